"""sandstorm: coupled CFD-DEM of wind-blown sand, orchestrating LIGGGHTS and OpenFOAM."""

__version__ = "0.1.0"
