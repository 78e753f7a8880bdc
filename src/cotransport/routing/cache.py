"""What a run's path searches derive from its obstacles, kept for the run.

A planner owns one `GeometryCache` (`cotransport.planner.cache.PlanCache.geometry`) and
hands it to `cotransport.routing.shortest_path`; nothing is kept between searches
otherwise, so two runs in one process share nothing.
"""

from __future__ import annotations

from typing import Any, cast

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry


class GeometryCache:
    """What path searches derive from the obstacles, kept for one run (a planner owns one
    and hands it to its searches): each obstacle grown by a margin (mitred), and each
    grown outline's rings and visibility-graph nodes. The racks and robots' discs of a
    cycle are grown by the same margin for hundreds of paths, and their outlines were
    rebuilt in every one.

    Entries are keyed by the geometry's identity and hold the geometry, so its identity
    is not reused while the entry lives; a geometry is immutable, so an entry never goes
    stale. `clear` empties it; it also empties itself when an entry would pass
    `max_entries` (a run's obstacles change from cycle to cycle). What it returns is what
    the search would compute without it, bit for bit."""

    def __init__(self, max_entries: int = 20_000) -> None:
        self.max_entries = max_entries
        #: (id of an obstacle, margin) -> (the obstacle, it grown by the margin, mitred).
        self._mitred: dict[tuple[int, float], tuple[BaseGeometry, BaseGeometry]] = {}
        #: id of a grown outline -> (it, what was derived from it by name).
        self._outline: dict[int, tuple[BaseGeometry, dict[str, Any]]] = {}

    def __len__(self) -> int:
        return len(self._mitred) + len(self._outline)

    def clear(self) -> None:
        self._mitred.clear()
        self._outline.clear()

    def mitred(self, ob: BaseGeometry, margin: float) -> BaseGeometry:
        """`ob.buffer(margin, join_style="mitre", mitre_limit=2.0)`."""
        key = (id(ob), margin)
        hit = self._mitred.get(key)
        if hit is not None and hit[0] is ob:
            return hit[1]
        grown = ob.buffer(margin, join_style="mitre", mitre_limit=2.0)
        if len(self._mitred) >= self.max_entries:
            self._mitred.clear()
        self._mitred[key] = (ob, grown)
        return grown

    def _derived(self, g: BaseGeometry) -> dict[str, Any]:
        hit = self._outline.get(id(g))
        if hit is None or hit[0] is not g:
            if len(self._outline) >= self.max_entries:
                self._outline.clear()
            hit = self._outline[id(g)] = (g, {})
        return hit[1]

    def rings(self, g: BaseGeometry) -> list[np.ndarray]:
        """The coordinates of every ring of `g`'s polygons."""
        memo = self._derived(g)
        if "rings" not in memo:
            memo["rings"] = [np.asarray(r.coords) for p in shapely.get_parts(g)
                             for r in (p.exterior, *p.interiors)]
        return memo["rings"]

    def hull_nodes(self, g: BaseGeometry) -> list[tuple[float, float]]:
        """The visibility graph's nodes of an inflated obstacle: its hull pushed out a
        hair (1e-3, mitred)."""
        memo = self._derived(g)
        if "nodes" not in memo:
            # (The hull of an obstacle grown by a positive distance is a polygon.)
            hull = cast(Polygon, g.buffer(1e-3, join_style="mitre", mitre_limit=2.0).convex_hull)
            memo["nodes"] = list(hull.exterior.coords)[:-1]
        return memo["nodes"]
