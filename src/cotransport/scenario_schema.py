"""The scenario file's schema: pydantic models with unknown keys refused, and the value
types they check (numbers with units, sizes, poses, polygons, ids, times, probabilities).

The same models give the JSON Schema (`cotransport.schema`, docs/scenarios.md). A
validation error becomes one `ScenarioError` line (`_validate`), its key path and a
message; the geometry is checked after, by `cotransport.scenario`.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from typing import Annotated, Any, Literal, TypeVar

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    PlainValidator,
    ValidationError,
    WithJsonSchema,
    model_validator,
)
from pydantic_core import PydanticCustomError
from shapely.geometry import Polygon
from shapely.geometry.polygon import orient
from shapely.validation import explain_validity

from cotransport.geometry import ring_of
from cotransport.params import (
    UnitError,
    parse_quantity,
    suggest,
)
from cotransport.planner.tasks import DEFAULT as DEFAULT_TASKS
from cotransport.scenario_limits import (
    _EPS,
    MAX_EXTRA_BYTES,
    MAX_NAME_CHARS,
    MAX_OBJECTS,
    MAX_OBSTACLES,
    MAX_ROBOTS,
    MAX_SEED,
    MAX_TEXT_CHARS,
    MAX_VERTICES,
    MAX_WORLD_M,
    _fail,
    _fmt,
    _short,
)

# --- value types (pydantic plain validators with one-line messages) -----------------


def _bad(message: str) -> PydanticCustomError:
    # The message goes in the context: a literal template would choke on braces.
    return PydanticCustomError("bad_value", "{message}", {"message": message})


def _number(value: Any, unit: str, *, positive: bool = False) -> float:
    if isinstance(value, str):
        try:
            value = parse_quantity(value, unit)
        except UnitError as exc:
            raise _bad(str(exc)) from None
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise _bad(f"expected a number ({unit}), got {_short(value)}")
    if isinstance(value, int) and abs(value) > 1e300:  # math.isfinite would overflow
        raise _bad(f"expected a finite number ({unit}), got {_short(value)}")
    if not math.isfinite(value):
        raise _bad(f"expected a finite number ({unit}), got {_short(value)}")
    if positive and value <= 0:
        raise _bad(f"must be positive, got {value!r}")
    return float(value)


def _numbers(value: Any, units: Sequence[str], shape: str, *, positive: bool = False) -> tuple:
    """A list of len(units) numbers in those units; `shape` describes it for messages."""
    if not isinstance(value, list | tuple) or len(value) != len(units):
        raise _bad(f"must be {shape}, got {_short(value)}")
    out = []
    for v, unit in zip(value, units, strict=True):
        if isinstance(v, str):  # a unit problem gets its own, more precise message
            try:
                parse_quantity(v, unit)
            except UnitError as exc:
                raise _bad(str(exc)) from None
        try:
            out.append(_number(v, unit, positive=positive))
        except PydanticCustomError:
            raise _bad(f"must be {shape}, got {_short(value)}") from None
    return tuple(out)


def _size(value: Any) -> tuple[float, float]:
    return _numbers(value, ("m", "m"), "two positive numbers [length, width] (m)", positive=True)


def _world_size(value: Any) -> tuple[float, float]:
    size = _size(value)
    if max(size) > MAX_WORLD_M:
        raise _bad(f"at most {MAX_WORLD_M:g} m a side (got {_fmt(max(size))} m)")
    return size


def _point(value: Any) -> tuple[float, float]:
    return _numbers(value, ("m", "m"), "[x, y] (m)")


def _pose(value: Any) -> tuple[float, float, float]:
    return _numbers(value, ("m", "m", "rad"), "[x, y, heading] (m, m, rad)")


def _points(value: list[Any] | tuple[Any, ...]) -> list[tuple[float, float]]:
    """Each item as an [x, y] point; a bad one is named by its index."""
    out = []
    for i, p in enumerate(value):
        try:
            out.append(_point(p))
        except PydanticCustomError as exc:
            raise _bad(f"point {i}: {exc.message()}") from None
    return out


def _polygon(value: Any) -> tuple[tuple[float, float], ...]:
    if not isinstance(value, list | tuple) or len(value) < 3:
        raise _bad(f"must be a list of at least three [x, y] points (m), got {_short(value)}")
    if len(value) > MAX_VERTICES:
        raise _bad(f"at most {MAX_VERTICES:,} vertices (got {len(value):,})")
    points = _points(value)
    poly = Polygon(points)
    if poly.convex_hull.area <= _EPS:
        raise _bad("invalid polygon: it has no area (its points are collinear)")
    if not poly.is_valid:
        raise _bad(f"invalid polygon: {_validity(poly)}")
    return ring_of(orient(poly, sign=1.0))  # counter-clockwise, as the spec wants


def _validity(poly: Polygon) -> str:
    # shapely says "Self-intersection[6.5 1.5]"; say "self-intersection at (6.5, 1.5)".
    why = explain_validity(poly)
    m = re.fullmatch(r"(.*?)\s*\[(\S+) (\S+)\]", why)
    return f"{m[1].lower()} at ({m[2]}, {m[3]})" if m else why


def _duration(value: Any) -> float:
    return _number(value, "s", positive=True)


def _seed(value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise _bad(f"must be an integer, got {_short(value)}")
    if value < 0:
        raise _bad(f"must be zero or positive, got {_short(value)}")
    if value > MAX_SEED:
        raise _bad(f"at most 2**63 - 1 (got {_short(value)})")
    return value


def _count(value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise _bad(f"must be an integer, got {_short(value)}")
    if value < 1:
        raise _bad(f"must be at least 1, got {_short(value)}")
    if value > MAX_ROBOTS:
        raise _bad(f"at most {MAX_ROBOTS:,} robots (got {_short(value)})")
    return value


def _ident(value: Any) -> str:
    if not isinstance(value, str):
        raise _bad(f"must be a string, got {_short(value)} (quote it)")
    if not value.strip():
        raise _bad("must not be empty")
    if len(value) > MAX_NAME_CHARS:
        raise _bad(f"at most {MAX_NAME_CHARS} characters (got {len(value):,})")
    return value


def _text(value: Any) -> str:
    if value is None:  # `description:` with nothing after it reads as null
        return ""
    if not isinstance(value, str):
        raise _bad(f"must be a string, got {_short(value)}")
    if len(value) > MAX_TEXT_CHARS:
        raise _bad(f"at most {MAX_TEXT_CHARS:,} characters (got {len(value):,})")
    return value


def _mapping(value: Any) -> dict:
    if value is None:  # `params:` with nothing after it reads as null
        return {}
    if not isinstance(value, Mapping):
        raise _bad(f"must be a mapping, got {_short(value)}")
    return dict(value)


def _list_or_none(value: Any) -> Any:
    return [] if value is None else value  # checked item by item later


# --- what the JSON Schema says of each value type (`cotransport schema`) ------------
# The validators above are the rules; these describe them to editors and to the reference
# page (docs/scenarios.md, cotransport.schema). "x-unit" and "x-default" are annotations
# of ours, which JSON Schema allows and editors ignore.


def _json_number(unit: str, **bounds: float) -> dict[str, Any]:
    """A number, or a string "<number> <unit>" in a unit of the same quantity."""
    from cotransport.params import quantity_pattern

    number: dict[str, Any] = {"type": "number", **bounds}
    return {"anyOf": [number, {"type": "string", "pattern": quantity_pattern(unit)}],
            "x-unit": unit}


def _json_vector(units: Sequence[str], **bounds: float) -> dict[str, Any]:
    """A list of len(units) numbers (each may be a quantity string), in that order."""
    from cotransport.params import quantity_pattern

    kinds = sorted(set(units))
    strings = [{"type": "string", "pattern": quantity_pattern(u)} for u in kinds]
    items = {"anyOf": [{"type": "number", **bounds}, *strings]}
    n = len(units)
    return {"type": "array", "items": items, "minItems": n, "maxItems": n,
            "x-unit": ", ".join(units)}


def _schema(schema: dict[str, Any]) -> WithJsonSchema:
    return WithJsonSchema(schema)


_POSITIVE = {"exclusiveMinimum": 0}
Size = Annotated[tuple[float, float], PlainValidator(_size),
                 _schema(_json_vector(("m", "m"), **_POSITIVE))]
PointT = Annotated[tuple[float, float], PlainValidator(_point), _schema(_json_vector(("m", "m")))]
Pose = Annotated[tuple[float, float, float], PlainValidator(_pose),
                 _schema(_json_vector(("m", "m", "rad")))]
PolygonT = Annotated[tuple[tuple[float, float], ...], PlainValidator(_polygon), _schema({
    "type": "array", "items": _json_vector(("m", "m")), "minItems": 3,
    "maxItems": MAX_VERTICES, "x-unit": "m"})]
Ident = Annotated[str, PlainValidator(_ident), _schema(
    {"type": "string", "minLength": 1, "maxLength": MAX_NAME_CHARS})]

# --- the schema ---------------------------------------------------------------------


def _field(description: str, *, example: Any = None, default_text: str | None = None,
           **kwargs: Any) -> Any:
    """A pydantic Field with the description (and an example) the reference page shows."""
    extra: dict[str, Any] = {}
    if default_text is not None:
        extra["x-default"] = default_text
    return Field(description=description,
                 examples=None if example is None else [example],
                 json_schema_extra=extra or None, **kwargs)


class _Strict(BaseModel):
    """Unknown keys are refused with a suggestion among this level's keys."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    @model_validator(mode="before")
    @classmethod
    def _known_keys(cls, data: Any) -> Any:
        if isinstance(data, Mapping):
            # A field may be spelt by its alias in the file (`from`, a Python keyword).
            names = [f.alias or n for n, f in cls.model_fields.items()]
            for key in data:
                if key not in names:
                    hint = suggest(str(key), names)
                    tail = f"did you mean {hint[0]}?" if hint else f"expected {', '.join(names)}"
                    raise PydanticCustomError(
                        "unknown_key", "unknown key; {tail}", {"key": str(key), "tail": tail}
                    )
        return data


class _World(_Strict):
    """The workspace: a rectangle from (0, 0), walled all round."""

    size: Annotated[tuple[float, float], PlainValidator(_world_size), _schema(
        _json_vector(("m", "m"), exclusiveMinimum=0, maximum=MAX_WORLD_M))] = _field(
        f"[length along x, width along y]; at most {MAX_WORLD_M:g} m a side",
        example=[12.0, 8.0])


def _grasps(value: Any) -> tuple[tuple[float, float], ...]:
    if not isinstance(value, list | tuple) or not value:
        raise _bad(f"must be a list of [x, y] points (m, object frame), got {_short(value)}")
    if len(value) > 64:
        raise _bad(f"at most 64 grasp positions (got {len(value)})")
    return tuple(_points(value))


GraspsT = Annotated[tuple[tuple[float, float], ...], PlainValidator(_grasps), _schema({
    "type": "array", "items": _json_vector(("m", "m")), "minItems": 1, "maxItems": 64,
    "x-unit": "m"})]


class _Object(_Strict):
    """A handling object (a truck) and where it goes."""

    name: Ident | None = _field("its name in the trace and the summary (objects: only)",
                                example="crate", default=None,
                                default_text="o1, o2, ... in the listed order")
    pose: Pose = _field("where the object's centre starts and its heading (0: length "
                        "along x)", example=[2.0, 4.0, 0.0])
    goal: PointT = _field("where its centre is to go; reached within goal_tolerance",
                          example=[10.0, 4.0])
    size: Size | None = _field("its [length, width]", example=[1.2, 0.6], default=None,
                               default_text="the parameter object.size")
    grasp_positions: GraspsT | None = _field(
        "its holes, [x, y] in its own frame (x along its length), diagonal pairs first",
        example=[[0.3, 0.5], [-0.3, -0.5], [-0.3, 0.5], [0.3, -0.5]], default=None,
        default_text="the parameter object.grasp_positions")


class _RobotCount(_Strict):
    """So many robots, placed by the program: first at the grasp positions."""

    count: Annotated[int, PlainValidator(_count), _schema(
        {"type": "integer", "minimum": 1, "maximum": MAX_ROBOTS})] = _field(
        "robots r1..rn: the first at object.grasp_positions in order, headed like the "
        "object; any beyond them on rings around the formation", example=4)


class _Robot(_Strict):
    """One robot where you put it."""

    id: Ident | None = _field("its name in the trace", example="r1", default=None,
                              default_text="r1, r2, ... (ids not given elsewhere)")
    pose: Pose = _field("its centre and heading", example=[2.3, 4.5, 0.0])


class _Box(_Strict):
    """A movable obstacle (a box the robots can push aside), unknown to the robots."""

    type: Literal["box"] = _field("the obstacle's kind", example="box")
    id: Ident | None = _field("its name in the trace", example="boxA", default=None,
                              default_text="box1, box2, ...")
    pose: Pose = _field("its centre and heading", example=[4.6, 4.7, 0.0])
    size: Size | None = _field("[length, width]", example=[0.6, 0.4], default=None,
                               default_text="the parameter box.size")


class _Wall(_Strict):
    """An immovable obstacle: a rectangle (pose and size) or a polygon."""

    type: Literal["wall"] = _field("the obstacle's kind", example="wall")
    id: Ident | None = _field("its name in the trace", example="pillar", default=None,
                              default_text="wall1, wall2, ...")
    pose: Pose | None = _field("a rectangle's centre and heading (with size)",
                               example=[3.6, 4.5, 0.0], default=None)
    size: Size | None = _field("a rectangle's [length, width] (with pose)",
                               example=[1.0, 2.0], default=None)
    polygon: PolygonT | None = _field(
        f"its outline, [x, y] points (at least 3, at most {MAX_VERTICES:,}, a simple "
        "polygon; instead of pose and size)", example=[[7, 1], [8, 1], [7.5, 2]], default=None)

    @model_validator(mode="after")
    def _one_shape(self) -> _Wall:
        rect = self.pose is not None or self.size is not None
        if self.polygon is not None and rect:
            raise _bad("a wall is either a polygon or a rectangle (pose and size), not both")
        if self.polygon is None and (self.pose is None or self.size is None):
            raise _bad("a wall needs pose and size (a rectangle), or polygon")
        return self


_OBSTACLE_TYPES: dict[str, type[_Strict]] = {"box": _Box, "wall": _Wall}


def _time(value: Any) -> float:
    t = _number(value, "s")
    if t < 0:
        raise _bad(f"must be zero or positive, got {t!r}")
    return t


def _probability(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise _bad(f"must be a probability between 0 and 1, got {_short(value)}")
    if not 0.0 <= value <= 1.0:  # compared before float(): a huge int would overflow
        raise _bad(f"must be a probability between 0 and 1, got {_short(value)}")
    return float(value)


TimeT = Annotated[float, PlainValidator(_time), _schema(_json_number("s", minimum=0))]
Probability = Annotated[float, PlainValidator(_probability), _schema(
    {"type": "number", "minimum": 0, "maximum": 1})]


class _Breakdown(_Strict):
    """A robot stops for good: it lets go, reports nothing, ignores commands."""

    kind: Literal["breakdown"] = _field("the fault's kind", example="breakdown")
    robot: Ident = _field("which robot (an id of robots)", example="r3")
    at: TimeT = _field("from when", example=60)


class _Silent(_Strict):
    """A robot's reports and commands are lost for a while (Sec. II-A)."""

    kind: Literal["silent"] = _field("the fault's kind", example="silent")
    robot: Ident = _field("which robot (an id of robots)", example="r2")
    from_: TimeT = _field("from when", example=30, alias="from")
    to: TimeT = _field("until when (after from)", example=60)


class _Loss(_Strict):
    """Each report and command (message_loss), or each sensor shot (sensor_miss), is lost
    at random, drawn from the run's seed."""

    kind: Literal["message_loss", "sensor_miss"] = _field("the fault's kind",
                                                          example="message_loss")
    p: Probability = _field("the probability that each one is lost", example=0.2)
    robot: Ident | None = _field("only this robot's", example="r1", default=None,
                                 default_text="every robot's")


_FAULT_KINDS: dict[str, type[_Strict]] = {
    "breakdown": _Breakdown, "silent": _Silent, "message_loss": _Loss, "sensor_miss": _Loss,
}


def _passed(value: Any) -> Any:
    return value  # checked by the function named beside the field


def _described(schema: Any, check: Any = _passed) -> PlainValidator:
    """A field checked by `check` and then by hand (it needs the rest of the file);
    `schema` is the type its JSON Schema shows."""
    return PlainValidator(check, json_schema_input_type=schema)


class _ScenarioFile(_Strict):
    """A scenario: the workspace, the object and its goal, the robots, the obstacles (which
    the robots do not know), the tasks, and what differs from configs/paper.yaml."""

    name: Ident | None = _field("shown in outputs and the trace", example="sim1", default=None,
                                default_text="the file's name without .yaml")
    description: Annotated[str, PlainValidator(_text), _schema(
        {"type": ["string", "null"], "maxLength": MAX_TEXT_CHARS})] = _field(
        "one line on what the scenario is", example="Simulation 1 of the paper", default="")
    seed: Annotated[int, PlainValidator(_seed), _schema(
        {"type": "integer", "minimum": 0, "maximum": MAX_SEED})] = _field(
        "the run's seed: every random stream is drawn from it (`run --seed` replaces it)",
        example=1, default=0)
    duration: Annotated[float, PlainValidator(_duration), _schema(
        _json_number("s", exclusiveMinimum=0))] = _field(
        "the time limit; the run ends there as timeout", example=600, default=600.0)
    params: Annotated[dict[Any, Any], PlainValidator(_mapping), _schema(
        {"type": ["object", "null"]})] = _field(
        "parameters that differ from configs/paper.yaml (full or unambiguous bare names, "
        "or nested by namespace); see the parameter table", example={"T_old": 60},
        default_factory=dict, default_text="none: every parameter as in configs/paper.yaml")
    world: _World = _field("the workspace")
    object: _Object | None = _field("the handling object (or objects:, a list)",
                                    default=None, default_text="objects: is given instead")
    objects: list[_Object] | None = _field(
        f"several handling objects (at most {MAX_OBJECTS:,}), each with its own goal; "
        "the run ends when every one has reached its goal (instead of object:)",
        example=[{"name": "a", "pose": [2.0, 2.0, 0.0], "goal": [10.0, 2.0]},
                 {"name": "b", "pose": [2.0, 6.0, 0.0], "goal": [10.0, 6.0]}],
        default=None, default_text="object: is given instead")
    robots: Annotated[Any, _described(_RobotCount | list[_Robot])] = _field(
        "{count: n} robots placed at the grasp positions, or a list of {id, pose}",
        example={"count": 4})
    obstacles: Annotated[Any, _described(
        list[Annotated[_Box | _Wall, Field(discriminator="type")]] | None,
        _list_or_none)] = _field(
        f"boxes and walls (at most {MAX_OBSTACLES:,}), unknown to the robots",
        example=[{"type": "box", "pose": [4.6, 4.7, 0.0]}], default_factory=list,
        default_text="none")
    tasks: list[str] = _field(
        "the task templates the planner runs, each listed once",
        example=list(DEFAULT_TASKS),
        default_factory=lambda: list(DEFAULT_TASKS), default_text=", ".join(DEFAULT_TASKS))
    faults: Annotated[Any, _described(
        list[Annotated[_Breakdown | _Silent | _Loss, Field(discriminator="kind")]] | None,
        _list_or_none)] = _field(
        f"failures to inject (at most {MAX_OBSTACLES:,}; cotransport.faults)",
        example=[{"kind": "breakdown", "robot": "r3", "at": 60}], default_factory=list,
        default_text="none")
    extra: Annotated[dict[Any, Any], PlainValidator(_mapping), _schema(
        {"type": ["object", "null"]})] = _field(
        "free-form, carried into Scenario.extra and the trace header; JSON values only, "
        f"at most {MAX_EXTRA_BYTES // 1024} kB", example={"note": "pilot"},
        default_factory=dict, default_text="{}")
    assigner: Annotated[Any, _described(str | dict[str, Any] | None)] = _field(
        "Step 4's method: a name, or {name: ..., <its parameters>}", example="greedy",
        default=None, default_text="paper")  # checked by _assigner against the registry


def _assigner(raw: Any, file: str, key: str) -> tuple[str, dict[str, Any]]:
    """`assigner:` as a name or `{name: ..., <param>: ...}` -> (name, params)."""
    from cotransport.planner.assigners import (
        ASSIGNERS,
        DEFAULT,
        check_assigner_params,
        registered_assigners,
    )

    if raw is None:
        return DEFAULT, {}
    if isinstance(raw, str):
        name, params = raw, {}
    elif isinstance(raw, Mapping):
        params = dict(raw)
        name = params.pop("name", None)
        if not isinstance(name, str):
            _fail(file, f"{key}.name", "required: the assigner's name (e.g. paper, greedy)")
    else:
        _fail(file, key, f"must be a name or {{name: ..., params}}, got {_short(raw)}")
    known = registered_assigners()
    given = isinstance(raw, Mapping)  # then the name and each parameter have their own key
    if name not in known:
        _fail(file, f"{key}.name" if given else key, ASSIGNERS.unknown(name, known))
    problem = check_assigner_params(name, params)
    if problem:
        bad = next((p for p, v in params.items() if check_assigner_params(name, {p: v})), None)
        _fail(file, f"{key}.{bad}" if bad is not None else key, problem)
    return name, params


# --- errors -------------------------------------------------------------------------

_MESSAGES = {
    "missing": "required key is missing",
    "model_type": "must be a mapping of keys, got {input}",
    "dict_type": "must be a mapping, got {input}",
    "model_attributes_type": "must be a mapping of keys, got {input}",
    "list_type": "must be a list, got {input}",
    "string_type": "must be a string, got {input}",
    "int_type": "must be an integer, got {input}",
}


_M = TypeVar("_M", bound=BaseModel)


def _validate(model: type[_M], data: Any, file: str, loc: tuple = ()) -> _M:
    """`model.model_validate(data)`, its first error turned into one ScenarioError line."""
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        err = exc.errors(include_url=False)[0]
        where = loc + tuple(err["loc"])
        if err["type"] == "unknown_key":
            where += (err["ctx"]["key"],)
        template = _MESSAGES.get(err["type"])
        message = template.format(input=_short(err.get("input"))) if template else err["msg"]
        _fail(file, where, message)
