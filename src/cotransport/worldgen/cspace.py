"""Is a world solvable? The formation's configuration space, exactly, and its shortest route.

Solvable means: a route for the object's formation, the truck plus a robot at
every grasp position, exists from the start to the goal around the walls once the boxes are
taken away. The formation translates and keeps the object's heading (the handle task moves
the object without turning it, Sec. IV-C), so its configuration space is the plane of the
object's centre:

    C_free = (workspace eroded by F)  minus  union over walls of (wall + (-F))

where F is the convex hull of the formation about the object's centre. The erosion of the
rectangular workspace by a convex F is again a rectangle. The Minkowski sum of a wall and
-F is exact for any simple polygon: the wall is split into triangles (constrained Delaunay),
each triangle plus the convex -F is the convex hull of the pairwise vertex sums, and their
union is the sum. Robot discs are replaced by circumscribed polygons, so F contains the
true formation: a world called solvable is solvable (a hair conservatively).

The route is the shortest path in C_free (a visibility graph over its reflex vertices), so
`length / robot.speed_handling` is the ideal completion time.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, cast

import numpy as np
import shapely
import shapely.affinity
from shapely.geometry import LineString, Polygon
from shapely.geometry import Point as SPoint
from shapely.geometry.base import BaseGeometry

from cotransport.driver import Point
from cotransport.geometry import disc_polygon, formation_hull, minkowski_sum, triangles
from cotransport.routing import graph_path

#: Sides of the polygon standing in for a robot disc (circumscribed, so it contains it).
DISC_SIDES = 12
_TOL = 1e-7  # m: a configuration touching an obstacle is free


def formation(params: Mapping[str, Any], heading: float) -> Polygon:
    """Convex hull of the truck and a robot disc at every grasp position, about (0, 0)
    (`geometry.formation_hull`, discs circumscribed: `disc_polygon`)."""
    radius = float(params["robot.radius"])
    return formation_hull((0.0, 0.0, heading), params["object.size"],
                          params["object.grasp_positions"],
                          lambda c: disc_polygon(c, radius, DISC_SIDES))


def minkowski_convex(poly: BaseGeometry, convex: Polygon) -> BaseGeometry:
    """`poly` (any simple polygon, or several) plus the convex polygon `convex`, exactly:
    every triangle of `poly` summed with it (`geometry.minkowski_sum`)."""
    return minkowski_sum(triangles(poly, min_area=0.0),
                         np.asarray(convex.exterior.coords)[:-1])


def workspace_space(world_size: Sequence[float], shape: Polygon) -> BaseGeometry:
    """Where the reference point of the convex `shape` keeps it inside the workspace."""
    x0, y0, x1, y1 = shape.bounds
    w, h = world_size
    if w - x1 < -x0 or h - y1 < -y0:
        return shapely.Polygon()
    return shapely.box(-x0, -y0, w - x1, h - y1)


def blocked_by(wall: BaseGeometry, shape: Polygon) -> BaseGeometry:
    """Where the reference point of `shape` makes it overlap `wall`: wall + (-shape)."""
    return minkowski_convex(wall, shapely.affinity.scale(shape, -1.0, -1.0, origin=(0, 0)))


def free_space(world_size: Sequence[float], walls: Sequence[BaseGeometry],
               shape: Polygon, blocked: Sequence[BaseGeometry] | None = None) -> BaseGeometry:
    """Configuration space of `shape` (convex, about its reference point) among `walls`;
    `blocked` may hold their `blocked_by` regions already computed."""
    space = workspace_space(world_size, shape)
    if space.is_empty or space.area <= 0.0:
        return shapely.Polygon()
    if blocked is None:
        blocked = [blocked_by(wall, shape) for wall in walls]
    if blocked:
        space = space.difference(shapely.union_all(list(blocked)))
    return space


def component_of(space: BaseGeometry, p: Point) -> Polygon | None:
    """The connected part of `space` that holds `p` (touching its boundary counts)."""
    pt = SPoint(p)
    best = None
    for part in shapely.get_parts(space):
        d = part.distance(pt)
        if d <= _TOL and (best is None or d < best[0]):
            best = (d, part)
    return None if best is None else best[1]


def _reflex_vertices(poly: Polygon) -> list[Point]:
    """Vertices where the free space turns inward (only they bend a shortest path)."""
    poly = shapely.geometry.polygon.orient(poly, sign=1.0)  # free space on each ring's left
    out: list[Point] = []
    for ring in (poly.exterior, *poly.interiors):
        v = np.asarray(ring.coords)[:-1]
        if len(v) < 3:
            continue
        a, b, c = np.roll(v, 1, axis=0), v, np.roll(v, -1, axis=0)
        u, v2 = b - a, c - b
        cross = u[:, 0] * v2[:, 1] - u[:, 1] * v2[:, 0]
        out.extend((float(x), float(y)) for x, y in v[cross < -1e-12])
    return out


def shortest_route(region: Polygon, start: Point, goal: Point) -> list[Point]:
    """Shortest polyline from start to goal inside `region` (both must lie in it)."""
    inside = region.buffer(_TOL * 10, join_style="mitre")  # edges along the boundary count
    shapely.prepare(inside)
    if inside.covers(LineString([start, goal])):
        return [start, goal]
    nodes = [start, goal, *_reflex_vertices(region)]
    xy = np.asarray(nodes)
    n = len(nodes)
    ii, jj = np.triu_indices(n, k=1)
    # (From an array of segments, an array: the stubs allow one line too.)
    segments = cast(np.ndarray, shapely.linestrings(np.stack([xy[ii], xy[jj]], axis=1)))
    order = graph_path(xy, shapely.covers(inside, segments), ii, jj)
    if order is None:  # cannot happen for points of one component; keep it honest
        raise ValueError("no route inside the region")
    return [nodes[k] for k in order]


@dataclass(frozen=True)
class Route:
    """The formation's shortest route from the object's start to its goal."""

    points: tuple[Point, ...]

    @property
    def length(self) -> float:
        return float(sum(math.dist(a, b) for a, b in itertools.pairwise(self.points)))


def formation_region(world_size: Sequence[float], walls: Sequence[BaseGeometry],
                     params: Mapping[str, Any], start: Sequence[float],
                     goal: Sequence[float],
                     blocked: Sequence[BaseGeometry] | None = None) -> Polygon | None:
    """The part of the formation's C_free holding start and goal, or None (unsolvable)."""
    shape = formation(params, float(start[2]))
    space = free_space(world_size, walls, shape, blocked)
    region = component_of(space, (float(start[0]), float(start[1])))
    if region is None or region.distance(SPoint(goal[0], goal[1])) > _TOL:
        return None
    return region


def formation_route(world_size: Sequence[float], walls: Sequence[BaseGeometry],
                    params: Mapping[str, Any], start: Sequence[float],
                    goal: Sequence[float]) -> Route | None:
    """The formation's route from `start` (x, y, heading) to `goal`, or None (unsolvable)."""
    region = formation_region(world_size, walls, params, start, goal)
    if region is None:
        return None
    a, b = (float(start[0]), float(start[1])), (float(goal[0]), float(goal[1]))
    return Route(tuple(shortest_route(region, a, b)))


def scenario_route(scenario: Any) -> Route | None:
    """`formation_route` for a validated `cotransport.spec.Scenario` (its walls only)."""
    walls = [Polygon(o.polygon) for o in scenario.obstacles if o.type == "wall"]
    return formation_route(scenario.world_size, walls, scenario.params,
                           scenario.object_pose, scenario.goal)
