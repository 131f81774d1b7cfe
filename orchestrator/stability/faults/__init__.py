"""The fault campaign (``sandstorm stability --faults``): seeded trials that start a small coupled
run, hurt it once (SIGKILL of the coupler, the LIGGGHTS worker or sandFoam, SIGTERM of the
coupler, or a full disk: a small tmpfs on the run directory), check that it stopped clearly,
left no process and no half-written file, restart it, and check the finished run against an
uninterrupted one (bit for bit with the reference DEM). ``plan`` draws the trials, ``inject``
starts runs and hurts them, ``checks`` judges the outputs, ``trial`` runs one trial,
``campaign`` all of them, ``report`` writes the table, CSV and figure."""

from .campaign import run_campaign
from .plan import KINDS, Trial, draw

__all__ = ["KINDS", "Trial", "draw", "run_campaign"]
