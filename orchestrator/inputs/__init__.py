"""Stage 3, the inputs: the effects a scene asks for and the Jinja templates they render into the
LIGGGHTS deck and the OpenFOAM case (an InputSet: file name to text)."""
