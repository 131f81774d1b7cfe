"""Knob -> scene: each knob moves what it names and keeps the rest; the plan; scenes back to TOML."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from orchestrator.scene.contact_theory import contact_numbers
from orchestrator.errors import StudyError
from orchestrator.scene import load_scene, scene_from_dict
from orchestrator.study.knobs import KNOBS, TURBULENCE_VALUES, KnobError, closure_of, contact_time_s, derive
from orchestrator.study.metrics import QOIS, Estimate
from orchestrator.study.plan import REFERENCE_ID, plan
from orchestrator.scene.tomlfile import scene_toml
from orchestrator.study.spec import KnobSpec, apply_knob, load_study
from orchestrator.study.table import Error, StudyRow, describe, table_lines

ROOT = Path(__file__).resolve().parents[2]
QUICK = load_scene(ROOT / "cases" / "quickstart")


def knob(name, value, **kw):
    return KNOBS[name].apply(QUICK, value, kw)


def test_dt_fraction_keeps_the_fluid_step():
    sc = knob("dt_fraction", 0.1)
    k = sc.coupling.dem_steps_per_fluid_step
    assert sc.coupling.fluid_dt_s == pytest.approx(QUICK.coupling.fluid_dt_s)
    assert sc.time.dem_dt_s * k == pytest.approx(sc.coupling.fluid_dt_s)
    # the nearest whole number of DEM steps per fluid step
    assert k == round(QUICK.coupling.fluid_dt_s / (0.1 * contact_time_s(QUICK)))
    assert sc.time.dem_dt_s / contact_time_s(sc) == pytest.approx(0.1, rel=0.05)
    exact = knob("dt_fraction", 0.1, keep="steps")
    assert exact.time.dem_dt_s == pytest.approx(0.1 * contact_time_s(QUICK))
    assert exact.coupling.dem_steps_per_fluid_step == QUICK.coupling.dem_steps_per_fluid_step


def test_stiffness_keeps_restitution_and_dt_over_tc():
    sc = knob("stiffness_factor", 4.0)
    assert sc.contact.kn_n_m == 4 * QUICK.contact.kn_n_m and sc.contact.kt_n_m == 4 * QUICK.contact.kt_n_m
    before, after = contact_numbers(QUICK), contact_numbers(sc)
    assert after["restitution_pair"] == pytest.approx(before["restitution_pair"], rel=1e-9)
    assert after["contact_time_pair_s"] == pytest.approx(before["contact_time_pair_s"] / 2, rel=1e-9)
    assert after["dt_over_contact_time"] == pytest.approx(before["dt_over_contact_time"], rel=1e-9)
    assert sc.coupling.fluid_dt_s == pytest.approx(QUICK.coupling.fluid_dt_s)
    hertz = derive(QUICK, {"contact": {"law": "hertz", "youngs_modulus_pa": 1e8, "poisson_ratio": 0.3,
                                       "restitution": 0.8, "friction": 0.4, "kn_n_m": None, "kt_n_m": None,
                                       "gamman_kg_s": None, "gammat_kg_s": None}})
    stiff = KNOBS["stiffness_factor"].apply(hertz, 10.0, {})
    assert stiff.contact.youngs_modulus_pa == pytest.approx(1e9)
    # the same dt / t_c up to the rounding to whole DEM steps per fluid step
    assert contact_numbers(stiff)["dt_over_contact_time"] == pytest.approx(
        contact_numbers(hertz)["dt_over_contact_time"], rel=0.05)


def test_grid_steps_width_drag_and_dimension():
    g = knob("cells_y", 20)
    assert (g.gas.mesh.cells_x, g.gas.mesh.cells_y) == (3, 20)
    s = knob("dem_steps_per_fluid_step", 20)
    assert s.time.dem_dt_s == QUICK.time.dem_dt_s and s.coupling.fluid_dt_s == pytest.approx(4e-5)
    w = knob("width_m", 0.06)
    assert (w.domain.length_x_m, w.particles.count, w.gas.mesh.cells_x) == (0.06, 3000, 12)
    assert knob("drag_law", "gidaspow").coupling.drag_law == "gidaspow"
    slab = knob("dimension", "3d", slab_depth_diameters=3.0)
    assert slab.domain.dimension == "3d" and slab.domain.z_boundary == "periodic"
    assert slab.domain.depth_z_m == pytest.approx(3 * QUICK.particles.diameter_m)
    assert slab.particles.count == 3 * QUICK.particles.count and slab.gas.mesh.cells_z == 1
    back = KNOBS["dimension"].apply(slab, "2d", {})
    assert back.domain.dimension == "2d" and back.domain.depth_z_m is None
    assert back.particles.count == QUICK.particles.count
    assert knob("window_s", 0.1) == QUICK


def test_knobs_refuse_a_scene_without_the_section():
    dry = load_scene(ROOT / "cases" / "settling")
    k = KnobSpec(name="drag_law", values=("gidaspow",), reference="gidaspow")
    with pytest.raises(StudyError, match=r"knobs.drag_law = 'gidaspow': knob drag_law needs a \[coupling\]"):
        apply_knob(dry, k, "gidaspow", "s.toml")
    soft = KnobSpec(name="stiffness_factor", values=(1e-9,), reference=1e-9)
    hertz = load_scene(ROOT / "cases" / "bounce")
    with pytest.raises(StudyError, match="knobs.stiffness_factor = 1e-09 gives an invalid scene"):
        apply_knob(hertz, soft, 1e-9, "s.toml")


@pytest.mark.parametrize("case", ["quickstart", "seed-2010", "binary-collision", "binary-collision/oblique.toml"])
def test_scene_toml_round_trips(case):
    sc = load_scene(ROOT / "cases" / case)
    assert scene_from_dict(tomllib.loads(scene_toml(sc, "a\nheader"))) == sc


def test_plan_is_the_reference_then_one_knob_at_a_time(tmp_path):
    p = tmp_path / "study.toml"
    p.write_text(f"""
base = "{ROOT / 'cases' / 'quickstart'}"
[overrides.time]
duration_s = 0.3
[[knobs]]
name = "window_s"
values = [0.05, 0.15]
reference = 0.15
[[knobs]]
name = "dt_fraction"
values = [0.1, 0.05, 0.2]
reference = 0.05
[[knobs]]
name = "dem_steps_per_fluid_step"
values = [10, 5]
reference = 10
""")
    st = load_study(p)
    ref = st.reference
    # the reference: dt = t_c / 20 exactly with 10 DEM steps per fluid step
    assert ref.time.dem_dt_s == pytest.approx(0.05 * contact_time_s(ref))
    assert ref.coupling.dem_steps_per_fluid_step == 10
    assert st.window_s == pytest.approx((0.15, 0.3))
    points = plan(st)
    assert [x.label for x in points] == [REFERENCE_ID, "window_s=0.05", "dt_fraction=0.1", "dt_fraction=0.2",
                                         "dem_steps_per_fluid_step=5"]
    assert len({x.id for x in points}) == len(points)
    win = points[1]
    assert not win.needs_run and win.window_s == pytest.approx((0.15, 0.2)) and win.scene.time == ref.time
    dt = points[2].scene
    assert dt.coupling.fluid_dt_s == pytest.approx(ref.coupling.fluid_dt_s)  # one knob moved, fluid step kept
    assert dt.coupling.dem_steps_per_fluid_step == 5
    steps = points[4].scene
    assert steps.time.dem_dt_s == ref.time.dem_dt_s and steps.coupling.dem_steps_per_fluid_step == 5
    assert all(math.isclose(x.scene.time.duration_s, 0.3) for x in points)


def test_turbulence_sets_the_closure_and_only_the_closure():
    base = derive(QUICK, {"gas": {"turbulence": "k-epsilon", "mixing_length": "solid-fraction"}})
    t = KNOBS["turbulence"]
    for value, closure, form in [("laminar", "laminar", "solid-fraction"),
                                 ("k-epsilon-two-phase", "k-epsilon-two-phase", "solid-fraction"),
                                 ("mixing-length", "mixing-length", "solid-fraction"),  # keeps the scene's form
                                 ("mixing-length/air-velocity", "mixing-length", "air-velocity"),
                                 ("mixing-length/solid-fraction", "mixing-length", "solid-fraction")]:
        sc = t.apply(base, t.check(value), {})
        assert (sc.gas.turbulence, sc.gas.mixing_length) == (closure, form), value
        assert closure_of(sc) == (f"mixing-length/{form}" if closure == "mixing-length" else closure)
        # nothing else moves
        assert sc.model_copy(update={"gas": base.gas}) == base
        assert sc.gas.model_copy(update={"turbulence": "k-epsilon", "mixing_length": "solid-fraction"}) == base.gas
    assert t.apply(derive(base, {"gas": {"turbulence": "laminar"}}), "k-epsilon", {}).gas.turbulence == "k-epsilon"


def test_turbulence_values_are_the_scene_closures_and_bad_ones_name_them():
    assert set(TURBULENCE_VALUES) == {"k-epsilon", "k-epsilon-two-phase", "mixing-length", "laminar",
                                      "mixing-length/air-velocity", "mixing-length/solid-fraction"}
    for v in TURBULENCE_VALUES:  # every value is a valid scene
        KNOBS["turbulence"].apply(QUICK, v, {})
    for bad in ("k-omega", "mixing-length/von-karman", "K-Epsilon", 1, True):
        with pytest.raises(KnobError, match="allowed: 'k-epsilon', 'k-epsilon-two-phase', 'mixing-length',"
                                            " 'laminar', 'mixing-length/air-velocity', 'mixing-length/solid-fraction'"):
            KNOBS["turbulence"].check(bad)


def test_turbulence_refuses_a_dry_scene():
    dry = load_scene(ROOT / "cases" / "settling")
    k = KnobSpec(name="turbulence", values=("laminar",), reference="laminar")
    with pytest.raises(StudyError, match=r"knobs.turbulence = 'laminar': knob turbulence needs a \[gas\] section"):
        apply_knob(dry, k, "laminar", "s.toml")


def test_turbulence_points_have_safe_ids_and_the_table_names_the_closure(tmp_path):
    p = tmp_path / "study.toml"
    p.write_text(f"""
base = "{ROOT / 'cases' / 'quickstart'}"
[overrides.gas]
turbulence = "mixing-length"
mixing_length = "air-velocity"
[[knobs]]
name = "turbulence"
values = ["k-epsilon", "mixing-length/solid-fraction", "laminar"]
reference = "k-epsilon"
""")
    st = load_study(p)
    assert st.reference.gas.turbulence == "k-epsilon"
    points = plan(st)
    assert [x.id for x in points] == [REFERENCE_ID, "turbulence-mixing-length_solid-fraction", "turbulence-laminar"]
    assert [x.label for x in points][1] == "turbulence=mixing-length/solid-fraction"
    assert [closure_of(x.scene) for x in points] == ["k-epsilon", "mixing-length/solid-fraction", "laminar"]
    assert [describe(x)["turbulence"] for x in points] == ["k-epsilon", "mixing-length/solid-fraction", "laminar"]
    nan = Estimate(math.nan, math.nan, "not run")
    rows = [StudyRow(x, "ok", 1.0, 1.0, False, {k: nan for k in QOIS}, {k: Error(*[math.nan] * 4) for k in QOIS})
            for x in points]
    head, rule, ref_line, long_line = table_lines(rows)[:4]
    assert long_line.startswith("turbulence=mixing-length/solid-fraction ok")  # the column fits the label
    assert head.index("status") == long_line.index(" ok") + 1


def test_seed_is_a_replicate_other_grains_same_physics():
    from orchestrator.initial.placement import initial_state
    cloud = load_scene(ROOT / "cases" / "wind-tunnel" / "cloud.toml")
    sc = KNOBS["seed"].apply(cloud, 7, {})
    assert sc.particles.seed == 7 and cloud.particles.seed != 7
    assert sc.model_copy(update={"particles": cloud.particles}) == cloud
    n = cloud.particles.count  # the mobile grains come first; the rough layer is drawn with the seed too
    a, b = initial_state(cloud).position_m[:n], initial_state(sc).position_m[:n]
    assert a.shape == b.shape and not np.allclose(a, b)
    lattice = derive(QUICK, {"bed": None})
    with pytest.raises(KnobError, match="changes nothing.*'lattice'"):
        KNOBS["seed"].apply(lattice, 7, {})
    assert KNOBS["seed"].check(0) == 0
    for bad in (-1, 1.5, True, "7"):
        with pytest.raises(KnobError, match="whole number >= 0"):
            KNOBS["seed"].check(bad)
