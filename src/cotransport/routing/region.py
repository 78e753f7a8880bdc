"""The formation's route: the shortest path of a point in a convex region, out of a
blocked set (its configuration space, Sec. IV-C step 3: `cotransport.planner.route`),
searched in windows, with the tests that prove there is none.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon
from shapely.geometry import Point as SPoint
from shapely.geometry.base import BaseGeometry

from cotransport.driver import Point
from cotransport.geometry import boxes_near
from cotransport.routing.graph import (
    PAIRS_PER_BLOCK,
    WINDOW_MARGIN,
    WINDOW_SHARE,
    WINDOW_TOL,
    graph_path,
    pair_blocks,
)

#: `visibility_path` searches windows only when `blocked` has more vertices than this
#: (below it the whole graph is cheap: the paper's worlds are always searched whole).
VISIBILITY_WINDOW_MIN_VERTICES = 256


class LazyUnion:
    """The union of many parts, each built only when a window asks for it: the formation's
    forbidden region among every rack of a warehouse (`cotransport.planner.route`), where
    building every part and their union for each route cost the whole floor.

    `part(k)` builds part k; `boxes[k]` (x0, y0, x1, y1) holds it. `near(area)` is the
    union of the parts whose boxes meet `area`'s bounds: within `area` the same point set
    as `whole()`, the union of them all."""

    def __init__(self, part: Callable[[int], BaseGeometry], boxes: np.ndarray) -> None:
        self.part = part
        self.boxes = np.asarray(boxes, dtype=float).reshape(-1, 4)
        self._whole: BaseGeometry | None = None
        b = self.boxes
        self.envelope = (shapely.box(b[:, 0].min(), b[:, 1].min(), b[:, 2].max(), b[:, 3].max())
                         if len(b) else Polygon())

    def near(self, area: BaseGeometry) -> BaseGeometry:
        ks = boxes_near(self.boxes, area.bounds)
        return shapely.union_all([self.part(k) for k in ks.tolist()]) if len(ks) \
            else Polygon()

    def whole(self) -> BaseGeometry:
        if self._whole is None:
            self._whole = (shapely.union_all([self.part(k) for k in range(len(self.boxes))])
                           if len(self.boxes) else Polygon())
        return self._whole


def visibility_path(start: Point, goal: Point, blocked: BaseGeometry | LazyUnion,
                    region: Polygon) -> list[Point] | None:
    """Shortest polyline from `start` to `goal` for a point that must stay in the convex
    `region` and out of the interior of `blocked`; None when there is none.

    A shortest path among polygons bends only at their convex corners, so the visibility
    graph's nodes are those corners (every ring, holes included), pushed out a hair;
    edges are the node pairs whose segment does not enter `blocked`. Dijkstra on the
    sparse graph (scipy) gives the path.

    The formation's route (Sec. IV-C step 3) among every known rack and every other
    object's truck in a warehouse: the whole graph has O(n^2) node pairs for n corners,
    and every object plans one. So when `blocked` is large, a window W (a
    rectangle along start-goal, as `shortest_path`'s) is searched first: the graph L of
    `blocked` clipped to W grown by a margin. Clipping only removes obstacles, so L's
    free space holds G's (the whole graph's): no path in L means none in G, and L's
    shortest length d is at most G's. Inside W the two free spaces are the same point
    set, so if the ellipse {p : |s p| + |p g| <= d} lies inside W, L's path (inside the
    ellipse) is a path of G, and no path of G is shorter: it is G's shortest. Otherwise
    W grows to hold d's ellipse (d only grows with W), and when W holds all of
    `blocked`, L is G. Of equally short paths the window may return another than the
    whole graph (scipy's predecessors follow its heap); their length is the same.

    A `LazyUnion` is always searched in windows, each window's part of it built from
    the parts that meet the window (the same point set there as the whole union's).

    No route at all used to be proved only by the window that holds all of `blocked`
    (a warehouse formation shut in by other objects' trucks grew its window eight times,
    to the whole floor, for each of four clearances: seconds a cycle). So
    after each window that does not prove its path, `_shut_in` asks whether start or
    goal lies in a part of the free plane that the window holds whole, and after the
    third, `_apart` whether they lie in different parts of the whole free plane (built
    whole: at a thousand robots every rack's part, so not at once): either way no graph
    has a path (None, as before).
    """
    if not isinstance(blocked, LazyUnion) \
            and shapely.get_num_coordinates(blocked) <= VISIBILITY_WINDOW_MIN_VERTICES:
        return _visibility_path(start, goal, blocked, region)
    s, g = start, goal
    dx, dy = g[0] - s[0], g[1] - s[1]
    length = math.hypot(dx, dy)
    ux, uy = (dx / length, dy / length) if length > 1e-12 else (1.0, 0.0)
    cx, cy = 0.5 * (s[0] + g[0]), 0.5 * (s[1] + g[1])
    f = 0.5 * length
    half_b = WINDOW_MARGIN + WINDOW_SHARE * length
    half_a = f + half_b
    everything = blocked.envelope
    failed = 0
    while True:
        window = Polygon([(cx + ux * a - uy * b, cy + uy * a + ux * b)
                          for a, b in ((-half_a, -half_b), (half_a, -half_b),
                                       (half_a, half_b), (-half_a, half_b))])
        if window.contains(everything):  # L is G
            return _visibility_path(s, g, blocked.whole() if isinstance(blocked, LazyUnion)
                                    else blocked, region)
        # Clipped a margin beyond W, so that the cut (and the hair the search erodes
        # `blocked` by) stays outside W.
        around = window.buffer(0.1, join_style="mitre")
        clipped = (blocked.near(around) if isinstance(blocked, LazyUnion)
                   else blocked).intersection(around)
        path = _visibility_path(s, g, clipped, region)
        if path is None:
            return None  # L's free space holds G's
        d = sum(math.dist(p, q) for p, q in itertools.pairwise(path))
        a = 0.5 * d
        b = math.sqrt(max(a * a - f * f, 0.0))
        slack = WINDOW_TOL * (1.0 + a)
        if a + slack < half_a and b + slack < half_b:
            return path
        failed += 1
        if _shut_in(s, g, clipped, around, region):
            return None
        if failed == _APART_AFTER and _apart(
                s, g, blocked.whole() if isinstance(blocked, LazyUnion) else blocked, region):
            return None
        # Past d's ellipse (G's path is no shorter), and at least half as wide again.
        half_a = max(1.5 * half_a, a + 0.05 + 1e-6 * a)
        half_b = max(1.5 * half_b, b + 0.05 + 1e-6 * a)


#: How far (m) the no-route tests' free plane reaches past the graph's: the region grown
#: by this, the obstacles eroded by it (`free_plane`).
FREE_MARGIN = 1e-5


def free_plane(region: Polygon, blocked: BaseGeometry) -> BaseGeometry:
    """`region` grown by `FREE_MARGIN` less `blocked` eroded by it: a superset of the plane
    `_visibility_path`'s legs run in (they keep off `blocked` eroded by 1e-6 and within
    `region` grown by 1e-6; its nodes stand 1e-4 off their corners), so that an overlay's
    rounding cannot close a gap the graph passes. Its parts touch at most at points of
    the eroded obstacles, which no leg crosses: a path stays in one part. The no-route
    tests (`_shut_in`, `_apart`, `FormationPlanner.unreachable`) ask which parts hold or
    come near start and goal."""
    grown = region.buffer(FREE_MARGIN, join_style="mitre")
    return grown if blocked.is_empty else grown.difference(blocked.buffer(-FREE_MARGIN))


def _shut_in(start: Point, goal: Point, clipped: BaseGeometry, around: Polygon,
             region: Polygon) -> bool:
    """Whether start or goal lies in a part of the free plane that the window `around`
    holds whole, without the other: then no path of `_visibility_path` joins them.

    The free plane here is `free_plane`'s within `around`, of `clipped` (`blocked` within
    `around`) rather than `blocked`, which frees a strip along the window's cut: more
    free plane, never less.
    A path from a part P (start's, without the goal) to the goal stays in the free plane
    and leaves P, so it leaves `around` through its border within the region, the cut;
    P then reaches the cut. A P that keeps 1e-7 off the cut is shut in."""
    free = free_plane(region, clipped).intersection(around)
    cut = around.exterior.intersection(region.buffer(FREE_MARGIN, join_style="mitre"))
    parts = shapely.get_parts(free)
    has_s = shapely.intersects(parts, SPoint(start))
    has_g = shapely.intersects(parts, SPoint(goal))
    if not has_s.any() or not has_g.any():
        return True  # deeper in `blocked` than the graph lets a start or goal be
    alone = np.flatnonzero(has_s != has_g)
    return bool(alone.size) and bool((shapely.distance(parts[alone], cut) > 1e-7).any())


def _apart(start: Point, goal: Point, blocked: BaseGeometry, region: Polygon) -> bool:
    """Whether no path of `_visibility_path` can join `start` and `goal`: they lie in
    different parts of `free_plane`, which holds every such path. A point in no part lies
    deeper in `blocked` than the graph allows a start or goal."""
    if blocked.is_empty:
        return False
    parts = shapely.get_parts(free_plane(region, blocked))
    return not (shapely.intersects(parts, SPoint(start))
                & shapely.intersects(parts, SPoint(goal))).any()


def _visibility_path(start: Point, goal: Point, blocked: BaseGeometry,
                     region: Polygon) -> list[Point] | None:
    """`visibility_path` over the whole of `blocked`."""
    tol = 1e-6
    inner = blocked.buffer(-tol) if not blocked.is_empty else blocked
    grown_region = region.buffer(tol)
    for p in (start, goal):
        if not grown_region.contains(SPoint(p)) or inner.contains(SPoint(p)):
            return None
    if inner.is_empty or not LineString([start, goal]).intersects(inner):
        return [start, goal]
    nodes: list[Point] = [start, goal]
    # Each corner's two edge directions (unit, towards its neighbours): start and goal
    # have none.
    sides: list[np.ndarray] = [np.full((2, 4), np.nan)]
    corners: list[np.ndarray] = [np.array([start, goal], dtype=float)]
    polys = [g for g in shapely.get_parts(blocked) if isinstance(g, Polygon)]
    for poly in polys:
        poly = shapely.geometry.polygon.orient(poly, sign=1.0)
        for ring in (poly.exterior, *poly.interiors):
            xy = np.asarray(ring.coords[:-1], dtype=float)
            if len(xy) < 3:
                continue
            prev, nxt = np.roll(xy, 1, axis=0), np.roll(xy, -1, axis=0)
            a, b = xy - prev, nxt - xy
            convex = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0] > 1e-12  # obstacle on the left
            u1 = (prev - xy) / np.maximum(np.hypot(*(prev - xy).T), 1e-12)[:, None]
            u2 = (nxt - xy) / np.maximum(np.hypot(*(nxt - xy).T), 1e-12)[:, None]
            out = -(u1 + u2)
            out /= np.maximum(np.hypot(*out.T), 1e-12)[:, None]
            pts = xy[convex] + 1e-4 * out[convex]
            nodes.extend((float(x), float(y)) for x, y in pts)
            sides.append(np.hstack([u1, u2])[convex])
            corners.append(xy[convex])
    xy = np.asarray(nodes)
    edge_dirs, at = np.vstack(sides), np.vstack(corners)
    keep = shapely.contains_xy(grown_region, xy[:, 0], xy[:, 1])
    keep[:2] = True
    keep[2:] &= ~shapely.contains_xy(inner, xy[2:, 0], xy[2:, 1])
    xy, edge_dirs, at = xy[keep], edge_dirs[keep], at[keep]
    shapely.prepare(inner)
    # The node pairs a block of rows at a time: a window over a thousand robots' racks
    # may hold thousands of corners, and all their pairs at once gigabytes.
    edges = []
    for ii, jj in pair_blocks(len(xy), PAIRS_PER_BLOCK):
        # A shortest path bends only round a corner it is tangent to: both of the
        # corner's edges on one side of the leg's line (the reduced visibility graph).
        # The other pairs are left out before the costly segment test (a
        # warehouse formation route's window holds hundreds of corners); the shortest
        # length is the same. The test is on the corners themselves, not the nodes
        # pushed off them, so that a leg along an edge is exactly along it.
        d = at[jj] - at[ii]
        fit = _tangent(d, edge_dirs[ii]) & _tangent(-d, edge_dirs[jj])
        ii, jj = ii[fit], jj[fit]
        free = _legs_free(inner, xy, ii, jj)
        edges.append((ii[free], jj[free]))
    ii, jj = (np.concatenate(e) for e in zip(*edges, strict=True))
    order = graph_path(xy, np.ones(len(ii), dtype=bool), ii, jj)
    if order is None:
        return None
    path = [(float(xy[k, 0]), float(xy[k, 1])) for k in order]
    path[0], path[-1] = start, goal
    return path


#: After how many windows that did not prove their path the whole free plane is tested.
_APART_AFTER = 3

#: Where along a leg `_legs_free` looks for a point inside the obstacles first.
_PROBES = (0.5, 0.25, 0.75)


def _legs_free(inner: BaseGeometry, xy: np.ndarray, ii: np.ndarray, jj: np.ndarray
               ) -> np.ndarray:
    """Whether each leg xy[ii] -> xy[jj] keeps off the (prepared) `inner`.

    Most legs of a warehouse's visibility graph run through a rack: a point of theirs
    inside it settles them, and a point test is a small part of a segment's. So the
    legs are probed at a few points first (`_PROBES`), and only those still open are
    built as segments and tested whole. A probe inside `inner` is a point of the leg in
    it (to a float's rounding of the leg, which passes the obstacles by 1e-4 or more
    wherever the graph lets it near them), as the segment test would find."""
    free = np.ones(len(ii), dtype=bool)
    a, b = xy[ii], xy[jj]
    open_ = np.arange(len(ii))
    for t in _PROBES:
        if not open_.size:
            break
        p = a[open_] + t * (b[open_] - a[open_])
        hit = shapely.contains_xy(inner, p[:, 0], p[:, 1])
        free[open_[hit]] = False
        open_ = open_[~hit]
    if open_.size:
        segments = shapely.linestrings(np.stack([a[open_], b[open_]], axis=1))
        free[open_] = ~shapely.intersects(inner, segments)
    return free


def _tangent(d: np.ndarray, dirs: np.ndarray) -> np.ndarray:
    """Whether a leg along `d` (m, 2), from a convex corner whose edges leave along `dirs`
    (m, 4: two unit vectors; NaN for start and goal, which always pass), may lie on a
    shortest path: not when its line, continued back through the corner (along -d),
    runs into the corner's cone, by a sine of more than 1e-9. A path bending there could
    cut the corner shorter. (Into the cone along +d the leg itself enters the obstacle:
    the segment test decides that, with its own margin.)"""
    norm = np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-300)
    ex, ey = -d[:, 0] / norm, -d[:, 1] / norm
    ax, ay, bx, by = dirs[:, 0], dirs[:, 1], dirs[:, 2], dirs[:, 3]
    turn = np.sign(ax * by - ay * bx)  # the cone runs from a to b this way round
    into = ((ax * ey - ay * ex) * turn > 1e-9) & ((ex * by - ey * bx) * turn > 1e-9)
    return ~into  # NaN compares False: start and goal pass
