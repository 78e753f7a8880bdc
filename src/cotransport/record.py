"""The cycle record: what one cycle of Sec. II-A decided and saw, one trace line (docs/trace.md).

The planner builds a `CycleRecord` at the end of Steps 1-6 (`cotransport.planner.recording`),
the simulation adds the fleet's side (`faults`, `truth` with its sampled `motion`, Step 7),
the trace writes it (`to_dict`, then JSON) and every reader (the Fig. 13 table, the
metrics, the figures, the viewer) reads its attributes.

Plain dataclasses with slots: a record at a thousand robots holds about a thousand robots
and five thousand instances, built every cycle, so building one is as cheap as building
the dicts it stands for (nothing is checked then: the planner is the source). Reading a
trace validates each line against the same classes with a pydantic `TypeAdapter`
(`parse_record`, imported on first use), so a malformed line is refused with the field it
gets wrong. `to_dict` gives the JSON object, field for field and in the order the trace has
always written it: a field that a record does not have (an older format's, a light
trace's, or `None` where docs/trace.md says "absent") is left out, not written as null.

What a task adds to the record (`Task.trace_fields`: the search's `gray_cells`, a plugin's
own) is `task_fields`, written flat among the record's keys as before; reading a trace puts
every key that is not one of the record's own there.

Nothing here imports physics or plotting: the planning core builds these.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from functools import cache
from typing import TYPE_CHECKING, Annotated, Any

from annotated_types import Len

if TYPE_CHECKING:
    from pydantic import TypeAdapter


class _Strict:
    """Strict scalars when validating (a JSON `true` is not a cycle number, "1.5" is not
    a pose; an integer is taken where a float is meant, a hand-made `"t": 0`): pydantic's
    `Strict()`, without importing pydantic for a planner that only builds records."""

    def __get_pydantic_core_schema__(self, source: Any, handler: Any) -> Any:
        schema = handler(source)
        schema["strict"] = True
        return schema


_STRICT = _Strict()
Int = Annotated[int, _STRICT]
Float = Annotated[float, _STRICT]
Str = Annotated[str, _STRICT]
Bool = Annotated[bool, _STRICT]
#: [x, y, theta] (m, m, rad).
Pose = Annotated[list[Float], Len(3, 3)]
#: [x, y] (m).
Point = Annotated[list[Float], Len(2, 2)]
Ring = list[Point]


@dataclass(slots=True)
class ObjectEntry:
    """One object's line of `objects` (docs/trace.md, "One line per cycle")."""

    name: Str
    #: The planner's estimate.
    pose: Pose
    #: move, stop_unsearched, stop_waiting, stop_displacing, stop_no_route, unreachable
    #: or reached.
    status: Str
    #: The handling path, goal last.
    subgoals: list[Point] = field(default_factory=list)
    #: The ids of the robots grasping it.
    holders: list[Str] = field(default_factory=list)
    #: What keeps it still ("" when it moves); None: a trace before format 3.
    why: Str | None = None
    #: When it reached its goal (s); None: not yet.
    reached_t: Float | None = None

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"name": self.name, "pose": self.pose, "status": self.status,
                               "subgoals": self.subgoals, "holders": self.holders}
        if self.why is not None:
            out["why"] = self.why
        if self.reached_t is not None:
            out["reached_t"] = self.reached_t
        return out


@dataclass(slots=True)
class SensorShot:
    """A robot's last shot reported: the sector's apex and what it saw (its `visible`
    rings; None in a light trace, which keeps only the apex)."""

    apex: Pose
    visible: list[Ring] | None = None

    def to_dict(self) -> dict[str, Any]:
        if self.visible is None:
            return {"apex": self.apex}
        return {"apex": self.apex, "visible": self.visible}


@dataclass(slots=True)
class RobotEntry:
    """One robot's line of `robots`: as the planner knows it, and what it was given."""

    id: Str
    #: Odometry (corrected by the landmark fixes).
    pose: Pose
    free: Bool
    #: The instance ids of its sensing and acting halves (the same for one instance).
    sense: Str | None = None
    act: Str | None = None
    #: The acting task's name.
    task: Str | None = None
    #: Grasp-position index while it grasps an object (None while unheard).
    grasping: Int | None = None
    #: False when its report did not arrive this cycle; None: a trace that does not say.
    heard: Bool | None = None
    sensor: SensorShot | None = None
    #: While grasping: the name of the object whose grasp position that is.
    holding: Str | None = None

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"id": self.id, "pose": self.pose, "free": self.free,
                               "sense": self.sense, "act": self.act, "task": self.task,
                               "grasping": self.grasping}
        if self.heard is not None:
            out["heard"] = self.heard
        out["sensor"] = self.sensor.to_dict() if self.sensor is not None else None
        if self.holding is not None:
            out["holding"] = self.holding
        return out


@dataclass(slots=True)
class InstanceEntry:
    """One task instance of the cycle (Step 3), and whom Step 4 gave it to."""

    id: Str
    task: Str
    #: sense, act or sense+act.
    ability: Str
    #: The task's priority level P (1 the highest).
    priority: Int
    required: Bool
    target: Point
    assigned: Str | None = None
    #: The name of the object whose template generated it (None: an older trace's).
    object: Str | None = None

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"id": self.id, "task": self.task, "ability": self.ability,
                               "priority": self.priority, "required": self.required,
                               "target": self.target, "assigned": self.assigned}
        if self.object is not None:
            out["object"] = self.object
        return out


@dataclass(slots=True)
class KnownObstacleEntry:
    """An obstacle of the planner's map."""

    id: Str
    polygon: Ring
    removable: Bool
    #: The robot an unheard robot's stand-in obstacle is for.
    robot: Str | None = None
    #: Its outline is seen only in part (the polygon is what is measured so far).
    partial: Bool = False
    #: The scenario's id of the true obstacle it was matched to (format 8), set by the
    #: simulation, which has the truth (`cotransport.naming.match_truth`); None (absent
    #: from the line): none matched, no truth (a real fleet) or an older trace.
    truth_id: Str | None = None

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"id": self.id, "polygon": self.polygon,
                               "removable": self.removable}
        if self.robot is not None:
            out["robot"] = self.robot
        if self.partial:
            out["partial"] = True
        if self.truth_id is not None:
            out["truth_id"] = self.truth_id
        return out


@dataclass(slots=True)
class SolverInfo:
    """What Step 4's method reported: `optimal`, or `fallback: <reason>`."""

    status: Str

    def to_dict(self) -> dict[str, Any]:
        return {"status": self.status}


#: The parts of the planning time, in the order they are written.
WALL_PARTS = ("integration_s", "templates_s", "weights_s", "assignment_s", "motion_s")


@dataclass(slots=True)
class WallTimes:
    """The cycle's wall-clock times (s): the only fields two runs of one seed may differ
    in. The parts (Steps 1-2, 3, 4's weights, 4's program, 5) add up to the planning
    time; None where an older trace does not say."""

    planning_time_s: Float
    solver_time_s: Float | None = None
    integration_s: Float | None = None
    templates_s: Float | None = None
    weights_s: Float | None = None
    assignment_s: Float | None = None
    motion_s: Float | None = None

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"planning_time_s": self.planning_time_s}
        if self.solver_time_s is not None:
            out["solver_time_s"] = self.solver_time_s
        for name in WALL_PARTS:
            value = getattr(self, name)
            if value is not None:
                out[name] = value
        return out


@dataclass(slots=True)
class TrueRobot:
    """A robot as the simulator has it."""

    id: Str
    pose: Pose
    broken: Bool = False

    def to_dict(self) -> dict[str, Any]:
        if self.broken:
            return {"id": self.id, "pose": self.pose, "broken": True}
        return {"id": self.id, "pose": self.pose}


@dataclass(slots=True)
class TrueObstacle:
    """An obstacle as the simulator has it (`box` or `wall`)."""

    id: Str
    type: Str
    polygon: Ring

    def to_dict(self) -> dict[str, Any]:
        return {"id": self.id, "type": self.type, "polygon": self.polygon}


@dataclass(slots=True)
class Motion:
    """The true poses sampled within the cycle (Step 7), every `dt` s from its start:
    each object's and each robot's track (in the order of `Truth.robots`), and the
    tracks of the boxes that moved."""

    dt: Float
    objects: list[list[Pose]] = field(default_factory=list)
    robots: list[list[Pose]] = field(default_factory=list)
    boxes: dict[Str, list[Pose]] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {"dt": self.dt, "objects": self.objects, "robots": self.robots,
                "boxes": self.boxes}


@dataclass(slots=True)
class Truth:
    """The simulator's ground truth at the cycle's start (a real fleet has none), which
    the planner never reads; `motion` once the cycle has run."""

    object_poses: list[Pose]
    robots: list[TrueRobot] = field(default_factory=list)
    obstacles: list[TrueObstacle] = field(default_factory=list)
    motion: Motion | None = None

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"object_poses": self.object_poses,
                               "robots": [r.to_dict() for r in self.robots],
                               "obstacles": [o.to_dict() for o in self.obstacles]}
        if self.motion is not None:
            out["motion"] = self.motion.to_dict()
        return out


@dataclass(slots=True)
class CycleRecord:
    """One cycle (docs/trace.md, "One line per cycle"). `None` marks a field the record
    does not have: `weights` and `terms` in a light trace (`terms` before format 8 too),
    `priority` before format 3, `faults` and
    `truth` until the simulation adds them (and `truth` for a real fleet)."""

    cycle: Int
    #: The cycle's start (s).
    t: Float
    objects: Annotated[list[ObjectEntry], Len(1)]
    robots: list[RobotEntry] = field(default_factory=list)
    instances: list[InstanceEntry] = field(default_factory=list)
    #: {instance: {robot: w}}, sparse: the pairs Step 4 considered.
    weights: dict[Str, dict[Str, Float]] | None = None
    #: {instance: {robot: {term: value}}} (format 8): the summands of each weight of
    #: `weights` (`config_task`, `config_rob`: docs/trace.md); None in a light trace.
    terms: dict[Str, dict[Str, dict[Str, Float]]] | None = None
    n_min: dict[Str, Int] = field(default_factory=dict)
    priority: dict[Str, Int] | None = None
    #: Tasks whose N_min constraint was dropped.
    relaxed: list[Str] = field(default_factory=list)
    #: PI of the assignment.
    objective: Float | None = None
    solver: SolverInfo | None = None
    wall: WallTimes | None = None
    known_obstacles: list[KnownObstacleEntry] = field(default_factory=list)
    events: list[Str] = field(default_factory=list)
    #: The tasks' own fields (`Task.trace_fields`), written flat after `events`.
    task_fields: dict[Str, Any] = field(default_factory=dict)
    #: The injected faults since the record before (the simulation's).
    faults: list[Str] | None = None
    truth: Truth | None = None
    #: A light trace's {task: [generated, required]} over every instance.
    instance_counts: dict[Str, list[Int]] | None = None

    def to_dict(self) -> dict[str, Any]:
        """The JSON object of the trace line."""
        out: dict[str, Any] = {
            "cycle": self.cycle, "t": self.t,
            "objects": [o.to_dict() for o in self.objects],
            "robots": [r.to_dict() for r in self.robots],
            "instances": [i.to_dict() for i in self.instances],
        }
        if self.weights is not None:
            out["weights"] = self.weights
        if self.terms is not None:
            out["terms"] = self.terms
        out["n_min"] = self.n_min
        if self.priority is not None:
            out["priority"] = self.priority
        out["relaxed"] = self.relaxed
        if self.objective is not None:
            out["objective"] = self.objective
        if self.solver is not None:
            out["solver"] = self.solver.to_dict()
        if self.wall is not None:
            out["wall"] = self.wall.to_dict()
        out["known_obstacles"] = [o.to_dict() for o in self.known_obstacles]
        out["events"] = self.events
        out.update(self.task_fields)
        if self.faults is not None:
            out["faults"] = self.faults
        if self.truth is not None:
            out["truth"] = self.truth.to_dict()
        if self.instance_counts is not None:
            out["instance_counts"] = self.instance_counts
        return out

    def task_field(self, name: str, default: Any = None) -> Any:
        """A task's field (`task_fields[name]`), or `default` when no task wrote it."""
        return self.task_fields.get(name, default)


#: The record's own top-level keys (a task field may not take one), with format 5's
#: `object` and a light trace's changes.
_OWN = frozenset(f.name for f in fields(CycleRecord)) - {"task_fields"}
RESERVED_FIELDS = _OWN | {"object", "task_fields", "known_obstacles_delta"}


@cache
def _adapter() -> TypeAdapter[CycleRecord]:
    from pydantic import TypeAdapter

    return TypeAdapter(CycleRecord)


def _where(loc: tuple[int | str, ...]) -> str:
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return f"`{out or 'the record'}`"


#: What a validation error says, by its type (else pydantic's own message).
_SAYS = {
    "missing": "is missing",
    "int_type": "is not an integer", "int_parsing": "is not an integer",
    "int_from_float": "is not an integer",
    "float_type": "is not a number", "float_parsing": "is not a number",
    "string_type": "is not a string", "bool_type": "is not true or false",
    "list_type": "is not a list", "dict_type": "is not a mapping",
    "dataclass_type": "is not a mapping",
}


def _say(error: Mapping[str, Any]) -> str:
    kind, ctx = error["type"], error.get("ctx") or {}
    if kind in ("too_short", "too_long"):
        than = f"fewer than {ctx.get('min_length')}" if kind == "too_short" \
            else f"more than {ctx.get('max_length')}"
        return f"{_where(error['loc'])} has {ctx.get('actual_length')} items, {than}"
    msg = str(error["msg"])
    return f"{_where(error['loc'])} {_SAYS.get(kind, msg[:1].lower() + msg[1:])}"


def parse_record(data: Mapping[str, Any]) -> CycleRecord:
    """A trace line's JSON object (format 8, as `Trace.load` reads older ones) as a
    `CycleRecord`, checked against the classes above; a ValueError naming the fields it
    gets wrong (the first three) otherwise. Keys that are not the record's own are its
    `task_fields`."""
    from pydantic import ValidationError

    own = {k: v for k, v in data.items() if k in _OWN}
    own["task_fields"] = {k: v for k, v in data.items() if k not in _OWN}
    try:
        return _adapter().validate_python(own)
    except ValidationError as exc:
        errors = exc.errors(include_url=False)
        more = f"; and {len(errors) - 3} more" if len(errors) > 3 else ""
        raise ValueError("; ".join(_say(e) for e in errors[:3]) + more) from None
