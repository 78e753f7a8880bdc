"""The planner's account of a cycle: what Steps 1-6 decided, as a `CycleRecord`, and the
key by which the simulation tells progress from a deadlock.

`build_record` is called at the end of each cycle (`Planner.cycle`); the fleet's side
(faults, ground truth, Step 7's motion) is added by the simulation. Values are rounded
here, once, to what the trace keeps (docs/trace.md): 0.1 mm for positions, 1 ms for the
clock, 1 us for wall-clock times, 3 decimals for weights and PI.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from cotransport.geometry import ring_of
from cotransport.planner.assignment import Assignment
from cotransport.planner.instances import TaskInstance
from cotransport.planner.weights import WeightTerms
from cotransport.record import (
    CycleRecord,
    InstanceEntry,
    KnownObstacleEntry,
    ObjectEntry,
    RobotEntry,
    SensorShot,
    SolverInfo,
    WallTimes,
)

if TYPE_CHECKING:
    from cotransport.planner.core import Planner


def _r(x: float, nd: int = 4) -> float:
    return round(float(x), nd)


def _pt(p: Iterable[float]) -> list[float]:
    return [_r(v) for v in p]


def sensor_shot(apex: Sequence[float], visible: Iterable[Iterable[Sequence[float]]],
                dx: float = 0.0, dy: float = 0.0) -> SensorShot:
    """A robot's last shot for the record, moved into the group's frame by (dx, dy)."""
    return SensorShot(apex=_pt((apex[0] + dx, apex[1] + dy, apex[2])),
                      visible=[[_pt((x + dx, y + dy)) for x, y in ring] for ring in visible])


def _kept(w: np.ndarray, considered: np.ndarray | None) -> tuple[list[int], list[int]]:
    """The pairs (instance rows, robot columns, row-major) the trace keeps: finite and,
    when the assigner says, considered."""
    keep = np.isfinite(w)
    if considered is not None:
        keep &= np.asarray(considered, dtype=bool).reshape(w.shape)
    ks, js = np.nonzero(keep)  # row-major: instance, then robot
    return ks.tolist(), js.tolist()


def sparse_weights(instances: Sequence[TaskInstance], robot_ids: Sequence[str], weights: Any,
                   considered: np.ndarray | None) -> dict[str, dict[str, float]]:
    """The trace's `weights` (format 4): `{instance: {robot: w}}` for the pairs Step 4
    considered (`Assignment.considered`; None: every pair), a non-finite weight never (no
    possible pair). Instances and robots keep their order; an instance without a pair is
    left out. The other pairs are in no optimal solution, so the trace drops them: at 64
    robots they are about half of all pairs (docs/trace.md)."""
    w = np.asarray(weights, dtype=float).reshape(len(instances), len(robot_ids))
    ks, js = _kept(w, considered)
    out: dict[str, dict[str, float]] = {}
    ids = [inst.id for inst in instances]
    # Python floats gathered at once (the same values; per pair numpy scalars were most
    # of the record's time at a thousand robots).
    for k, j, v in zip(ks, js, w[ks, js].tolist(), strict=True):
        out.setdefault(ids[k], {})[robot_ids[j]] = round(v, 3)
    return out


def sparse_terms(instances: Sequence[TaskInstance], robot_ids: Sequence[str],
                 terms: WeightTerms, considered: np.ndarray | None,
                 weights: Any = None) -> dict[str, dict[str, dict[str, float]]]:
    """The trace's `terms` (format 8): `{instance: {robot: {term: value}}}` for the pairs
    of `weights` (`sparse_weights`), the summands of w_ij (eq. (1), Sec. III-C;
    `WeightTerms`): `config_task` = C0 C_num,i C_config-task,i, rounded to 3 decimals as
    the weight is, and `config_rob` = -C1 alpha_ij d_ij, written as the recorded weight
    less the recorded `config_task` (then rounded to 3 decimals), so that the recorded
    terms add up to the recorded weight (to a float's rounding) and `config_rob` is within
    1e-3 of its own value. `weights`: `terms.weights()`, when the caller has it."""
    w = terms.weights() if weights is None else np.asarray(weights, dtype=float).reshape(
        len(instances), len(robot_ids))
    ks, js = _kept(w, considered)
    out: dict[str, dict[str, dict[str, float]]] = {}
    ids = [inst.id for inst in instances]
    task = [round(v, 3) for v in terms.config_task.tolist()]
    for k, j, v in zip(ks, js, w[ks, js].tolist(), strict=True):
        part = task[k]
        out.setdefault(ids[k], {})[robot_ids[j]] = {
            "config_task": part, "config_rob": round(round(v, 3) - part, 3)}
    return out


def build_record(planner: Planner, t: float, statuses: Sequence[str], whys: Sequence[str],
                 instances: Sequence[TaskInstance], result: Assignment, weights: Any,
                 free_ids: Sequence[str], n_min: Mapping[str, int], planning_time: float,
                 parts_s: Mapping[str, float] | None = None,
                 terms: WeightTerms | None = None) -> CycleRecord:
    """The cycle's record: every object, robot and instance, the assignment, the map and
    the events, and each task's own fields (`Task.trace_fields`); with `terms` (the
    summands of `weights`), each considered pair's terms (`CycleRecord.terms`)."""
    b = planner.belief
    names = [view.name for view in planner.beliefs]
    free = set(free_ids)
    # Each robot's task by its instance's id: a search of the instances for every robot
    # was quadratic (a thousand robots, five thousand instances).
    task_of: dict[str, str] = {}
    for i in instances:
        task_of.setdefault(i.id, i.task)  # the first, as the search found it
    robots = []
    for rid, r in planner.robots.items():
        bound = planner.bound.get(rid)
        act = bound.id if bound else result.act.get(rid)
        sense = bound.id if bound else result.sense.get(rid)
        robots.append(RobotEntry(
            id=rid, pose=_pt(r.pose), free=rid in free, sense=sense, act=act,
            task=bound.task if bound else (task_of.get(act) if act else None),
            grasping=r.grasping, heard=r.heard, sensor=planner.last_shot.get(rid),
            holding=names[r.holding] if r.grasping is not None else None))
    rows = [InstanceEntry(id=i.id, task=i.task, ability=str(i.ability), priority=i.priority,
                          required=i.required, target=_pt(i.target),
                          assigned=result.robot_of.get(i.id), object=names[i.owner])
            for i in instances]
    objects = [
        ObjectEntry(name=view.name, pose=_pt(view.object_pose), status=status,
                    subgoals=[_pt(sg) for sg in view.subgoals],
                    holders=[r.id for r in view.robots.values() if r.grasping is not None],
                    why=why,
                    reached_t=None if (at := planner.reached_at[view.index]) is None
                    else _r(at, 3))
        for view, status, why in zip(planner.beliefs, statuses, whys, strict=True)]
    parts = {k: _r(v, 6) for k, v in (parts_s or {}).items()}
    return CycleRecord(
        cycle=b.cycle,
        t=_r(t, 3),
        objects=objects,
        robots=robots,
        instances=rows,
        weights=sparse_weights(instances, free_ids, weights, result.considered),
        terms=None if terms is None
        else sparse_terms(instances, free_ids, terms, result.considered, weights),
        n_min=dict(n_min),
        # Each task's priority level P (1 the highest): what `relaxed` drops, lowest first.
        priority={task.name: task.priority for task in planner.tasks},
        relaxed=list(result.relaxed),
        objective=_r(result.objective, 3),
        solver=SolverInfo(status=result.status),
        # Wall-clock times, the only fields two runs of one seed may differ in.
        wall=WallTimes(planning_time_s=_r(planning_time, 6),
                       solver_time_s=_r(result.time_s, 6), **parts),
        known_obstacles=[
            KnownObstacleEntry(id=o.id, polygon=[_pt(c) for c in ring_of(o.polygon)],
                               removable=o.removable, robot=o.robot or None,
                               partial=not o.complete)
            for o in planner.obstacle_map.known.values()],
        events=list(b.events),
        task_fields=task_fields(planner),
    )


def task_fields(planner: Planner) -> dict[str, Any]:
    """Every task's `trace_fields`, the first object's as they are; the other objects'
    lists (the gray cells) joined to them, any other kind under `<field>_by_object`. A
    delivered object adds none."""
    out: dict[str, Any] = {}
    b = planner.belief
    for task in planner.tasks if b.active else ():
        out.update(task.trace_fields(b))
    for view in planner.beliefs[1:]:
        if not view.active:
            continue
        for task in planner.task_sets[view.index]:
            for key, value in task.trace_fields(view).items():
                if isinstance(value, list) and isinstance(out.get(key), list):
                    out[key] = out[key] + value
                else:
                    out.setdefault(f"{key}_by_object", {})[view.name] = value
    return out


def progress_key(planner: Planner) -> tuple[Any, ...]:
    """Progress, for deadlock detection: where things are (to 5 cm), who holds, what is
    known, who is bound to what; not the one-cycle assignments, which may flicker."""
    return (
        tuple(round(v * 20) for view in planner.beliefs for v in view.object_pose[:2]),
        tuple((r.id, round(r.pose[0] * 20), round(r.pose[1] * 20), r.grasping, r.holding)
              for r in planner.robots.values()),
        tuple(sorted((o.id, o.removable, tuple(round(v * 20) for v in o.centre))
                     for o in planner.obstacle_map.known.values())),
        tuple(sorted((rid, inst.id) for rid, inst in planner.bound.items())),
    )
