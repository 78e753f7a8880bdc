"""A resolved, validated scenario: what a run is made from.

`cotransport.scenario.load_scenario` turns a YAML file into a `Scenario`; the world builds
the ground truth from it and the planner reads only the parts the robots are given (the
workspace, the object and its goal, the robots' start poses, the parameters, the map given
beforehand).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from typing import Any, Literal

import numpy as np

from cotransport.driver import Point, Pose, Ring
from cotransport.planner.tasks import DEFAULT as DEFAULT_TASKS

#: The independent random streams of a run, in a fixed order (same seed, same trace).
#: New streams are appended only: `SeedSequence.spawn` gives child i the same state
#: whatever the count, so appending leaves every earlier stream (and old traces) unchanged.
STREAMS = ("sensing", "odometry", "scenario", "message_loss", "sensor_miss", "assigner")


def streams(seed: int) -> dict[str, np.random.Generator]:
    """Split one run seed into explicit, independent streams."""
    children = np.random.SeedSequence(seed).spawn(len(STREAMS))
    return {name: np.random.default_rng(s) for name, s in zip(STREAMS, children, strict=True)}


class Streams:
    """One run's random streams (`STREAMS`), derived once from its seed and handed out by
    name, each to the one part of the run that draws on it: the fleet (sensing, odometry,
    sensor_miss), the fault link (message_loss), the assigner.

    A stream goes to one taker only. Its takers spawn per-robot children from it, and a
    generator's `spawn` moves its seed sequence on: a second taker of the same stream
    would draw other numbers, and two runs given one `Streams` would change each other.
    So `take` hands each stream out once, and each run makes its own `Streams`."""

    def __init__(self, seed: int) -> None:
        self.seed = seed
        self._left = streams(seed)

    def take(self, name: str) -> np.random.Generator:
        """Stream `name`, fresh from the seed; a stream already taken is refused."""
        if name not in STREAMS:
            raise KeyError(f"no random stream {name!r}; the streams: {', '.join(STREAMS)}")
        try:
            return self._left.pop(name)
        except KeyError:
            raise ValueError(f"the random stream {name!r} of seed {self.seed} has been "
                             "handed out already: each run draws on its own") from None


@dataclass(frozen=True, slots=True)
class RobotSpec:
    id: str
    pose: Pose


@dataclass(frozen=True, slots=True)
class ObstacleSpec:
    """Ground truth of one obstacle, unknown to the robots. A box is movable; a wall is not."""

    id: str
    type: Literal["box", "wall"]
    polygon: Ring  # footprint at the start, counter-clockwise
    pose: Pose | None = None  # boxes and rectangular walls
    size: tuple[float, float] | None = None  # boxes and rectangular walls


@dataclass(frozen=True, slots=True)
class ObjectSpec:
    """One handling object (a truck): where it starts, where it goes, its footprint and
    its grasp positions (object frame). A scenario's `object:` is a one-element list.
    Built once, when the scenario is read; the planner and the world take it as it is."""

    name: str
    pose: Pose
    goal: Point
    size: tuple[float, float]
    grasp_positions: tuple[Point, ...]
    #: Whether the file gave its own size / grasp positions (else object.size and
    #: object.grasp_positions): only those are written back in `Scenario.to_dict`.
    own_size: bool = False
    own_grasps: bool = False

    @classmethod
    def default(cls, pose: Pose, goal: Point, params: Mapping[str, Any],
                name: str = "o1") -> ObjectSpec:
        """An object of the parameters' object.size and object.grasp_positions."""
        return cls(name, tuple(pose), tuple(goal),  # type: ignore[arg-type]
                   (float(params["object.size"][0]), float(params["object.size"][1])),
                   tuple((float(g[0]), float(g[1])) for g in params["object.grasp_positions"]))

    def resolved(self, params: Mapping[str, Any]) -> ObjectSpec:
        """This object with the size and grasp positions it did not give its own taken
        from `params` (after a change of the parameters)."""
        base = ObjectSpec.default(self.pose, self.goal, params, self.name)
        return ObjectSpec(self.name, self.pose, self.goal,
                          self.size if self.own_size else base.size,
                          self.grasp_positions if self.own_grasps else base.grasp_positions,
                          self.own_size, self.own_grasps)

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"name": self.name, "pose": list(self.pose),
                               "goal": list(self.goal)}
        if self.own_size:
            out["size"] = list(self.size)
        if self.own_grasps:
            out["grasp_positions"] = [list(g) for g in self.grasp_positions]
        return out


@dataclass(frozen=True, slots=True)
class SearchedArea:
    """Part of the workspace seen before the start: at t = 0 the timer of every cell whose
    centre lies in `polygon` reads `age` seconds (Sec. IV-A: "The timer counts the
    elapsed time since the area was last searched")."""

    polygon: Ring  # counter-clockwise
    age: float  # s, >= 0

    def to_dict(self) -> dict[str, Any]:
        return {"polygon": [list(p) for p in self.polygon], "age": self.age}


@dataclass(frozen=True, slots=True)
class MapSpec:
    """What the robots are given before the start (Sec. VI-B: "Robots start to transport
    after being given the map in Fig. 12(a) beforehand"): obstacles known from the start
    (a wall unremovable, a box removable; the planner's belief, which need not be the
    truth) and areas already searched, each with the age of its timers. Empty: nothing
    is known, every timer starts older than any T_old."""

    obstacles: tuple[ObstacleSpec, ...] = ()
    searched: tuple[SearchedArea, ...] = ()

    def __bool__(self) -> bool:
        return bool(self.obstacles or self.searched)

    def to_dict(self) -> dict[str, Any]:
        return {"obstacles": [asdict(o) for o in self.obstacles],
                "searched": [a.to_dict() for a in self.searched]}


#: The kinds of fault a scenario may inject (see `cotransport.faults`).
FAULT_KINDS = ("breakdown", "silent", "message_loss", "sensor_miss")


@dataclass(frozen=True, slots=True)
class FaultSpec:
    """One injected fault (scenario key `faults:`; semantics in `cotransport.faults`).

    breakdown: `robot` stops for good at `start` s. silent: `robot`'s reports and commands
    are lost for `start` <= t < `end`. message_loss / sensor_miss: each report and command
    (each sensor shot) is lost with probability `p`, for `robot` or, if None, for every robot.
    """

    kind: Literal["breakdown", "silent", "message_loss", "sensor_miss"]
    robot: str | None = None
    start: float = 0.0
    end: float = math.inf
    p: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"kind": self.kind}
        if self.robot is not None:
            out["robot"] = self.robot
        if self.kind == "breakdown":
            out["at"] = self.start
        elif self.kind == "silent":
            out["from"], out["to"] = self.start, self.end
        else:
            out["p"] = self.p
        return out


@dataclass(frozen=True, slots=True)
class Scenario:
    name: str
    world_size: tuple[float, float]
    object_pose: Pose
    goal: Point
    robots: tuple[RobotSpec, ...]
    obstacles: tuple[ObstacleSpec, ...]
    params: Mapping[str, Any]  # fully resolved: configs/paper.yaml + scenario + --set
    description: str = ""
    seed: int = 0
    duration: float = 600.0
    tasks: tuple[str, ...] = DEFAULT_TASKS
    source: str = ""
    extra: Mapping[str, Any] = field(default_factory=dict)
    faults: tuple[FaultSpec, ...] = ()
    assigner: str = "paper"  # Step 4's method, cotransport.planner.assigners
    assigner_params: Mapping[str, Any] = field(default_factory=dict)
    #: Every handling object, the first at `object_pose` / `goal` (`object:` is one);
    #: given empty, the one object there, of the parameters' object.size and
    #: object.grasp_positions. Never empty once built.
    objects: tuple[ObjectSpec, ...] = ()
    #: The map given beforehand (`map:`): what the planner knows at the start.
    map: MapSpec = field(default_factory=MapSpec)

    def __post_init__(self) -> None:
        if not self.objects:
            object.__setattr__(self, "objects", (
                ObjectSpec.default(self.object_pose, self.goal, self.params),))

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready form, as written in the trace header."""
        out: dict[str, Any] = {
            "name": self.name,
            "description": self.description,
            "seed": self.seed,
            "duration": self.duration,
            "world": {"size": list(self.world_size)},
            "objects": [o.to_dict() for o in self.objects],
            "robots": [{"id": r.id, "pose": list(r.pose)} for r in self.robots],
            "obstacles": [asdict(o) for o in self.obstacles],
            "tasks": list(self.tasks),
            "params": dict(self.params),
            "extra": dict(self.extra),
            "faults": [f.to_dict() for f in self.faults],
            "assigner": {"name": self.assigner, **dict(self.assigner_params)},
            "source": self.source,
        }
        if self.map:  # only when given: the headers of runs without one are unchanged
            out["map"] = self.map.to_dict()
        return out
