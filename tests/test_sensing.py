"""The sensor model: sector minus shadows, detection by visible outline, noise."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
import shapely.affinity
from shapely.geometry import LineString, Point, Polygon

from cotransport.geometry import rect_ring, sector
from cotransport.spec import streams
from cotransport.world.sensing import detect, disc, rings_of, seen, shadow, visible_region

BOUNDS = (-10.0, -10.0, 10.0, 10.0)


def rect(x: float, y: float, w: float, h: float, th: float = 0.0) -> np.ndarray:
    return np.asarray(rect_ring((x, y, th), (w, h)))


def test_box_behind_wall_is_not_detected_but_one_in_view_is() -> None:
    wall = rect(1.0, 0.0, 0.2, 1.0)  # across the axis, 1 m ahead
    hidden = rect(1.8, 0.0, 0.4, 0.6)  # right behind it
    shown = rect(1.2, 0.9, 0.4, 0.4)  # off to the side, inside a 90-degree sector
    vis = visible_region((0.0, 0.0, 0.0), 1.5, 90.0, [wall, hidden, shown], BOUNDS)
    mask = seen(vis, [hidden, shown, wall], 0.1)
    assert mask.tolist() == [False, True, True]
    dets = detect(vis, [hidden, shown], 0.1, np.random.default_rng(0), 0.0)
    assert len(dets) == 1
    assert Polygon(dets[0].polygon).equals_exact(Polygon(shown), 1e-12)


def test_cell_behind_a_box_is_not_visible_and_one_in_front_is() -> None:
    box = rect(1.0, 0.0, 0.4, 0.6)
    vis = visible_region((0.0, 0.0, 0.0), 1.5, 20.0, [box], BOUNDS)
    assert not vis.contains(Point(1.4, 0.0))  # behind, within range
    assert not vis.intersects(Point(1.0, 0.0))  # inside the box itself
    assert vis.contains(Point(0.6, 0.0))  # in front
    assert vis.area < sector((0.0, 0.0, 0.0), 1.5, 20.0).area * 0.7


def random_scene(seed: int) -> tuple[tuple[float, float, float], list[np.ndarray]]:
    rng = np.random.default_rng(seed)
    apex = (0.3, -0.2, float(rng.uniform(-math.pi, math.pi)))
    occ: list[np.ndarray] = []
    while len(occ) < 5:
        r = rng.uniform(0.15, 1.4)
        a = apex[2] + rng.uniform(-0.6, 0.6)
        c = (apex[0] + r * math.cos(a), apex[1] + r * math.sin(a))
        o = (disc(c, 0.2) if rng.random() < 0.3 else
             rect(c[0], c[1], rng.uniform(0.05, 1.0), rng.uniform(0.05, 0.5), rng.uniform(0, 3)))
        if Polygon(o).distance(Point(apex[:2])) > 1e-3:  # the apex is never inside
            occ.append(o)
    return apex, occ


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_visible_region_matches_line_of_sight_brute_force(seed: int) -> None:
    apex, occ = random_scene(seed)
    vis = visible_region(apex, 1.5, 60.0, occ, BOUNDS)
    polys = [Polygon(o) for o in occ]
    view = sector(apex, 1.5, 60.0)
    rng = np.random.default_rng(100 + seed)
    checked = 0
    for x, y in rng.uniform(-1.5, 2.0, size=(3000, 2)):
        p = Point(x, y)
        # Skip points on an occluder, or within a hair of a shadow edge (grazing rays).
        if not view.contains(p) or any(q.distance(p) < 1e-3 for q in polys):
            continue
        if vis.boundary.distance(p) < 1e-4:
            continue
        ray = LineString([apex[:2], (x, y)])
        blocked = any(ray.intersects(q) and ray.intersection(q).length > 1e-6 for q in polys)
        assert vis.contains(p) == (not blocked), (x, y)
        checked += 1
    assert checked > 50


@pytest.mark.parametrize("gap", [1e-3, 1e-6])
def test_apex_very_close_to_a_wide_occluder(gap: float) -> None:
    # A wall right in front of the sensor: the shadow spans almost 180 degrees, and a
    # naive "vertices projected far" hull would leave its far end uncovered.
    wall = rect(gap + 0.05, 0.0, 0.1, 4.0)
    vis = visible_region((0.0, 0.0, 0.0), 1.5, 20.0, [wall], BOUNDS)
    assert vis.area < 1e-4
    for r in (0.5, 1.0, 1.49):
        assert not vis.contains(Point(r, 0.0))


def test_apex_near_the_end_of_a_long_oblique_wall_keeps_the_front_visible() -> None:
    # The wall runs away from the sensor just above the axis: the region below it, in
    # front of its facing edge, is visible although the wall's far end is beyond range.
    wall = np.array([(0.1, 0.05), (10.0, 0.05), (10.0, 0.07), (0.1, 0.07)])
    vis = visible_region((0.0, 0.0, 0.0), 1.5, 20.0, [wall], BOUNDS)
    assert vis.contains(Point(1.0, 0.0))
    assert vis.contains(Point(1.4, -0.1))
    assert not vis.contains(Point(1.0, 0.1))


def test_apex_inside_an_occluder_sees_nothing() -> None:
    assert shadow((0.0, 0.0), rect(0.0, 0.0, 1.0, 1.0), 1.5) is None
    vis = visible_region((0.0, 0.0, 0.0), 1.5, 20.0, [rect(0.0, 0.0, 1.0, 1.0)], BOUNDS)
    assert vis.is_empty


def test_far_occluders_are_ignored_and_the_workspace_clips() -> None:
    far = rect(5.0, 0.0, 0.4, 0.4)
    vis = visible_region((0.2, 0.2, math.pi), 1.5, 20.0, [far], (0.0, 0.0, 10.0, 10.0))
    assert vis.bounds[0] >= -1e-12 and vis.bounds[1] >= -1e-12
    assert vis.area == pytest.approx(sector((0.2, 0.2, math.pi), 1.5, 20.0).intersection(
        shapely.box(0, 0, 10, 10)).area)


def test_robots_occlude_as_discs() -> None:
    vis = visible_region((0.0, 0.0, 0.0), 1.5, 20.0, [disc((0.8, 0.0), 0.2)], BOUNDS)
    assert not vis.contains(Point(1.3, 0.0))
    assert vis.contains(Point(0.5, 0.0))


def test_detection_needs_enough_visible_outline() -> None:
    # Only a corner of the box pokes into the sector: < 0.15 m and < 10 % of its outline.
    corner = rect(1.75, 0.45, 0.6, 0.4)
    vis = visible_region((0.0, 0.0, 0.0), 1.5, 20.0, [], BOUNDS)
    lengths = shapely.length(shapely.intersection(
        shapely.linearrings(corner), vis.buffer(1e-6)))
    assert 0.0 < lengths < 0.15
    assert not seen(vis, [corner], 0.1)[0]
    assert seen(vis, [corner], lengths / 2.0 - 1e-6)[0]  # a lower fraction sees it
    assert seen(vis, [rect(1.2, 0.0, 0.6, 0.4)], 0.1)[0]


def test_noise_is_reproducible_and_fresh_per_detection() -> None:
    boxes = [rect(1.0, 0.0, 0.2, 0.2), rect(1.4, 0.25, 0.2, 0.2)]
    vis = visible_region((0.0, 0.0, 0.0), 1.5, 40.0, [], BOUNDS)

    def shifts(seed: int) -> np.ndarray:
        rng = streams(seed)["sensing"]
        dets = detect(vis, boxes, 0.1, rng, 0.05)
        assert len(dets) == 2
        return np.array([np.mean(d.polygon, axis=0) - b.mean(axis=0)
                         for d, b in zip(dets, boxes, strict=True)])

    a, b, c = shifts(3), shifts(3), shifts(4)
    assert np.array_equal(a, b)
    assert not np.allclose(a, c)
    assert not np.allclose(a[0], a[1])  # each detection has its own draw
    assert 0.0 < np.abs(a).max() < 0.3


def test_detection_reports_the_whole_footprint_ccw_and_offset() -> None:
    b = rect(1.0, 0.0, 0.6, 0.4, 0.3)[::-1]  # clockwise input
    vis = visible_region((0.0, 0.0, 0.0), 1.5, 20.0, [b], BOUNDS)
    (det,) = detect(vis, [b], 0.1, np.random.default_rng(0), 0.0, offset=(0.1, -0.2))
    poly = Polygon(det.polygon)
    assert poly.exterior.is_ccw
    assert poly.area == pytest.approx(0.24)
    assert poly.centroid.x == pytest.approx(1.1) and poly.centroid.y == pytest.approx(-0.2)


def test_rings_are_ccw_and_shifted() -> None:
    vis = visible_region((0.0, 0.0, 0.0), 1.5, 20.0, [rect(1.0, 0.0, 0.1, 0.1)], BOUNDS)
    rings = rings_of(vis, (1.0, 2.0))
    assert rings
    total = sum(Polygon(r).area for r in rings)
    assert total == pytest.approx(vis.area)
    assert all(Polygon(r).exterior.is_ccw for r in rings)
    moved = shapely.affinity.translate(vis, 1.0, 2.0)
    assert shapely.union_all([Polygon(r) for r in rings]).symmetric_difference(moved).area < 1e-9


# --- partial outlines ("an outline that runs into unseen or occluded space is of
# unknown size") ---------------------------------------------------------------------------


def _pieces(apex: tuple[float, float, float], occluders: list[np.ndarray],
            footprints: list[np.ndarray], owners: list[frozenset[int]], angle: float = 20.0):
    from cotransport.world.sensing import outline_pieces, sector_shadows

    view, cast = sector_shadows(apex, 1.5, angle, occluders, BOUNDS)
    assert cast is not None
    return outline_pieces(view, cast, footprints, owners)


def _cut_length(cut) -> float:
    return sum(math.dist(a, b) for a, b in cut)


def test_a_wall_wider_than_the_sector_is_measured_in_part_with_its_cuts() -> None:
    wall = rect(1.0, 0.0, 0.2, 3.0)  # 3 m across the axis: the 20-degree sector sees 0.35 m
    ((piece, cut),) = _pieces((0.0, 0.0, 0.0), [wall], [wall], [frozenset({0})])
    p = Polygon(piece)
    assert p.within(Polygon(wall).buffer(1e-9))
    assert 0.3 < p.bounds[3] - p.bounds[1] < 0.45  # what the sector spans at 0.9-1.1 m
    assert cut  # runs out of the sector on both sides
    # The cuts lie on the sector's sides, not on the wall's outline.
    side = sector((0.0, 0.0, 0.0), 1.5, 20.0).exterior.buffer(1e-6)
    assert all(side.contains(LineString(seg)) for seg in cut)


def test_a_box_wholly_in_the_field_has_no_cut() -> None:
    small = rect(1.2, 0.0, 0.2, 0.2)
    ((piece, cut),) = _pieces((0.0, 0.0, 0.0), [small], [small], [frozenset({0})])
    assert cut == ()
    assert Polygon(piece).equals_exact(Polygon(small), 1e-9)


def test_an_outline_hidden_in_part_by_another_body_is_cut_at_its_shadow() -> None:
    front = rect(0.6, 0.06, 0.1, 0.1)  # a small body in front of the lower half
    back = rect(1.2, 0.0, 0.2, 0.4)
    # Aimed so that `back` fits the sector: only the other body can cut it.
    ((piece, cut),) = _pieces((0.0, 0.0, 0.0), [front, back], [back], [frozenset({1})],
                              angle=60.0)
    assert cut
    assert Polygon(piece).area < 0.9 * Polygon(back).area
    # Its own back does not hide its shape: alone, the same footprint comes whole.
    ((alone, none),) = _pieces((0.0, 0.0, 0.0), [back], [back], [frozenset({0})], angle=60.0)
    assert none == () and Polygon(alone).area == pytest.approx(Polygon(back).area)
