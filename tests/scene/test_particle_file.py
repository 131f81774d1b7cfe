"""placement = "file": the grains of a CSV next to the scene, exactly as the same [[particles.explicit]]
tables; every malformed file is one line naming particles.file, the line and what is allowed; the
path survives being written elsewhere (scene_toml, derive, a study's points)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from orchestrator.scene.contact_theory import contact_numbers
from orchestrator.errors import SceneError
from orchestrator.initial.placement import initial_state
from orchestrator.scene import load_scene, scene_from_dict
from orchestrator.scene.particle_file import HEADER, write_particle_file
from orchestrator.scene.tomlfile import scene_toml
from orchestrator.study.knobs import derive
from orchestrator.study.plan import plan
from orchestrator.study.runner import write_point
from orchestrator.study.spec import load_study
from orchestrator.checks.bounds import initial_overlap_m

from ..conftest import CASES, case_dict

FIELDS = ("position_m", "velocity_m_s", "angular_velocity_rad_s", "types")
ROW = "0.004,0.005,0.005,0.5,0.0,0.0,0.0,0.0,0.0"
ROW2 = "0.006,0.005,0.005,-0.5,0.0,0.0,0.0,0.0,0.0"


def grains(n: int = 6, seed: int = 3) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Full-precision floats (17 significant digits) inside binary-collision's 1 cm box."""
    rng = np.random.default_rng(seed)
    return rng.uniform(0.001, 0.009, (n, 3)), rng.normal(0.0, 0.3, (n, 3)), rng.normal(0.0, 50.0, (n, 3))


def explicit_dict(pos, vel, omg) -> dict:
    data = case_dict("binary-collision")
    data["particles"].update(count=len(pos), explicit=[
        {"position_m": p.tolist(), "velocity_m_s": v.tolist(), "angular_velocity_rad_s": w.tolist()}
        for p, v, w in zip(pos, vel, omg)])
    return data


def file_scene(directory: Path, count: int, csv: str = "grains.csv") -> Path:
    """binary-collision with placement = "file" and a relative ``csv``, as directory/scene.toml."""
    data = case_dict("binary-collision")
    part = data["particles"]
    part.pop("explicit")
    part.update(count=count, placement="file", file=csv)
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / "scene.toml"
    path.write_text(scene_toml(scene_from_dict(data)))
    return path


def assert_same_state(a, b) -> None:
    for k in FIELDS:
        x, y = getattr(a, k), getattr(b, k)
        assert x.dtype == y.dtype and np.array_equal(x, y), k


@pytest.fixture
def case(tmp_path):
    """A file scene in tmp_path/case and its explicit twin: (scene path, explicit scene)."""
    pos, vel, omg = grains()
    path = file_scene(tmp_path / "case", len(pos))
    write_particle_file(path.parent / "grains.csv", pos, vel, omg)
    return path, scene_from_dict(explicit_dict(pos, vel, omg))


def test_the_file_gives_the_explicit_state(case):
    path, explicit = case
    scene = load_scene(path)
    assert scene.particles.placement == "file" and scene.particles.explicit == ()
    assert_same_state(initial_state(scene), initial_state(explicit))
    assert contact_numbers(scene) == contact_numbers(explicit)
    assert initial_overlap_m(scene) == initial_overlap_m(explicit)


def test_the_relative_path_is_stored_absolute(case):
    path, _ = case
    assert load_scene(path).particles.file == str((path.parent / "grains.csv").resolve())


def test_written_elsewhere_it_still_finds_the_file(case, tmp_path, monkeypatch):
    path, explicit = case
    scene = load_scene(path)
    moved = tmp_path / "elsewhere" / "deeper"
    moved.mkdir(parents=True)
    (moved / "round-trip.toml").write_text(scene_toml(scene))
    (moved / "derived.toml").write_text(scene_toml(derive(scene, {"time": {"duration_s": 1e-3}})))
    monkeypatch.chdir(moved)
    for name in ("round-trip.toml", "derived.toml"):
        again = load_scene(name)
        assert again.particles.file == scene.particles.file
        assert_same_state(initial_state(again), initial_state(explicit))


def test_a_study_point_written_elsewhere_finds_the_file(case, tmp_path):
    path, explicit = case
    study = tmp_path / "study" / "study.toml"
    study.parent.mkdir()
    study.write_text('base = "../case"\n[[knobs]]\nname = "dt_fraction"\nvalues = [0.05, 0.1]\nreference = 0.05\n')
    points = plan(load_study(study))
    assert len(points) == 2
    for p in points:
        scene_file = write_point(p, tmp_path / "out" / p.id, "")
        assert load_scene(scene_file) == p.scene
        assert_same_state(initial_state(load_scene(scene_file)), initial_state(explicit))


BAD_FILES = [
    ("missing", None, ["no-such.csv'", "no such file (a CSV of the grains; a relative path is read from the"
                       " scene file's directory)"]),
    ("header", "x,y,z,vx,vy,vz,wx,wy,wz\n" + ROW + "\n" + ROW2 + "\n",
     ["line 1 is 'x,y,z,vx,vy,vz,wx,wy,wz'; the header must be", repr(HEADER)]),
    ("no spin columns", "x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s\n0.004,0.005,0.005,0.5,0,0\n0.006,0.005,0.005,-0.5,0,0\n",
     ["line 1 is 'x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s'; the header must be"]),
    ("empty", "", ["line 1 is ''; the header must be"]),
    ("columns", f"{HEADER}\n{ROW}\n0.006,0.005,0.005,-0.5,0.0,0.0,0.0,0.0\n",
     ["line 3 has 8 columns; allowed: 9 (x_m,y_m,z_m,vx_m_s"]),
    ("blank line", f"{HEADER}\n{ROW}\n\n{ROW2}\n", ["line 3 has 1 column; allowed: 9"]),
    ("nan", f"{HEADER}\n0.004,0.005,0.005,0.5,nan,0.0,0.0,0.0,0.0\n{ROW2}\n",
     ["line 2 vy_m_s = nan is not finite; allowed: a finite number"]),
    ("inf", f"{HEADER}\n{ROW}\n-inf,0.005,0.005,-0.5,0.0,0.0,0.0,0.0,0.0\n", ["line 3 x_m = -inf is not finite"]),
    ("text", f"{HEADER}\n{ROW}\n0.006,0.005,0.005,-0.5,0.0,0.0,0.0,0.0,fast\n",
     ["line 3 wz_rad_s = 'fast' is not a number"]),
    ("too few rows", f"{HEADER}\n{ROW}\n", ["holds 1 row but particles.count = 2; allowed: one row per particle"]),
    ("too many rows", f"{HEADER}\n{ROW}\n{ROW2}\n{ROW2}\n", ["holds 3 rows but particles.count = 2"]),
]


@pytest.mark.parametrize("text, expected", [b[1:] for b in BAD_FILES], ids=[b[0] for b in BAD_FILES])
def test_a_bad_file_is_one_clear_line(tmp_path, text, expected):
    csv = "no-such.csv" if text is None else "grains.csv"
    path = file_scene(tmp_path / "case", 2, csv)
    if text is not None:
        (path.parent / csv).write_text(text)
    with pytest.raises(SceneError) as info:
        load_scene(path)
    msg = str(info.value)
    assert len(msg.splitlines()) == 1, msg
    assert msg.startswith(f"{path}: particles.file = {str((path.parent / csv).resolve())!r}"), msg
    for piece in expected:
        assert piece in msg, f"{piece!r} missing from: {msg}"


def test_the_placement_reads_the_file_too(tmp_path):
    """A scene built from a dict (no load_scene) meets the same checks when its grains are placed."""
    csv = tmp_path / "grains.csv"
    csv.write_text(f"{HEADER}\n{ROW}\n")
    data = case_dict("binary-collision")
    data["particles"].pop("explicit")
    data["particles"].update(placement="file", file=str(csv))
    with pytest.raises(SceneError, match=r"^cases/x.toml: particles.file = .* holds 1 row but particles.count = 2"):
        initial_state(scene_from_dict(data), source="cases/x.toml")


def _placed(tmp_path: Path, case_name: str, rows: list[str], **sections):
    """The initial state of a case with placement = "file" and these rows; ``sections`` replace the case's."""
    csv = tmp_path / "grains.csv"
    csv.write_text("\n".join([HEADER, *rows]) + "\n")
    data = {**case_dict(case_name), **sections}
    data["particles"].pop("explicit", None)
    data["particles"].update(placement="file", file=str(csv), count=len(rows))
    return initial_state(scene_from_dict(data), source="s.toml")


def test_rows_outside_the_box_are_named_by_line(tmp_path):
    with pytest.raises(SceneError) as info:
        _placed(tmp_path, "binary-collision", [ROW, "0.02,0.005,0.011,0.0,0.0,0.0,0.0,0.0,0.0"])
    assert str(info.value).splitlines() == ["s.toml: particles.file line 3 x_m = 0.02 is outside [0, 0.01]",
                                            "s.toml: particles.file line 3 z_m = 0.011 is outside [0, 0.01]"]


def test_rows_in_the_rough_layer_are_refused(tmp_path):
    """bounce with bed.rough_layer_m = 0.01: every grain starts one radius above it, as for explicit."""
    with pytest.raises(SceneError, match=r"particles.file line 2 y_m = 0.01 is outside \[0.0105, .*one radius above"
                                         r" bed.rough_layer_m"):
        _placed(tmp_path, "bounce", ["0.005,0.01,0.0,0.05,0.0,0.0,0.0,0.0,0.0"], bed={"rough_layer_m": 0.01})


def test_in_2d_rows_stay_in_the_plane(tmp_path):
    with pytest.raises(SceneError, match=r"particles.file: in 2D, z_m, vz_m_s, wx_rad_s and wy_rad_s must be 0"
                                         r"; line 2 is not \(1 row in all\)"):
        _placed(tmp_path, "bounce", ["0.005,0.005,0.0,0.0,0.0,0.0,3.0,0.0,0.0"])


def test_the_launched_cases_load():
    """The threshold study's launched starts: short scenes, their grains in shared CSVs."""
    threshold = CASES / "wind-tunnel" / "threshold"
    files = {p.name: load_scene(p).particles for p in sorted(threshold.glob("launched*.toml"))}
    assert sorted(files) == ["launched-lift-0.4.toml", "launched30-0.4.toml", "launched5-0.3.toml",
                             "launched5-0.4.toml", "launched5-0.5.toml"]
    assert {Path(p.file).name for n, p in files.items() if n.startswith("launched5-")} == {"launched5.csv"}
    assert all(p.placement == "file" and Path(p.file).parent == threshold for p in files.values())
