"""The LIGGGHTS input deck of a scene, assembled from one fragment per effect.

2D scenes are one layer of spheres in a 3D box: every centre at z = 0, z periodic with
a period of ``SLAB_PERIOD_DIAMETERS`` diameters (no particle meets its own image), and
no z velocity or x/y spin. Every contact normal, wall normal, gravity and drag then lies
in the x-y plane, so the motion stays exactly planar, while mass (pi d^3 rho / 6) and
moment of inertia (m d^2 / 10) are the sphere's. LIGGGHTS' ``dimension 2`` is not used:
it gives particles the mass of a disk (density x pi r^2) and, in ``nve/sphere``, the
inertia of a disk (m r^2 / 2).
"""

from __future__ import annotations

from ...inputs.effects import resolve_effects
from ...initial.placement import InitialState
from ...scene.model import FROZEN_TYPE
from ...scene import Scene
from ...scene.model import HertzContact
from ...inputs.templating import render
from ..base import CUTOFF_DIAMETERS, NEIGHBOUR_SKIN_DIAMETERS
from .exchange import restart_file_name

DECK_FILE = "in.liggghts"
DATA_FILE = "particles.data"
RESTART_DECK = "in.liggghts-restart"
"""The deck of a restarted run: it reads the checkpoint's restart file instead of the data file."""
CHECKPOINT_FILE = "dem.restart"
"""The LIGGGHTS restart file in a checkpoint (``orchestrator.rundir.checkpoint``)."""
CHECKPOINT_LINE = "sandstorm checkpoint"
"""What a dry run prints once it has written the restart file of a step (then complete)."""
SLAB_PERIOD_DIAMETERS = 4.0
"""z period of a 2D scene's single layer: beyond the neighbour cutoff (1.5 d), so no ghosts."""


def liggghts_density(scene: Scene) -> float:
    """The density LIGGGHTS is given: the sphere's, in 2D too (the deck is a 3D layer)."""
    return scene.particles.density_kg_m3


def model_args(scene: Scene) -> str:
    """``model ... tangential ... [rolling_friction ...]`` of pair_style gran and wall/gran."""
    c = scene.contact
    if isinstance(c, HertzContact):
        parts = ["model hertz"]
    else:
        parts = ["model hooke/stiffness"]
    parts.append("tangential history" if c.friction > 0 else "tangential no_history")
    if c.rolling_friction is not None:
        parts.append("rolling_friction cdt")
    return " ".join(parts)


def model_keywords(scene: Scene) -> str:
    """Model keywords; they follow the model list (pair) or the wall geometry (wall/gran)."""
    return "" if isinstance(scene.contact, HertzContact) else "absolute_damping on"


def atom_types(scene: Scene) -> int:
    """1 (the mobile grains), or 2 when the scene has a frozen bed (its grains are type 2)."""
    return FROZEN_TYPE if scene.bed is not None else 1


def run_segments(scene: Scene, first_step: int = 0) -> list[tuple[int, int]]:
    """The dry run's ``run`` commands as (up to step, checkpoint every): a restart file is written
    every ``dem_steps_per_checkpoint`` steps counted from step 0 (so a restart from the run's end,
    or with another interval, first runs up to the next multiple) and at the last step."""
    total, every = scene.time.steps, scene.dem_steps_per_checkpoint
    if not every:
        return [(total, 0)]
    segments = []
    if first_step % every:
        first_step = min(total, (first_step // every + 1) * every)
        segments.append((first_step, 0))
    if first_step < total:
        segments.append((total, every))
    return segments


def needs_step_zero(scene: Scene, restart_file: str | None) -> bool:
    """A restart with contact output and no contact history: LIGGGHTS defines the contact compute
    only at step 0 unless history data from the restart file is pending (friction > 0), so the
    deck sets the step to 0 for it and back before the run."""
    return restart_file is not None and scene.output.contacts and scene.contact.friction == 0


def deck_context(scene: Scene, restart_file: str | None = None, first_step: int = 0) -> dict:
    dom = scene.domain
    p = scene.particles
    dt = scene.time.dem_dt_s
    if dom.dimension == "2d":
        zb = "p"
    else:
        zb = "p" if dom.z_boundary == "periodic" else "f"
    return {
        "scene": scene,
        "c": scene.contact,
        "dimension": 3,
        "boundary": ("p" if dom.periodic_x else "f", "f", zb),
        "skin_m": NEIGHBOUR_SKIN_DIAMETERS * p.diameter_m,
        "bin_m": CUTOFF_DIAMETERS * p.diameter_m,
        "dt_s": dt,
        "model_args": model_args(scene),
        "model_keywords": model_keywords(scene),
        "rolling": scene.contact.rolling_friction is not None,
        "height_m": dom.height_y_m,
        "depth_m": scene.depth_m,
        "g": scene.gravity.acceleration_m_s2 if scene.gravity else 0.0,
        "frozen_type": FROZEN_TYPE,
        "frozen_what": _frozen_what(scene),
        "atom_types": atom_types(scene),
        "mobile_group": "mobile" if scene.bed else "all",
        "rotation": p.rotation,
        "two_d": dom.dimension == "2d",
        "processors": processor_grid(scene),
        "dump_every": scene.dem_steps_per_output,
        "thermo_every": scene.dem_steps_per_thermo,
        "steps": scene.time.steps,
        "duration_s": scene.time.duration_s,
        "dem_steps_per_fluid_step": scene.coupling.dem_steps_per_fluid_step if scene.coupling else 0,
        "restart_file": restart_file,
        "first_step": first_step,
        "reset_timestep": needs_step_zero(scene, restart_file),
        "run_segments": run_segments(scene, first_step) if scene.coupling is None else [],
        "checkpoint_every": scene.dem_steps_per_checkpoint,
        "checkpoint_line": CHECKPOINT_LINE,
        "restart_name": restart_file_name,
    }


def processor_grid(scene: Scene) -> str:
    """LIGGGHTS' ``processors`` grid: ranks split x (and z in 3D), never y, the vertical: a cut
    in y would leave the ranks above the bed with no grains and the ones below with all."""
    return "* 1 1" if scene.domain.dimension == "2d" else "* 1 *"


def _frozen_what(scene: Scene) -> str:
    bed = scene.bed
    if bed is None:
        return ""
    if bed.rough_layer_m is not None:
        return f"the generated rough layer, {bed.rough_layer_m} m thick"
    return f"the particles starting with centre at or below y = {bed.frozen_below_m} m"


def render_deck(scene: Scene, restart_file: str | None = None, first_step: int = 0) -> str:
    """The deck of a scene; with ``restart_file`` it continues from a LIGGGHTS restart file
    (written at DEM step ``first_step``) instead of reading the initial particles."""
    ctx = deck_context(scene, restart_file, first_step)
    names = [e.name for e in resolve_effects(scene)]
    head = (
        f"# LIGGGHTS deck for scene '{scene.name}', generated by sandstorm; do not edit.\n"
        f"# effects: {', '.join(names)}\n"
    )
    body = [render("liggghts", e.deck_fragment, **ctx) for e in resolve_effects(scene) if e.deck_fragment]
    return head + "\n".join(body)


def render_data_file(scene: Scene, state: InitialState) -> str:
    """A LIGGGHTS ``read_data`` file (atom_style granular) holding the initial state."""
    dom = scene.domain
    p = scene.particles
    n = state.count
    types = state.types
    if dom.dimension == "2d":
        zlo, zhi = -0.5 * SLAB_PERIOD_DIAMETERS * p.diameter_m, 0.5 * SLAB_PERIOD_DIAMETERS * p.diameter_m
    else:
        zlo, zhi = 0.0, scene.depth_m
    rho = liggghts_density(scene)
    lines = [
        f"LIGGGHTS data file for scene '{scene.name}' (sandstorm)",
        "",
        f"{n} atoms",
        f"{atom_types(scene)} atom types",
        "",
        f"0.0 {dom.length_x_m!r} xlo xhi",
        f"0.0 {dom.height_y_m!r} ylo yhi",
        f"{zlo!r} {zhi!r} zlo zhi",
        "",
        "Atoms",
        "",
    ]
    tail = f"{_g(p.diameter_m)} {_g(rho)}"
    lines.extend(f"{i + 1} {types[i]} {tail} {_row(state.position_m[i])}" for i in range(n))
    lines += ["", "Velocities", ""]
    v, w = state.velocity_m_s, state.angular_velocity_rad_s
    lines.extend(f"{i + 1} {_row(v[i])} {_row(w[i])}" for i in range(n))
    return "\n".join(lines) + "\n"


def _g(x: float) -> str:
    """Full double precision, plain text."""
    return f"{float(x):.17g}"


def _row(values) -> str:
    return " ".join(_g(x) for x in values)
