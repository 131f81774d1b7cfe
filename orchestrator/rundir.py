"""Run directories: render every input file of a scene, then write them atomically.

Rendering produces a ``{relative path: text}`` mapping first, so nothing is
written when any part fails; each file is written under a temporary name and
renamed into place, so no file is ever left half-written.
"""

from __future__ import annotations

import json
import os
import platform
from pathlib import Path
from typing import Mapping

from . import __version__
from .contact_theory import contact_numbers
from .dem.liggghts.deck import liggghts_density
from .bed_layer import scene_layer
from .effects import resolve_effects
from .errors import SandstormError
from .gas.initial import scene_start
from .placement import initial_state
from .scene import Scene

RUN_JSON = "run.json"
GAS_CASE_DIR = "gas"


def derived_numbers(scene: Scene) -> dict:
    t = scene.time
    out = dict(contact_numbers(scene))
    out.update(
        steps=t.steps,
        particle_output_every_steps=scene.dem_steps_per_output,
        particle_outputs=scene.particle_outputs,
        liggghts_density=liggghts_density(scene),
        slab_depth_m=scene.depth_m,
        solid_volume_fraction_of_box=scene.particles.count
        * scene.particles.mass_kg
        / scene.particles.density_kg_m3
        / (scene.domain.length_x_m * scene.domain.height_y_m * scene.depth_m),
    )
    layer = scene_layer(scene)
    if layer is not None:
        out.update(layer.as_dict())
        out.update(particles_total=scene.particles.count + layer.count)
    if scene.gas is not None:
        out.update(top_shear_stress_pa=scene.gas.shear_stress_pa, friction_velocity_m_s=scene.gas.u_star_m_s)
    if scene.coupling is not None:
        out.update(fluid_steps=scene.fluid_steps)
        start = scene_start(scene)
        out.update(gas_initial_state=start.record if start is not None else "at rest (U = 0)")
    return out


def run_record(scene: Scene, scene_path: str | None, dem: str) -> dict:
    return {
        "sandstorm_version": __version__,
        "scene_file": scene_path,
        "dem_solver": dem,
        "effects": [e.name for e in resolve_effects(scene)],
        "scene": scene.model_dump(mode="json"),
        "derived": derived_numbers(scene),
        "host": {"python": platform.python_version(), "machine": platform.machine()},
    }


def render_run_files(scene: Scene, scene_path: str | None = None, dem: str = "liggghts") -> dict[str, str]:
    """Every input file of the run, keyed by path relative to the run directory."""
    from .dem.registry import make_solver

    initial_state(scene, source=scene_path or "<scene>")  # placement problems name the scene file
    files: dict[str, str] = dict(make_solver(dem, scene).input_files())
    if scene.gas is not None:
        from .gas.case import render_case

        for rel, text in render_case(scene).items():
            files[f"{GAS_CASE_DIR}/{rel}"] = text
    files[RUN_JSON] = json.dumps(run_record(scene, scene_path, dem), indent=2) + "\n"
    return files


def write_files(files: Mapping[str, str], out_dir: Path) -> None:
    out_dir.mkdir(parents=True, exist_ok=True)
    for rel, text in files.items():
        write_atomic(out_dir / rel, text)


def write_atomic(path: Path, text: str | bytes) -> None:
    """Write to ``path.tmp-<pid>`` then rename: readers see the old file or the whole new one."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    mode = "wb" if isinstance(text, bytes) else "w"
    with open(tmp, mode) as fh:
        fh.write(text)
    os.replace(tmp, path)


def prepare_run_dir(out_dir: Path, force: bool = True) -> Path:
    """Create the run directory; refuse a path that is a file."""
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise SandstormError(f"run directory {out_dir} exists and is not a directory")
    out_dir.mkdir(parents=True, exist_ok=True)
    return out_dir.resolve()
