"""docs/scene-reference.md is generated from the schema, and the annotated scene of
docs/howto/scene-file.md is a scene the schema accepts (pure Python: no solver runs)."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

from orchestrator.scene import scene_from_dict
from orchestrator.scene import reference

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "scene-reference.md"
HOWTO = ROOT / "docs" / "howto" / "scene-file.md"
REGENERATE = "PYTHONPATH=. python -m orchestrator.scene.reference > docs/scene-reference.md"


def test_the_committed_page_is_the_generated_one():
    assert PAGE.read_text(encoding="utf-8") == reference.render(), (
        f"docs/scene-reference.md is not what the schema gives: run `{REGENERATE}` and commit the page")


def test_every_field_has_a_description():
    missing = [path for path, field in reference.all_fields().items()
               if not (field.description or reference.NOTES.get(path))]
    assert not missing, ("fields without a description (give Field(description=...) in"
                         f" orchestrator/scene/model.py): {', '.join(missing)}")


def test_each_note_is_for_a_field_the_schema_leaves_undescribed():
    fields = reference.all_fields()
    unknown = [path for path in reference.NOTES if path not in fields]
    assert not unknown, f"reference.NOTES names fields the schema does not have: {', '.join(unknown)}"
    described = [path for path in reference.NOTES if fields[path].description]
    assert not described, ("the schema describes these fields now; delete their reference.NOTES entries:"
                           f" {', '.join(described)}")


def test_units_follow_the_name():
    for path in reference.all_fields():
        name = path.rsplit(".", 1)[-1]
        unit = reference._unit(name)
        if name.endswith(("_m", "_s", "_pa")):
            assert unit, path
    assert reference._unit("viscosity_pa_s") == "Pa s"
    assert reference._unit("friction_velocity_m_s") == "m/s"
    assert reference._unit("angular_velocity_rad_s") == "rad/s"
    assert reference._unit("count") == ""


def test_every_table_has_its_section():
    page = reference.render()
    for heading in ("The top level", "`[domain]`", "`[particles]`", "`[[particles.explicit]]`",
                    '`[contact]` with law = "hertz"', '`[contact]` with law = "hooke/stiffness"',
                    "`[time]`", "`[output]`", "`[gas]`", "`[gas.mesh]`", "`[gas.solver]`", "`[coupling]`"):
        assert f"\n## {heading}\n" in page, heading


def _example() -> str:
    text = HOWTO.read_text(encoding="utf-8")
    blocks = re.findall(r"```toml\n(.*?)```", text, flags=re.S)
    assert blocks, "docs/howto/scene-file.md has no ```toml block"
    return blocks[0]


def test_the_annotated_scene_loads():
    scene = scene_from_dict(tomllib.loads(_example()), source=HOWTO)
    assert scene.name


def test_the_annotated_scene_names_only_real_fields():
    """Every key of the example, also in its commented-out lines, is a field of its table."""
    fields = reference.all_fields()
    section = ""
    wrong = []
    for line in _example().splitlines():
        head = re.match(r"^#?\s*\[\[?([A-Za-z_.]+)\]\]?", line)
        if head:
            section = head.group(1)
            continue
        for key in re.findall(r"(?:^#?\s*|;\s*)([a-z][a-z0-9_]*)\s*=", line):
            path = f"{section}.{key}" if section else key
            if path not in fields:
                wrong.append(path)
    assert not wrong, f"docs/howto/scene-file.md names fields the schema does not have: {', '.join(wrong)}"
