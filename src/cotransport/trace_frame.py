"""A trace as pandas DataFrames, one row per robot per cycle (`frame`) and one row per
object per cycle (`objects_frame`): what Mesa's `DataCollector` gives as its agent table,
read from the records alone (docs/trace.md, "DataFrames").

`Trace.frame` and `Trace.objects_frame` are these functions. pandas is imported when one
is called, never when cotransport is: without it they raise `MissingPandas`, naming what
to install. A light trace gives the same columns as a full one (what it drops, the
weights, the visible rings and the sampled motion, is not in them); a trace without
ground truth (a real fleet) has NaN in the `true_` columns.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from cotransport.metrics import travel_points

if TYPE_CHECKING:
    import pandas as pd

    from cotransport.trace import Trace

#: The columns of `frame`, in order.
ROBOT_COLUMNS = ("cycle", "t", "robot", "x", "y", "theta", "true_x", "true_y", "true_theta",
                 "broken", "free", "heard", "sense", "sense_task", "act", "act_task",
                 "grasping", "holding", "distance_m")
#: The columns of `objects_frame`, in order.
OBJECT_COLUMNS = ("cycle", "t", "object", "x", "y", "theta", "true_x", "true_y",
                  "true_theta", "status", "why", "holders", "n_holders", "subgoals_left",
                  "goal_x", "goal_y", "goal_distance_m", "true_goal_distance_m", "reached_t")


class MissingPandas(ImportError):
    """pandas is not installed: `Trace.frame` and `Trace.objects_frame` need it."""


def _pandas() -> Any:
    try:
        import pandas as pd
    except ImportError:
        raise MissingPandas("Trace.frame() needs pandas: pip install pandas "
                            "(or pip install \"cotransport[bench]\")") from None
    return pd


_NAN = math.nan


def _or_nan(value: float | None) -> float:
    return _NAN if value is None else float(value)


def frame(trace: Trace) -> pd.DataFrame:
    """One row per robot per cycle (see `Trace.frame`)."""
    pd = _pandas()
    lookup = trace.instance_tasks()
    rows: list[tuple[Any, ...]] = []
    travelled: dict[str, float] = {}
    where: dict[str, tuple[float, float]] = {}
    for rec in trace.records:
        truth = {r.id: r for r in rec.truth.robots} if rec.truth is not None else {}
        # The distance so far: up to this cycle's start (metrics.RunMetrics's, cycle by cycle).
        for rid, p in travel_points(rec).items():
            last = where.get(rid)
            if last is not None:
                travelled[rid] = travelled.get(rid, 0.0) + math.hypot(p[0] - last[0],
                                                                       p[1] - last[1])
            where[rid] = p
        for r in rec.robots:
            true = truth.get(r.id)
            tp = true.pose if true is not None else (_NAN, _NAN, _NAN)
            rows.append((
                rec.cycle, rec.t, r.id, r.pose[0], r.pose[1], r.pose[2], tp[0], tp[1], tp[2],
                None if true is None else true.broken, r.free, r.heard,
                r.sense, lookup.get(r.sense) if r.sense is not None else None,
                r.act, r.task or (lookup.get(r.act) if r.act is not None else None),
                r.grasping, r.holding, round(travelled.get(r.id, 0.0), 4)))
    df = pd.DataFrame.from_records(rows, columns=list(ROBOT_COLUMNS))
    for col in ("broken", "heard", "free"):
        df[col] = df[col].astype("boolean")
    df["grasping"] = df["grasping"].astype("Int64")
    for col in ("cycle",):
        df[col] = df[col].astype("int64")
    return df


def objects_frame(trace: Trace) -> pd.DataFrame:
    """One row per object per cycle (see `Trace.objects_frame`)."""
    pd = _pandas()
    goals = {o["name"]: o.get("goal") for o in trace.objects()}
    rows: list[tuple[Any, ...]] = []
    for rec in trace.records:
        true_poses = rec.truth.object_poses if rec.truth is not None else []
        for k, o in enumerate(rec.objects):
            goal = goals.get(o.name)
            gx, gy = (float(goal[0]), float(goal[1])) if goal else (_NAN, _NAN)
            tp = true_poses[k] if k < len(true_poses) else (_NAN, _NAN, _NAN)
            rows.append((
                rec.cycle, rec.t, o.name, o.pose[0], o.pose[1], o.pose[2],
                tp[0], tp[1], tp[2], o.status, o.why, list(o.holders), len(o.holders),
                len(o.subgoals), gx, gy, math.hypot(gx - o.pose[0], gy - o.pose[1]),
                math.hypot(gx - tp[0], gy - tp[1]), _or_nan(o.reached_t)))
    df = pd.DataFrame.from_records(rows, columns=list(OBJECT_COLUMNS))
    df["cycle"] = df["cycle"].astype("int64")
    return df
