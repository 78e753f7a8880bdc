"""The stories of Miyata et al. (2002), Sec. V-B and VI-B, checked on a trace.

Each `check_*` function reads one run's trace (docs/trace.md: `Trace.load(dir)` or
`result.trace`) and returns a list of failures, each a readable sentence naming what the
paper reports and what the trace shows; an empty list means the story happened. They read
the trace only -- the records, the header's parameters and the ground truth the simulator
writes into each record -- never live objects, and they know nothing of the scenario
files: any layout that tells the story passes.

The tolerances sit next to the paper's figures (`PAPER`). They are wide where the paper
gives one time from one run and our search, whose parameters the paper leaves open
(configs/paper.yaml, docs/decisions.md), paces the whole run; they are never widened to let
a run pass.

`timeline(trace)` collects the times the reproduction report (benchmarks/reproduction.py)
puts next to the paper's.
"""

from __future__ import annotations

import itertools
import math
import re
import statistics
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from shapely.geometry import Polygon

from cotransport.geometry import rect_polygon
from cotransport.record import CycleRecord, InstanceEntry


@dataclass(frozen=True)
class Within:
    """A time the paper reports and how far ours may be from it."""

    paper_s: float
    tol_s: float
    where: str  # where the paper says it

    def check(self, what: str, ours: float | None) -> list[str]:
        if ours is None:
            return [f"{what}: never happened (paper: {self.paper_s:g} s, {self.where})"]
        if abs(ours - self.paper_s) > self.tol_s + 1e-9:
            return [f"{what} at {ours:g} s, outside {self.paper_s:g} s +- {self.tol_s:g} s "
                    f"({self.where})"]
        return []


@dataclass(frozen=True)
class By:
    """An event the paper reports at `paper_s`; ours must come no later than `limit_s`."""

    paper_s: float
    limit_s: float
    where: str

    def check(self, what: str, ours: float | None) -> list[str]:
        if ours is None:
            return [f"{what}: never happened (paper: {self.paper_s:g} s, {self.where})"]
        if ours > self.limit_s + 1e-9:
            return [f"{what} at {ours:g} s, later than {self.limit_s:g} s "
                    f"(paper: {self.paper_s:g} s, {self.where})"]
        return []


#: The paper's figures and our tolerances.
PAPER = {
    # Sec. V-B, Fig. 6(b): "two of the four robots leave the object and go on to the
    # 'displace movable objects' task at 48 s". +-15 s is five cycles: when a box is found
    # depends on where the search happens to look, one 20-degree shot a robot a cycle.
    "sim1_displace": Within(48.0, 15.0, "Sec. V-B, Fig. 6(b)"),
    # Sec. V-B, Fig. 7(b)-(c): group B leaves the object "at 54 s"; same reasoning.
    "sim2_displace": Within(54.0, 15.0, "Sec. V-B, Fig. 7(b)-(c)"),
    # Sec. V-B: "At 3 s, robot 2 finds the unremovable object". 9 s: within the first
    # three shots (the records at 3, 6 and 9 s integrate them).
    "sim3_detect": By(3.0, 9.0, "Sec. V-B, Fig. 8"),
    # Sec. VI-B, Fig. 13: "At 3 s, robot 1 found the movable object"; 6 s: the first two shots.
    "exp_detect": By(3.0, 6.0, "Sec. VI-B, Fig. 13"),
}

#: The object counts as moving during a cycle when its true centre moved more than this
#: (m): one cycle at handling speed is 0.3 m; the compliance lets a held truck creep by mm.
MOVED = 0.01
#: Position error (m) a robot may keep after a landmark correction: the +-25 mm stroke
#: of the ZEN hand's compliance unit (Sec. VI-A), what a grasp absorbs.
COMPLIANCE = 0.025
#: Overlap (m^2) between the object's swept footprint and a true obstacle that counts as
#: sweeping over it: 1 cm^2, above the physics engine's contact slop.
OVERLAP = 1e-4

_DETECT = re.compile(r"^(\S+) detected (?:(removable|unremovable) )?obstacle (\S+) at")
#: An obstacle seen only in part is classed later, when more of it has been seen.
_UNREMOVABLE = re.compile(r"^(ob\d+) (?:seen larger than a box: unremovable|outline seen "
                          r"whole: unremovable|reclassed unremovable)")
_MERGED = re.compile(r"^(\S+) detected (\S+) again ([0-9.]+) m from its known position: "
                     r"merged duplicate detection")
_CORRECTED = re.compile(r"^(\S+) corrected its odometry by ([0-9.]+) m")


# --- reading a record ---------------------------------------------------------------


def displacers(rec: CycleRecord) -> set[str]:
    """Robots whose acting task this cycle is displacing."""
    return {r.id for r in rec.robots if r.task == "displace"}


def holders(rec: CycleRecord) -> set[str]:
    """Robots grasping the object at the start of this cycle."""
    return {r.id for r in rec.robots if r.grasping is not None}


def robot_ids(rec: CycleRecord) -> set[str]:
    return {r.id for r in rec.robots}


def sensing_task(rec: CycleRecord, robot_id: str) -> str | None:
    """The task of the instance on `robot_id`'s sensor this cycle (None: idle sensor)."""
    tasks = {i.id: i.task for i in rec.instances}
    robot = next(r for r in rec.robots if r.id == robot_id)
    return tasks.get(robot.sense) if robot.sense else None


def instances_of(rec: CycleRecord, task: str) -> list[InstanceEntry]:
    return [i for i in rec.instances if i.task == task]


def events(trace: Any, pattern: re.Pattern[str] | str) -> list[tuple[float, re.Match[str]]]:
    """(cycle start, match) of every event matching `pattern`, in order."""
    rx = re.compile(pattern) if isinstance(pattern, str) else pattern
    out = []
    for rec in trace.records:
        for e in rec.events:
            m = rx.search(e)
            if m:
                out.append((float(rec.t), m))
    return out


def _xy(pose: Sequence[float]) -> tuple[float, float]:
    return float(pose[0]), float(pose[1])


def motion(trace: Any) -> list[float]:
    """How far the object's true centre moved during each cycle (to the next record's
    start); the last record, which is not executed, counts as 0."""
    poses = [_xy(r.truth.object_poses[0]) for r in trace.records]
    return [math.dist(a, b) for a, b in itertools.pairwise(poses)] + [0.0]


def first(trace: Any, predicate: Any) -> float | None:
    """Start time of the first record for which `predicate(record)` holds."""
    return next((float(r.t) for r in trace.records if predicate(r)), None)


def _fmt(t: float | None) -> str:
    return "never" if t is None else f"{t:g} s"


# --- what the traces of all three simulations show ----------------------------------


def move_stop_move(trace: Any) -> int:
    """How often the object moved, stopped to let an unsearched area be observed
    (`stop_unsearched`), and moved again (Sec. V-B, Fig. 9 (1)-(2)); each move counts
    only if the object truly moved during it."""
    moved = motion(trace)
    runs: list[tuple[str, bool]] = []  # (status, truly moved during the run)
    for rec, d in zip(trace.records, moved, strict=True):
        status = rec.objects[0].status
        if runs and runs[-1][0] == status:
            runs[-1] = (status, runs[-1][1] or d > MOVED)
        else:
            runs.append((status, d > MOVED))
    return sum(1 for a, b, c in zip(runs, runs[1:], runs[2:], strict=False)
               if a == ("move", True) and b[0] == "stop_unsearched" and c == ("move", True))


def check_common(trace: Any, tasks: Iterable[str]) -> list[str]:
    """Sec. V-B, for every simulation: task instances of every kind are generated as the
    work progresses (Fig. 9), and the object moves, stops to observe an unsearched area,
    and moves again, more than once."""
    out = []
    if trace.end is None:
        out.append("the trace has no end line: the run crashed")
    for task in tasks:
        counts = [len(instances_of(r, task)) for r in trace.records]
        if not any(counts):
            out.append(f"no {task} instance was ever generated (Fig. 9 shows all three kinds)")
        elif min(counts) == max(counts):
            out.append(f"the number of {task} instances never changed ({counts[0]} every "
                       "cycle): they are not generated as the work progresses (Fig. 9)")
    n = move_stop_move(trace)
    if n < 2:
        out.append(f"the object moved, stopped with stop_unsearched and moved again {n} "
                   "time(s); the paper observed it 'often' (Sec. V-B), we ask for >= 2")
    return out


def _reached(trace: Any) -> list[str]:
    end = trace.end or {}
    if end.get("status") != "reached":
        return [f"the run ended {end.get('status', 'without an end line')} at "
                f"{end.get('time_s', '?')} s, not reached"]
    return []


def _displace_spans(trace: Any) -> dict[str, list[float]]:
    """Robot id -> start times of the cycles in which it was displacing."""
    spans: dict[str, list[float]] = {}
    for rec in trace.records:
        for rid in displacers(rec):
            spans.setdefault(rid, []).append(float(rec.t))
    return spans


def _came_back(trace: Any, spans: dict[str, list[float]]) -> list[str]:
    """Every robot that displaced grasps the object again after its last displacing."""
    out = []
    for rid, ts in sorted(spans.items()):
        back = first(trace, lambda r, rid=rid, t=ts[-1]: r.t > t and rid in holders(r))
        if back is None:
            out.append(f"{rid} displaced until {ts[-1]:g} s and never grasped the object again")
    return out


# --- Simulation 1 ------------------------------------------------------------------


def _searched_first(recs: list[CycleRecord]) -> list[str]:
    """Fig. 7(c)-(d), said of Simulation 1: "though they can afford to be assigned task
    instances to remove an object, they are first assigned the task instances to search
    around". Two parts: the two tasks compete (some cycle has displacing instances and
    required search instances at once), and search wins: no robot acts on a displacing
    instance in a cycle where a required search part it could take is left unassigned.
    "Could take" is read off the trace's weights: a part lists only the robots that can
    aim at it (a pair with w = -inf is not in the trace; docs/decisions.md, "The search's
    parts")."""
    out: list[str] = []
    if not any(instances_of(r, "displace") and any(i.required for i in
                                                   instances_of(r, "search")) for r in recs):
        out.append("no cycle where displacing and required search instances competed for "
                   "the robots (robots are sent to search first)")
    for r in recs:
        left = [i.id for i in instances_of(r, "search") if i.required
                and not i.assigned]
        if not left:
            continue
        for d in instances_of(r, "displace"):
            rid = d.assigned
            could = [i for i in left if rid in (r.weights or {}).get(i, {})]
            if rid and could:
                out.append(f"at {r.t:g} s {rid} was sent to displace ({d.id}) while "
                           f"required search {', '.join(could)} it could take was left "
                           "(robots are sent to search first)")
    return out


def check_sim1(trace: Any) -> list[str]:
    """Sec. V-B, Fig. 6: group A (four robots) handles while searching from the start; a
    robot finds the obstacle; two of the four leave to displace at 48 s while the other
    two keep handling; they come back and all four handle to the goal. Fig. 7(c)-(d)
    (said of Simulation 1): robots are sent to search before they are sent to displace."""
    out = check_common(trace, ("search", "displace", "handle"))
    recs = trace.records
    everyone = robot_ids(recs[0])
    # Handling while searching from the start: the first two cycles.
    for rec in recs[:2]:
        for rid in sorted(everyone):
            robot = next(r for r in rec.robots if r.id == rid)
            if robot.task != "handle" or sensing_task(rec, rid) != "search":
                out.append(f"at {rec.t:g} s {rid} does not both handle and search "
                           f"(acting {robot.task}, sensing {sensing_task(rec, rid)})")
    spans = _displace_spans(trace)
    t_first = min((ts[0] for ts in spans.values()), default=None)
    found = [t for t, m in events(trace, _DETECT) if m[2] == "removable"]
    if not found:
        out.append("no robot detected a removable obstacle")
    elif t_first is not None and found[0] > t_first:
        out.append(f"displacing began at {t_first:g} s, before any box was found")
    if len(spans) != 2:
        out.append(f"{len(spans)} robots displaced ({', '.join(sorted(spans)) or 'none'}); "
                   "the paper's story is two of the four (Sec. V-B)")
    out += PAPER["sim1_displace"].check("the first robot left to displace", t_first)
    # The other two keep holding the object from the first displacing to the last.
    if spans:
        others = everyone - set(spans)
        t_last = max(ts[-1] for ts in spans.values())
        for rec in recs:
            if t_first <= rec.t <= t_last and not others <= holders(rec):
                out.append(f"at {rec.t:g} s, while robots displace, "
                           f"{', '.join(sorted(others - holders(rec)))} does not hold the "
                           "object (the other two keep transferring it, Fig. 6(c)-(d))")
                break
        moved = motion(trace)
        if not any(displacers(r) and r.objects[0].status == "move" and d > MOVED
                   for r, d in zip(recs, moved, strict=True)):
            out.append("the object never moved while a robot was displacing "
                       "(Fig. 6(c)-(d): the rest of them continue transferring)")
        out += _came_back(trace, spans)
    last = recs[-1]
    if holders(last) != everyone:
        out.append(f"at the end {len(holders(last))} of {len(everyone)} robots hold the "
                   "object (Fig. 6(f): all rejoin)")
    out += _searched_first(recs)
    return out + _reached(trace)


# --- Simulation 2 ------------------------------------------------------------------


def check_sim2(trace: Any, sim1_time_s: float | None = None) -> list[str]:
    """Sec. V-B, Fig. 7: group B (two robots) -- both leave the object to displace at
    54 s; the object stays still; one comes back first and waits for the other (stop2);
    they reach the goal later than group A."""
    out = check_common(trace, ("search", "displace", "handle"))
    recs = trace.records
    everyone = robot_ids(recs[0])
    spans = _displace_spans(trace)
    t_first = min((ts[0] for ts in spans.values()), default=None)
    t_both = first(trace, lambda r: displacers(r) == everyone)
    if t_both is None:
        who = ", ".join(f"{k} from {v[0]:g} s" for k, v in sorted(spans.items()))
        out.append(f"the robots never all displaced at once (displacing: {who or 'none'}); "
                   "the paper: all the robots in the group leave the object")
    out += PAPER["sim2_displace"].check("the first robot left to displace", t_first)
    moved = motion(trace)
    for rec, d in zip(recs, moved, strict=True):
        if not holders(rec) and (d > MOVED or rec.objects[0].status == "move"):
            how = f"moved {d:.2f} m" if d > MOVED else "has status move"
            out.append(f"at {rec.t:g} s nobody holds the object, yet it {how}")
            break
    if t_both is not None:
        # Both have let go of it; the first one back holds alone and the object waits for
        # the other (stop2).
        t_away = first(trace, lambda r: r.t >= t_both and not holders(r))
        if t_away is None:
            out.append("the robots never all let go of the object to displace")
        elif first(trace, lambda r: r.t > t_away and len(holders(r)) == 1
                   and r.objects[0].status == "stop_waiting") is None:
            out.append("no cycle, after both robots had left, with one robot holding and the "
                       "object stop_waiting (Fig. 7(d): the first back waits for the other)")
    out += _came_back(trace, spans)
    out += _reached(trace)
    end = trace.end or {}
    if sim1_time_s is not None and end.get("status") == "reached" \
            and not end["time_s"] > sim1_time_s:
        out.append(f"group B reached at {end['time_s']:g} s, not later than group A "
                   f"({sim1_time_s:g} s)")
    return out


# --- Simulation 3 ------------------------------------------------------------------


def _footprint(trace: Any, pose: Sequence[float]) -> Polygon:
    return rect_polygon(tuple(pose), tuple(trace.param("object.size")))


def _lateral(start: Sequence[float], goal: Sequence[float], p: Sequence[float]) -> float:
    ux, uy = goal[0] - start[0], goal[1] - start[1]
    n = math.hypot(ux, uy)
    return ((p[0] - start[0]) * -uy + (p[1] - start[1]) * ux) / n


def check_sim3(trace: Any) -> list[str]:
    """Sec. V-B, Fig. 8: an unremovable object is found at 3 s and the transport path is
    changed to go around it (a subgoal, Sec. IV-C); the object never sweeps over it."""
    out = check_common(trace, ("search", "handle"))
    recs = trace.records
    # Found: first detected, of an obstacle classed unremovable then or once more of it
    # was seen (a wall is seen in part; Sec. V-A classes by size).
    later = {m[1] for _, m in events(trace, _UNREMOVABLE)}
    found = [t for t, m in events(trace, _DETECT) if m[2] == "unremovable" or m[3] in later]
    out += PAPER["sim3_detect"].check("the unremovable object was detected",
                                      found[0] if found else None)
    if not any(len(r.objects[0].subgoals) > 1 for r in recs):
        out.append("no subgoal was ever added to the handling path (Sec. IV-C, Step 3)")
    walls = [(o.id, Polygon(o.polygon)) for o in recs[0].truth.obstacles
             if o.type == "wall"]
    start = recs[0].truth.object_poses[0]
    goal = trace.goal
    beeline = _footprint(trace, start).union(_footprint(trace, (*goal, start[2]))).convex_hull
    blocking = [(i, w) for i, w in walls if beeline.intersection(w).area > OVERLAP]
    if not blocking:
        out.append("no unremovable obstacle stands in the beeline: nothing to go around")
    poses = [r.truth.object_poses[0] for r in recs]
    for a, b in itertools.pairwise(poses):
        swept = _footprint(trace, a).union(_footprint(trace, b)).convex_hull
        for oid, w in walls:
            area = swept.intersection(w).area
            if area > OVERLAP:
                out.append(f"the object swept over {oid} ({area * 1e4:.0f} cm^2) moving from "
                           f"({a[0]:.2f}, {a[1]:.2f}) to ({b[0]:.2f}, {b[1]:.2f})")
                break
    # The bend: as far off the beeline as it takes for the footprint to clear the wall.
    half = float(trace.param("object.size")[1]) / 2
    dev = [_lateral(start, goal, p) for p in poses]
    for oid, w in blocking:
        lat = [_lateral(start, goal, c) for c in w.exterior.coords]
        need = min(max(lat) + half, -(min(lat) - half))  # pass beside it, left or right
        if max(abs(d) for d in dev) < need - 0.01:
            out.append(f"the path bent at most {max(abs(d) for d in dev):.2f} m off the "
                       f"beeline; going around {oid} takes {need:.2f} m")
    return out + _reached(trace)


# --- The experiment ----------------------------------------------------------------


def check_experiment(trace: Any) -> list[str]:
    """Sec. VI-B, Fig. 12, Fig. 13: two robots; the box is found at 3 s; one robot
    displaces it while the other only searches and the object waits; the same box,
    detected twice at different positions, is merged; the 120 s run ends before the goal
    (Fig. 12(f)). The landmark correction is `check_landmark`."""
    out = []
    recs = trace.records
    everyone = robot_ids(recs[0])
    found = [t for t, m in events(trace, _DETECT) if m[2] == "removable"]
    out += PAPER["exp_detect"].check("the box was detected", found[0] if found else None)
    spans = _displace_spans(trace)
    if len(spans) != 1:
        out.append(f"{len(spans)} robots displaced ({', '.join(sorted(spans)) or 'none'}); "
                   "in the experiment one robot displaces while the other searches")
    moved = motion(trace)
    searched = False
    for rec, d in zip(recs, moved, strict=True):
        busy = displacers(rec)
        if not busy:
            continue
        for rid in sorted(everyone - busy):
            task = sensing_task(rec, rid)
            searched |= task == "search"
            if task not in ("search", None):
                out.append(f"at {rec.t:g} s {rid} senses for {task} while {', '.join(busy)} "
                           "displaces (robot 1 only searches, Fig. 13)")
        if d > MOVED or rec.objects[0].status == "move":
            out.append(f"at {rec.t:g} s the object moves while {', '.join(busy)} displaces "
                       "(it waits, Fig. 13)")
            break
    if spans and not searched:
        out.append("the robot left on the object never searched while the other displaced")
    if not events(trace, _MERGED):
        out.append("no duplicate detection was merged (Sec. VI-B: 'the robots detected the "
                   "same object twice')")
    end = trace.end or {}
    duration = float(trace.scenario.get("duration", 120.0))
    if end.get("status") not in ("reached", "timeout"):
        out.append(f"the run ended {end.get('status')}: neither reached nor the time limit")
    elif end["status"] == "timeout" and abs(float(end["time_s"]) - duration) > 1e-6:
        out.append(f"timeout at {end['time_s']} s, not at the {duration:g} s limit")
    return out


def pose_error(rec: CycleRecord, robot_id: str) -> float:
    """How far the planner's estimate of a robot's position is from the truth (m)."""
    est = next(r.pose for r in rec.robots if r.id == robot_id)
    true = next(r.pose for r in rec.truth.robots if r.id == robot_id)
    return math.dist(_xy(est), _xy(true))


def check_landmark(trace: Any) -> list[str]:
    """Sec. VI-B, Fig. 12(e): "Robot 1 corrected its positioning error because of the dead
    reckoning by measuring the landmark put on the handling object, and grasped the
    object". At least one correction, and every correction leaves the robot's position
    estimate within COMPLIANCE of the truth (m; the +-25 mm stroke of the ZEN hand, what
    a grasp can absorb): a correction that moves the estimate away from the truth
    corrupts it rather than corrects it."""
    out = []
    found = events(trace, _CORRECTED)
    if not found:
        out.append("no robot corrected its odometry from the landmark on the object "
                   "(Sec. VI-B, Fig. 12(e))")
    index = {float(r.t): k for k, r in enumerate(trace.records)}
    for t, m in found:
        k = index[t]
        after = pose_error(trace.records[k], m[1])
        before = pose_error(trace.records[k - 1], m[1]) if k else float("nan")
        if not after <= COMPLIANCE:
            out.append(f"at {t:g} s {m[1]} 'corrected its odometry by {m[2]} m': its position "
                       f"error went from {before * 1000:.0f} mm to {after * 1000:.0f} mm "
                       f"(more than the {COMPLIANCE * 1000:.0f} mm compliance stroke)")
    return out


# --- the times the report lists -----------------------------------------------------


def timeline(trace: Any) -> dict[str, Any]:
    """The times (s) of the paper's events in one trace; None when it did not happen."""
    recs = trace.records
    everyone = robot_ids(recs[0]) if recs else set()
    moved = motion(trace)
    spans = _displace_spans(trace)
    det = events(trace, _DETECT)
    t_first = min((ts[0] for ts in spans.values()), default=None)
    t_last = max((ts[-1] for ts in spans.values()), default=None)
    t_all = first(trace, lambda r: len(everyone) > 1 and displacers(r) == everyone)
    t_away = None if t_all is None else first(trace, lambda r: r.t >= t_all
                                              and not holders(r))
    first_move = next((float(r.t) for r, d in zip(recs, moved, strict=True)
                       if d > MOVED), None)
    back = {rid: first(trace, lambda r, rid=rid, t=ts[-1]: r.t > t and rid in holders(r))
            for rid, ts in spans.items()}
    planning = [float(r.wall.planning_time_s) for r in recs]
    return {
        "first_removable": next((t for t, m in det if m[2] == "removable"), None),
        "first_unremovable": next((t for t, m in det if m[2] == "unremovable"), None),
        "first_finder": next((m[1] for _, m in det), None),
        "displace_instance": first(trace, lambda r: bool(instances_of(r, "displace"))),
        "first_displace": t_first,
        "last_displace": t_last,
        "displace_done": next((t for t, _ in events(trace, r"^\S+ finished displace ")), None),
        "displacers": sorted(spans),
        "all_displacing": t_all,
        "back": back,
        "all_back": max(back.values()) if back and None not in back.values() else None,
        "one_waits": first(trace, lambda r: t_away is not None and r.t > t_away
                           and len(holders(r)) == 1
                           and r.objects[0].status == "stop_waiting"),
        "moved_while_displacing": first(trace, lambda r: bool(displacers(r))
                                        and r.objects[0].status == "move"),
        "first_move": first_move,
        "subgoal": first(trace, lambda r: len(r.objects[0].subgoals) > 1),
        "move_stop_move": move_stop_move(trace),
        "searched_first": first(trace, lambda r: bool(instances_of(r, "displace"))
                                and "displace" in r.relaxed
                                and bool(req := [i for i in instances_of(r, "search")
                                                 if i.required])
                                and all(i.assigned for i in req)),
        "landmark": [(t, m[1], float(m[2])) for t, m in events(trace, _CORRECTED)],
        "merged": [(t, m[1], float(m[3])) for t, m in events(trace, _MERGED)],
        "end": dict(trace.end or {}),
        "planning_median_s": statistics.median(planning) if planning else None,
        "planning_max_s": max(planning) if planning else None,
    }
