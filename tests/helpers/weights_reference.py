"""The weights module's occlusion test as it was before its indexed form (every segment tested
against every occluder's bounding box), kept as the reference the faster
`weights.occlusion_matrix` must equal bit for bit (tests/test_weights.py, which also puts
it into the unchanged `weights.weight_matrix`). Do not change.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry


def _outline(geom: BaseGeometry) -> tuple[np.ndarray, np.ndarray]:
    """The vertices (k, 2) of a geometry's boundary and its edges as index pairs (e, 2):
    polygon rings (closed), line strings (open, unless a ring), points (a vertex alone)."""
    verts: list[np.ndarray] = []
    edges: list[np.ndarray] = []
    n = 0
    stack = [geom]
    while stack:
        g = stack.pop()
        if g.is_empty:
            continue
        if isinstance(g, Polygon):
            chains = [(np.asarray(r.coords)[:-1, :2], True) for r in (g.exterior, *g.interiors)]
        elif isinstance(g, LineString):  # LinearRing too
            xy = np.asarray(g.coords)[:, :2]
            chains = [(xy[:-1], True)] if g.is_ring else [(xy, False)]
        elif isinstance(g, Point):
            chains = [(np.asarray(g.coords)[:, :2], False)]
        else:  # multi-part geometries and collections
            stack.extend(shapely.get_parts(g))
            continue
        for xy, closed in chains:
            k = len(xy)
            idx = np.arange(n, n + k)
            verts.append(xy.astype(float))
            if k > 1:
                edges.append(np.stack([idx, np.roll(idx, -1)] if closed
                                      else [idx[:-1], idx[1:]], axis=1))
            n += k
    v = np.concatenate(verts) if verts else np.zeros((0, 2))
    e = np.concatenate(edges) if edges else np.zeros((0, 2), dtype=np.int64)
    return v, e


def _near(ax: np.ndarray, ay: np.ndarray, ux: np.ndarray, uy: np.ndarray, length: np.ndarray,
          v: np.ndarray, e: np.ndarray, reach: float) -> np.ndarray:
    """Whether each segment a + s u (0 <= s <= length, |u| = 1) comes within `reach` of the
    outline (v, e) (`_outline`), exactly.

    In the frame of the segment (s along it, t across), two segments that do not cross are
    closest at an endpoint of one of them, so the distance is within `reach` iff an edge
    crosses the segment, a vertex is within `reach` of it, or an end of the segment is
    within `reach` of an edge. Vertices all on one side farther than `reach` rule a
    segment out first (most candidates of the bounding-box test).
    """
    ux, uy = ux[:, None], uy[:, None]
    dx = v[None, :, 0] - ax[:, None]
    dy = v[None, :, 1] - ay[:, None]
    t = dy * ux - dx * uy
    out = np.zeros(len(ax), dtype=bool)
    live = np.flatnonzero((t.min(axis=1) <= reach) & (t.max(axis=1) >= -reach))
    if len(live) == 0:
        return out
    t, ln = t[live], length[live, None]
    s = dx[live] * ux[live] + dy[live] * uy[live]
    hit = np.zeros(len(live), dtype=bool)
    if len(e):
        s1, s2, t1, t2 = s[:, e[:, 0]], s[:, e[:, 1]], t[:, e[:, 0]], t[:, e[:, 1]]
        with np.errstate(invalid="ignore", divide="ignore"):  # t1 == t2: no crossing anyway
            s_x = s1 + (s2 - s1) * (t1 / (t1 - t2))
        hit = ((t1 * t2 < 0) & (s_x >= 0) & (s_x <= ln)).any(axis=1)
    rest = np.flatnonzero(~hit)
    if len(rest):
        sr, tr = s[rest], t[rest]
        ds = sr - np.clip(sr, 0.0, ln[rest])
        hit[rest] = (ds * ds + tr * tr <= reach * reach).any(axis=1)
    rest = np.flatnonzero(~hit)
    if len(rest) and len(e):
        s1, s2, t1, t2 = s1[rest], s2[rest], t1[rest], t2[rest]
        es, et = s2 - s1, t2 - t1
        l2 = es * es + et * et
        l2 = np.where(l2 > 0, l2, 1.0)
        for end in (0.0, ln[rest]):  # the ends (0, 0) and (length, 0) against every edge
            f = np.clip(((end - s1) * es - t1 * et) / l2, 0.0, 1.0)
            px, py = s1 + f * es - end, t1 + f * et
            hit[rest] |= (px * px + py * py <= reach * reach).any(axis=1)
    out[live] = hit
    return out


def occlusion_matrix(
    robot_xy: np.ndarray,
    target_xy: np.ndarray,
    occluders: Sequence[BaseGeometry],
    *,
    robot_radius: float,
    graze: float = 0.05,
) -> np.ndarray:
    """Boolean (n_targets x n_robots): whether the robot's straight way to the target is
    occluded, by the rule in the module docstring (Table I(f): alpha "with occlusion").

    "Within `robot_radius - graze`" is the exact distance (at most that much) between the
    shortened segment and the occluder's outline or inside, computed in numpy (`_near`).
    Per occluder (largest first) only the segments not yet occluded whose bounding boxes,
    grown by that distance, overlap its bounding box are tested; the exclusions (the target
    or the robot inside the occluder) are point-in-polygon tests on the targets and robots.
    This replaced a prepared-union `intersects` of shapely segments against the buffered
    occluders, which took 3-4 times as long at 128 robots and approximated the arcs.
    """
    robot_xy = np.asarray(robot_xy, dtype=float).reshape(-1, 2)
    target_xy = np.asarray(target_xy, dtype=float).reshape(-1, 2)
    n_t, n_r = len(target_xy), len(robot_xy)
    occluded = np.zeros((n_t, n_r), dtype=bool)
    occ = [g for g in occluders if g is not None and not g.is_empty]
    if n_t == 0 or n_r == 0 or not occ:
        return occluded

    # Shortened segments a .. a + length u, only for pairs farther apart than 2 radii; flat
    # 1-D arrays over those pairs (gathers from them are the inner loop's main cost).
    dx = target_xy[:, 0, None] - robot_xy[None, :, 0]
    dy = target_xy[:, 1, None] - robot_xy[None, :, 1]
    d = np.hypot(dx, dy)
    pair = np.flatnonzero(d > 2.0 * robot_radius)  # index into the (n_t, n_r) matrix
    if len(pair) == 0:
        return occluded
    ti, rj = pair // n_r, pair % n_r
    dist = d.ravel()[pair]
    ux, uy = dx.ravel()[pair] / dist, dy.ravel()[pair] / dist
    ax, ay = robot_xy[rj, 0] + robot_radius * ux, robot_xy[rj, 1] + robot_radius * uy
    length = dist - 2.0 * robot_radius
    bx, by = ax + length * ux, ay + length * uy
    reach = max(0.0, robot_radius - graze)
    lo_x, lo_y = np.minimum(ax, bx) - reach, np.minimum(ay, by) - reach
    hi_x, hi_y = np.maximum(ax, bx) + reach, np.maximum(ay, by) + reach

    hit = np.zeros(len(pair), dtype=bool)
    box = np.empty(len(pair), dtype=bool)
    tmp = np.empty(len(pair), dtype=bool)
    bounds = shapely.bounds(np.asarray(occ, dtype=object))
    area = (bounds[:, 2] - bounds[:, 0]) * (bounds[:, 3] - bounds[:, 1])
    for k in np.argsort(-area, kind="stable"):  # big first: fewer segments left for the rest
        g = occ[k]
        x0, y0, x1, y1 = bounds[k]
        np.less_equal(lo_x, x1, out=box)  # in place: this runs over every segment
        box &= np.greater_equal(hi_x, x0, out=tmp)
        box &= np.less_equal(lo_y, y1, out=tmp)
        box &= np.greater_equal(hi_y, y0, out=tmp)
        box &= ~hit
        cand = np.flatnonzero(box)
        if len(cand) == 0:
            continue
        shapely.prepare(g)
        t_in = shapely.contains_xy(g, target_xy[:, 0], target_xy[:, 1])
        r_in = shapely.contains_xy(g, robot_xy[:, 0], robot_xy[:, 1])
        cand = cand[~(t_in[ti[cand]] | r_in[rj[cand]])]  # the exclusions of rule 3
        if len(cand) == 0:
            continue
        v, e = _outline(g)
        near = _near(ax[cand], ay[cand], ux[cand], uy[cand], length[cand], v, e, reach)
        hit[cand[near]] = True
        rest = cand[~near]
        if len(rest) and len(e):  # no boundary within reach: occluded iff wholly inside
            hit[rest[shapely.contains_xy(g, ax[rest], ay[rest])]] = True
    occluded.ravel()[pair[hit]] = True
    return occluded
