"""The package tree is the pipeline: each stage imports only from the stages before it.

The order is the one data flows in (docs/architecture.md). ``errors`` and ``output`` (the file
formats every stage reads or writes) sit below every stage; ``cli`` and ``api`` above them all.
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[2] / "orchestrator"

STAGES = (
    "errors", "scene", "initial", "inputs", "checks", "runtime", "rundir", "output",
    "coupling", "gas", "dem", "stats", "run", "view", "report", "study", "validation",
    "stability", "bench", "api", "cli",
)


def _stage(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "orchestrator"


def _imports(path: Path) -> list[str]:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
        package = parts
    else:
        package = parts[:-1]
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target == "orchestrator":
                found.extend(f"orchestrator.{a.name}" for a in node.names)
            else:
                found.append(target)
        elif isinstance(node, ast.Import):
            found.extend(a.name for a in node.names)
    return [t for t in found if t.startswith("orchestrator.")]


def test_every_top_level_module_belongs_to_a_stage():
    names = {p.stem if p.is_file() else p.name for p in PACKAGE.iterdir()
             if (p.suffix == ".py" or (p.is_dir() and (p / "__init__.py").exists()))}
    names.discard("__init__")
    assert names <= set(STAGES), f"not in the pipeline's order: {sorted(names - set(STAGES))}"


def test_no_import_runs_back_up_the_pipeline():
    rank = {s: i for i, s in enumerate(STAGES)}
    back = []
    for path in sorted(PACKAGE.rglob("*.py")):
        here = _stage(".".join(path.relative_to(PACKAGE.parent).with_suffix("").parts))
        if here not in rank:
            continue
        for target in _imports(path):
            there = _stage(target)
            if there in rank and rank[there] > rank[here]:
                back.append(f"{path.relative_to(PACKAGE.parent)} ({here}) imports {target} ({there})")
    assert not back, "imports that run back up the pipeline:\n" + "\n".join(back)
