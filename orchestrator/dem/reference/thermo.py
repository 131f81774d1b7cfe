"""``log.reference``, the reference DEM's thermo log: one format for standalone and coupled runs.

    reference DEM (NumPy) for scene 'NAME': N particles, 2d, hooke, dt = 2e-06 s, S steps
    frozen particles: F; neighbour skin 0.000165 m; inertia 1.2e-12 kg m2
    Step Atoms KinEng RotKinEng CPU
    0 150 0 0 0.0012
    ...

Thermo lines are the only lines that start with a digit (the columns of the LIGGGHTS log:
step, particles, translational and rotational kinetic energy in J, wall time in s since the
log was opened).
"""

from __future__ import annotations

from ...initial.placement import particle_total
from ...scene import Scene
from .engine import ReferenceEngine

COLUMNS = "Step Atoms KinEng RotKinEng CPU"


def header(scene: Scene, engine: ReferenceEngine) -> str:
    """The lines before the first thermo line: the run, the engine's numbers, the columns."""
    return (f"reference DEM (NumPy) for scene '{scene.name}': {particle_total(scene)} particles,"
            f" {scene.domain.dimension}, {scene.contact.law}, dt = {scene.time.dem_dt_s:g} s,"
            f" {scene.time.steps} steps\n"
            f"frozen particles: {int((~engine.mobile).sum())}; neighbour skin {engine.skin:g} m;"
            f" inertia {engine.inertia:.6g} kg m2\n"
            f"{COLUMNS}\n")


def line(engine: ReferenceEngine, cpu_s: float) -> str:
    """The thermo line of the engine's current step."""
    ke, rke = engine.kinetic_energy()
    return f"{engine.step_count} {engine.n} {ke:.8g} {rke:.8g} {cpu_s:.6g}\n"
