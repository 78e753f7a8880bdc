"""`random`: a feasible random assignment, the floor of any comparison.

Required instances first, then optional ones, each group in a random order; each instance
goes to a robot drawn uniformly among those whose slot(s) for it are free (none free: it
stays unassigned). Weights and priority levels are ignored; capacity is always honoured
and N_min is met whenever the draw leaves the slots for it (tasks left short are
`relaxed`). `p_optional` is the chance an optional instance is offered at all (1: every
one). Draws come from the run's `assigner` stream: the seed changes the run.
Cost: O(n_i n_r).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, ClassVar

import numpy as np

from cotransport.planner.assigners.base import Assigner, Slots, register_assigner
from cotransport.planner.assignment import Assignment
from cotransport.planner.instances import TaskInstance


@register_assigner
class RandomAssigner(Assigner):
    name = "random"
    summary = "uniformly random feasible assignment, required instances first"
    defaults: ClassVar[dict[str, Any]] = {"p_optional": 1.0}
    stochastic = True

    def assign(self, instances: Sequence[TaskInstance], robot_ids: Sequence[str],
               weights: np.ndarray, n_min: Mapping[str, int], *, time_limit: float = 1.0,
               priorities: Mapping[str, int] | None = None) -> Assignment:
        s = Slots.of(instances, robot_ids, weights, n_min, priorities)
        p = float(self.params["p_optional"])
        for required in (True, False):
            rows = np.flatnonzero(s.required == required)
            for i in self.rng.permutation(rows).tolist():
                if not required and self.rng.random() >= p:
                    continue
                free = s.free_for(i)
                if len(free):
                    s.take(i, int(self.rng.choice(free)))
        return s.result("random")
