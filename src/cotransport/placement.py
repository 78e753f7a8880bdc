"""Spare robots: where the robots beyond the grasp positions start.

`robots: {count: n}` puts the first robots at the grasp positions; the rest are placed
deterministically on rings around the formation (the truck plus a robot at every grasp
position), clear of the workspace edge, the walls and the boxes (see `spare_positions`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import shapely
from shapely.geometry import Point as SPoint
from shapely.geometry import Polygon

from cotransport.geometry import body_to_world, rect_polygon

#: Gap (m) between a spare robot and the formation, the other robots and the obstacles.
SPARE_GAP = 0.1


def spare_positions(
    n: int,
    params: Mapping[str, Any],
    object_pose: tuple[float, float, float],
    world: Polygon,
    obstacles: Sequence[Polygon],
    *,
    size: Sequence[float] | None = None,
    grasps: Sequence[Sequence[float]] | None = None,
) -> list[tuple[float, float]]:
    """Up to `n` positions for robots beyond the grasp positions, on rings around the
    formation (the truck plus a robot disc at every grasp position, convex hull), clear
    of the workspace edge, of `obstacles` and of each other. Deterministic: the rings go
    outwards, each walked from its first vertex, so the same scenario gives the same
    places."""
    radius = float(params["robot.radius"])
    pitch = 2.0 * radius + SPARE_GAP
    x0, y0, x1, y1 = world.bounds
    # Each robot needs about pitch^2 of floor: refuse at once what cannot fit at all.
    if n <= 0 or n * pitch * pitch > (x1 - x0) * (y1 - y0):
        return []
    parts = [rect_polygon(object_pose, size or params["object.size"])]
    parts += [SPoint(body_to_world(object_pose, g)).buffer(radius, quad_segs=8)
              for g in (grasps or params["object.grasp_positions"])]
    hull = shapely.union_all(parts).convex_hull
    blocked = shapely.union_all(list(obstacles)) if obstacles else None
    if blocked is not None:
        shapely.prepare(blocked)
    reach = math.hypot(x1 - x0, y1 - y0)
    out: list[tuple[float, float]] = []
    # Placed positions hashed by pitch-sized cell: a new one is checked against the 3 x 3
    # cells around it, not against all (10,000 spare robots validate in seconds).
    cells: dict[tuple[int, int], list[tuple[float, float]]] = {}

    def crowded(x: float, y: float) -> bool:
        i, j = int(x // pitch), int(y // pitch)
        return any(math.dist((x, y), q) < pitch
                   for di in (-1, 0, 1) for dj in (-1, 0, 1)
                   for q in cells.get((i + di, j + dj), ()))

    offset = radius + SPARE_GAP
    while len(out) < n and offset <= reach:
        ring = hull.buffer(offset, quad_segs=16).exterior
        steps = max(1, int(ring.length // pitch))
        for k in range(steps):
            p = ring.interpolate(k * ring.length / steps)
            x, y = float(p.x), float(p.y)
            if not (x0 + radius <= x <= x1 - radius and y0 + radius <= y <= y1 - radius):
                continue
            if blocked is not None and blocked.distance(p) < radius + SPARE_GAP:
                continue
            if crowded(x, y):
                continue
            q = (round(x, 3), round(y, 3))
            out.append(q)
            cells.setdefault((int(q[0] // pitch), int(q[1] // pitch)), []).append(q)
            if len(out) == n:
                break
        offset += pitch
    return out
