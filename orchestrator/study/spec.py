"""STUDY.toml: which base scene, which knobs and values, which setting is the reference.

    base = "../quickstart"              # scene file or case directory, relative to this file
    name = "quickstart"                 # optional: default is the study file's directory name
    jobs = 2                            # sweep points run at once (default: the machine's cores)
    dem = "liggghts"                    # or "reference"

    [overrides.time]                    # optional: deep-merged into the base scene first
    duration_s = 0.4

    [statistics]
    start_s = 0.2                       # window start (default: half the duration)
    bins = 100                          # equal bins of the lambda fit (as `sandstorm report`)
    replicates = 400                    # bootstrap replicates

    [[knobs]]
    name = "dt_fraction"
    values = [0.05, 0.1, 0.2]
    reference = 0.05                    # the most accurate value (must be one of values)

Every problem becomes one line naming the field, the value and what is allowed.
"""

from __future__ import annotations

import os
import tomllib
from pathlib import Path
from typing import Annotated, Any, Literal, Optional, Union

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from ..errors import SandstormError, SceneError, StudyError
from ..scene import Scene, load_scene, resolve_scene_path
from .knobs import KNOBS, ORDER, KnobError, closure_of, derive

Value = Union[bool, int, float, str]


class _Frozen(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)


class KnobSpec(_Frozen):
    name: str
    values: tuple[Value, ...] = Field(min_length=1)
    reference: Value
    slab_depth_diameters: Optional[Annotated[float, Field(gt=0, le=1000)]] = Field(
        None, description="dimension knob only: depth of the 3D slab in particle diameters")

    @model_validator(mode="after")
    def _check(self) -> "KnobSpec":
        if self.name not in KNOBS:
            raise ValueError(f"name = {self.name!r} is not a knob; allowed: {', '.join(KNOBS)}")
        knob = KNOBS[self.name]
        for i, v in enumerate(self.values):
            try:
                knob.check(v)
            except KnobError as exc:
                raise ValueError(f"values[{i}] = {v!r} for knob {self.name}: {exc}") from None
        if len(set(self.values)) != len(self.values):
            raise ValueError(f"values = {list(self.values)} of knob {self.name} repeat a value")
        if self.reference not in self.values:
            raise ValueError(f"reference = {self.reference!r} of knob {self.name} is not one of its values"
                             f" {list(self.values)}")
        if self.slab_depth_diameters is not None and self.name != "dimension":
            raise ValueError(f"slab_depth_diameters = {self.slab_depth_diameters} is only allowed with"
                             " the knob 'dimension'")
        return self

    @property
    def options(self) -> dict:
        return {"slab_depth_diameters": self.slab_depth_diameters} if self.slab_depth_diameters else {}


class Statistics(_Frozen):
    start_s: Optional[Annotated[float, Field(ge=0)]] = Field(
        None, description="statistics window start in s (default: half the run's duration)")
    bins: Annotated[int, Field(ge=1, le=10_000)] = 100
    replicates: Annotated[int, Field(ge=10, le=100_000)] = 400


class StudySpec(_Frozen):
    base: str = Field(description="the base scene: a scene file or case directory, relative to the study file")
    name: Optional[Annotated[str, Field(min_length=1, max_length=60, pattern=r"^[A-Za-z0-9_.-]+$")]] = None
    description: str = ""
    jobs: Optional[Annotated[int, Field(ge=1, le=1024)]] = Field(None, description="default: the machine's cores")
    dem: Literal["liggghts", "reference"] = "liggghts"
    overrides: dict[str, Any] = Field(default_factory=dict, description="scene sections deep-merged into the base")
    statistics: Statistics = Statistics()
    knobs: tuple[KnobSpec, ...] = Field(min_length=1)

    @model_validator(mode="after")
    def _check(self) -> "StudySpec":
        names = [k.name for k in self.knobs]
        for n in set(names):
            if names.count(n) > 1:
                raise ValueError(f"knob {n!r} is given {names.count(n)} times; give each knob once")
        return self

    @property
    def job_count(self) -> int:
        return self.jobs or os.cpu_count() or 1

    def knob(self, name: str) -> Optional[KnobSpec]:
        return next((k for k in self.knobs if k.name == name), None)

    def ordered_knobs(self) -> list[KnobSpec]:
        return sorted(self.knobs, key=lambda k: ORDER.index(k.name))


class Study:
    """A validated study: the spec, where it lives, the base and the reference scene."""

    def __init__(self, spec: StudySpec, path: Path, base: Scene, reference: Scene):
        self.spec = spec
        self.path = path
        self.base = base
        self.reference = reference

    @property
    def name(self) -> str:
        return self.spec.name or self.path.resolve().parent.name

    @property
    def window_s(self) -> tuple[float, float]:
        """The reference statistics window: [start, start + window_s reference] or [start, end]."""
        duration = self.reference.time.duration_s
        start = self.spec.statistics.start_s
        start = 0.5 * duration if start is None else start
        k = self.spec.knob("window_s")
        return start, (start + float(k.reference) if k is not None else duration)


def load_study(path: str | Path) -> Study:
    """Read and validate a study file, its base scene and its reference scene."""
    p = Path(path)
    if not p.is_file():
        raise StudyError(p, ["no such study file"])
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise StudyError(p, [f"cannot read the file: {exc}"]) from None
    except tomllib.TOMLDecodeError as exc:
        raise StudyError(p, [f"not valid TOML: {exc}"]) from None
    spec = study_from_dict(data, p)
    try:
        scene_path = resolve_scene_path(p.parent / spec.base)
    except SandstormError:
        raise StudyError(p, [f"base = {spec.base!r}: no scene file or case directory with scene.toml"
                             f" at {p.parent / spec.base}"]) from None
    base = load_scene(scene_path)
    if spec.overrides:
        try:
            base = derive(base, spec.overrides)
        except SceneError as exc:
            raise StudyError(p, [f"overrides: {q}" for q in exc.problems]) from None
    reference = base
    exact_dt = {"keep": "steps"} if spec.knob("dem_steps_per_fluid_step") is not None else {}
    for k in spec.ordered_knobs():
        reference = apply_knob(reference, k, k.reference, p, exact_dt if k.name == "dt_fraction" else {})
    tk = spec.knob("turbulence")
    if tk is not None:
        _check_distinct_closures(reference, tk, p)
    study = Study(spec, p, base, reference)
    t0, t1 = study.window_s
    duration = reference.time.duration_s
    if not t0 < t1 <= duration * (1 + 1e-9):
        raise StudyError(p, [f"statistics window [{t0:g}, {t1:g}] s (statistics.start_s and the window_s"
                             f" reference) must lie inside the run [0, {duration:g}] s and be non-empty"])
    wk = spec.knob("window_s")
    if wk is not None:
        for v in wk.values:
            if t0 + float(v) > duration * (1 + 1e-9):
                raise StudyError(p, [f"knobs.window_s value {v!r}: window [{t0:g}, {t0 + float(v):g}] s ends"
                                     f" after the run's duration {duration:g} s; allowed: <= {duration - t0:g}"])
    return study


def apply_knob(scene: Scene, knob: KnobSpec, value: Value, source: Path | str, extra: Optional[dict] = None) -> Scene:
    """The scene with one knob set, or a one-line StudyError naming knob, value and cause."""
    try:
        return KNOBS[knob.name].apply(scene, value, {**knob.options, **(extra or {})})
    except KnobError as exc:
        raise StudyError(source, [f"knobs.{knob.name} = {value!r}: {exc}"]) from None
    except SandstormError as exc:
        lines = str(exc).splitlines()
        raise StudyError(source, [f"knobs.{knob.name} = {value!r} gives an invalid scene: "
                                  + "; ".join(ln.split(": ", 1)[-1] for ln in lines)]) from None


def _check_distinct_closures(reference: Scene, knob: KnobSpec, source: Path) -> None:
    """Plain "mixing-length" keeps the reference's form: refuse two values that give the same closure."""
    seen: dict[str, Value] = {}
    for v in knob.values:
        closure = closure_of(apply_knob(reference, knob, v, source))
        if closure in seen:
            raise StudyError(source, [f"knobs.turbulence values {seen[closure]!r} and {v!r} give the same closure"
                                      f" {closure!r} (plain 'mixing-length' keeps the reference's form,"
                                      f" {reference.gas.mixing_length!r}); give one of them"])
        seen[closure] = v


def study_from_dict(data: dict[str, Any], source: str | Path = "<study>") -> StudySpec:
    try:
        return StudySpec.model_validate(data)
    except ValidationError as exc:
        errors = exc.errors()
        # a bad table in a list also fails the list's minimum length (pydantic counts the valid items):
        # the table's own line says it all
        inside = {e["loc"][0] for e in errors if len(e["loc"]) > 1 and isinstance(e["loc"][1], int)}
        errors = [e for e in errors if not (e["type"] == "too_short" and len(e["loc"]) == 1 and e["loc"][0] in inside)]
        raise StudyError(source, [_describe(e) for e in errors]) from None


def _describe(err: dict[str, Any]) -> str:
    loc = "".join(f"[{x}]" if isinstance(x, int) else f".{x}" for x in err["loc"]).lstrip(".") or "(top level)"
    msg = err["msg"]
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, "):]
    if err["type"] == "missing":
        model = _model_at(err["loc"][:-1])
        field = model.model_fields.get(err["loc"][-1]) if model else None
        about = f" ({field.description})" if field is not None and field.description else ""
        return f"{loc}: required field is missing{about}"
    if err["type"] == "too_short":
        least = (err.get("ctx") or {}).get("min_length", 1)
        return f"{loc} = {_show(err.get('input'))}: give at least {least} (an empty list is not allowed)"
    if err["type"] == "extra_forbidden":
        model = _model_at(err["loc"][:-1])
        allowed = f"; allowed fields: {', '.join(model.model_fields)}" if model else ""
        return f"{loc}: unknown field (value {_show(err.get('input'))}){allowed}"
    if err["type"] == "value_error":
        return f"{loc}: {msg}" if loc != "(top level)" else msg
    return f"{loc} = {_show(err.get('input'))}: {msg[0].lower() + msg[1:]}"


def _model_at(loc: tuple) -> Optional[type[BaseModel]]:
    model: Any = StudySpec
    for part in loc:
        if isinstance(part, int):
            continue
        fields = getattr(model, "model_fields", {})
        if part not in fields:
            return None
        ann = fields[part].annotation
        model = next((a for a in (ann, *getattr(ann, "__args__", ())) if isinstance(a, type)
                      and issubclass(a, BaseModel)), None)
    return model


def _show(value: Any) -> str:
    if isinstance(value, dict):
        return "{...}"
    text = repr(value)
    return text if len(text) < 60 else text[:57] + "..."
