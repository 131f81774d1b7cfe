"""The forcing rewritten in a gas time directory: the top's tau, and epsilon for k-epsilon."""

from __future__ import annotations

import pytest

from orchestrator.errors import SetupError
from orchestrator.gas.case import case_options, render_case, write_case
from orchestrator.gas.forcing import set_forcing
from orchestrator.scene import load_scene, scene_from_dict


def _scene(u_star: float, turbulence: str):
    d = load_scene("cases/quickstart").model_dump(mode="json")
    d["gas"]["friction_velocity_m_s"] = u_star
    d["gas"]["turbulence"] = turbulence
    return scene_from_dict(d)


def _top(text: str) -> str:
    patches = text[text.index("boundaryField"):]
    return patches[patches.index("top"):].split("}")[0]


@pytest.mark.parametrize("turbulence", ["mixing-length", "k-epsilon"])
def test_the_forcing_is_set_in_the_time_directory(tmp_path, turbulence):
    old, new = _scene(3.5, turbulence), _scene(2.0, turbulence)
    write_case(render_case(old, case_options(old)), tmp_path)
    before = {f.name: f.read_text() for f in (tmp_path / "0").iterdir()}
    assert set_forcing(tmp_path / "0", old, case_options(old)) == []
    assert {f.name: f.read_text() for f in (tmp_path / "0").iterdir()} == before
    changed = set_forcing(tmp_path / "0", new, case_options(new))
    assert changed == (["U", "epsilon"] if turbulence == "k-epsilon" else ["U"])
    fresh = tmp_path / "fresh"
    write_case(render_case(new, case_options(new)), fresh)
    for name in changed:  # the top patch now reads as a case set up with the new u* from the start
        assert _top((tmp_path / "0" / name).read_text()) == _top((fresh / "0" / name).read_text()), name
    assert (tmp_path / "0" / "U").read_text().count("tau") == before["U"].count("tau")


def test_a_time_directory_without_the_top_stress_is_refused(tmp_path):
    (tmp_path / "U").write_text("boundaryField\n{\n    top\n    {\n        type zeroGradient;\n    }\n}\n")
    with pytest.raises(SetupError, match="no top patch with the entry"):
        set_forcing(tmp_path, _scene(1.0, "mixing-length"), case_options(_scene(1.0, "mixing-length")))
