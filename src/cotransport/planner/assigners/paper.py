"""`paper`: the 0-1 program of Sec. III-C with priority relaxation (the default).

"We propose an algorithm that relaxes the constraints from the lower priority level until
it becomes solvable." This is `cotransport.planner.assignment.assign`, unchanged: the
exactness guarantees (an optimal PI of eq. (1) for the least-relaxed feasible program) and
their tests (tests/test_assignment.py) are its own.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from cotransport.planner.assigners.base import Assigner, register_assigner
from cotransport.planner.assignment import Assignment, assign
from cotransport.planner.instances import TaskInstance


@register_assigner
class PaperAssigner(Assigner):
    name = "paper"
    summary = "the exact 0-1 program of Sec. III-C, relaxing N_min from the lowest level"

    def assign(self, instances: Sequence[TaskInstance], robot_ids: Sequence[str],
               weights: np.ndarray, n_min: Mapping[str, int], *, time_limit: float = 1.0,
               priorities: Mapping[str, int] | None = None) -> Assignment:
        return assign(instances, robot_ids, weights, n_min, time_limit=time_limit,
                      priorities=priorities)
