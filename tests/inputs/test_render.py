"""Generated decks: periodic x, effect fragments exactly when asked, no gas unless asked."""

from __future__ import annotations

import copy
import json
import math
import re

import pytest

from orchestrator.dem.liggghts.deck import liggghts_density, render_data_file, render_deck
from orchestrator.inputs.effects import EFFECTS, effect_names
from orchestrator.initial.placement import initial_state
from orchestrator.run.inputs import render_run_files
from orchestrator.scene import scene_from_dict

from ..conftest import case_dict


def _variants():
    """Scenes switching each optional effect on and off."""
    base = case_dict("settling")
    out = {"settling": base}
    v = copy.deepcopy(base)
    v["gravity"] = None
    del v["gravity"]
    out["no-gravity"] = v
    v = copy.deepcopy(base)
    v["walls"] = {"bottom": True, "top": True}
    out["top-wall"] = v
    v = copy.deepcopy(base)
    v["bed"] = {"frozen_below_m": 0.001}
    out["frozen-bed"] = v
    v = copy.deepcopy(base)
    v["bed"] = {"rough_layer_m": 0.001}
    out["rough-bed"] = v
    v = copy.deepcopy(base)
    v["particles"]["rotation"] = False
    out["no-rotation"] = v
    v = copy.deepcopy(base)
    v["output"]["contacts"] = False
    out["no-contacts"] = v
    v = copy.deepcopy(base)
    v["domain"].update(dimension="3d", depth_z_m=0.002, z_boundary="walls")
    out["3d-walls"] = v
    v = copy.deepcopy(base)
    v["contact"]["rolling_friction"] = 0.1
    out["rolling"] = v
    out["hertz"] = case_dict("binary-collision")
    out["coupled"] = case_dict("quickstart")
    return {k: scene_from_dict(d) for k, d in out.items()}


VARIANTS = _variants()
FRAGMENT_EFFECTS = [e for e in EFFECTS if e.deck_fragment]


@pytest.mark.parametrize("name", sorted(VARIANTS))
def test_fragments_present_exactly_when_asked(name):
    scene = VARIANTS[name]
    deck = render_deck(scene)
    asked = effect_names(scene)
    for effect in FRAGMENT_EFFECTS:
        marker = f"# --- {effect.name}:"
        assert (marker in deck) == (effect.name in asked), f"{effect.name} in {name}"


def test_every_optional_effect_is_exercised_both_ways():
    seen_on = set().union(*(effect_names(s) for s in VARIANTS.values()))
    seen_off = set().union(*({e.name for e in EFFECTS} - effect_names(s) for s in VARIANTS.values()))
    optional = {e.name for e in FRAGMENT_EFFECTS} - {"box", "integration", "particle-output", "run"}
    assert optional <= seen_on and optional <= seen_off


def test_periodic_x_and_2d():
    deck = render_deck(VARIANTS["settling"])
    assert re.search(r"^boundary\s+p f p$", deck, re.M)
    # one layer of spheres in a 3D box: LIGGGHTS' dimension 2 would integrate disks
    assert re.search(r"^dimension\s+3$", deck, re.M)
    assert "enforce2d" not in deck
    assert "thermo_modify   lost error" in deck


def test_3d_walls_deck():
    deck = render_deck(VARIANTS["3d-walls"])
    assert re.search(r"^boundary\s+p f f$", deck, re.M)
    assert "zplane 0.0" in deck and "zplane 0.002" in deck
    assert "enforce2d" not in deck


def test_rotation_off_uses_plain_nve():
    assert re.search(r"fix\s+integrate all nve$", render_deck(VARIANTS["no-rotation"]), re.M)
    assert "nve/sphere" in render_deck(VARIANTS["settling"])


def test_frozen_bed_integrates_only_mobile():
    deck = render_deck(VARIANTS["frozen-bed"])
    assert "fix             integrate mobile nve/sphere" in deck
    # one mechanism for every frozen grain: atom type 2, chosen when the data file is written
    assert re.search(r"^group\s+frozen type 2$", deck, re.M)
    assert "region" not in deck
    v = case_dict("settling")
    v["bed"] = {"frozen_below_m": 0.004}
    scene = scene_from_dict(v)
    data = render_data_file(scene, initial_state(scene))
    rows = [ln.split() for ln in data.split("Atoms")[1].split("Velocities")[0].strip().splitlines()]
    below = [float(r[5]) <= 0.004 for r in rows]
    assert 0 < sum(below) < len(rows) and [r[1] for r in rows] == ["2" if b else "1" for b in below]


def test_scene_without_bed_has_one_atom_type():
    deck = render_deck(VARIANTS["settling"])
    assert "peratomtypepair 1 1500.0\n" in deck and "frozen" not in deck
    assert "1 atom types" in render_data_file(VARIANTS["settling"], initial_state(VARIANTS["settling"]))


def test_dry_scene_renders_no_gas_case():
    files = render_run_files(VARIANTS["settling"])
    assert not any(k.startswith("gas/") for k in files)
    assert set(files) == {"in.liggghts", "particles.data", "run.json"}
    rec = json.loads(files["run.json"])
    assert "gas" not in rec["effects"] and rec["scene"]["gas"] is None


def test_coupled_scene_renders_gas_case_and_no_run_command():
    scene = VARIANTS["coupled"]
    files = render_run_files(scene)
    gas = {k for k in files if k.startswith("gas/")}
    # the coupled default closure, the mixing length: nu_t only, no k or epsilon to transport
    assert {"gas/system/blockMeshDict", "gas/system/controlDict", "gas/0/U", "gas/0/nut"} <= gas
    assert "gas/0/k" not in gas and "gas/0/epsilon" not in gas
    assert "RASModel        bedMixingLength;" in files["gas/constant/turbulenceProperties"]
    assert "form            airVelocity;" in files["gas/constant/turbulenceProperties"]
    for closure, model in (("k-epsilon", "kEpsilon"), ("k-epsilon-two-phase", "twoPhaseKEpsilon")):
        data = copy.deepcopy(case_dict("quickstart"))
        data["gas"]["turbulence"] = closure
        keps = render_run_files(scene_from_dict(data))
        assert {"gas/0/k", "gas/0/epsilon", "gas/0/nut"} <= set(keps)
        assert f"RASModel        {model};" in keps["gas/constant/turbulenceProperties"]
    deck = files["in.liggghts"]
    assert not re.search(r"^run\s", deck, re.M)
    assert "fix             drag all couple/cfd/force" in deck
    laminar = copy.deepcopy(case_dict("quickstart"))
    laminar["gas"]["turbulence"] = "laminar"
    lam = render_run_files(scene_from_dict(laminar))
    assert "gas/0/k" not in lam and "gas/0/epsilon" not in lam


def test_run_json_derived_numbers():
    scene = VARIANTS["settling"]
    rec = json.loads(render_run_files(scene)["run.json"])
    d = rec["derived"]
    m = 2650 * math.pi * 0.33e-3**3 / 6
    assert d["particle_mass_kg"] == pytest.approx(m, rel=1e-12)
    assert d["contact_time_pair_s"] == pytest.approx(math.pi / math.sqrt(1500 / (m / 2) - (0.002 / m) ** 2), rel=1e-12)
    assert d["dt_over_contact_time"] == pytest.approx(2e-6 / d["contact_time_pair_s"])
    assert d["steps"] == 125000
    # docs/physics.md (the grains): e = 0.69 with m_eff = m and 0.59 with m_eff = m/2 (not the paper's 0.85)
    assert d["restitution_wall"] == pytest.approx(0.69, abs=0.005)
    assert d["restitution_pair"] == pytest.approx(0.59, abs=0.005)


def test_2d_layer_has_true_density_and_room_in_z():
    scene = VARIANTS["settling"]
    assert liggghts_density(scene) == scene.particles.density_kg_m3
    text = render_data_file(scene, initial_state(scene))
    zlo, zhi = (float(v) for v in text.split("zlo zhi")[0].splitlines()[-1].split())
    # the z period exceeds the neighbour cutoff (2 r + skin = 1.5 d): no particle meets its image
    assert zhi - zlo > 1.5 * scene.particles.diameter_m and zlo < 0 < zhi


def test_data_file_full_precision_and_no_overlap():
    scene = VARIANTS["settling"]
    state = initial_state(scene)
    text = render_data_file(scene, state)
    assert "np.float64" not in text and "2000 atoms" in text
    pos = state.position_m
    from scipy.spatial import cKDTree

    lx = scene.domain.length_x_m
    tree = cKDTree(pos[:, :2] % [lx, 1e9], boxsize=[lx, 1e9])
    assert not tree.query_pairs(scene.particles.diameter_m)
    assert pos[:, 1].min() >= scene.particles.fill_y_min_m - 1e-12
    assert pos[:, 1].max() <= scene.particles.fill_y_max_m + 1e-12


def test_strict_undefined_catches_missing_variables():
    import jinja2

    from orchestrator.inputs.templating import render

    with pytest.raises(jinja2.UndefinedError):
        render("liggghts", "gravity.j2")


def test_seed_case_is_the_papers():
    """cases/seed-2010 renders with the paper's numbers (docs/physics.md, the seed case) and passes pre-flight."""
    from orchestrator.checks.preflight import preflight

    scene = scene_from_dict(case_dict("seed-2010"))
    d = json.loads(render_run_files(scene)["run.json"])["derived"]
    assert d["particle_mass_kg"] == pytest.approx(4.99e-8, rel=1e-3)
    assert d["restitution_pair"] == pytest.approx(0.59, abs=0.005)
    assert d["restitution_wall"] == pytest.approx(0.69, abs=0.005)
    assert d["contact_time_pair_s"] == pytest.approx(1.3e-5, rel=0.02)
    assert d["fluid_steps"] == 450_000 and d["steps"] == 4_500_000
    assert d["friction_velocity_m_s"] == pytest.approx(3.5, rel=1e-3)
    assert not [f for f in preflight(scene) if f.level == "error"]
