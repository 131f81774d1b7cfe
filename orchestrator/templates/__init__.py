"""The Jinja templates of every generated input file, shipped as package data.

    liggghts/   one LIGGGHTS deck fragment per effect
    openfoam/   the OpenFOAM case (0/, constant/, system/)
    report/     the report page
"""
