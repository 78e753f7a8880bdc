"""Scenario files: YAML in, a validated `cotransport.spec.Scenario` out.

The schema (pydantic models with unknown keys refused) checks structure, types and units;
then the geometry is checked (everything inside the walled workspace, nothing overlapping,
the goal reachable by the object's footprint). Every problem becomes one `ScenarioError`
or `ParamError` line, `<file>: <key path>: <message>`, never a traceback.

```yaml
name: sim1
seed: 1                       # optional, default 0
duration: 600                 # s, optional
params: {T_old: 12.0}         # overrides of configs/paper.yaml (bare names when unambiguous)
world: {size: [12.0, 8.0]}    # m, rectangle from (0, 0)
object: {pose: [2.0, 4.0, 0.0], goal: [10.0, 4.0]}
robots: {count: 4}            # at the grasp positions; or [{id: r1, pose: [x, y, th]}, ...]
obstacles:
  - {type: box, pose: [6.5, 4.2, 0.0]}                   # movable, size defaults to box.size
  - {type: wall, size: [1.0, 2.0], pose: [6.0, 5.0, 0.0]}
  - {type: wall, polygon: [[7, 1], [8, 1], [7.5, 2]]}
tasks: [search, displace, handle]
faults:                       # optional; see cotransport.faults and docs/decisions.md
  - {kind: breakdown, robot: r3, at: 60}        # stops for good at 60 s, lets go, silent
  - {kind: silent, robot: r2, from: 30, to: 60} # reports and commands lost in [30, 60) s
  - {kind: message_loss, p: 0.2}                # each report, each command lost w.p. 0.2
  - {kind: sensor_miss, p: 0.5, robot: r1}      # each shot lost w.p. 0.5 (robot: optional)
assigner: paper               # or {name: random, p_optional: 0.5}; cotransport.planner.assigners
extra: {}                     # free-form, carried into Scenario.extra
```

`robots: {count: n}` puts the first robots at the grasp positions (object.grasp_positions,
in their listed order), headed like the object. Robots beyond the grasp positions are
spare: they are placed deterministically on rings around the formation (the truck plus a
robot at every grasp position), the first ring one robot radius plus 0.1 m off it, each
next ring one robot diameter plus 0.1 m further, robots 0.1 m apart along a ring, keeping
clear of the workspace edge, the walls and the boxes. When they do not all fit, the error
names robots.count.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from types import MappingProxyType
from typing import Annotated, Any, Literal, NoReturn, TypeVar

import shapely
import yaml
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
from shapely.geometry import Point as SPoint
from shapely.geometry import Polygon
from shapely.geometry.polygon import orient
from shapely.validation import explain_validity
from yaml.constructor import ConstructorError

from cotransport import shipped
from cotransport.errors import ScenarioError
from cotransport.geometry import body_to_world, rect_polygon, rect_ring, ring_of
from cotransport.params import (
    COMMAND_LINE,
    UnitError,
    check_overrides,
    defaults,
    parse_quantity,
    suggest,
)
from cotransport.spec import FaultSpec, ObjectSpec, ObstacleSpec, RobotSpec, Scenario

#: The tasks a scenario may name when the caller gives no list (the paper's three).
DEFAULT_TASKS = ("search", "displace", "handle")

_EPS = 1e-9  # m^2 / m: touching is fine, overlapping is not

# --- limits (issue 7, item 5): whatever passes runs in bounded time and memory --------
# Generous, far past any world drawn by hand; each refusal names the key and the limit.

#: Largest scenario file read, in bytes (a 20,000-vertex wall takes some 0.5 MB; YAML is
#: read at some 1 MB/s).
MAX_FILE_BYTES = 4 * 1024 * 1024
#: Most YAML nodes after expanding anchors and aliases (a billion-laughs file has 1e9).
MAX_YAML_NODES = 1_000_000
#: Most characters of scalars after expanding aliases.
MAX_YAML_CHARS = 16 * 1024 * 1024
#: Deepest nesting of YAML collections.
MAX_YAML_DEPTH = 64
#: Longest name or id, and longest description, in characters.
MAX_NAME_CHARS = 200
MAX_TEXT_CHARS = 100_000
#: Largest `extra:` mapping, as JSON (it is copied into every trace header).
MAX_EXTRA_BYTES = 1024 * 1024
#: Most robots: the team is bounded by time and memory only, and this is far past both
#: the paper's 4-6 robots and what one cycle plans in seconds.
MAX_ROBOTS = 10_000
#: Most obstacles (and faults), and most vertices of one wall polygon. GEOS's validity check is
#: quadratic on spiky outlines (a 10,000-point star: 0.5 s; 20,000: 2 s; 50,000: 12 s;
#: 100,000: a minute), so the cap is at 20,000, twice the 10,000 issue 7 asks for.
MAX_OBSTACLES = 10_000
#: Most handling objects (issue 10: a warehouse of a thousand robots moves some 250).
MAX_OBJECTS = 2_500
MAX_VERTICES = 20_000
#: Longest side of the workspace (m).
MAX_WORLD_M = 10_000.0
#: Most cells of the timer grid (world.size / grid.cell): three float arrays of this size
#: are kept and scanned every cycle (the paper's 12 x 8 m at 0.2 m has 2,400).
MAX_GRID_CELLS = 1_000_000
#: Most cycles of a run (duration / cycle_s): the trace and the run's records grow by one
#: record a cycle (the paper's runs have some 200).
MAX_CYCLES = 10_000
#: Most physics steps of a run (duration x physics_hz).
MAX_PHYSICS_STEPS = 10_000_000
#: Largest seed (numpy's SeedSequence takes any, but a seed is written in file names and
#: tables; 2**63 - 1 keeps it an int64 everywhere).
MAX_SEED = 2**63 - 1

# --- value types (pydantic plain validators with one-line messages) -----------------


def _bad(message: str) -> PydanticCustomError:
    # The message goes in the context: a literal template would choke on braces.
    return PydanticCustomError("bad_value", "{message}", {"message": message})


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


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
        example=["search", "displace", "handle"],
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
    from cotransport.planner.assigners import DEFAULT, check_assigner_params, registered_assigners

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
    if name not in known:
        hint = suggest(name, known)
        tail = f"did you mean {hint[0]}?" if hint else f"known: {', '.join(sorted(known))}"
        _fail(file, key, f"unknown assigner {name!r}; {tail}")
    problem = check_assigner_params(name, params)
    if problem:
        _fail(file, key, problem)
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


def _key_path(loc: Iterable[str | int]) -> str:
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def _fail(file: str, loc: Iterable[str | int] | str | None, message: str) -> NoReturn:
    key = loc if isinstance(loc, str) or loc is None else _key_path(loc)
    raise ScenarioError(file, key or None, message)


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


# --- reading ------------------------------------------------------------------------


# libyaml's parser when PyYAML has it: some ten times faster on long polygons.
_SafeLoader: type = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class _Loader(_SafeLoader):  # type: ignore[misc, valid-type]
    """SafeLoader that refuses duplicate keys (PyYAML would silently keep the last)."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        seen: set = set()
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue
            key = self.construct_object(key_node, deep=deep)
            try:
                duplicate = key in seen
            except TypeError:  # unhashable: the base class reports it
                continue
            if duplicate:
                raise ConstructorError(
                    None, None, f"duplicate key {key!r}", key_node.start_mark
                )
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


def _check_expansion(root: yaml.Node, file: str) -> None:
    """Refuse a document whose anchors and aliases expand past the limits.

    PyYAML shares an aliased node's object, so loading a billion-laughs file is cheap; but
    everything after (validation, the JSON of the trace header) walks the expanded tree.
    The expanded size is counted per distinct node (memoised), so this takes time in the
    file's size, not in the expansion's.
    """
    sizes: dict[int, tuple[int, int]] = {}  # id(node) -> (nodes, characters) expanded
    open_: set[int] = set()

    def size(node: yaml.Node, depth: int) -> tuple[int, int]:
        key = id(node)
        if key in sizes:
            return sizes[key]
        if key in open_:
            _fail(file, None, "an alias refers to a node that contains it (a recursive "
                  "anchor); scenario files must be trees")
        if depth > MAX_YAML_DEPTH:
            _fail(file, None, f"nested deeper than {MAX_YAML_DEPTH} levels")
        if isinstance(node, yaml.ScalarNode):
            out = (1, len(node.value))
        else:
            open_.add(key)
            children = (node.value if isinstance(node, yaml.SequenceNode)
                        else [n for pair in node.value for n in pair])
            nodes, chars = 1, 0
            for child in children:
                n, c = size(child, depth + 1)
                nodes, chars = nodes + n, chars + c
                if nodes > MAX_YAML_NODES:
                    _fail(file, None, f"expands (anchors and aliases included) to more than "
                          f"{MAX_YAML_NODES:,} YAML nodes")
                if chars > MAX_YAML_CHARS:
                    _fail(file, None, f"expands (anchors and aliases included) to more than "
                          f"{MAX_YAML_CHARS:,} characters of text")
            open_.discard(key)
            out = (nodes, chars)
        sizes[key] = out
        return out

    size(root, 0)


def _parse(text: str, file: str) -> Any:
    """`yaml.load` with the expansion checked between composing and constructing."""
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        _check_expansion(node, file)
        return loader.construct_document(node)
    finally:
        loader.dispose()


def _no_such_file(given: str) -> str:
    """The message for a missing file, naming the shipped scenarios when `given` is a name."""
    known = shipped.names()
    stem = shipped.name_of(given)
    if stem is None or not known:
        return "no such file"
    hint = suggest(stem, known)
    tail = f"did you mean {hint[0]}?" if hint else f"shipped: {', '.join(known)}"
    return f"no such file, nor a shipped scenario of that name; {tail}"


def _read(path: str | Path, file: str) -> Any:
    p = Path(path)
    if not p.exists():
        _fail(file, None, _no_such_file(file))
    if p.is_dir():
        _fail(file, None, "is a directory, not a scenario file")
    if not p.is_file():
        _fail(file, None, "is not a regular file")
    try:
        with p.open("rb") as fh:
            raw = fh.read(MAX_FILE_BYTES + 1)
        if len(raw) > MAX_FILE_BYTES:
            _fail(file, None, f"is larger than {MAX_FILE_BYTES // 2**20} MB, the most a "
                  "scenario file may be")
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        _fail(file, None, "is not UTF-8 text")
    except OSError as exc:
        _fail(file, None, f"cannot read ({exc.strerror or exc})")
    try:
        return _parse(text, file)  # a SafeLoader subclass
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        problem = getattr(exc, "problem", None) or str(exc)
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        _fail(file, None, f"invalid YAML{at}: {problem}")
    except RecursionError:
        _fail(file, None, f"nested deeper than {MAX_YAML_DEPTH} levels")
    except (ValueError, TypeError, OverflowError) as exc:
        # A scalar the constructor cannot make: an int of 5,000 digits, a bad date, ...
        _fail(file, None, f"invalid YAML: {exc}")


# --- building the scenario ----------------------------------------------------------


def _assign_ids(given: list[str | None], prefixes: list[str]) -> list[str]:
    """Fill missing ids with `<prefix>1, 2, ...`, skipping ids given explicitly."""
    taken = {g for g in given if g is not None}
    counters: dict[str, int] = {}
    out = []
    for g, prefix in zip(given, prefixes, strict=True):
        if g is None:
            n = counters.get(prefix, 0) + 1
            while f"{prefix}{n}" in taken:
                n += 1
            counters[prefix] = n
            g = f"{prefix}{n}"
            taken.add(g)
        out.append(g)
    return out


def _check_unique(ids: list[str | None], file: str, where: list[str]) -> None:
    first: dict[str, str] = {}
    for ident, loc in zip(ids, where, strict=True):
        if ident is None:
            continue
        if ident in first:
            _fail(file, f"{loc}.id", f"duplicate id {ident!r} (also {first[ident]})")
        first[ident] = loc


# The cheap predicates first: an overlay of a polygon with thousands of vertices takes
# seconds, `intersects` and `covers` a few milliseconds.


def _overlaps(a: shapely.Geometry, b: shapely.Geometry) -> bool:
    # Interiors meet (a predicate, no overlay), then the overlap is more than rounding.
    return bool(shapely.relate_pattern(a, b, "T********")) and a.intersection(b).area > _EPS


def _inside(shape: shapely.Geometry, world: Polygon) -> bool:
    return bool(world.covers(shape)) or shape.difference(world).area <= _EPS


def _outside(shape: shapely.Geometry, world: Polygon) -> bool:
    if world.covers(shape):
        return False
    return not world.intersects(shape) or shape.intersection(world).area <= _EPS


def _obstacles(raw: Any, params: Mapping[str, Any], file: str) -> list[tuple[str, ObstacleSpec]]:
    """(key path, spec) per obstacle, ids assigned, polygons resolved."""
    if not isinstance(raw, list):
        _fail(file, "obstacles", f"must be a list of obstacles, got {_short(raw)}")
    if len(raw) > MAX_OBSTACLES:
        _fail(file, "obstacles", f"at most {MAX_OBSTACLES:,} obstacles (got {len(raw):,})")
    parsed: list[tuple[str, Any]] = []
    for i, item in enumerate(raw):
        loc = ("obstacles", i)
        if not isinstance(item, Mapping):
            _fail(file, loc, f"must be a mapping with a type (box or wall), got {_short(item)}")
        kind = item.get("type")
        if kind is None:
            _fail(file, (*loc, "type"), "required key is missing (box or wall)")
        if kind not in _OBSTACLE_TYPES:
            hint = suggest(str(kind), _OBSTACLE_TYPES)
            tail = f"did you mean {hint[0]}?" if hint else "expected box or wall"
            _fail(file, (*loc, "type"), f"unknown obstacle type {kind!r}; {tail}")
        parsed.append((_key_path(loc), _validate(_OBSTACLE_TYPES[kind], item, file, loc)))
    where = [w for w, _ in parsed]
    given = [m.id for _, m in parsed]
    _check_unique(given, file, where)
    ids = _assign_ids(given, [m.type for _, m in parsed])
    out = []
    for (w, m), ident in zip(parsed, ids, strict=True):
        if isinstance(m, _Box):
            size = m.size or tuple(float(v) for v in params["box.size"])
            spec = ObstacleSpec(ident, "box", rect_ring(m.pose, size), m.pose, size)
        elif m.polygon is not None:
            spec = ObstacleSpec(ident, "wall", m.polygon)
        else:
            spec = ObstacleSpec(ident, "wall", rect_ring(m.pose, m.size), m.pose, m.size)
        out.append((w, spec))
    return out


class _Placed:
    """The obstacles as placed, with a spatial index: checking thousands of robots and
    boxes against each other stays near-linear, not quadratic."""

    def __init__(self, obstacles: Sequence[tuple[str, ObstacleSpec, Polygon]]) -> None:
        self.items = list(obstacles)
        self.tree = shapely.STRtree([poly for _, _, poly in self.items])

    def candidates(self, shape: shapely.Geometry) -> list[int]:
        return sorted(int(k) for k in self.tree.query(shape))  # in file order


def _faults(raw: Any, robot_ids: Sequence[str], file: str) -> tuple[FaultSpec, ...]:
    """The `faults:` list, each robot named checked against the scenario's robots."""
    if not isinstance(raw, list):
        _fail(file, "faults", f"must be a list of faults, got {_short(raw)}")
    if len(raw) > MAX_OBSTACLES:
        _fail(file, "faults", f"at most {MAX_OBSTACLES:,} faults (got {len(raw):,})")
    out: list[FaultSpec] = []
    broken: dict[str, str] = {}
    kinds = ", ".join(_FAULT_KINDS)
    for i, item in enumerate(raw):
        loc = ("faults", i)
        if not isinstance(item, Mapping):
            _fail(file, loc, f"must be a mapping with a kind ({kinds}), got {_short(item)}")
        kind = item.get("kind")
        if kind is None:
            _fail(file, (*loc, "kind"), f"required key is missing ({kinds})")
        if kind not in _FAULT_KINDS:
            hint = suggest(str(kind), _FAULT_KINDS)
            tail = f"did you mean {hint[0]}?" if hint else f"expected {kinds}"
            _fail(file, (*loc, "kind"), f"unknown fault kind {kind!r}; {tail}")
        m = _validate(_FAULT_KINDS[kind], item, file, loc)
        robot = getattr(m, "robot", None)
        if robot is not None and robot not in robot_ids:
            _fail(file, (*loc, "robot"), f"no robot {robot!r} (robots: {', '.join(robot_ids)})")
        if isinstance(m, _Breakdown):
            if robot in broken:
                _fail(file, (*loc, "robot"), f"robot {robot!r} already breaks down "
                      f"({broken[robot]})")
            broken[m.robot] = _key_path(loc)
            out.append(FaultSpec("breakdown", m.robot, start=m.at))
        elif isinstance(m, _Silent):
            if m.to <= m.from_:
                _fail(file, (*loc, "to"), f"must be after from ({m.from_:g} s), got {m.to:g} s")
            out.append(FaultSpec("silent", m.robot, start=m.from_, end=m.to))
        else:
            out.append(FaultSpec(kind, robot, p=m.p))  # type: ignore[union-attr]
    return tuple(out)


def _check_placement(
    file: str,
    key: str,
    what: str,
    shape: shapely.Geometry,
    world: Polygon,
    size_text: str,
    obstacles: _Placed,
    kinds: tuple[str, ...] = ("wall", "box"),
    before: int | None = None,
) -> None:
    """`shape` inside the world and clear of `obstacles` of `kinds` (boxes only among the
    first `before` obstacles, when given)."""
    if not _inside(shape, world):
        _fail(file, key, f"{what} lies (partly) outside the workspace {size_text}")
    for k in obstacles.candidates(shape):
        where, spec, poly = obstacles.items[k]
        if spec.type == "box" and before is not None and k >= before:
            continue
        if spec.type in kinds and _overlaps(shape, poly):
            _fail(file, key, f"{what} overlaps {spec.type} {spec.id} ({where})")


def _fmt(v: float) -> str:
    return f"{v:.3g}"


def scenario_from_dict(
    data: Any,
    *,
    file: str = "<scenario>",
    seed: int | None = None,
    overrides: Mapping[str, Any] | None = None,
    known_tasks: Iterable[str] | None = None,
    assigner: Any = None,
) -> Scenario:
    """Validate an already-parsed scenario mapping (as read from YAML); see `load_scenario`."""
    if data is None:
        _fail(file, None, "is empty; expected a mapping with name, world, object, robots")
    if not isinstance(data, Mapping):
        _fail(file, None, f"top level must be a mapping (name:, world:, ...), got {_short(data)}")
    top = _validate(_ScenarioFile, data, file)

    if seed is not None:
        try:
            seed = _seed(seed)
        except PydanticCustomError as exc:
            _fail(COMMAND_LINE, "--seed", exc.message())

    assigner_name, assigner_params = (_assigner(top.assigner, file, "assigner")
                                      if assigner is None
                                      else _assigner(assigner, COMMAND_LINE, "--assigner"))

    # Parameters: defaults <- scenario params <- command-line overrides.
    params = defaults()
    params.update(check_overrides(top.params, file=file, key_prefix="params"))
    if overrides:
        params.update(check_overrides(overrides, file=COMMAND_LINE, key_prefix="--set"))

    # Tasks.
    if known_tasks is None:
        # Built-in tasks and plugins (the planning core loads no physics or plotting).
        from cotransport.planner.tasks.base import registered_tasks

        known_tasks = registered_tasks()
    known = tuple(known_tasks)
    if not top.tasks:
        _fail(file, "tasks", f"names no task; give some of {', '.join(known)}")
    for i, task in enumerate(top.tasks):
        if task not in known:
            hint = suggest(task, known)
            tail = f"did you mean {hint[0]}?" if hint else f"known tasks: {', '.join(known)}"
            _fail(file, ("tasks", i), f"unknown task {task!r}; {tail}")
        if task in top.tasks[:i]:
            _fail(file, ("tasks", i), f"task {task!r} is listed twice")

    # The workspace and the ground truth.
    width, height = top.world.size
    world = shapely.box(0.0, 0.0, width, height)
    size_text = f"{_fmt(width)} x {_fmt(height)} m"
    _check_budget(top, params, file)
    specs = _obstacles(top.obstacles, params, file)
    placed = _Placed([(w, s, Polygon(s.polygon)) for w, s in specs])
    for n, (w, spec, poly) in enumerate(placed.items):
        if spec.type == "box":  # inside, clear of every wall and of the boxes before it
            _check_placement(file, w, f"box {spec.id}", poly, world, size_text, placed,
                             before=n)
        elif _outside(poly, world):
            _fail(file, w, f"wall {spec.id} lies outside the workspace {size_text}")

    # The objects, at their starts and at their goals (a box there is fine: it can be
    # moved); apart from each other at both.
    objects = _objects(top, params, file)
    footprints = []
    for n, (key, ob) in enumerate(objects):
        footprint = rect_polygon(ob.pose, ob.size)
        what = (f"the object{'' if key == 'object' else ' ' + ob.name} ({_fmt(ob.size[0])} x "
                f"{_fmt(ob.size[1])} m{', parameter object.size' if not ob.own_size else ''})")
        _check_placement(file, f"{key}.pose", what, footprint, world, size_text, placed)
        at_goal = rect_polygon((ob.goal[0], ob.goal[1], ob.pose[2]), ob.size)
        _check_placement(file, f"{key}.goal", f"{what} at the goal", at_goal, world,
                         size_text, placed, ("wall",))
        for k, (other_key, other) in enumerate(objects[:n]):
            if _overlaps(footprint, footprints[k][0]):
                _fail(file, f"{key}.pose", f"{what} overlaps object {other.name} ({other_key})")
            if _overlaps(at_goal, footprints[k][1]):
                _fail(file, f"{key}.goal", f"{what} at the goal overlaps object "
                      f"{other.name} at its goal ({other_key}.goal)")
        footprints.append((footprint, at_goal))
    pose = objects[0][1].pose
    goal = objects[0][1].goal

    # The robots.
    robots = _robots(top.robots, params, [o for _, o in objects], file, world, placed.items)
    radius = float(params["robot.radius"])
    centres = shapely.points([r.pose[:2] for _, _, r in robots])
    near = shapely.STRtree(centres)
    bodies = shapely.STRtree([f for f, _ in footprints])
    for n, (key, label, r) in enumerate(robots):
        disc = SPoint(r.pose[0], r.pose[1]).buffer(radius, quad_segs=16)
        what = f"robot {r.id} (radius {_fmt(radius)} m){label}"
        _check_placement(file, key, what, disc, world, size_text, placed)
        for k in sorted(int(k) for k in bodies.query(disc)):
            if _overlaps(disc, footprints[k][0]):
                name = "" if objects[k][0] == "object" else f" {objects[k][1].name}"
                _fail(file, key, f"{what} overlaps the object{name}")
        for k in sorted(int(k) for k in near.query(centres[n], "dwithin", 2 * radius)):
            other = robots[k][2]
            if k < n and math.dist(r.pose[:2], other.pose[:2]) < 2 * radius - _EPS:
                _fail(file, key, f"{what} overlaps robot {other.id}")
    holders = int(params["object.min_holders"])
    if len(robots) < holders:
        _fail(file, "robots", f"{len(robots)} robot{'s' if len(robots) != 1 else ''} but the "
              f"object needs at least {holders} to be carried (object.min_holders)")
    faults = _faults(top.faults, [r.id for _, _, r in robots], file)

    extra = dict(top.extra)
    _check_json(extra, file, "extra")
    return Scenario(
        name=top.name or Path(file).stem,
        world_size=(width, height),
        object_pose=pose,
        goal=goal,
        robots=tuple(r for _, _, r in robots),
        obstacles=tuple(s for _, s in specs),
        params=MappingProxyType(params),
        description=top.description,
        seed=top.seed if seed is None else seed,
        duration=top.duration,
        tasks=tuple(top.tasks),
        source=file,
        extra=MappingProxyType(extra),
        faults=faults,
        assigner=assigner_name,
        assigner_params=MappingProxyType(assigner_params),
        objects=tuple(o for _, o in objects),
    )


def _objects(top: _ScenarioFile, params: Mapping[str, Any], file: str
             ) -> list[tuple[str, ObjectSpec]]:
    """(key path, spec) per handling object: `object:` is a one-element `objects:`."""
    if top.object is not None and top.objects is not None:
        _fail(file, "objects", "give object: (one) or objects: (a list), not both")
    if top.object is None and top.objects is None:
        _fail(file, "object", "required key is missing (or objects:, a list)")
    if top.objects is not None and not top.objects:
        _fail(file, "objects", "is empty; list at least one object")
    if top.objects is not None and len(top.objects) > MAX_OBJECTS:
        _fail(file, "objects", f"at most {MAX_OBJECTS:,} objects (got {len(top.objects):,})")
    listed = [("object", top.object)] if top.object is not None else \
        [(f"objects[{i}]", o) for i, o in enumerate(top.objects or [])]
    if top.object is not None and top.object.name is not None:
        _fail(file, "object.name", "only objects: (a list) names its objects")
    first: dict[str, str] = {}
    for key, o in listed:
        if o.name is not None:
            if o.name in first:
                _fail(file, f"{key}.name", f"duplicate name {o.name!r} (also {first[o.name]})")
            first[o.name] = key
    names = _assign_ids([o.name for _, o in listed], ["o"] * len(listed))
    default_size = (float(params["object.size"][0]), float(params["object.size"][1]))
    default_grasps = tuple((float(g[0]), float(g[1])) for g in params["object.grasp_positions"])
    holders = int(params["object.min_holders"])
    out = []
    for (key, o), name in zip(listed, names, strict=True):
        grasps = o.grasp_positions or default_grasps
        if len(grasps) < holders:
            _fail(file, f"{key}.grasp_positions", f"{len(grasps)} grasp positions but "
                  f"{holders} holders are needed (object.min_holders)")
        out.append((key, ObjectSpec(name, o.pose, o.goal, o.size or default_size, grasps,
                                    own_size=o.size is not None,
                                    own_grasps=o.grasp_positions is not None)))
    return out


def _check_budget(top: _ScenarioFile, params: Mapping[str, Any], file: str) -> None:
    """The limits that join several values: cells of the timer grid, cycles and physics
    steps of a run, grasp positions for the holders needed."""
    width, height = top.world.size
    cell = float(params["grid.cell"])
    cells = math.ceil(width / cell - 1e-9) * math.ceil(height / cell - 1e-9)
    if cells > MAX_GRID_CELLS:
        _fail(file, "world.size", f"{width:g} x {height:g} m on cells of grid.cell = "
              f"{_fmt(cell)} m is {cells:,} timer-grid cells; at most {MAX_GRID_CELLS:,} "
              "(make the world smaller or grid.cell larger)")
    cycle = float(params["cycle_s"])
    cycles = math.ceil(top.duration / cycle - 1e-9)
    if cycles > MAX_CYCLES:
        _fail(file, "duration", f"{top.duration:g} s is {cycles:,} cycles of cycle_s = "
              f"{_fmt(cycle)} s; at most {MAX_CYCLES:,} cycles "
              f"({MAX_CYCLES * cycle:g} s at this cycle)")
    hz = float(params["physics_hz"])
    steps = round(top.duration * hz)
    if steps > MAX_PHYSICS_STEPS:
        _fail(file, "duration", f"{top.duration:g} s at physics_hz = {_fmt(hz)} Hz is "
              f"{steps:,} physics steps; at most {MAX_PHYSICS_STEPS:,} "
              f"({MAX_PHYSICS_STEPS / hz:g} s at this rate)")
    grasps = len(params["object.grasp_positions"])
    holders = int(params["object.min_holders"])
    if holders > grasps:
        _fail(file, "params.object.min_holders", f"{holders} holders needed but the object "
              f"has only {grasps} grasp positions (object.grasp_positions)")


def _check_json(value: Any, file: str, key: str) -> None:
    """`value` can be written as JSON (the trace header embeds it) and is not too big."""
    stack: list[tuple[str, Any]] = [(key, value)]
    while stack:
        where, v = stack.pop()
        if isinstance(v, Mapping):
            for k, item in v.items():
                if not isinstance(k, str):
                    _fail(file, where, f"key {_short(k)} is not a string; JSON keys are "
                          "strings (quote it)")
                stack.append((f"{where}.{k}", item))
        elif isinstance(v, list | tuple):
            stack.extend((f"{where}[{i}]", item) for i, item in enumerate(v))
        elif isinstance(v, float) and not math.isfinite(v):
            _fail(file, where, f"{v!r} cannot be written as JSON; use a finite number")
        elif isinstance(v, int) and abs(v) > 2**63:
            _fail(file, where, "an integer this large cannot be read back by most JSON "
                  "readers; quote it")
        elif not (v is None or isinstance(v, str | int | float | bool)):
            _fail(file, where, f"a {type(v).__name__} ({_short(v)}) cannot be written as "
                  "JSON; quote it, or use a string, number, list or mapping")
    size = len(json.dumps(value, separators=(",", ":")))
    if size > MAX_EXTRA_BYTES:
        _fail(file, key, f"at most {MAX_EXTRA_BYTES // 1024} kB as JSON (got {size // 1024} kB)")


def _robots(
    raw: Any,
    params: Mapping[str, Any],
    objects: Sequence[ObjectSpec],
    file: str,
    world: Polygon,
    placed: Sequence[tuple[str, ObstacleSpec, Polygon]],
) -> list[tuple[str, str, RobotSpec]]:
    """(key path, label for messages, spec) per robot: at grasp positions, or as listed.

    With several objects, `{count: n}` fills their grasp positions in turn (each object's
    first hole, then each one's second, ...), so that each gets its diagonal pair first."""
    if isinstance(raw, Mapping):
        n = _validate(_RobotCount, raw, file, ("robots",)).count
        holes = [(o, h) for h in range(max(len(o.grasp_positions) for o in objects))
                 for o in objects if h < len(o.grasp_positions)]
        out = []
        one = len(objects) == 1
        for k, (o, hole) in enumerate(holes[:n]):
            x, y = body_to_world(o.pose, o.grasp_positions[hole])
            label = (f" at grasp position {hole}{'' if one else ' of object ' + o.name} "
                     f"({x:.2f}, {y:.2f})")
            out.append(("robots.count", label, RobotSpec(f"r{k + 1}", (x, y, o.pose[2]))))
        if n > len(holes):
            first = objects[0]
            others = [rect_polygon(o.pose, o.size) for o in objects[1:]]
            spare = spare_positions(n - len(holes), params, first.pose, world,
                                    [*(p for _, _, p in placed), *others],
                                    size=first.size, grasps=first.grasp_positions)
            if len(spare) < n - len(holes):
                _fail(
                    file,
                    "robots.count",
                    f"{n} robots but only {len(holes) + len(spare)} fit: "
                    f"{len(holes)} at the grasp positions (object.grasp_positions) and "
                    f"{len(spare)} around the object; list the robots with poses instead",
                )
            for k, (x, y) in enumerate(spare, start=len(holes)):
                label = f" (spare, placed at ({x:.2f}, {y:.2f}))"
                out.append(("robots.count", label,
                            RobotSpec(f"r{k + 1}", (x, y, first.pose[2]))))
        return out
    if isinstance(raw, list):
        if not raw:
            _fail(file, "robots", "no robots; give {count: n} or a list of {id, pose}")
        if len(raw) > MAX_ROBOTS:
            _fail(file, "robots", f"at most {MAX_ROBOTS:,} robots (got {len(raw):,})")
        listed = [_validate(_Robot, r, file, ("robots", i)) for i, r in enumerate(raw)]
        where = [f"robots[{i}]" for i in range(len(listed))]
        _check_unique([r.id for r in listed], file, where)
        ids = _assign_ids([r.id for r in listed], ["r"] * len(listed))
        return [
            (w, "", RobotSpec(i, r.pose)) for w, i, r in zip(where, ids, listed, strict=True)
        ]
    if raw is None:
        _fail(file, "robots", "required; give {count: n} or a list of {id, pose}")
    hint = f"; write robots: {{count: {raw}}}" if isinstance(raw, int) else ""
    _fail(file, "robots", f"must be {{count: n}} or a list of {{id, pose}}, got {_short(raw)}"
          + hint)


#: Gap (m) between a spare robot and the formation, the other robots and the obstacles.
SPARE_GAP = 0.1


def spare_positions(
    n: int,
    params: Mapping[str, Any],
    object_pose: tuple[float, float, float],
    world: Polygon,
    obstacles: Sequence[Polygon],
    *,
    size: Sequence[float] | None = None,
    grasps: Sequence[Sequence[float]] | None = None,
) -> list[tuple[float, float]]:
    """Up to `n` positions for robots beyond the grasp positions, on rings around the
    formation (the truck plus a robot disc at every grasp position, convex hull), clear
    of the workspace edge, of `obstacles` and of each other. Deterministic: the rings go
    outwards, each walked from its first vertex, so the same scenario gives the same
    places."""
    radius = float(params["robot.radius"])
    pitch = 2.0 * radius + SPARE_GAP
    x0, y0, x1, y1 = world.bounds
    # Each robot needs about pitch^2 of floor: refuse at once what cannot fit at all.
    if n <= 0 or n * pitch * pitch > (x1 - x0) * (y1 - y0):
        return []
    parts = [rect_polygon(object_pose, size or params["object.size"])]
    parts += [SPoint(body_to_world(object_pose, g)).buffer(radius, quad_segs=8)
              for g in (grasps or params["object.grasp_positions"])]
    hull = shapely.union_all(parts).convex_hull
    blocked = shapely.union_all(list(obstacles)) if obstacles else None
    if blocked is not None:
        shapely.prepare(blocked)
    reach = math.hypot(x1 - x0, y1 - y0)
    out: list[tuple[float, float]] = []
    # Placed positions hashed by pitch-sized cell: a new one is checked against the 3 x 3
    # cells around it, not against all (10,000 spare robots validate in seconds).
    cells: dict[tuple[int, int], list[tuple[float, float]]] = {}

    def crowded(x: float, y: float) -> bool:
        i, j = int(x // pitch), int(y // pitch)
        return any(math.dist((x, y), q) < pitch
                   for di in (-1, 0, 1) for dj in (-1, 0, 1)
                   for q in cells.get((i + di, j + dj), ()))

    offset = radius + SPARE_GAP
    while len(out) < n and offset <= reach:
        ring = hull.buffer(offset, quad_segs=16).exterior
        steps = max(1, int(ring.length // pitch))
        for k in range(steps):
            p = ring.interpolate(k * ring.length / steps)
            x, y = float(p.x), float(p.y)
            if not (x0 + radius <= x <= x1 - radius and y0 + radius <= y <= y1 - radius):
                continue
            if blocked is not None and blocked.distance(p) < radius + SPARE_GAP:
                continue
            if crowded(x, y):
                continue
            q = (round(x, 3), round(y, 3))
            out.append(q)
            cells.setdefault((int(q[0] // pitch), int(q[1] // pitch)), []).append(q)
            if len(out) == n:
                break
        offset += pitch
    return out


def load_scenario(
    path: str | Path,
    *,
    seed: int | None = None,
    overrides: Mapping[str, Any] | None = None,
    known_tasks: Iterable[str] | None = None,
    assigner: Any = None,
) -> Scenario:
    """Read and validate a scenario file.

    `seed` replaces the file's seed; `overrides` (e.g. from `params.parse_set`) are applied
    over the file's `params:` and reported as `--set KEY` in errors; `known_tasks` is the
    list of task names a scenario may use (default: search, displace, handle); `assigner`
    (a name or `{name: ..., params}`) replaces the file's `assigner:`, reported as `--assigner`.
    `path` may also name a shipped scenario (`"sim1"`, see `cotransport.shipped`) when no
    file of that name exists. Raises `cotransport.errors.InputError` (one line) on any
    problem.
    """
    path = shipped.resolve(path)
    file = str(path)
    data = _read(path, file)
    return scenario_from_dict(
        data, file=file, seed=seed, overrides=overrides, known_tasks=known_tasks,
        assigner=assigner,
    )


def validate_file(path: str | Path, *, known_tasks: Iterable[str] | None = None) -> Scenario:
    """What `cotransport validate` runs: `load_scenario` with nothing overridden."""
    return load_scenario(path, known_tasks=known_tasks)


def _count_of(ids: Sequence[str], one: str, many: str) -> str:
    text = f"{len(ids)} {one if len(ids) == 1 else many}"
    return f"{text} ({', '.join(ids)})" if ids else text


def _fault_text(f: FaultSpec) -> str:
    who = f.robot or "every robot"
    if f.kind == "breakdown":
        return f"{who} breaks down at {_fmt(f.start)} s"
    if f.kind == "silent":
        return f"{who} silent {_fmt(f.start)}-{_fmt(f.end)} s"
    return f"{f.kind.replace('_', ' ')} p={_fmt(f.p)} ({who})"


def describe(scenario: Scenario) -> str:
    """A few lines summing up a scenario, for `cotransport validate`."""
    s = scenario
    x, y, th = s.object_pose
    dist = math.dist((x, y), s.goal)
    where = (f"object at ({x:.2f}, {y:.2f}, {math.degrees(th):.0f} deg) -> goal "
             f"({s.goal[0]:.2f}, {s.goal[1]:.2f}), {dist:.2f} m away")
    if len(s.objects) > 1:
        where = f"{len(s.objects)} objects: " + ", ".join(
            f"{o.name} ({o.pose[0]:.2f}, {o.pose[1]:.2f}) -> ({o.goal[0]:.2f}, "
            f"{o.goal[1]:.2f})" for o in s.objects)
    boxes = [o.id for o in s.obstacles if o.type == "box"]
    walls = [o.id for o in s.obstacles if o.type == "wall"]
    base = defaults()
    changed = [
        f"{k} = {v!r} (paper: {base[k]!r})" for k, v in s.params.items() if base.get(k) != v
    ]
    lines = [
        f"{s.name}" + (f": {s.description}" if s.description else ""),
        f"  source {s.source or '-'}, seed {s.seed}, time limit {_fmt(s.duration)} s",
        f"  world {_fmt(s.world_size[0])} x {_fmt(s.world_size[1])} m; {where}",
        f"  {len(s.robots)} robots: "
        + ", ".join(f"{r.id} ({r.pose[0]:.2f}, {r.pose[1]:.2f})" for r in s.robots),
        f"  obstacles: {_count_of(boxes, 'box', 'boxes')}, {_count_of(walls, 'wall', 'walls')}",
        f"  tasks: {', '.join(s.tasks)}; assigner {s.assigner}"
        + "".join(f", {k} = {v!r}" for k, v in s.assigner_params.items()),
        *([f"  faults: {'; '.join(_fault_text(f) for f in s.faults)}"] if s.faults else []),
        "  params as in configs/paper.yaml"
        if not changed
        else "  params changed: " + "; ".join(changed),
    ]
    return "\n".join(lines)
