"""Warnings about a valid scenario that is unlikely to work as meant.

`validate` and `run` print them on stderr and go on: they are estimates, not rules. Each
task of the scenario gives its own (`Task.warnings`); the search task's is that
search.T_old is too short for the team (`cotransport.planner.shots.search_warning`:
the "bankruptcy of the task assignment system" of Sec. I-A.2, docs/decisions.md,
"T_old = 90 s"). And one of the scenario itself: an object's formation (the object with a
robot at each grasp position) at its goal overlaps a wall (`goal_warnings`).
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import Polygon

from cotransport.geometry import formation_hull
from cotransport.planner.reach import standing_blockers
from cotransport.planner.route import FormationPlanner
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
    return [*goal_warnings(scenario),
            *(w for name in scenario.tasks if name in available
              for w in available[name].warnings(params, len(scenario.robots)))]


def goal_warnings(scenario: Scenario) -> list[str]:
    """One line for each object whose formation, at its goal (heading as at its start),
    overlaps a wall of the scenario: what the loader allows (the object itself is clear
    of the walls) but the handling route cannot end at. Whether some pose within
    `goal_tolerance` is clear of every wall says whether the run can still reach."""
    walls = [(ob.id, Polygon(ob.polygon)) for ob in scenario.obstacles if ob.type == "wall"]
    if not walls:
        return []
    radius = float(scenario.params["robot.radius"])
    tol = float(scenario.params["goal_tolerance"])
    router = FormationPlanner(scenario.world_size)
    out = []
    for o in scenario.objects:
        gx, gy = o.goal
        hull = formation_hull((gx, gy, o.pose[2]), o.size, o.grasp_positions,
                              lambda c: shapely.Point(c).buffer(radius, 8))
        hit = [oid for oid, poly in walls if poly.intersection(hull).area > 1e-9]
        if not hit:
            continue
        verts = np.asarray(hull.exterior.coords[:-1], dtype=float) - np.array([gx, gy])
        shut = standing_blockers(router, (gx, gy), tol, [p for _, p in walls], verts)
        tail = ("at no pose within the goal tolerance is it clear: the run will end "
                "unreachable once the robots have seen the wall" if shut is not None
                else f"it is clear only off the goal, within the goal tolerance ({tol:g} m)")
        out.append(f"object {o.name}: its formation (the object with a robot at each grasp "
                   f"position) at the goal overlaps wall {', '.join(hit)}; {tail}")
    return out
