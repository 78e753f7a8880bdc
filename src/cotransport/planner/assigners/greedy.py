"""`greedy`: pairs taken by priority level, then by weight.

The simplest rule a designer would try before a solver. All (instance, robot) pairs are
ranked by the instance's priority level P (1 first), then required before optional
instances, then weight w_ij (best first, ties by index); each pair is taken when the
instance is still unassigned and the robot's slot(s) for it are free. An optional
instance is taken only at a positive weight (it would lower PI); a required one at any
weight (it counts toward N_min). It never looks ahead: a high level may take every robot
a lower level's N_min needed, so N_min is honoured only as far as the levels above leave
robots; the tasks left short are reported as `relaxed`. Cost: one sort of the n_i x n_r
pairs, O(n_i n_r log(n_i n_r)).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from cotransport.planner.assigners.base import Assigner, Slots, register_assigner
from cotransport.planner.assignment import Assignment
from cotransport.planner.instances import TaskInstance


@register_assigner
class GreedyAssigner(Assigner):
    name = "greedy"
    summary = "pairs by priority level, required first, then weight"

    def assign(self, instances: Sequence[TaskInstance], robot_ids: Sequence[str],
               weights: np.ndarray, n_min: Mapping[str, int], *, time_limit: float = 1.0,
               priorities: Mapping[str, int] | None = None) -> Assignment:
        s = Slots.of(instances, robot_ids, weights, n_min, priorities)
        n_i, n_r = s.w.shape
        if n_i and n_r:
            ii = np.repeat(np.arange(n_i), n_r)
            jj = np.tile(np.arange(n_r), n_i)
            w = s.w[ii, jj]
            keep = s.required[ii] | (w > 0)
            ii, jj, w = ii[keep], jj[keep], w[keep]
            order = np.lexsort((-w, ~s.required[ii], s.level[ii]))
            for i, j in zip(ii[order].tolist(), jj[order].tolist(), strict=True):
                s.take(i, j)
        return s.result("greedy")
