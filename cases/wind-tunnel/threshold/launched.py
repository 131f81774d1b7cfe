"""Write a "launched" start: the bed at rest from a finished run, a few of its top grains launched.

    .venv/bin/python cases/wind-tunnel/threshold/launched.py [--lift] RUN_DIR OUT.toml [N] [UX] [UY] [USTAR]

The scene is RUN_DIR's (run.json) with placement = "file": the mobile grains where they are in
the last snapshot (velocities zero), except the N highest (default 30, 5 %), which start with
(UX, UY) m/s (default 1.0, 0.6: a hop 18 mm high, like a saltating grain leaving the bed); USTAR replaces
the run's gas.friction_velocity_m_s. The grains go to a CSV next to OUT named after it without its
last "-" part, the u* (launched5-0.4.toml: launched5.csv), so the scenes of one start at several u*
share one file; an existing file with other grains is refused, not overwritten.
Default: every grain of the snapshot is written (the rough layer's frozen grains too) and
bed.frozen_below_m (between the highest frozen centre and the lowest mobile one) freezes the layer's
grains again, so the bed is exactly the snapshot's. With --lift: only the mobile grains, the rough
layer regenerated from the same seed, and the whole mobile bed lifted so that every grain is one
radius above the layer's cap (the scene check's rule for rough_layer_m); the lifted bed falls back
and its top grains meet the log-law wind 0.3 mm higher than at rest: a burst, not a gentle start. The air starts
from the closure's log law as in cloud.toml. Without the cloud the air keeps its momentum: this
tests whether saltation, once some grains fly, sustains itself at the scene's u*.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
from orchestrator.output.particles import particle_files, read_particles
from orchestrator.scene import scene_from_dict
from orchestrator.scene.particle_file import particle_file_text
from orchestrator.scene.tomlfile import scene_toml


def main(run_dir: Path, out: Path, n: int = 30, ux: float = 1.0, uy: float = 0.6, ustar: float | None = None,
         lift_mode: bool = False) -> None:
    info = json.loads((run_dir / "run.json").read_text())
    scene = info["scene"]
    if ustar is not None:
        scene["gas"]["friction_velocity_m_s"] = ustar
    step, path = particle_files(run_dir)[-1]
    frame = read_particles(path, step)
    mobile = frame.types != 2
    vmax = float(np.linalg.norm(frame.velocity_m_s[mobile], axis=1).max())
    if lift_mode:
        pos = frame.position_m[mobile].copy()
        # the scene check wants every mobile grain at least one radius above the layer's cap
        # (bed.rough_layer_m + r); grains at rest sit lower, in the layer's hollows: lift the whole bed
        r = 0.5 * scene["particles"]["diameter_m"]
        lift = max(0.0, scene["bed"]["rough_layer_m"] + r - float(pos[:, 1].min())) + 1e-6
        pos[:, 1] += lift
        how = (f"the bed lifted by {lift * 1e3:.3f} mm (the check wants every grain one\n"
               "radius above the rough layer's cap; it settles back within the first hundredths of a second).\n")
        candidates = np.arange(len(pos))
    else:
        pos = frame.position_m.copy()
        y_frozen = float(frame.position_m[~mobile, 1].max())
        y_mobile = float(frame.position_m[mobile, 1].min())
        if y_mobile <= y_frozen:
            raise SystemExit(f"no gap between the frozen ({y_frozen}) and the mobile grains ({y_mobile}): use --lift")
        frozen_below = 0.5 * (y_frozen + y_mobile)
        scene["bed"] = {"frozen_below_m": frozen_below}
        how = (f"the rough layer's {int((~mobile).sum())} grains written too and frozen by bed.frozen_below_m =\n"
               f"{frozen_below:.4g} m (its highest centre {y_frozen:.4g}, the lowest mobile one {y_mobile:.4g} m): the bed exactly as at rest.\n")
        candidates = np.nonzero(mobile)[0]
    top = candidates[np.argsort(pos[candidates, 1])[-n:]]
    vel = np.zeros_like(pos, dtype=float)
    vel[top] = [ux, uy, 0.0]
    grains = grains_file(out)
    write_grains(grains, pos, vel)
    part = scene["particles"]
    for k in ("fill_y_min_m", "fill_y_max_m", "explicit"):
        part.pop(k, None)
    part["placement"] = "file"
    part["file"] = grains.name
    part["count"] = len(pos)
    t_snap = step * scene["time"]["dem_dt_s"]
    name = Path(out).stem
    scene["name"] = f"threshold-{name}"
    scene["description"] = (f"the bed at rest of {run_dir} at {t_snap:.2f} s, its {n} highest grains launched"
                            f" at ({ux}, {uy}) m/s; u* = {scene['gas']['friction_velocity_m_s']} m/s")
    d = scene["particles"]["diameter_m"]
    mass = scene["particles"]["density_kg_m3"] * np.pi * d**3 / 6.0
    area = scene["domain"]["length_x_m"] * d
    clean = _drop_none(scene)
    header = (
        "Wind-tunnel validation (docs/validation/wind-tunnel.md, section 8): a launched start instead of the falling cloud.\n"
        f"Written by cases/wind-tunnel/threshold/launched.py from {run_dir} (snapshot at {t_snap:.2f} s, the\n"
        f"fastest grain then {vmax:.2g} m/s): the {int(mobile.sum())} mobile grains of that bed at rest, the {n} highest\n"
        f"launched at ({ux}, {uy}) m/s; " + how + grains_note(grains.name, len(pos)) +
        "Why: the cloud (600 grains, 25 times the air column's mass) drains the air near the bed while it lands;\n"
        "here the air starts undisturbed (the log law, as in cloud.toml)\n"
        f"and only a few grains fly ({n} grains: {n * mass / area:.3g} kg/m2 in the air, against Q / u_grain ~ 0.015-0.03\n"
        "kg/m2 in steady saltation at u* = 0.4-0.5 m/s): does saltation sustain itself at this u*?\n"
        "\n"
        f"    sandstorm run {out} --out runs/{name}\n"
    )
    Path(out).write_text(scene_toml(scene_from_dict(clean, source=str(out)), header))


def grains_file(out: Path) -> Path:
    """The start's CSV: OUT's name without its last "-" part (the u*), next to OUT."""
    return Path(out).with_name(Path(out).stem.rsplit("-", 1)[0] + ".csv")


def write_grains(path: Path, pos: np.ndarray, vel: np.ndarray) -> None:
    """Write the grains at rest but the launched ones (no spin); a file already there must hold
    the same grains (another u* of this start), else the scenes sharing it would change."""
    text = particle_file_text(pos, vel, np.zeros_like(vel))
    if path.exists() and path.read_text() != text:
        raise SystemExit(f"{path} holds other grains (another start): give OUT another name")
    path.write_text(text)


def grains_note(name: str, count: int) -> str:
    """The header's line on where the grains are."""
    return (f"The {count} grains (position, velocity, spin) are the rows of {name}, next to this file\n"
            "(particles.placement = \"file\"; a scene of this start at another u* shares it).\n")


def _drop_none(d):
    if isinstance(d, dict):
        return {k: _drop_none(v) for k, v in d.items() if v is not None}
    if isinstance(d, list):
        return [_drop_none(v) for v in d]
    return d


if __name__ == "__main__":
    a = sys.argv[1:]
    lift_mode = "--lift" in a
    a = [x for x in a if x != "--lift"]
    main(Path(a[0]), Path(a[1]), *(int(a[2]),) if len(a) > 2 else (), *(float(x) for x in a[3:6]), lift_mode=lift_mode)
