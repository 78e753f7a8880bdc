"""routing.shortest_path searches a window near start and goal: its
path must be the one the search over every obstacle finds, vertex for vertex."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import shapely
import shapely.affinity
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Polygon
from shapely.geometry import Point as SPoint

from cotransport import geometry, routing
from cotransport.geometry import rect_polygon
from cotransport.routing import disc, graph, graph_path, shortest_path

SIZE = 30.0
CLEARANCE = 0.22
BOUNDS = (0.0, 0.0, SIZE, SIZE)


def global_path(start, goal, obstacles, clearance=CLEARANCE, bounds=BOUNDS):
    """The same search over every obstacle at once (no window)."""
    obs = np.asarray(list(obstacles), dtype=object)
    search = disc._RouteSearch(start, goal, obs, clearance, bounds,
                               routing.GeometryCache())
    path = search.route(rounded=False, windows=False)
    if path is None and search.covering:
        path = search.route(rounded=True, windows=False)
    return [start, goal] if path is None else path


def union_reference(start, goal, obstacles, clearance=CLEARANCE, bounds=BOUNDS):
    """The search as it was before windows: every obstacle, their union, plain Dijkstra
    (mitred inflation only). Its length is what the new search must match."""
    inflated = []
    for ob in obstacles:
        margin = min(clearance, ob.distance(SPoint(start)), ob.distance(SPoint(goal))) - 1e-3
        if margin > 0.0:
            inflated.append(ob.buffer(margin, join_style="mitre", mitre_limit=2.0))
    if not inflated:
        return [start, goal]
    blocked = shapely.union_all(inflated)
    if not LineString([start, goal]).intersects(blocked):
        return [start, goal]
    nodes = [start, goal]
    for g in inflated:
        hull = g.buffer(1e-3, join_style="mitre", mitre_limit=2.0).convex_hull
        for x, y in list(hull.exterior.coords)[:-1]:
            x0, y0, x1, y1 = bounds
            if x0 + clearance <= x <= x1 - clearance and y0 + clearance <= y <= y1 - clearance:
                nodes.append((float(x), float(y)))
    xy = np.asarray(nodes)
    ii, jj = np.triu_indices(len(nodes), k=1)
    segments = shapely.linestrings(np.stack([xy[ii], xy[jj]], axis=1))
    order = graph_path(xy, ~shapely.intersects(blocked, segments), ii, jj)
    return None if order is None else [nodes[k] for k in order]


def length(path):
    return sum(math.dist(a, b) for a, b in itertools.pairwise(path))


coord = st.floats(1.0, SIZE - 1.0, allow_nan=False)
grid = st.integers(1, int(SIZE) - 1).map(float)


@st.composite
def worlds(draw, on_grid: bool = False):
    """A crowd of robots (discs), boxes and a few walls, start and goal among them."""
    c = grid if on_grid else coord
    obstacles: list[Polygon] = []
    for _ in range(draw(st.integers(0, 40))):  # robots
        obstacles.append(SPoint(draw(c), draw(c)).buffer(0.2, quad_segs=2))
    for _ in range(draw(st.integers(0, 25))):  # boxes
        th = 0.0 if on_grid else draw(st.floats(0.0, math.pi))
        size = (draw(st.sampled_from([0.6, 1.0, 2.0])), draw(st.sampled_from([0.4, 1.0])))
        obstacles.append(rect_polygon((draw(c), draw(c), th), size))
    for _ in range(draw(st.integers(0, 4))):  # walls, some L-shaped (not convex)
        x, y = draw(c), draw(c)
        a, b = draw(st.sampled_from([2.0, 4.0, 6.0])), draw(st.sampled_from([2.0, 3.0]))
        wall = shapely.union(shapely.box(x, y, x + a, y + 0.3), shapely.box(x, y, x + 0.3, y + b))
        obstacles.append(wall if draw(st.booleans()) else shapely.box(x, y, x + a, y + 0.3))
    start = (draw(c) + (0.5 if on_grid else 0.0), draw(c))
    # Goals mostly near the start (the planners' case), sometimes across the world.
    if draw(st.booleans()):
        goal = (draw(c), draw(c))
    else:
        d, a = draw(st.floats(0.3, 8.0)), draw(st.floats(0.0, 2 * math.pi))
        goal = (
            min(max(start[0] + d * math.cos(a), 0.5), SIZE - 0.5),
            min(max(start[1] + d * math.sin(a), 0.5), SIZE - 0.5),
        )
        if on_grid:
            goal = (round(goal[0] * 2) / 2, round(goal[1] * 2) / 2)
    if draw(st.booleans()):  # an obstacle touching the start (a holder, a pusher at a box)
        obstacles.append(SPoint(start[0] + 0.41, start[1]).buffer(0.2, quad_segs=2))
    order = draw(st.permutations(range(len(obstacles))))
    return start, goal, [obstacles[k] for k in order]


SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@SETTINGS
@given(worlds())
def test_window_path_is_the_global_path(world):
    start, goal, obstacles = world
    path = shortest_path(start, goal, obstacles, CLEARANCE, BOUNDS)
    assert path == global_path(start, goal, obstacles)
    old = union_reference(start, goal, obstacles)
    if old is not None and path != [start, goal]:
        assert length(path) == pytest.approx(length(old), rel=1e-9, abs=1e-9)


@SETTINGS
@given(worlds(on_grid=True))
def test_window_path_is_the_global_path_among_ties(world):
    # On a grid, equally long paths (round a box either way) are common: the tie rule
    # must not depend on the obstacles outside the window.
    start, goal, obstacles = world
    assert shortest_path(start, goal, obstacles, CLEARANCE, BOUNDS) == global_path(
        start, goal, obstacles
    )


def _counting_searches(monkeypatch):
    seen: list[int] = []
    real = disc._visibility_route

    def counting(start, goal, inflated, clearance, bounds, bound=math.inf, **kwargs):
        seen.append(len(inflated))
        return real(start, goal, inflated, clearance, bounds, bound, **kwargs)

    monkeypatch.setattr(disc, "_visibility_route", counting)
    return seen


def test_window_keeps_far_obstacles_out(monkeypatch):
    # A box between start and goal in a crowd of 400 robots: the one searches made see the
    # box and the robots near it, not the crowd.
    rng = np.random.default_rng(3)
    crowd = [
        SPoint(x, y).buffer(0.2, quad_segs=2) for x, y in rng.uniform(15.0, 29.0, size=(400, 2))
    ]
    box = rect_polygon((5.0, 5.0, 0.0), (1.0, 2.0))
    seen = _counting_searches(monkeypatch)
    path = shortest_path((3.0, 5.0), (7.0, 5.0), [*crowd, box], CLEARANCE, BOUNDS)
    assert len(path) == 4 and set(seen) == {1} and len(seen) <= 2
    assert path == global_path((3.0, 5.0), (7.0, 5.0), [*crowd, box])


def test_window_widens_round_a_long_wall(monkeypatch):
    # A wall far longer than the first window: the route goes round its end, out of the
    # first window; the search widens until the route proves itself.
    wall = shapely.box(10.0, 2.0, 10.3, 30.0)
    far = [SPoint(28.0, y).buffer(0.2, quad_segs=2) for y in range(2, 28)]
    seen = _counting_searches(monkeypatch)
    path = shortest_path((8.0, 10.0), (12.0, 10.0), [wall, *far], CLEARANCE, BOUNDS)
    assert len(seen) >= 2 and max(seen) < len(far)  # widened, never to everything
    assert path == global_path((8.0, 10.0), (12.0, 10.0), [wall, *far])
    assert min(y for _, y in path) < 2.0  # round the lower end, the shorter way


def test_no_route_is_proved_in_the_window(monkeypatch):
    # The goal is walled in by four boxes: no route, proved without the far crowd.
    ring = [
        shapely.box(4.0, 4.0, 6.0, 4.3),
        shapely.box(4.0, 5.7, 6.0, 6.0),
        shapely.box(4.0, 4.0, 4.3, 6.0),
        shapely.box(5.7, 4.0, 6.0, 6.0),
    ]
    crowd = [
        SPoint(20.0 + 0.5 * (k % 10), 20.0 + 0.5 * (k // 10)).buffer(0.2, quad_segs=2)
        for k in range(100)
    ]
    seen = _counting_searches(monkeypatch)
    path = shortest_path((2.0, 5.0), (5.0, 5.0), [*ring, *crowd], CLEARANCE, BOUNDS)
    assert path == [(2.0, 5.0), (5.0, 5.0)]
    assert seen and max(seen) == 4


def _length(path):
    return sum(math.dist(p, q) for p, q in itertools.pairwise(path))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 2**32 - 1))
def test_the_windowed_visibility_path_is_as_short_as_the_whole_graphs(seed: int) -> None:
    """The formation's route (routing.visibility_path) among many boxes, searched in
    windows, has the whole graph's length, and is None exactly when the whole graph has
    no path (every object's route among every rack and truck)."""
    rng = np.random.default_rng(seed)
    boxes = [shapely.box(x, y, x + w, y + h) for x, y, w, h in zip(
        rng.uniform(0, SIZE, 70), rng.uniform(0, SIZE, 70), rng.uniform(0.3, 3.0, 70),
        rng.uniform(0.3, 3.0, 70), strict=True)]
    blocked = shapely.union_all(boxes)
    assert shapely.get_num_coordinates(blocked) > routing.VISIBILITY_WINDOW_MIN_VERTICES
    region = shapely.box(0, 0, SIZE, SIZE)
    start, goal = (tuple(rng.uniform(0, SIZE, 2)) for _ in range(2))
    windowed = routing.visibility_path(start, goal, blocked, region)
    whole = routing.region._visibility_path(start, goal, blocked, region)
    assert (windowed is None) == (whole is None)
    if whole is not None:
        assert windowed[0] == start and windowed[-1] == goal
        assert _length(windowed) == pytest.approx(_length(whole), rel=1e-9, abs=1e-9)
        inner = blocked.buffer(-1e-6)
        assert not LineString(windowed).intersects(inner)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 2**32 - 1), st.sampled_from([0.0, 1e-5, 3e-4, 1e-3, 0.5]))
def test_shut_in_is_proved_only_when_the_whole_graph_has_no_path(seed: int, gap: float
                                                                 ) -> None:
    """The goal inside a ring of walls with a gap (none, a hair, a crack, a door) among
    many boxes: `_apart` (the whole free plane) and `_shut_in` (a window's) say start and
    goal are apart only when the whole visibility graph has no path, and the windowed
    search that uses them (formations shut in
    by trucks grew their windows to the whole floor) is None exactly when the whole
    graph is."""
    rng = np.random.default_rng(seed)
    boxes = [shapely.box(x, y, x + w, y + h) for x, y, w, h in zip(
        rng.uniform(0, SIZE, 60), rng.uniform(0, SIZE, 60), rng.uniform(0.3, 3.0, 60),
        rng.uniform(0.3, 3.0, 60), strict=True)]
    cx, cy = rng.uniform(6.0, SIZE - 6.0, 2)
    half, t = float(rng.uniform(1.5, 4.0)), 0.3
    ring = shapely.box(cx - half, cy - half, cx + half, cy + half).difference(
        shapely.box(cx - half + t, cy - half + t, cx + half - t, cy + half - t))
    door = shapely.box(cx - gap / 2, cy - half - 1.0, cx + gap / 2, cy - half + t + 1e-9)
    ring = ring.difference(door) if gap > 0 else ring
    inside = shapely.box(cx - half + t, cy - half + t, cx + half - t, cy + half - t)
    blocked = shapely.union_all([*(b.difference(inside.buffer(0.05)) for b in boxes), ring])
    region = shapely.box(0, 0, SIZE, SIZE)
    goal = (float(cx + rng.uniform(-0.5, 0.5)), float(cy + rng.uniform(-0.5, 0.5)))
    start = tuple(float(v) for v in rng.uniform(0, SIZE, 2))
    whole = routing.region._visibility_path(start, goal, blocked, region)
    if routing.region._apart(start, goal, blocked, region):
        assert whole is None
    # A window round start and goal, as the search's: shut in only if apart.
    pad = float(rng.uniform(0.2, 8.0))
    around = shapely.box(min(start[0], goal[0]) - pad, min(start[1], goal[1]) - pad,
                         max(start[0], goal[0]) + pad, max(start[1], goal[1]) + pad)
    if routing.region._shut_in(start, goal, blocked.intersection(around), around, region):
        assert whole is None
    windowed = routing.visibility_path(start, goal, blocked, region)
    assert (windowed is None) == (whole is None)
    if whole is not None:
        assert _length(windowed) == pytest.approx(_length(whole), rel=1e-9, abs=1e-9)
    if gap == 0.0 and not shapely.Point(start).within(inside):
        assert windowed is None


@pytest.mark.parametrize("door", [0.0, 1.0])
@pytest.mark.parametrize("pad", [0.5, 1.0, 12.0])
def test_a_window_shuts_in_only_what_it_holds_whole(door: float, pad: float) -> None:
    """The goal in a room whose door (if any) faces away from the start: a narrow window
    cuts the room and proves nothing; a window holding the closed room proves the goal
    shut in; an open door is never shut."""
    region = shapely.box(0, 0, SIZE, SIZE)
    room = shapely.box(12, 12, 18, 18).difference(shapely.box(12.3, 12.3, 17.7, 17.7))
    if door:
        room = room.difference(shapely.box(15 - door / 2, 11, 15 + door / 2, 12.4))
    start, goal = (15.0, 25.0), (15.0, 15.0)
    around = shapely.box(15 - pad, 15 - pad, 15 + pad, 25 + pad)
    shut = routing.region._shut_in(start, goal, room.intersection(around), around, region)
    whole = routing.region._visibility_path(start, goal, room, region)
    assert shut == (door == 0.0 and pad > 3.0)
    assert (whole is None) == (door == 0.0)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 2**32 - 1))
def test_a_lazy_union_routes_as_the_whole_union(seed: int) -> None:
    """The same boxes as a `LazyUnion` (each part built when a window reaches it, issue
    10) give the whole union's route: None exactly when it is, else as long."""
    rng = np.random.default_rng(seed)
    boxes = [shapely.box(x, y, x + w, y + h) for x, y, w, h in zip(
        rng.uniform(0, SIZE, 70), rng.uniform(0, SIZE, 70), rng.uniform(0.3, 3.0, 70),
        rng.uniform(0.3, 3.0, 70), strict=True)]
    built: list[int] = []

    def part(k: int) -> shapely.Polygon:
        built.append(k)
        return boxes[k]

    lazy = routing.LazyUnion(part, shapely.bounds(np.asarray(boxes, dtype=object)))
    region = shapely.box(0, 0, SIZE, SIZE)
    start, goal = (tuple(rng.uniform(0, SIZE, 2)) for _ in range(2))
    got = routing.visibility_path(start, goal, lazy, region)
    whole = routing.visibility_path(start, goal, shapely.union_all(boxes), region)
    assert (got is None) == (whole is None)
    if whole is not None:
        assert got[0] == start and got[-1] == goal
        assert _length(got) == pytest.approx(_length(whole), rel=1e-9, abs=1e-9)
    assert lazy.whole().equals(shapely.union_all(boxes))


def test_the_formation_routes_lazily_among_many_racks(monkeypatch) -> None:
    """Above `LAZY_OBSTACLES` racks the formation's route builds its forbidden region
    window by window; it is the route the whole region gives, vertex for vertex."""
    from cotransport.planner import route as formation

    rng = np.random.default_rng(7)
    racks = [shapely.box(x, y, x + 0.6, y + 3.0) for x in np.arange(2.0, 38.0, 2.4)
             for y in (2.0, 7.0, 12.0, 17.0, 22.0)]
    assert len(racks) > formation.LAZY_OBSTACLES
    verts = formation.footprint_vertices(rect_polygon((0.0, 0.0, 0.0), (1.6, 1.2)),
                                         (0.0, 0.0), 0.3)
    for _ in range(6):
        start = (float(rng.uniform(1.0, 39.0)), 1.0)
        goal = (float(rng.uniform(1.0, 39.0)), 26.0)
        got = formation.FormationPlanner((40.0, 27.0)).route(start, goal, racks, verts,
                                                             goal_slack=0.075)
        monkeypatch.setattr(formation, "LAZY_OBSTACLES", 10**9)
        whole = formation.FormationPlanner((40.0, 27.0)).route(start, goal, racks, verts,
                                                               goal_slack=0.075)
        monkeypatch.setattr(formation, "LAZY_OBSTACLES", 64)
        assert got is not None and got == whole


@pytest.mark.parametrize("door", [0.0, 0.5, 1.9, 3.0])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_unreachable_on_the_hull_rules_out_every_clearance(door: float, seed: int) -> None:
    """Handling skips its route searches when the formation's hull, the smallest
    footprint, has no way: then no clearance's footprint has one. The goal
    stands in a walled bay among racks, its door too narrow, a squeeze or wide."""
    from cotransport.planner import route as formation

    rng = np.random.default_rng(seed)
    racks = [shapely.box(x, y, x + 0.6, y + 2.5) for x in np.arange(2.0, 30.0, 2.0)
             for y in (1.0, 5.0, 9.0, 13.0, 17.0)]
    bay = shapely.box(33.0, 8.0, 38.0, 14.0).difference(shapely.box(33.3, 8.3, 37.7, 13.7))
    if door:
        bay = bay.difference(shapely.box(32.9, 11.0 - door / 2, 33.4, 11.0 + door / 2))
    walls = [*racks, *shapely.get_parts(bay)]
    assert len(walls) > formation.LAZY_OBSTACLES  # the lazy union's whole
    body = rect_polygon((0.0, 0.0, 0.0), (1.2, 0.6))
    planner = formation.FormationPlanner((40.0, 20.0))
    for _ in range(3):
        start = (float(rng.uniform(2.0, 30.0)), float(rng.choice([4.25, 8.25, 12.25, 16.25])))
        goal = (35.5, 11.0)
        hull = formation.footprint_vertices(body, (0.0, 0.0), 0.0, exact=True)
        shut = planner.unreachable(start, goal, walls, hull, goal_slack=0.075)
        routes = [planner.route(start, goal, walls,
                                formation.footprint_vertices(body, (0.0, 0.0), c), 0.075)
                  for c in (0.3, 0.15, 0.05, 0.0)]
        routes.append(planner.route(start, goal, walls, hull, 0.075))
        if shut:
            assert all(r is None for r in routes)
        assert shut == (door < 1.0)


@pytest.mark.parametrize("door", [0.0, 3.0])
def test_a_lazy_route_with_no_way_or_a_way_out_is_the_whole_regions(monkeypatch,
                                                                   door: float) -> None:
    """A formation that finds no way is asked whether it stands free near its start only,
    before every rack's part is built for the ways out: the answer, a way
    out and on or none, is the whole region's, for starts that stand free and starts
    whose hull overlaps a rack's corner (the way out is needed)."""
    from cotransport.planner import route as formation

    racks = [shapely.box(x, y, x + 0.6, y + 2.5) for x in np.arange(2.0, 30.0, 2.0)
             for y in (1.0, 5.0, 9.0, 13.0, 17.0)]
    bay = shapely.box(33.0, 8.0, 38.0, 14.0).difference(shapely.box(33.3, 8.3, 37.7, 13.7))
    if door:
        bay = bay.difference(shapely.box(32.9, 11.0 - door / 2, 33.4, 11.0 + door / 2))
    # a thin wall along the aisle at y = 20, its ends far outside a way out's reach
    walls = [*racks, *shapely.get_parts(bay), shapely.box(5.0, 19.95, 25.0, 20.05)]
    assert len(walls) > formation.LAZY_OBSTACLES
    hull = formation.footprint_vertices(rect_polygon((0.0, 0.0, 0.0), (1.2, 0.6)),
                                        (0.0, 0.0), 0.0, exact=True)
    # two that stand free, four whose hull overlaps a rack by 5 mm (free space within
    # the box the test asks) to 0.2 m, one astride the thin wall (a way out on either
    # side within reach, one part of the whole plane round its ends)
    starts = [(5.0, 4.25), (7.5, 8.25), (5.0, 4.705), (5.0, 4.8), (7.0, 4.9), (3.0, 3.7),
              (15.0, 20.02)]
    union = shapely.union_all(walls)
    body = [shapely.Polygon(hull + np.asarray(s)) for s in starts]
    assert [b.intersects(union) for b in body] == [False, False, *[True] * 5]
    got = {}
    for lazy in (64, 10**9):
        monkeypatch.setattr(formation, "LAZY_OBSTACLES", lazy)
        planner = formation.FormationPlanner((40.0, 20.0))
        got[lazy] = [planner.route(s, (35.5, 11.0), walls, hull, 0.075) for s in starts]
    assert got[64] == got[10**9]
    assert all((r is None) == (door == 0.0) for r in got[64])
    if door:  # the overlapping starts leave by a way out, then route
        assert all(r[0] == s for r, s in zip(got[64], starts, strict=True))


def _mixed_shapes(rng: np.random.Generator, n: int) -> list[shapely.Polygon]:
    """`n` boxes, three in ten of them turned and two in ten discs, over the square."""
    shapes = []
    for x, y, w, h, r in zip(rng.uniform(0, SIZE, n), rng.uniform(0, SIZE, n),
                             rng.uniform(0.3, 3.0, n), rng.uniform(0.3, 3.0, n),
                             rng.random(n), strict=True):
        b = shapely.box(x, y, x + w, y + h)
        if r < 0.3:
            b = shapely.affinity.rotate(b, float(rng.uniform(0, 90)))
        elif r < 0.5:
            b = shapely.Point(x, y).buffer(w / 2, quad_segs=2)
        shapes.append(b)
    return shapes


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 2**32 - 1))
def test_the_reduced_visibility_graph_keeps_the_shortest_path(seed: int) -> None:
    """The formation's route leaves out the legs not tangent to the corners they end at;
    among boxes, turned boxes and discs the path is as long as the whole
    visibility graph's, and None exactly when it is."""
    rng = np.random.default_rng(seed)
    shapes = _mixed_shapes(rng, 40)
    blocked = shapely.union_all(shapes)
    region = shapely.box(0, 0, SIZE, SIZE)
    start, goal = (tuple(rng.uniform(0, SIZE, 2)) for _ in range(2))
    reduced = routing.region._visibility_path(start, goal, blocked, region)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(routing.region, "_tangent", lambda d, dirs: np.ones(len(d), dtype=bool))
        whole = routing.region._visibility_path(start, goal, blocked, region)
    assert (reduced is None) == (whole is None)
    if whole is not None:
        assert _length(reduced) == pytest.approx(_length(whole), rel=1e-9, abs=1e-9)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 2**32 - 1))
def test_probing_legs_decides_as_the_segment_test(seed: int) -> None:
    """`_legs_free` settles most legs by a point inside an obstacle; over
    the graph's own nodes (corners pushed 1e-4 out) and random points among boxes,
    turned boxes and discs, it says what the whole segment test says, leg for leg."""
    rng = np.random.default_rng(seed)
    shapes = _mixed_shapes(rng, 30)
    inner = shapely.union_all(shapes).buffer(-1e-6)
    corners = shapely.get_coordinates(shapely.union_all(shapes).buffer(1e-4, quad_segs=1))
    xy = np.vstack([corners, rng.uniform(0, SIZE, (60, 2))])
    ii, jj = np.triu_indices(len(xy), k=1)
    shapely.prepare(inner)
    whole = ~shapely.intersects(inner, shapely.linestrings(np.stack([xy[ii], xy[jj]], axis=1)))
    assert np.array_equal(routing.region._legs_free(inner, xy, ii, jj), whole)
    assert whole.any() and not whole.all()


@pytest.mark.parametrize("n", [2, 3, 7, 50, 301])
@pytest.mark.parametrize("size", [1, 3, 10, 1000, 10**6])
def test_pair_blocks_are_the_upper_triangle_in_order(n: int, size: int) -> None:
    """A visibility graph's node pairs, a run of rows at a time (bounded memory for a
    window over thousands of corners): together `np.triu_indices(n, k=1)`, in order,
    and no block over `size` pairs unless it is one row."""
    blocks = list(graph.pair_blocks(n, size))
    ti, tj = np.triu_indices(n, k=1)
    assert np.array_equal(np.concatenate([b[0] for b in blocks]), ti)
    assert np.array_equal(np.concatenate([b[1] for b in blocks]), tj)
    assert all(len(ii) <= size or len(set(ii.tolist())) == 1 for ii, _ in blocks)


def test_geometries_near_a_box() -> None:
    """The bounds test the local searches share: within the pad or not, and an empty
    geometry's (NaN) bounds meet nothing."""
    boxes = [shapely.box(0, 0, 1, 1), shapely.box(3, 0, 4, 1), shapely.box(0, 5, 1, 6)]
    assert geometry.geometries_near(boxes, (1.5, 0.0, 2.0, 1.0)) == []
    assert geometry.geometries_near(boxes, (1.5, 0.0, 2.0, 1.0), pad=0.5) == [0]
    assert geometry.geometries_near(boxes, (1.5, 0.0, 2.0, 1.0), pad=1.0) == [0, 1]
    assert geometry.geometries_near(boxes, Polygon().bounds, pad=100.0) == []
    assert geometry.geometries_near([], (0.0, 0.0, 1.0, 1.0)) == []
