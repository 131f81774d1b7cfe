"""The report of a run: figures (matplotlib Agg), CSV tables and the HTML page.

    figures   the seed's Figs. 3-12 with bootstrap bands, plus Q(t) and the packing
    tables    CSV writers (the HDF5 store is orchestrator.stats.store)
    opening   the page's top: the last snapshot drawn by orchestrator.view, the link to the movie
    html      report.html from templates/report/ (Jinja2, StrictUndefined)
    findings  the seed paper's findings (docs/physics.md, the seed paper's findings) checked: yes / no / cannot tell
    cli       main(run_dir, window, bins, out) for ``sandstorm report``
"""
