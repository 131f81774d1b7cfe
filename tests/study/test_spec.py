"""STUDY.toml validation: every bad input is one line naming the field, the value and what is allowed."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from orchestrator.cli import app
from orchestrator.errors import StudyError
from orchestrator.study.spec import load_study

ROOT = Path(__file__).resolve().parents[2]

GOOD = """
base = "{base}"
[overrides.time]
duration_s = 0.3
[statistics]
start_s = 0.1
[[knobs]]
name = "dem_steps_per_fluid_step"
values = [10, 20]
reference = 10
[[knobs]]
name = "window_s"
values = [0.1, 0.2]
reference = 0.2
"""


def write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "study.toml"
    p.write_text(text.replace("{base}", str(ROOT / "cases" / "quickstart")))
    return p


def problem(tmp_path: Path, text: str) -> str:
    with pytest.raises(StudyError) as exc:
        load_study(write(tmp_path, text))
    msg = str(exc.value)
    assert len(msg.splitlines()) == 1, msg
    return msg


def test_a_good_study_loads(tmp_path):
    st = load_study(write(tmp_path, GOOD))
    assert st.reference.time.duration_s == 0.3
    assert st.window_s == pytest.approx((0.1, 0.3))
    assert st.spec.job_count >= 1
    assert st.name == tmp_path.name


@pytest.mark.parametrize("edit, expected", [
    (('name = "dem_steps_per_fluid_step"', 'name = "timestep"'),
     "knobs[0]: name = 'timestep' is not a knob; allowed: stiffness_factor, dt_fraction"),
    (("reference = 10", "reference = 30"), "knobs[0]: reference = 30 of knob dem_steps_per_fluid_step is not one of"),
    (("values = [10, 20]", "values = [10, 2.5]"),
     "knobs[0]: values[1] = 2.5 for knob dem_steps_per_fluid_step: allowed: a whole number >= 1"),
    (("values = [10, 20]", "values = [10, 10]"), "repeat a value"),
    (("values = [10, 20]", "values = []"), "knobs[0].values = []: "),
    (("start_s = 0.1", "start_s = -1"), "statistics.start_s = -1: input should be greater than or equal to 0"),
    (("start_s = 0.1", "strat_s = 0.1"), "statistics.strat_s: unknown field (value 0.1); allowed fields: start_s"),
    (("values = [0.1, 0.2]", "values = [0.25, 0.2]"), "ends after the run's duration 0.3 s; allowed: <= 0.2"),
    (("duration_s = 0.3", "duration_s = -0.3"), "time.duration_s = -0.3: input should be greater than 0"),
    (('base = "{base}"', 'base = "nowhere"'), "base = 'nowhere': no scene file or case directory"),
    (('base = "{base}"', ''), "base: required field is missing"),
])
def test_bad_values_are_one_line(tmp_path, edit, expected):
    msg = problem(tmp_path, GOOD.replace(*edit))
    assert expected in msg, msg
    assert msg.startswith(str(tmp_path / "study.toml"))


def test_a_knob_given_twice(tmp_path):
    twice = GOOD + '[[knobs]]\nname = "window_s"\nvalues = [0.1]\nreference = 0.1\n'
    assert "knob 'window_s' is given 2 times" in problem(tmp_path, twice)


def test_a_knob_the_scene_cannot_take(tmp_path):
    dry = GOOD.replace('"{base}"', f'"{ROOT / "cases" / "settling"}"').replace("duration_s = 0.3", "duration_s = 0.3")
    msg = problem(tmp_path, dry)
    assert "knobs.dem_steps_per_fluid_step = 10: knob dem_steps_per_fluid_step needs a [coupling] section" in msg


def test_the_cli_prints_one_line_and_exits_2(tmp_path):
    path = write(tmp_path, GOOD.replace("reference = 10", "reference = 30"))
    result = CliRunner().invoke(app, ["study", str(path)])
    assert result.exit_code == 2
    assert "Traceback" not in result.output
    proc = subprocess.run([sys.executable, "-m", "orchestrator.cli", "study", str(path)], capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "reference = 30" in lines[0]


TURB = """
base = "{base}"
[overrides.gas]
turbulence = "k-epsilon"
mixing_length = "air-velocity"
[[knobs]]
name = "turbulence"
values = ["k-epsilon", "k-epsilon-two-phase", "mixing-length/solid-fraction", "laminar"]
reference = "k-epsilon"
"""


def test_a_turbulence_study_loads(tmp_path):
    st = load_study(write(tmp_path, TURB.replace('reference = "k-epsilon"', 'reference = "laminar"')))
    assert st.base.gas.turbulence == "k-epsilon" and st.reference.gas.turbulence == "laminar"
    assert st.spec.knob("turbulence").values[2] == "mixing-length/solid-fraction"


ALLOWED = ("allowed: 'k-epsilon', 'k-epsilon-two-phase', 'mixing-length', 'laminar', 'mixing-length/air-velocity',"
           " 'mixing-length/solid-fraction'")


@pytest.mark.parametrize("edit, expected", [
    (('"laminar"]', '"k-omega"]'), f"knobs[0]: values[3] = 'k-omega' for knob turbulence: {ALLOWED}"),
    (('"mixing-length/solid-fraction"', '"mixing-length/li-sawamoto"'),
     f"knobs[0]: values[2] = 'mixing-length/li-sawamoto' for knob turbulence: {ALLOWED}"),
    (('"laminar"]', '2]'), f"knobs[0]: values[3] = 2 for knob turbulence: {ALLOWED}"),
    (('reference = "k-epsilon"', 'reference = "mixing-length"'),
     "knobs[0]: reference = 'mixing-length' of knob turbulence is not one of its values"),
    # plain "mixing-length" keeps the reference's form: the same closure as an explicit value
    (('"laminar"]', '"mixing-length/air-velocity", "mixing-length"]'),
     "knobs.turbulence values 'mixing-length/air-velocity' and 'mixing-length' give the same closure"
     " 'mixing-length/air-velocity'"),
    (('reference = "k-epsilon"', 'reference = "mixing-length/solid-fraction"'), None),
])
def test_bad_turbulence_values_are_one_line(tmp_path, edit, expected):
    text = TURB.replace(*edit)
    if expected is None:  # the reference's own form, reached through plain "mixing-length"
        text = text.replace('"laminar"]', '"mixing-length"]')
        expected = ("knobs.turbulence values 'mixing-length/solid-fraction' and 'mixing-length' give the same"
                    " closure 'mixing-length/solid-fraction' (plain 'mixing-length' keeps the reference's form,"
                    " 'solid-fraction'); give one of them")
    msg = problem(tmp_path, text)
    assert expected in msg, msg
    assert msg.startswith(str(tmp_path / "study.toml"))


def test_turbulence_needs_gas(tmp_path):
    dry = TURB.replace('"{base}"', f'"{ROOT / "cases" / "settling"}"').replace(
        '[overrides.gas]\nturbulence = "k-epsilon"\nmixing_length = "air-velocity"\n', "")
    assert "knobs.turbulence = 'k-epsilon': knob turbulence needs a [gas] section" in problem(tmp_path, dry)
