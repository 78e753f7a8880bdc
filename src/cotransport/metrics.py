"""The metrics of one run, from its trace records: one row of a sweep's results table,
and one row per robot of its robots table.

The trace is the single source of truth; `Simulation.summary` (summary.json) and
`cotransport.study` (results.parquet, robots.parquet) both call `RunMetrics`, so one run
already gives its rows. The run's keys are flat (column names):

- `completion_time_s`: the time the object reached its goal (NaN when it did not);
- `object_path_m`: length of the object's true path (0 when the fleet has no ground truth);
- `displacements`: displace instances completed (events "... finished displace ...");
- `cycles_<status>`: cycles in each object status (move, stop_waiting, reached, ...);
  with several objects, object-cycles (each object's status counts, every cycle);
- with several objects, `objects_delivered` (how many reached their goal) and
  `completion_time_<name>_s` per object (NaN when it did not);
- `share_<task>`: the robots' mean share of cycles on each task, and `share_idle`; a robot
  is on the task of its acting instance (or the one it is bound to) and on that of its
  sensing instance (both at once: a holder searching), idle with neither, so the shares
  of a robot may sum past 1. Every task the scenario lists has its column, and
  `share_idle` is always there (0 when no robot was ever idle);
- `robot_distance_m` (the robots' distances added up) and `reassignments` (added up):
  see the robots' keys below;
- `relaxations`: cycles whose assignment dropped an N_min constraint (Sec. III-C:
  "relaxes the constraints from the lower priority level until it becomes solvable";
  the record's `relaxed` is not empty); `solver_fallbacks`: cycles whose Step 4 method
  reported a fallback (`solver.status` "fallback: ..."), not the optimum;
- `contacts`: robot-robot contacts, `wall_contacts`: robot-wall contacts, from the ground
  truth (`contacts` below; NaN without ground truth);
- `ideal_time_s`: the scenario's ideal time, the formation's shortest route (walls only)
  at handling speed, as a generated world records it (`extra.generator.ideal_time_s`;
  NaN for a scenario that does not say), and `time_over_ideal`, the completion time over
  it (NaN unless reached), the figure docs/robustness.md reports;
- `planning_time_median_s` / `_max_s` (Steps 1-6) and `solver_time_median_s` / `_max_s`
  (Step 4 alone, whatever the assigner).

Each robot's keys (`RunMetrics.robots()`, one dict per robot, in the order of the
records):

- `robot`: its id;
- `distance_m`: the length of its path between cycle starts (straight lines), from its
  true pose when the records have the ground truth, else from the planner's (odometry);
  `Trace.frame()`'s `distance_m` on its last row;
- `reassignments`: how many times its acting instance changed to another. Instances are
  generated anew each cycle (Sec. II-B) and their ids carry the cycle (`h12-g0`: cycle 12, grasp
  position 0), so two cycles' instances are the same when their ids are without it
  (`instance_key`); the first assignment is not a reassignment, nor a cycle without one
  between two of the same;
- `contacts` and `wall_contacts`: its contacts (below);
- `cycles_unheard`: cycles whose report did not reach the planner (`heard` false);
- `share_<task>` and `share_idle`: as the run's, for this robot.

Contacts: the trace records no physical contact (the physics resolves them and says
nothing), so they are computed from the ground truth: at every sampled instant
(`truth.motion`, or the cycle's start when the record has no motion) two robots whose
discs are within `CONTACT_GAP_M` of each other touch, as does a robot within it of a wall
(boxes are left out: pushing one is touching it). A contact is counted when it begins
(a pair apart at the instant before), so one lasting several samples counts once.
"""

from __future__ import annotations

import math
import re
import statistics
from collections import Counter
from collections.abc import Iterable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from cotransport.record import CycleRecord


#: How close two bodies are to be touching (m): the physics lets them overlap a little
#: (`world.physics.COLLISION_SLOP`), and the trace rounds poses to the millimetre.
CONTACT_GAP_M = 0.01


def _stats(values: list[float], name: str) -> dict[str, float]:
    values = values or [math.nan]
    return {f"{name}_median_s": round(statistics.median(values), 6),
            f"{name}_max_s": round(max(values), 6)}


def instance_key(instance: str, cycle: int) -> str:
    """An instance id without the cycle it was generated in (`h12-g0` at cycle 12 is
    `h-g0`, `north:s12-3` is `north:s-3`): what stays the same when a robot keeps its
    instance from one cycle to the next. An id that does not carry its cycle (a bound
    instance, `d-ob1`) is its own key."""
    return re.sub(rf"(?<=[A-Za-z]){cycle}-", "-", instance, count=1)


def travel_points(rec: CycleRecord) -> dict[str, tuple[float, float]]:
    """Where each robot is at the cycle's start, for its distance: its true position
    when the record has the ground truth, else the planner's (odometry)."""
    if rec.truth is not None and rec.truth.robots:
        return {r.id: (r.pose[0], r.pose[1]) for r in rec.truth.robots}
    return {r.id: (r.pose[0], r.pose[1]) for r in rec.robots}


class Contacts:
    """Robot-robot and robot-wall contacts from the ground truth (module docstring). The
    pairs near enough to touch come from a KD-tree of the robots (scipy) and a spatial
    index of the walls (shapely), so a sample of N robots costs about N log N, not N
    squared."""

    def __init__(self, radius: float, gap: float = CONTACT_GAP_M) -> None:
        self.reach = 2 * radius + gap  # centre to centre
        self.wall_reach = radius + gap  # centre to a wall's outline (or inside it)
        self.robot_pairs: set[tuple[str, str]] = set()  # in contact at the last sample
        self.wall_pairs: set[tuple[str, str]] = set()
        self.robots: Counter[str] = Counter()  # contacts begun, per robot
        self.walls: Counter[str] = Counter()
        self.robot_contacts = 0
        self.wall_contacts = 0
        self._walls_of: tuple[str, ...] | None = None
        self._wall_tree: Any = None  # shapely.STRtree of the walls, None without walls

    def _index_walls(self, rec: CycleRecord) -> None:
        import shapely

        assert rec.truth is not None
        walls = [o for o in rec.truth.obstacles if o.type == "wall"]
        ids = tuple(o.id for o in walls)
        if ids == self._walls_of:
            return  # walls do not move
        self._walls_of = ids
        self._wall_tree = shapely.STRtree([shapely.Polygon([q[:2] for q in o.polygon])
                                           for o in walls]) if walls else None

    def add(self, rec: CycleRecord) -> None:
        """The record's sampled instants: its motion's, else its start's."""
        truth = rec.truth
        if truth is None or not truth.robots:
            return
        self._index_walls(rec)
        ids = [r.id for r in truth.robots]  # a broken robot's body is touched like any
        motion = truth.motion
        if motion is not None and motion.robots and len(motion.robots) == len(ids):
            samples = [[track[s] for track in motion.robots]
                       for s in range(min(len(t) for t in motion.robots))]
        else:
            samples = [[r.pose for r in truth.robots]]
        for poses in samples:
            self._sample(ids, poses)

    def _sample(self, ids: Sequence[str], poses: Sequence[Sequence[float]]) -> None:
        import numpy as np
        from scipy.spatial import cKDTree

        xy = np.array([(p[0], p[1]) for p in poses], dtype=float).reshape(-1, 2)
        touching = {(ids[a], ids[b]) if ids[a] < ids[b] else (ids[b], ids[a])
                    for a, b in cKDTree(xy).query_pairs(self.reach)}
        walls: set[tuple[str, str]] = set()
        if self._wall_tree is not None:
            import shapely

            assert self._walls_of is not None
            robot, wall = self._wall_tree.query(shapely.points(xy), predicate="dwithin",
                                                distance=self.wall_reach)
            walls = {(ids[k], self._walls_of[w])
                     for k, w in zip(robot.tolist(), wall.tolist(), strict=True)}
        for pair in touching - self.robot_pairs:
            self.robot_contacts += 1
            self.robots.update(pair)
        for rid, _wall in walls - self.wall_pairs:
            self.wall_contacts += 1
            self.walls[rid] += 1
        self.robot_pairs, self.wall_pairs = touching, walls


class RunMetrics:
    """`run_metrics` one record at a time: what a run keeps so that its summary needs none
    of its records (they are streamed to the trace). It holds the counters, a position
    and an instance per robot, and one float or two a cycle (the wall-clock times, for
    their median).

    `tasks`: the scenario's task names (each gets its `share_` column even if it never
    generated an instance); `radius`: the robots' (`robot.radius`), for the contacts;
    `ideal_time_s`: the scenario's ideal time (`ideal_time`), if it has one.
    """

    def __init__(self, tasks: Iterable[str] = (), *, radius: float = 0.2,
                 ideal_time_s: float | None = None) -> None:
        self.tasks = list(tasks)
        self.ideal_time_s = ideal_time_s
        self.cycles = 0
        self.statuses: Counter[str] = Counter()
        self.per_robot: dict[str, Counter[str]] = {}
        self.displacements = 0
        self.planning_times: list[float] = []
        self.solver_times: list[float] = []
        self.delivered: dict[str, float] = {}  # object name -> when it reached its goal
        #: The objects, when there are several (one object's is `completion_time_s`).
        self.names: list[str] = []
        self.relaxations = 0
        self.fallbacks = 0
        self.distance: dict[str, float] = {}
        self.reassigned: Counter[str] = Counter()
        self.unheard: Counter[str] = Counter()
        self._where: dict[str, tuple[float, float]] = {}
        self._acting: dict[str, str] = {}  # robot -> its last acting instance's key
        self.contacts = Contacts(radius)
        self._truth = False

    def add(self, rec: CycleRecord) -> None:
        self.cycles += 1
        objects = rec.objects
        if len(objects) > 1:
            self.names = self.names or [o.name for o in objects]
        for o in objects:
            self.statuses[o.status] += 1
            if o.reached_t is not None:
                self.delivered.setdefault(o.name, o.reached_t)
        task_of = {i.id: i.task for i in rec.instances}
        for r in rec.robots:
            on = {t for t in (r.task, task_of.get(r.sense or "")) if t is not None}
            self.per_robot.setdefault(r.id, Counter()).update(on or {"idle"})
            if r.act is not None:
                key = instance_key(r.act, rec.cycle)
                if self._acting.get(r.id, key) != key:
                    self.reassigned[r.id] += 1
                self._acting[r.id] = key
            if r.heard is False:
                self.unheard[r.id] += 1
        for rid, p in travel_points(rec).items():
            last = self._where.get(rid)
            self.distance[rid] = self.distance.get(rid, 0.0) + (
                math.hypot(p[0] - last[0], p[1] - last[1]) if last is not None else 0.0)
            self._where[rid] = p
        if rec.truth is not None:
            self._truth = True
            self.contacts.add(rec)
        self.relaxations += bool(rec.relaxed)
        if rec.solver is not None and rec.solver.status.startswith("fallback"):
            self.fallbacks += 1
        self.displacements += sum(1 for e in rec.events if " finished displace " in e)
        wall = rec.wall  # wall-clock (docs/trace.md)
        if wall is not None:
            self.planning_times.append(wall.planning_time_s)
            if wall.solver_time_s is not None:
                self.solver_times.append(wall.solver_time_s)

    def _tasks(self) -> list[str]:
        seen = {t for c in self.per_robot.values() for t in c} - {"idle"}
        return [*sorted(set(self.tasks) | seen), "idle"]

    def result(self, *, status: str | None = None, time_s: float | None = None,
               object_path_m: float | None = None) -> dict[str, Any]:
        n = self.cycles
        completion = float(time_s) if status == "reached" and time_s is not None \
            else math.nan
        out: dict[str, Any] = {
            "completion_time_s": completion,
            "object_path_m": float(object_path_m) if object_path_m is not None else math.nan,
            "displacements": self.displacements,
            "cycles": n,
        }
        out.update({f"cycles_{s}": c for s, c in sorted(self.statuses.items())})
        if self.names:
            out["objects_delivered"] = len(self.delivered)
            for name in self.names:
                out[f"completion_time_{name}_s"] = self.delivered.get(name, math.nan)
        for task in self._tasks():
            shares = [c[task] / n for c in self.per_robot.values()] if n else [0.0]
            out[f"share_{task}"] = round(sum(shares) / len(shares), 4) if shares else 0.0
        out["robot_distance_m"] = round(sum(self.distance.values()), 4)
        out["reassignments"] = sum(self.reassigned.values())
        out["relaxations"] = self.relaxations
        out["solver_fallbacks"] = self.fallbacks
        out["contacts"] = self.contacts.robot_contacts if self._truth else math.nan
        out["wall_contacts"] = self.contacts.wall_contacts if self._truth else math.nan
        ideal = self.ideal_time_s
        out["ideal_time_s"] = float(ideal) if ideal is not None else math.nan
        out["time_over_ideal"] = round(completion / ideal, 4) \
            if ideal and not math.isnan(completion) else math.nan
        out.update(_stats(self.planning_times, "planning_time"))
        out.update(_stats(self.solver_times, "solver_time"))
        return out

    def robots(self) -> list[dict[str, Any]]:
        """One dict per robot (the module docstring's robot keys), in the records' order."""
        n = self.cycles
        tasks = self._tasks()
        out: list[dict[str, Any]] = []
        for rid, counts in self.per_robot.items():
            row: dict[str, Any] = {
                "robot": rid,
                "distance_m": round(self.distance.get(rid, 0.0), 4),
                "reassignments": self.reassigned[rid],
                "contacts": self.contacts.robots[rid] if self._truth else math.nan,
                "wall_contacts": self.contacts.walls[rid] if self._truth else math.nan,
                "cycles_unheard": self.unheard[rid],
            }
            row.update({f"share_{t}": round(counts[t] / n, 4) if n else 0.0 for t in tasks})
            out.append(row)
        return out


def ideal_time(extra: Mapping[str, Any]) -> float | None:
    """The ideal completion time a scenario records (s), or None: a generated world's
    `extra.generator.ideal_time_s` (`cotransport.worldgen`: its formation's shortest
    route, walls only, at `robot.speed_handling`; the longest route's with several
    objects)."""
    gen = extra.get("generator") if isinstance(extra, Mapping) else None
    value = gen.get("ideal_time_s") if isinstance(gen, Mapping) else None
    return float(value) if isinstance(value, int | float) and value > 0 else None


def run_metrics(records: Iterable[CycleRecord], *, status: str | None = None,
                time_s: float | None = None, object_path_m: float | None = None,
                tasks: Iterable[str] = (), radius: float = 0.2,
                ideal_time_s: float | None = None) -> dict[str, Any]:
    """The flat metrics of a run (see the module docstring) from its cycle records."""
    acc = RunMetrics(tasks, radius=radius, ideal_time_s=ideal_time_s)
    for rec in records:
        acc.add(rec)
    return acc.result(status=status, time_s=time_s, object_path_m=object_path_m)


def robot_metrics(records: Iterable[CycleRecord], *, tasks: Iterable[str] = (),
                  radius: float = 0.2) -> list[dict[str, Any]]:
    """Each robot's metrics (the module docstring's robot keys) from a run's records."""
    acc = RunMetrics(tasks, radius=radius)
    for rec in records:
        acc.add(rec)
    return acc.robots()


def overridden(params: Mapping[str, Any]) -> dict[str, Any]:
    """The parameters whose value differs from configs/paper.yaml (what a run overrode)."""
    from cotransport.params import defaults

    base = defaults()
    return {k: v for k, v in params.items() if base.get(k) != v}
