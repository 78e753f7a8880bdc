"""Warnings about a valid scenario that is unlikely to work as meant.

`validate` and `run` print them on stderr and go on: they are estimates, not rules. Each
task of the scenario gives its own (`Task.warnings`); the search task's is that
search.T_old is too short for the team (`cotransport.planner.shots.search_warning`:
the "bankruptcy of the task assignment system" of Sec. I-A.2, docs/decisions.md,
"T_old = 90 s").
"""

from __future__ import annotations

from cotransport.planner.shots import search_refresh_s
from cotransport.planner.tasks.base import registered_tasks
from cotransport.spec import Scenario

__all__ = ["search_refresh_s", "warnings"]


def warnings(scenario: Scenario) -> list[str]:
    """Every warning for `scenario` (empty: none), its tasks' in the scenario's order."""
    available = registered_tasks()
    # The first object's size and holes (each object's own, else the parameters').
    first = scenario.objects[0]
    params = {**scenario.params, "object.size": list(first.size),
              "object.grasp_positions": [list(g) for g in first.grasp_positions]}
    return [w for name in scenario.tasks if name in available
            for w in available[name].warnings(params, len(scenario.robots))]
