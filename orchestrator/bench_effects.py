"""What each optional effect costs: the quickstart with one effect switched at a time.

    python -m orchestrator.bench_effects [--scene cases/quickstart] [--steps N]

Every variant runs the same N fluid steps of the coupler loop (start-up excluded) and the
table shows the wall time per fluid step and its change against the scene as given. The
dry row is the same particles without gas, drag or coupling (LIGGGHTS' own loop time for
the same DEM steps): what the gas effects cost together.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from .bench_coupling import _with, coupled_loop, dem_alone_per_step
from .effects import effect_names
from .scene import Scene, load_scene


def variants(scene: Scene) -> list[tuple[str, Scene]]:
    c = scene.contact
    out = [("as given", scene)]
    out.append(("rotation off", _with(scene, particles={"rotation": False})))
    friction_off = {"friction": 0.0}
    if c.law == "hooke/stiffness":
        friction_off.update(kt_n_m=0.0, gammat_kg_s=0.0)
    out.append(("tangential friction off", _with(scene, contact=friction_off)))
    out.append(("one-way coupling", _with(scene, coupling={"two_way": False})))
    out.append(("laminar gas", _with(scene, gas={"turbulence": "laminar"})))
    out.append(("smoothed void fraction", _with(scene, coupling={"void_fraction": "smoothed"})))
    out.append(("linear gas interpolation", _with(scene, coupling={"velocity_interpolation": "linear"})))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default="cases/quickstart")
    ap.add_argument("--steps", type=int, default=300)
    args = ap.parse_args(argv)
    scene = load_scene(args.scene)
    k = scene.coupling.dem_steps_per_fluid_step
    rows = []
    base_effects = effect_names(scene)
    with tempfile.TemporaryDirectory(prefix="sandstorm-effects-") as tmp:
        work = Path(tmp)
        for i, (label, sc) in enumerate(variants(scene)):
            t = coupled_loop(sc, work / f"v{i}", args.steps)["loop_s"] / args.steps
            changed = sorted(base_effects ^ effect_names(sc))
            rows.append((label, t, ", ".join(changed) or "-"))
            print(f"[bench] {label}: {1e3 * t:.2f} ms per fluid step", flush=True)
        dry = dem_alone_per_step(scene, work, args.steps * k) * k
        rows.append(("dry (no gas, drag, coupling)", dry, "gas, k-epsilon, drag, two-way-coupling, coupled-run off"))
    base = rows[0][1]
    print(f"\n{scene.name}: {scene.particles.count} particles, {args.steps} fluid steps of {k} DEM steps\n")
    print(f"{'variant':32s} {'ms/fluid step':>14s} {'vs as given':>12s}  effects changed")
    for label, t, changed in rows:
        print(f"{label:32s} {1e3 * t:14.2f} {100 * (t - base) / base:+11.1f}%  {changed}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
