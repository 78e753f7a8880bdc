"""Shortest paths in the plane: visibility graphs among polygons, searched in windows.

Sec. II-A: "it is necessary to assign tasks and plan each robot's motion in real time".

- `shortest_path` (`disc`): a robot's path, a disc among inflated obstacles;
- `visibility_path` (`region`): the formation's route in its configuration space
  (Sec. IV-C, step 3: `cotransport.planner.route`), with `LazyUnion` and `free_plane`;
- `graph_path` (`graph`): Dijkstra on a visibility graph (also the world generator's
  solvability route, `cotransport.worldgen.cspace`);
- `GeometryCache` (`cache`): what a run's searches derive from its obstacles, owned by
  the run and handed in.

The shapes come from `cotransport.geometry`; nothing here imports physics or plotting.
"""

from cotransport.routing.cache import GeometryCache
from cotransport.routing.disc import shortest_path
from cotransport.routing.graph import PAIRS_PER_BLOCK, graph_path
from cotransport.routing.region import (
    FREE_MARGIN,
    VISIBILITY_WINDOW_MIN_VERTICES,
    LazyUnion,
    free_plane,
    visibility_path,
)

__all__ = [
    "FREE_MARGIN",
    "PAIRS_PER_BLOCK",
    "VISIBILITY_WINDOW_MIN_VERTICES",
    "GeometryCache",
    "LazyUnion",
    "free_plane",
    "graph_path",
    "shortest_path",
    "visibility_path",
]
