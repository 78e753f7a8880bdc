"""The sensor model: what a sector sensor can see past the bodies in front of it.

Table II: "sensing area of the robots: a sector with a 1.5-[m] radius and a 20-degree
interior angle". Sec. IV: "robots can detect the attributes of a nearby obstacle (distance
to obstacles, obstacles' shape) inside the limited stretch of their sensing area".

Pure shapely + numpy on plain vertex arrays: the physics hands in true footprints, this
module returns the visible region and the detections. Occluders are convex polygons
(split non-convex ones first, e.g. with `cotransport.geometry.convex_parts`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import cast

import numpy as np
import shapely
from numpy.typing import ArrayLike
from shapely.geometry import Polygon, box
from shapely.geometry.base import BaseGeometry

from cotransport.driver import Detection, Point, Pose, Ring
from cotransport.geometry import line_segments, sector

#: Arc step of a shadow's far boundary. The chord between two arc points stays beyond
#: the range when the far radius exceeds range / cos(step / 2).
_ARC_STEP = math.radians(10.0)
#: Outline tolerance: an obstacle's facing edges lie on the border of its own shadow.
EDGE_BUFFER = 1e-6
#: An obstacle is seen when this much of its outline is visible, whatever its size.
MIN_VISIBLE_OUTLINE = 0.15


@functools.cache
def _unit_polygon(n: int) -> np.ndarray:
    a = np.arange(n) * (2.0 * math.pi / n)
    return np.column_stack((np.cos(a), np.sin(a))) / math.cos(math.pi / n)


def disc(center: Point, radius: float, n: int = 12) -> np.ndarray:
    """A circumscribed n-gon of a disc (a robot as an occluder): never casts less shadow."""
    return _unit_polygon(n) * radius + (center[0], center[1])


def _clip(lo: float, hi: float, c: float, half: float) -> tuple[float, float] | None:
    """Overlap of [lo, hi] with the angular window c +- half (< pi/2), all relative."""
    for k in (0.0, -2.0 * math.pi, 2.0 * math.pi):
        a, b = max(lo, c - half + k), min(hi, c + half + k)
        if a <= b:
            return (a, b)
    return None


def shadow(apex: Point, vertices: ArrayLike, reach: float,
           window: tuple[float, float] | None = None) -> Polygon | None:
    """The occluder plus all that lies behind it as seen from `apex`, out to `reach`.

    For a convex occluder P and an apex outside it, P together with its shadow is convex
    (the cone from the apex over P, cut by P's facing edges), so it is the hull of P's
    vertices and points behind P on every ray. Those points are taken on an arc at a
    radius beyond both `reach` and P's farthest vertex, every 10 degrees between the two
    tangent rays: a plain "vertex projected far away" hull would let the far chord cut
    into the range when the apex is close to a wide occluder. Returns None when the apex
    is inside the occluder (the caller then sees nothing).

    `window` (absolute angles lo, hi; narrower than 180 degrees) restricts the result to
    the rays that matter (the sector's): an occluder wholly outside it casts an empty
    shadow, and the far arc spans only the overlap. Rays outside the window are then not
    necessarily covered.
    """
    v = np.asarray(vertices, dtype=float)
    d = v - apex
    dist = np.hypot(d[:, 0], d[:, 1])
    mid = d.mean(axis=0)
    a0 = math.atan2(mid[1], mid[0])
    # Angles relative to the direction of the centroid: within (-pi, pi) for an apex
    # outside a convex occluder, so the tangent rays are the extremes.
    rel = (np.arctan2(d[:, 1], d[:, 0]) - a0 + math.pi) % (2.0 * math.pi) - math.pi
    lo, hi = float(rel.min()), float(rel.max())
    if hi - lo >= math.pi - 1e-9:  # no half-plane through the apex holds P: inside
        return None
    if window is not None and window[1] - window[0] < math.pi:
        half = 0.5 * (window[1] - window[0])
        c = (0.5 * (window[0] + window[1]) - a0 + math.pi) % (2.0 * math.pi) - math.pi
        span = _clip(lo, hi, c, half)
        if span is None:
            return Polygon()
        lo, hi = span
    far = max(reach, float(dist.max())) * 1.1 + 0.01
    n = max(2, math.ceil((hi - lo) / _ARC_STEP) + 1)
    arc = a0 + np.linspace(lo, hi, n)
    pts = np.vstack((v, np.column_stack((apex[0] + far * np.cos(arc),
                                         apex[1] + far * np.sin(arc)))))
    # (The hull of the occluder and the far arc beyond it is a polygon.)
    return cast(Polygon, shapely.convex_hull(shapely.multipoints(pts)))


def visible_region(
    apex_pose: Pose,
    range_: float,
    angle_deg: float,
    occluders: Sequence[ArrayLike],
    workspace_bounds: tuple[float, float, float, float],
) -> BaseGeometry:
    """The sensing sector minus the shadow of every occluder, clipped to the workspace.

    `occluders` are convex vertex arrays (n, 2), world frame: the other robots (`disc`),
    the truck, boxes and wall pieces. Those out of reach are dropped before any geometry.
    """
    return unshadowed(*sector_shadows(apex_pose, range_, angle_deg, occluders,
                                      workspace_bounds))


def unshadowed(view: BaseGeometry, cast: Sequence[tuple[int, Polygon]] | None
               ) -> BaseGeometry:
    """The visible region: `view` minus the shadows `sector_shadows` cast in it (nothing
    when the apex is inside an occluder)."""
    if cast is None:
        return Polygon()
    if cast:
        return view.difference(shapely.union_all([s for _, s in cast]))
    return view


def sector_shadows(
    apex_pose: Pose,
    range_: float,
    angle_deg: float,
    occluders: Sequence[ArrayLike],
    workspace_bounds: tuple[float, float, float, float],
) -> tuple[BaseGeometry, list[tuple[int, Polygon]] | None]:
    """The sector clipped to the workspace, and the non-empty shadow of each occluder in
    it as (occluder index, shadow); None for the shadows when the apex is inside one."""
    ax, ay, th = float(apex_pose[0]), float(apex_pose[1]), float(apex_pose[2])
    half = 0.5 * math.radians(angle_deg)
    window = (th - half - 1e-9, th + half + 1e-9)
    view: BaseGeometry = sector((ax, ay, th), range_, angle_deg)
    view = view.intersection(box(*workspace_bounds))
    cast: list[tuple[int, Polygon]] = []
    for i in _within_reach(occluders, ax, ay, range_):
        s = shadow((ax, ay), occluders[i], range_, window)
        if s is None:
            return view, None
        if not s.is_empty:
            cast.append((int(i), s))
    return view, cast


def outline_pieces(
    view: BaseGeometry,
    cast: Sequence[tuple[int, Polygon]],
    footprints: Sequence[ArrayLike],
    owners: Sequence[frozenset[int]],
) -> list[tuple[np.ndarray, tuple[tuple[Point, Point], ...]]]:
    """What the sensor measures of each footprint: the part in its field, and where it is
    cut off (an outline that runs into unseen or occluded space is of unknown size).

    Sec. IV: robots detect "obstacles' shape inside the limited stretch of their sensing
    area". The field of footprint k is the sector (range, interior angle, workspace) minus
    the shadows of every *other* body (`owners[k]` are the occluder indices of its own
    pieces: an obstacle's own back does not hide its shape). The piece is the footprint
    inside that field; the cut is the part of the piece's boundary that is not the
    footprint's outline (the sector's arc or sides, another body's shadow): empty when the
    whole footprint was in the field. A footprint split in two by a shadow gives its
    largest part. Returns (piece vertices, cut segments) per footprint.
    """
    out: list[tuple[np.ndarray, tuple[tuple[Point, Point], ...]]] = []
    for f, own in zip(footprints, owners, strict=True):
        foot = shapely.orient_polygons(Polygon(np.asarray(f, dtype=float)))
        others = [s for i, s in cast if i not in own]
        field = view.difference(shapely.union_all(others)) if others else view
        if field.covers(foot):
            out.append((np.asarray(foot.exterior.coords[:-1]), ()))
            continue
        parts = [g for g in shapely.get_parts(foot.intersection(field))
                 if isinstance(g, Polygon) and g.area > 1e-9]
        if not parts:  # seen only along an edge of the field: a sliver of it, cut
            parts = [g for g in shapely.get_parts(foot.intersection(field.buffer(0.02)))
                     if isinstance(g, Polygon) and g.area > 1e-9] or [foot]
        piece = shapely.orient_polygons(max(parts, key=lambda g: g.area))
        # (The stubs type simplify as any geometry; with its topology kept, a polygon.)
        piece = piece.simplify(1e-7)  # type: ignore[assignment]
        cut = piece.exterior.difference(foot.exterior.buffer(EDGE_BUFFER, quad_segs=1))
        out.append((np.asarray(piece.exterior.coords[:-1]),
                    tuple(line_segments(cut, min_length=1e-6))))
    return out


def _within_reach(polygons: Sequence[ArrayLike], ax: float, ay: float, reach: float
                  ) -> np.ndarray:
    """Indices of the polygons whose bounding circle comes within `reach` of the apex.

    One vectorised pass over all vertices, so that far bodies cost no geometry.
    """
    if len(polygons) == 0:
        return np.zeros(0, dtype=int)
    arrays = [np.asarray(p, dtype=float) for p in polygons]
    counts = np.array([len(a) for a in arrays])
    starts = np.concatenate(([0], np.cumsum(counts)[:-1]))
    v = np.concatenate(arrays)
    centres = np.add.reduceat(v, starts, axis=0) / counts[:, None]
    own = np.repeat(centres, counts, axis=0)
    radii = np.maximum.reduceat(np.hypot(*(v - own).T), starts)
    gap = np.hypot(centres[:, 0] - ax, centres[:, 1] - ay) - radii
    return np.flatnonzero(gap <= reach)


def rings_of(region: BaseGeometry, offset: Point = (0.0, 0.0)) -> tuple[Ring, ...]:
    """Exterior rings (counter-clockwise, not closed) of a region's polygons, shifted.

    Every shadow reaches beyond the sector's arc, so a visible region has no holes.
    """
    out: list[Ring] = []
    for poly in shapely.get_parts(region):
        if not isinstance(poly, Polygon) or poly.is_empty or poly.area <= 1e-12:
            continue
        ring = shapely.orient_polygons(poly).exterior.coords[:-1]
        out.append(tuple((x + offset[0], y + offset[1]) for x, y in ring))
    return tuple(out)


def visible_outline(visible: BaseGeometry, footprints: Sequence[ArrayLike]
                    ) -> tuple[np.ndarray, np.ndarray]:
    """(visible length, perimeter) of each footprint's outline; the region is buffered by
    1e-6 m because an occluder's facing edges lie on the border of its own shadow."""
    n = len(footprints)
    if n == 0:
        return np.zeros(0), np.zeros(0)
    # Footprints differ in vertex count (boxes 4, walls any): one flat array with indices.
    arrays = [np.asarray(f, dtype=float) for f in footprints]
    indices = np.repeat(np.arange(n), [len(a) for a in arrays])
    # (With indices, an array of rings: the stubs allow one ring too.)
    lines = cast(np.ndarray, shapely.linearrings(np.concatenate(arrays), indices=indices))
    perimeters = shapely.length(lines)
    out = np.zeros(n)
    if visible.is_empty:
        return out, perimeters
    near = shapely.dwithin(lines, visible, EDGE_BUFFER)
    if near.any():  # buffering costs more than the test: only when something is near
        grown = visible.buffer(EDGE_BUFFER, quad_segs=1)
        out[near] = shapely.length(shapely.intersection(lines[near], grown))
    return out, perimeters


def seen(visible: BaseGeometry, footprints: Sequence[ArrayLike], detect_fraction: float
         ) -> np.ndarray:
    """Which footprints are seen: `detect_fraction` of the outline, or 0.15 m of it."""
    lengths, perimeters = visible_outline(visible, footprints)
    need = np.minimum(detect_fraction * perimeters, MIN_VISIBLE_OUTLINE)
    return lengths >= need - 1e-12


def detect(
    visible: BaseGeometry,
    obstacles: Sequence[ArrayLike],
    detect_fraction: float,
    rng: np.random.Generator,
    noise: float,
    offset: Point = (0.0, 0.0),
) -> tuple[Detection, ...]:
    """Detections of the obstacles (true footprints, world frame) seen in `visible`.

    Sec. IV assumes the sensor measures an obstacle's shape: a detection reports the whole
    footprint, translated by a fresh Gaussian error (std `noise`) per detection, plus
    `offset` (the observer's odometry error: a measurement relative to the robot lands in
    its odometry frame). Order follows `obstacles`; no draw is made when `noise` is 0.
    """
    return detections(obstacles, seen(visible, obstacles, detect_fraction), rng, noise, offset)


def detections(
    obstacles: Sequence[ArrayLike],
    mask: np.ndarray,
    rng: np.random.Generator,
    noise: float,
    offset: Point = (0.0, 0.0),
    cuts: Sequence[tuple[tuple[Point, Point], ...]] | None = None,
) -> tuple[Detection, ...]:
    """The detections of the obstacles selected by `mask` (see `detect`). `cuts` (per
    obstacle) marks the measured outline as cut off there; the same error shifts both."""
    k = int(mask.sum())
    if k == 0:
        return ()
    shifts = np.tile(np.asarray(offset, dtype=float), (k, 1))
    if noise > 0.0:
        shifts = shifts + rng.normal(0.0, noise, size=(k, 2))
    out = []
    for (dx, dy), i in zip(shifts, np.flatnonzero(mask).tolist(), strict=True):
        f = np.asarray(obstacles[i], dtype=float)
        ring = shapely.orient_polygons(Polygon(f)).exterior.coords[:-1]
        cut = cuts[i] if cuts is not None else ()
        out.append(Detection(
            polygon=tuple((x + dx, y + dy) for x, y in ring),
            cut=tuple(((a[0] + dx, a[1] + dy), (b[0] + dx, b[1] + dy)) for a, b in cut),
        ))
    return tuple(out)
