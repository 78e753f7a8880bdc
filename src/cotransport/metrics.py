"""The metrics of one run, from its trace records: one row of a sweep's results table.

The trace is the single source of truth; `Simulation.summary` (summary.json) and
`cotransport.study` (results.parquet) both call `run_metrics`, so one run already gives its
row. Keys are flat (column names):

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
  of a robot may sum past 1; `share_<robot>_<task>` the same per robot;
- `planning_time_median_s` / `_max_s` (Steps 1-6) and `solver_time_median_s` / `_max_s`
  (Step 4 alone, whatever the assigner).
"""

from __future__ import annotations

import math
import statistics
from collections import Counter
from collections.abc import Iterable, Mapping
from typing import TYPE_CHECKING, Any, cast

if TYPE_CHECKING:
    from cotransport.record import CycleRecord


def _stats(values: list[float], name: str) -> dict[str, float]:
    values = values or [math.nan]
    return {f"{name}_median_s": round(statistics.median(values), 6),
            f"{name}_max_s": round(max(values), 6)}


class RunMetrics:
    """`run_metrics` one record at a time: what a run keeps so that its summary needs none
    of its records (they are streamed to the trace). It holds the counters and one float
    or two a cycle (the wall-clock times, for their median)."""

    def __init__(self) -> None:
        self.cycles = 0
        self.statuses: Counter[str] = Counter()
        self.per_robot: dict[str, Counter[str]] = {}
        self.displacements = 0
        self.planning_times: list[float] = []
        self.solver_times: list[float] = []
        self.delivered: dict[str, float] = {}  # object name -> when it reached its goal
        #: The objects, when there are several (one object's is `completion_time_s`).
        self.names: list[str] = []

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
            on = cast(set[str], {r.task, task_of.get(r.sense or "")} - {None})  # (None taken out)
            self.per_robot.setdefault(r.id, Counter()).update(on or {"idle"})
        self.displacements += sum(1 for e in rec.events if " finished displace " in e)
        wall = rec.wall  # wall-clock (docs/trace.md)
        if wall is not None:
            self.planning_times.append(wall.planning_time_s)
            if wall.solver_time_s is not None:
                self.solver_times.append(wall.solver_time_s)

    def result(self, *, status: str | None = None, time_s: float | None = None,
               object_path_m: float | None = None) -> dict[str, Any]:
        n = self.cycles
        out: dict[str, Any] = {
            "completion_time_s": float(time_s) if status == "reached" and time_s is not None
            else math.nan,
            "object_path_m": float(object_path_m) if object_path_m is not None else math.nan,
            "displacements": self.displacements,
            "cycles": n,
        }
        out.update({f"cycles_{s}": c for s, c in sorted(self.statuses.items())})
        if self.names:
            out["objects_delivered"] = len(self.delivered)
            for name in self.names:
                out[f"completion_time_{name}_s"] = self.delivered.get(name, math.nan)
        tasks = sorted({t for c in self.per_robot.values() for t in c})
        for task in tasks:
            shares = [c[task] / n for c in self.per_robot.values()] if n else [0.0]
            out[f"share_{task}"] = round(sum(shares) / len(shares), 4)
        for rid, counts in sorted(self.per_robot.items()):
            for task in tasks:
                out[f"share_{rid}_{task}"] = round(counts[task] / n, 4) if n else 0.0
        out.update(_stats(self.planning_times, "planning_time"))
        out.update(_stats(self.solver_times, "solver_time"))
        return out


def run_metrics(records: Iterable[CycleRecord], *, status: str | None = None,
                time_s: float | None = None, object_path_m: float | None = None
                ) -> dict[str, Any]:
    """The flat metrics of a run (see the module docstring) from its cycle records."""
    acc = RunMetrics()
    for rec in records:
        acc.add(rec)
    return acc.result(status=status, time_s=time_s, object_path_m=object_path_m)


def overridden(params: Mapping[str, Any]) -> dict[str, Any]:
    """The parameters whose value differs from configs/paper.yaml (what a run overrode)."""
    from cotransport.params import defaults

    base = defaults()
    return {k: v for k, v in params.items() if base.get(k) != v}
