"""A robot's path: the shortest polyline for a disc among obstacles, searched in windows.

Sec. II-A: "it is necessary to assign tasks and plan each robot's motion in real time";
every robot going somewhere on its own (a search viewpoint, a push's start, a grasp
position) is sent along `shortest_path`.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Sequence

import numpy as np
import shapely
from shapely.geometry import Point as SPoint
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from cotransport.driver import Point
from cotransport.routing.cache import GeometryCache
from cotransport.routing.graph import (
    PAIRS_PER_BLOCK,
    WINDOW_MARGIN,
    WINDOW_SHARE,
    WINDOW_TOL,
    pair_blocks,
    tie_path,
)


def shortest_path(
    start: Point,
    goal: Point,
    obstacles: Iterable[BaseGeometry],
    clearance: float,
    bounds: tuple[float, float, float, float] | None = None,
    cache: GeometryCache | None = None,
) -> list[Point]:
    """Shortest collision-free polyline for a disc of radius `clearance` (visibility graph).

    Sec. II-A: "it is necessary to assign tasks and plan each robot's motion in real time";
    this is the motion planners' route for a robot going somewhere on its own.

    Obstacles are inflated by `clearance`; nodes are the inflated hulls' vertices (pushed
    out a hair so that edges along them do not graze). An obstacle closer to the start or
    the goal than `clearance` is inflated only that far, so that a robot touching it can
    leave it and approach it, but never cuts through it. Returns [start, ..., goal];
    [start, goal] when the straight line is free or no path exists (the physics then stops
    the robot at contact: callers must not send it so across the truck, which it would
    shove, see `crosses`). Of several equally short paths, the one with the fewest legs
    (then the lowest node indices) is returned.

    Only the obstacles near the route are looked at (every robot in a warehouse
    is an obstacle): a window W, a rectangle along start-goal, is searched first and
    widened only when it cannot prove its answer; the answer is always the one the search
    over every obstacle gives (`_windowed_route` has the argument).

    `cache`: the run's `GeometryCache` (the inflated obstacles and their outlines recur
    in the hundreds of paths of a cycle); None: a fresh one for this path alone. Either
    way the same path.
    """
    # Vectorised: a robot's path takes every other robot's disc, so the list grows with
    # the team.
    listed = list(obstacles)
    obs = np.empty(len(listed), dtype=object)
    obs[:] = listed
    obs = obs[~shapely.is_empty(obs)]
    if len(obs) == 0:
        return [start, goal]
    search = _RouteSearch(start, goal, obs, clearance, bounds,
                          cache if cache is not None else GeometryCache())
    path = search.route(rounded=False)
    if path is None and search.covering:
        # A mitred corner reaches about 1.4 times the margin along its diagonal, over a
        # start or goal beside it: nothing was visible from there. Those obstacles with
        # round (inscribed) corners instead, which stay within the margin.
        path = search.route(rounded=True)
    return [start, goal] if path is None else path




class _RouteSearch:
    """`shortest_path` for one start and goal: obstacles indexed once (shapely STRtree),
    inflated lazily (only those a window reaches), the same inflation for every window."""

    def __init__(self, start: Point, goal: Point, obstacles: np.ndarray, clearance: float,
                 bounds: tuple[float, float, float, float] | None,
                 cache: GeometryCache) -> None:
        self.start, self.goal = start, goal
        self.cache = cache
        self.obstacles = obstacles
        self.clearance = clearance
        self.bounds = bounds
        self.tree = shapely.STRtree(obstacles)
        # Every point of an inflated obstacle, and every node of its hull, lies within
        # 2 x margin + 2e-3 of it (mitre limit 2, twice: the margin, then the 1e-3 push).
        self.reach = 2.0 * clearance + 0.01
        self._grown: dict[int, BaseGeometry | None] = {}
        self._margin: dict[int, float] = {}
        # Obstacles whose inflation covers the start or goal (all within `reach` of them,
        # so every window finds all of them: the covering set is the global one).
        near = self.tree.query(shapely.multipoints([start, goal]), predicate="dwithin",
                               distance=self.reach)
        self.covering = [int(k) for k in np.sort(near) if self._covers(int(k))]

    def _inflate(self, k: int) -> BaseGeometry | None:
        if k not in self._grown:
            self._inflate_all([k])
        return self._grown[k]

    def _inflate_all(self, ks: Sequence[int]) -> None:
        """Inflate the obstacles `ks` not inflated yet (their distances to start and goal
        at once)."""
        ks = [k for k in ks if k not in self._grown]
        if not ks:
            return
        obs = self.obstacles[ks]
        # A robot touching an obstacle (a holder beside the object, a pusher at its
        # box) must still go round it: inflate that one only as far as the robot
        # stands off. Only an obstacle the start or goal lies inside is ignored.
        d_start = shapely.distance(obs, SPoint(self.start))
        d_goal = shapely.distance(obs, SPoint(self.goal))
        for k, ob, ds, dg in zip(ks, obs, d_start.tolist(), d_goal.tolist(), strict=True):
            margin = min(self.clearance, ds, dg) - 1e-3
            self._margin[k] = margin
            # Mitred corners: as safe as round ones, and a rectangle keeps four vertices,
            # so the visibility graph stays small.
            self._grown[k] = None if margin <= 0.0 else self.cache.mitred(ob, margin)

    def _covers(self, k: int) -> bool:
        g = self._inflate(k)
        return g is not None and (g.intersects(SPoint(self.start))
                                  or g.intersects(SPoint(self.goal)))

    def grown(self, ks: Iterable[int], rounded: bool) -> list[BaseGeometry]:
        """The inflated obstacles `ks` (those not ignored), in the order given; with
        `rounded`, the covering ones with round corners."""
        ks = list(ks)
        self._inflate_all(ks)
        out = []
        for k in ks:
            g = self._grown[k]
            if g is not None and rounded and k in self.covering:
                g = self.obstacles[k].buffer(self._margin[k], quad_segs=2)
            if g is not None:
                out.append(g)
        return out

    def free(self, path: Sequence[Point], rounded: bool) -> bool:
        """Whether every leg of `path` is an edge of the global graph: free of every
        inflated obstacle near it (the same test as the graph's)."""
        legs = shapely.linestrings([[a, b] for a, b in itertools.pairwise(path)])
        near = np.unique(self.tree.query(legs, predicate="dwithin", distance=self.reach)[1])
        grown = self.grown(near.tolist(), rounded)
        if not grown:
            return True
        k = np.arange(len(path) - 1)
        return bool(_Blockers(grown, self.cache).free(np.asarray(path, dtype=float), k,
                                                      k + 1).all())

    def route(self, rounded: bool, windows: bool = True) -> list[Point] | None:
        """The global search's answer (None: no route), found in windows (or, with
        `windows` False, over every obstacle at once: the reference the tests hold the
        windows to)."""
        if windows:
            return _windowed_route(self, rounded)
        grown = self.grown(range(len(self.obstacles)), rounded)
        return _visibility_route(self.start, self.goal, grown, self.clearance, self.bounds,
                                 cache=self.cache)[0]


def _windowed_route(search: _RouteSearch, rounded: bool) -> list[Point] | None:
    """The shortest route among all obstacles, found among the few near start and goal.

    Write G for the visibility graph over every obstacle and, for a convex window W
    holding start s and goal g, L for the graph over S, the obstacles within `reach` of
    W (an STRtree query). Every node of G inside W belongs to an obstacle of S (nodes lie
    within `reach` of their obstacle), so it is a node of L; an edge between two nodes in
    W lies in W (convex), and whatever blocks it meets W, so it is in S: inside W, G and
    L are the same graph. Let d be the length of L's shortest path. A path leaving W
    passes a point p of W's border, so it is at least |s p| + |p g| long; if the ellipse
    {p : |s p| + |p g| <= d} lies inside W (strictly, by a relative 1e-9 against float
    sums), every path of either graph that leaves W is longer than d. So L's path (in the
    ellipse) is a path of G, and nothing in G is shorter: d is G's length too. More: a
    node q on any shortest path has dist(q) + |q g| <= d, so every path that decides
    dist(q), or ties with it, stays in the ellipse; Dijkstra's distances (the unique
    fixed point of dist(q) = min over neighbours r of dist(r) + |r q|, in floats too)
    agree on those nodes, and so do the tied predecessors `tie_path` chooses among
    (nodes are numbered in the same order: S in the order of `obstacles`). The two
    graphs return the same path, vertex for vertex.

    A bound D prunes both graphs alike: an edge u v with |s u| + |u v| + |v g| > D
    (either way round) lies on no path of length <= D. If D >= the shortest length, such
    an edge is on no shortest path and in no tie, and dropping it changes neither
    graph's answer; the argument above holds for the pruned graphs. D is the length of a
    path of G found earlier, and, in W, the longest path whose ellipse fits W (a longer
    one could not prove itself: if L's shortest path is longer, the pruned L's path is
    longer still, or there is none, and W grows).

    W is a rectangle along s-g (the ellipse's own axes), narrow at first. When L's path
    does not prove itself but is a path of G (every leg free of the obstacles near it),
    its length is D and W grows to D's ellipse, where the next path proves itself (it
    is no longer than D). Otherwise W doubles. No route is proved when the free space
    around s or g in W (W minus S's inflated obstacles, these eroded by 1e-7 so that
    float noise cannot close a gap) does not reach W's border: no edge of G leaves it,
    and G's component is L's. When W takes in every obstacle, L is G.
    """
    s, g = search.start, search.goal
    dx, dy = g[0] - s[0], g[1] - s[1]
    length = math.hypot(dx, dy)
    ux, uy = (dx / length, dy / length) if length > 1e-12 else (1.0, 0.0)
    cx, cy = 0.5 * (s[0] + g[0]), 0.5 * (s[1] + g[1])
    f = 0.5 * length  # the ellipse's focal distance
    half_b = WINDOW_MARGIN + WINDOW_SHARE * length
    half_a = f + half_b
    bound = math.inf
    n = len(search.obstacles)
    while True:
        window = Polygon([(cx + ux * a - uy * b, cy + uy * a + ux * b)
                          for a, b in ((-half_a, -half_b), (half_a, -half_b),
                                       (half_a, half_b), (-half_a, half_b))])
        near = np.sort(search.tree.query(window, predicate="dwithin", distance=search.reach))
        grown = search.grown(near.tolist(), rounded)
        if len(near) == n:  # L is G
            return _visibility_route(s, g, grown, search.clearance, search.bounds, bound,
                                     cache=search.cache)[0]
        # Only a path whose ellipse fits W can prove itself: no longer than `fits`.
        fits = 2.0 * min(half_a, math.hypot(half_b, f))
        path, dist = _visibility_route(s, g, grown, search.clearance, search.bounds,
                                       min(bound, fits), cache=search.cache)
        if path is not None:
            a = 0.5 * dist
            b = math.sqrt(max(a * a - f * f, 0.0))
            slack = WINDOW_TOL * (1.0 + a)
            if a + slack < half_a and b + slack < half_b:
                return path
            if dist < bound and search.free(path, rounded):
                bound = dist  # a path of G: its ellipse holds G's shortest path
            if math.isfinite(bound):
                a = 0.5 * bound
                b = math.sqrt(max(a * a - f * f, 0.0))
                grow_a, grow_b = a + 0.05 + 1e-6 * a, b + 0.05 + 1e-6 * a
                if grow_a > half_a or grow_b > half_b:
                    half_a, half_b = max(half_a, grow_a), max(half_b, grow_b)
                    continue
        elif _enclosed(window, grown, s) or _enclosed(window, grown, g):
            return None
        half_a, half_b = 2.0 * half_a, 2.0 * half_b


def _enclosed(window: Polygon, grown: list[BaseGeometry], p: Point) -> bool:
    """Whether the free part of `window` around `p` stays off the window's border (or p
    lies in an obstacle: nothing is visible from there)."""
    blocked = shapely.union_all(grown).buffer(-1e-7) if grown else Polygon()
    if blocked.intersects(SPoint(p)):
        return True
    free = window.difference(blocked)
    for part in shapely.get_parts(free):
        if part.intersects(SPoint(p)):
            return part.distance(window.exterior) > 1e-9
    return False


class _Blockers:
    """Inflated obstacles, ready to tell which segments meet none of them.

    Tested against the obstacles themselves, not their union (whose vertices where
    obstacles overlap are rounded differently with other obstacles in the list): a
    segment meets an obstacle iff it meets an edge of it or starts inside it. Each test
    is then exact on the obstacle's own vertices, whatever else is in the list (the
    window's argument needs exactly that).
    """

    def __init__(self, inflated: list[BaseGeometry], cache: GeometryCache) -> None:
        self.edges = shapely.MultiLineString([r for g in inflated for r in cache.rings(g)])
        shapely.prepare(self.edges)
        self.tree = shapely.STRtree(inflated)

    def free(self, xy: np.ndarray, ii: np.ndarray, jj: np.ndarray) -> np.ndarray:
        """Which of the segments xy[ii] - xy[jj] are free."""
        inside = np.zeros(len(xy), dtype=bool)
        inside[self.tree.query(shapely.points(xy), predicate="intersects")[0]] = True
        free = ~inside[ii] & ~inside[jj]
        k = np.flatnonzero(free)
        segments = shapely.linestrings(np.stack([xy[ii[k]], xy[jj[k]]], axis=1))
        free[k] = ~shapely.intersects(self.edges, segments)
        return free


def _visibility_route(start: Point, goal: Point, inflated: list[BaseGeometry],
                      clearance: float, bounds: tuple[float, float, float, float] | None,
                      bound: float = math.inf, *, cache: GeometryCache
                      ) -> tuple[list[Point] | None, float]:
    """`shortest_path`'s search among obstacles already grown: the path (None when there
    is none) and its length. Edges that cannot lie on a path of length `bound` or less
    are not considered (see `_windowed_route`)."""
    if not inflated:
        return [start, goal], math.dist(start, goal)
    blockers = _Blockers(inflated, cache)
    if blockers.free(np.asarray([start, goal], dtype=float), np.array([0]), np.array([1]))[0]:
        return [start, goal], math.dist(start, goal)
    nodes: list[Point] = [start, goal]
    for g in inflated:
        for x, y in cache.hull_nodes(g):
            if bounds is not None:
                x0, y0, x1, y1 = bounds
                inside_x = x0 + clearance <= x <= x1 - clearance
                if not (inside_x and y0 + clearance <= y <= y1 - clearance):
                    continue
            nodes.append((float(x), float(y)))
    xy = np.asarray(nodes)
    limit = bound * (1.0 + WINDOW_TOL) + WINDOW_TOL
    to_s = np.hypot(*(xy - xy[0]).T)
    to_g = np.hypot(*(xy - xy[1]).T)
    if math.isfinite(bound):  # nodes out of the bound's ellipse are on no such path
        keep = np.flatnonzero(to_s + to_g <= limit)
        keep[:2] = (0, 1)
        xy, to_s, to_g = xy[keep], to_s[keep], to_g[keep]
        nodes = [nodes[k] for k in keep]
    # The visibility graph in vectorised tests, a block of node pairs at a time (a
    # search over every obstacle of a thousand robots' floor has thousands of nodes).
    edges = []
    for ii, jj in pair_blocks(len(nodes), PAIRS_PER_BLOCK):
        if math.isfinite(bound):
            span = np.hypot(*(xy[ii] - xy[jj]).T)
            ends = np.minimum(to_s[ii] + to_g[jj], to_s[jj] + to_g[ii])
            short = span + ends <= limit
            ii, jj = ii[short], jj[short]
        free = blockers.free(xy, ii, jj)
        edges.append((ii[free], jj[free]))
    ii, jj = (np.concatenate(e) for e in zip(*edges, strict=True))
    found = tie_path(xy, ii, jj)
    if found is None:
        return None, math.inf
    order, dist = found
    return [nodes[k] for k in order], dist
