"""What the planner keeps between the calls of a cycle, and who says when it is stale.

Step 3 and Step 5 of the cycle (Sec. II-A) ask the same questions of the same belief many
times a cycle: every template of every object wants the team's positions, every robot's
path the other robots' discs and the obstacles grown by its clearance. A `PlanCache`
keeps those answers for one run. The planner owns one (`Planner.cache`), shares it with
the beliefs of its objects (`Belief.cache`) and hands its `geometry` to the path searches
(`cotransport.routing.shortest_path`); nothing is kept at module level, so several
planners in one process share nothing.

Invalidation is explicit: whoever sets the robots' poses says so (`moved`), once, after
setting them (the planner core, in Step 2); what depends on the poses is keyed on
(this cache, `poses`) and rebuilt on its next use. The obstacle map keeps its own
version (`cotransport.planner.belief.ObstacleMap.version`).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING, Any

import numpy as np

from cotransport.routing import GeometryCache

if TYPE_CHECKING:
    from cotransport.planner.belief import RobotState


class PlanCache:
    """One run's kept answers: the robots' positions and discs (keyed on `poses`) and the
    path searches' geometry (`GeometryCache`, keyed on the geometries themselves)."""

    __slots__ = ("_at", "_positions", "discs", "geometry", "poses")

    def __init__(self) -> None:
        #: How many times the robots' poses have been set, as their setter said
        #: (`moved`): an unchanged count means unchanged poses.
        self.poses = 0
        self.geometry = GeometryCache()
        #: `Belief.robot_discs`' discs: (radius, quad_segs) -> (robot ids, `poses` then,
        #: discs, id -> index, centres).
        self.discs: dict[tuple[float, int], tuple[Any, ...]] = {}
        #: `positions`' arrays while `poses` is `_at`, by the robots' identities (the
        #: robots are held, so their identities are not reused while they are here).
        self._positions: dict[tuple[int, ...], tuple[tuple[RobotState, ...], np.ndarray]] = {}
        self._at = 0

    def moved(self) -> None:
        """Robots' poses have been set: what depends on them is rebuilt on next use."""
        self.poses += 1

    def positions(self, robots: Iterable[RobotState]) -> np.ndarray:
        """The robots' positions as an (n, 2) array, read-only (it is shared). Every
        object's templates ask for the team's or the free robots' (four times an object
        a cycle: a thousand robots' positions read 250 x 4 times, a quadratic part), so
        the array is kept until a pose is set (`moved`)."""
        team = tuple(robots)
        if self._at != self.poses:
            self._positions.clear()
            self._at = self.poses
        key = tuple(map(id, team))
        hit = self._positions.get(key)
        if hit is None:
            xy = np.array([r.position for r in team], dtype=float).reshape(-1, 2)
            xy.flags.writeable = False
            hit = self._positions[key] = (team, xy)
        return hit[1]
