"""The weight coefficients w_ij of the performance index PI (Sec. III-C, eq. (1)).

The paper writes

    w_ij = C0 * C_num,i * C_config-task,i + C1 * C_config-rob,ij
    C_num = C_surp when n_freerob > N_min, C_lack otherwise

with C_config-rob = alpha x distance (Table I(f)), alpha = 1 without occlusion and 10
with it. Since PI is maximised yet the nearest robot is to be preferred, the distance
must cost; we read (docs/paper-reading.md, Sec. 3, "The sign of the distance term")

    w_ij = C0 * C_num,i * C_config-task,i - C1 * alpha_ij * d_ij.

Occlusion rule (ours; the paper says only "with occlusion"). alpha_ij = alpha_occluded
when the straight way from robot j to the target of instance i, swept by the robot's
radius, crosses an occluder (the handling object's footprint or a known obstacle):

1. The segment robot -> target is shortened by `robot_radius` at both ends. The robot's
   own disc (it may be pressed against the object it holds) and the disc it will occupy
   at the target (a grasp position touches the object's side) are contact, not
   occlusion. When the robot is within 2 radii of the target nothing can lie between.
2. An occluder counts when it comes within `robot_radius - graze` of the shortened
   segment. `graze` (default 5 cm, about the grasp reach and compliance stroke) lets a
   robot run along a side it is touching, e.g. from one grasp position to the next on
   the same side of the object, without being counted occluded.
3. An occluder that contains the target point is the thing to be reached (the box a
   displacing robot pushes): it never occludes its own instance. An occluder that
   contains the robot's position (a belief error) is ignored for that robot, as in
   `cotransport.routing.shortest_path`.
4. A sensing-only instance is not reached but looked at: its robot need not move, so
   its occlusion is the line of sight, a thin ray from the robot's centre (where the
   sensor is) to the target. A robot holding the object sees along its side but not
   through it, and so is not sent to search what the object hides from it.
5. An instance that names its takers (`TaskInstance.takers`: a search part only some
   robots can aim at from where they stand) is impossible for the others: w_ij = -inf.
   Its occlusion is not tested.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import cast

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry

from cotransport.planner.belief import RobotState
from cotransport.planner.instances import Ability, TaskInstance

LINE_OF_SIGHT = 1e-3  # m: the "radius" of a ray, rule 4
# Occluders are tested several at once while their segments are few (fewer numpy calls,
# which then cost more than the tests), one by one when many (a segment may otherwise be
# tested against several before the first that occludes it is known): up to CHUNK
# occluders and CHUNK_SEGMENTS of the fan's segments at once. Costs only; no weight changes.
CHUNK = 16
CHUNK_SEGMENTS = 4000


def c_num(C_surp: float, C_lack: float, n_free: int, n_min: int) -> float:
    """C_num of Sec. III-C: C_surp "when n_freerob > N_min", C_lack otherwise."""
    return C_surp if n_free > n_min else C_lack


def _outline(geom: BaseGeometry) -> tuple[np.ndarray, np.ndarray]:
    """The vertices (k, 2) of a geometry's boundary and its edges as index pairs (e, 2):
    polygon rings (closed), line strings (open, unless a ring), points (a vertex alone)."""
    if isinstance(geom, Polygon) and not geom.is_empty and not geom.interiors:
        xy = np.asarray(geom.exterior.coords)[:-1, :2].astype(float)  # the common case
        idx = np.arange(len(xy))
        return xy, np.stack([idx, np.roll(idx, -1)], axis=1)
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
    outline (v, e) (`_outline`), exactly. `v` may also be one outline per segment
    (segments, k, 2), all with the edges `e`: each segment's answer is the same.

    In the frame of the segment (s along it, t across), two segments that do not cross are
    closest at an endpoint of one of them, so the distance is within `reach` iff an edge
    crosses the segment, a vertex is within `reach` of it, or an end of the segment is
    within `reach` of an edge. Vertices all on one side farther than `reach` rule a
    segment out first (most candidates of the bounding-box test).
    """
    ux, uy = ux[:, None], uy[:, None]
    vx, vy = (v[:, :, 0], v[:, :, 1]) if v.ndim == 3 else (v[None, :, 0], v[None, :, 1])
    dx = vx - ax[:, None]
    dy = vy - ay[:, None]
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


def _inside(g: np.ndarray, bounds: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """(geometries, points): `shapely.contains_xy` of every geometry of `g` and point,
    tested only on the points within the geometry's bounding box (`bounds`, one row a
    geometry): no other point can be inside."""
    out = np.zeros((len(g), len(xy)), dtype=bool)
    x, y = xy[None, :, 0], xy[None, :, 1]
    k, i = np.nonzero((x >= bounds[:, 0, None]) & (x <= bounds[:, 2, None])
                      & (y >= bounds[:, 1, None]) & (y <= bounds[:, 3, None]))
    if len(k):
        out[k, i] = shapely.contains_xy(g[k], xy[i, 0], xy[i, 1])
    return out


class _Fan:
    """The segments of `occlusion_matrix` grouped by robot and, per robot, by the angle of
    their direction, so that the segments which can meet a box are found without looking
    at the others: a segment leaves its robot's centre along its direction, so it meets a
    box only if the direction lies within the angle the box subtends from that centre
    (all directions when the centre is in the box). The box is widened by `EPS` m and the
    angle by `EPS_ANGLE` rad, far above their rounding, and whole bins of angle are taken,
    so the fan returns every segment that can meet the box and some more;
    `occlusion_matrix` applies its exact tests to these alone. This replaced a
    bounding-box test of every segment against every occluder (quadratic in the team
    times the occluders)."""

    EPS = 1e-6
    EPS_ANGLE = 1e-9

    def __init__(self, robot_xy: np.ndarray, rj: np.ndarray, dx: np.ndarray,
                 dy: np.ndarray, n_bins: int) -> None:
        self.robot_xy = robot_xy
        self.n_bins = n_bins
        self.per_rad = n_bins / (2 * np.pi)
        code = rj * n_bins + self._bin(np.arctan2(dy, dx) + np.pi)
        self.order = np.argsort(code, kind="stable")
        # where each (robot, bin) starts in that order; one past the end last
        self.start = np.concatenate(
            [[0], np.cumsum(np.bincount(code, minlength=len(robot_xy) * n_bins))])

    def _bin(self, angle: np.ndarray) -> np.ndarray:
        """The bin of an angle in [0, 2 pi] (monotone: a larger angle, a bin no lower)."""
        return cast(np.ndarray,
                    np.clip(np.floor(angle * self.per_rad), 0, self.n_bins - 1).astype(np.int64))

    def towards(self, boxes: np.ndarray) -> list[np.ndarray]:
        """Per box [x0, y0, x1, y1] (rows of `boxes`), the positions in the fan's order
        (the arrays `rj`, `dx`, `dy` were given in, taken by `order`) of the segments whose
        direction from their robot points into the box, and of some more."""
        eps = self.EPS
        x0, y0 = boxes[:, 0, None] - eps, boxes[:, 1, None] - eps  # (boxes, 1)
        x1, y1 = boxes[:, 2, None] + eps, boxes[:, 3, None] + eps
        px, py = self.robot_xy[None, :, 0], self.robot_xy[None, :, 1]  # (1, robots)
        inside = (px >= x0 - eps) & (px <= x1 + eps) & (py >= y0 - eps) & (py <= y1 + eps)
        mid = np.arctan2(0.5 * (y0 + y1) - py, 0.5 * (x0 + x1) - px)
        lo = np.full(mid.shape, np.inf)
        hi = np.full(mid.shape, -np.inf)
        for cx, cy in ((x0, y0), (x1, y0), (x1, y1), (x0, y1)):
            # seen from outside a box, the box subtends less than pi around its middle
            off = np.mod(np.arctan2(cy - py, cx - px) - mid + np.pi, 2 * np.pi) - np.pi
            np.minimum(lo, off, out=lo)
            np.maximum(hi, off, out=hi)
        a = mid + lo + (np.pi - self.EPS_ANGLE)  # in the bins' frame: angle + pi
        b = mid + hi + (np.pi + self.EPS_ANGLE)
        a = np.where(inside, 0.0, a)
        b = np.where(inside, 2 * np.pi, b)
        row = np.arange(len(self.robot_xy))[None, :] * self.n_bins
        # one range per box and robot, and a second where the fan wraps past 0 or 2 pi
        first = self.start[row + self._bin(np.maximum(a, 0.0))]
        n = self.start[row + self._bin(np.minimum(b, 2 * np.pi)) + 1] - first
        under = (a < 0) & ~inside
        first2 = np.where(under, self.start[row + self._bin(a + 2 * np.pi)], self.start[row])
        last2 = np.where(under, self.start[row + self.n_bins],
                         self.start[row + self._bin(b - 2 * np.pi) + 1])
        n2 = np.where(under | ((b > 2 * np.pi) & ~inside), last2 - first2, 0)
        out = []
        for k in range(len(boxes)):
            start = np.concatenate([first[k], first2[k]])
            m = np.concatenate([n[k], n2[k]])
            keep = m > 0
            start, m = start[keep], m[keep]
            total = int(m.sum())
            out.append(np.repeat(start - np.cumsum(m) + m, m) + np.arange(total))
        return out


def occlusion_matrix(
    robot_xy: np.ndarray,
    target_xy: np.ndarray,
    occluders: Sequence[BaseGeometry],
    *,
    robot_radius: float,
    graze: float = 0.05,
    pairs: np.ndarray | None = None,
) -> np.ndarray:
    """Boolean (n_targets x n_robots): whether the robot's straight way to the target is
    occluded, by the rule in the module docstring (Table I(f): alpha "with occlusion").
    With `pairs` (bool, n_targets x n_robots) only those pairs are tested, the others
    reported not occluded; a tested pair's answer is the same as without `pairs` (each
    pair meets its own tests, whichever others are there).

    "Within `robot_radius - graze`" is the exact distance (at most that much) between the
    shortened segment and the occluder's outline or inside, computed in numpy (`_near`).
    Per occluder (largest first) only the segments not yet occluded whose bounding boxes,
    grown by that distance, overlap its bounding box are tested; the exclusions (the target
    or the robot inside the occluder) are point-in-polygon tests on the targets and robots
    within its bounding box. The segments a box can concern are found by direction from
    their robot (`_Fan`), not by testing every segment's box (that was quadratic in the
    team times the occluders); since every test a pair meets is the same, so is
    the result (tests/test_weights.py compares it bit for bit with the earlier module,
    tests/helpers/weights_reference.py). This replaced in turn a prepared-union `intersects` of
    shapely segments against the buffered occluders, which took 3-4 times as long at 128
    robots and approximated the arcs.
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
    far = d > 2.0 * robot_radius
    if pairs is not None:
        far &= np.asarray(pairs, dtype=bool).reshape(n_t, n_r)
    pair = np.flatnonzero(far)  # index into the (n_t, n_r) matrix
    if len(pair) == 0:
        return occluded
    # in the fan's order (by robot, then direction): the segments it finds for an occluder
    # are a few runs of consecutive ones, so the gathers below read memory in order
    fan = _Fan(robot_xy, pair % n_r, dx.ravel()[pair], dy.ravel()[pair],
               n_bins=max(16, n_t))
    pair = pair[fan.order]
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
    bounds = shapely.bounds(np.asarray(occ, dtype=object))
    area = (bounds[:, 2] - bounds[:, 0]) * (bounds[:, 3] - bounds[:, 1])
    fans = fan.towards(bounds + np.array([-reach, -reach, reach, reach]))
    geoms = np.asarray(occ, dtype=object)
    outlines = [_outline(g) for g in occ]
    order = list(np.argsort(-area, kind="stable"))  # big first: fewer segments left after
    while order:
        # a run of occluders with outlines of the same edges, tested at once (CHUNK)
        ks = [order.pop(0)]
        v0, e0 = outlines[ks[0]]
        n_seg = len(fans[ks[0]])
        while order and len(ks) < CHUNK and n_seg + len(fans[order[0]]) <= CHUNK_SEGMENTS \
                and outlines[order[0]][0].shape == v0.shape \
                and np.array_equal(outlines[order[0]][1], e0):
            n_seg += len(fans[order[0]])
            ks.append(order.pop(0))
        cand = np.concatenate([fans[k] for k in ks])
        which = np.repeat(np.arange(len(ks)), [len(fans[k]) for k in ks])
        keep = ~hit[cand]
        cand, which = cand[keep], which[keep]
        # The bounding-box test on the segments the fan found: the same comparisons as
        # when it ran over every segment, so the same pairs pass it.
        x0, y0, x1, y1 = bounds[ks][which].T
        keep = (lo_x[cand] <= x1) & (hi_x[cand] >= x0) & (lo_y[cand] <= y1) & (hi_y[cand] >= y0)
        cand, which = cand[keep], which[keep]
        if len(cand) == 0:
            continue
        g = geoms[ks]
        shapely.prepare(g)
        t_in = _inside(g, bounds[ks], target_xy)
        r_in = _inside(g, bounds[ks], robot_xy)
        keep = ~(t_in[which, ti[cand]] | r_in[which, rj[cand]])  # the exclusions of rule 3
        cand, which = cand[keep], which[keep]
        if len(cand) == 0:
            continue
        v = v0 if len(ks) == 1 else np.stack([outlines[k][0] for k in ks])[which]
        near = _near(ax[cand], ay[cand], ux[cand], uy[cand], length[cand], v, e0, reach)
        hit[cand[near]] = True
        rest, which = cand[~near], which[~near]
        if len(rest) and len(e0):  # no boundary within reach: occluded iff wholly inside
            hit[rest[shapely.contains_xy(g[which], ax[rest], ay[rest])]] = True
    occluded.ravel()[pair[hit]] = True
    return occluded


@dataclass(frozen=True, slots=True)
class WeightTerms:
    """The two summands of w_ij (Sec. III-C), per instance i (rows) and robot j (columns):

    - `config_task[i]` = C0 * C_num,i * C_config-task,i, the instance's part (the same
      for every robot);
    - `config_rob[i, j]` = -C1 * alpha_ij * d_ij, the robot's part (C1 * C_config-rob,ij
      with the distance as a cost: the module docstring);
    - `possible[i, j]`: False for a robot not among the instance's takers (rule 5).

    `weights()` is w_ij: their sum where possible, -inf elsewhere.
    """

    config_task: np.ndarray
    config_rob: np.ndarray
    possible: np.ndarray

    #: The trace's names of the terms (`CycleRecord.terms`, docs/symbols.md).
    NAMES = ("config_task", "config_rob")

    def weights(self) -> np.ndarray:
        """w_ij (n_instances x n_robots); -inf for an impossible pair."""
        if self.config_rob.size == 0:
            return np.zeros(self.config_rob.shape)
        # x + (-y) is x - y exactly (IEEE 754): the weights the planner always had.
        return np.where(self.possible, self.config_task[:, None] + self.config_rob, -np.inf)


def weight_terms(
    instances: Sequence[TaskInstance],
    robots: Sequence[RobotState],
    c_num: Mapping[str, float],
    occluders: Sequence[BaseGeometry],
    *,
    C0: float,  # the paper's symbols
    C1: float,
    alpha_occluded: float,
    robot_radius: float,
    graze: float = 0.05,
) -> WeightTerms:
    """The terms of w_ij of Sec. III-C for every instance i and robot j (`WeightTerms`).

    C_num,i is `c_num[instance.task]` (see `c_num()`), C_config-task,i is
    `instance.config_task`, d_ij the Euclidean distance from robot j to `instance.target`
    and alpha_ij is `alpha_occluded` when occluded (`occlusion_matrix`), else 1
    (Table I(f)).
    """
    n_i, n_r = len(instances), len(robots)
    if n_i == 0 or n_r == 0:
        return WeightTerms(np.zeros(n_i), np.zeros((n_i, n_r)), np.ones((n_i, n_r), dtype=bool))
    target_xy = np.array([inst.target for inst in instances], dtype=float).reshape(n_i, 2)
    robot_xy = np.array([r.position for r in robots], dtype=float).reshape(n_r, 2)
    task_term = C0 * np.array([c_num[inst.task] * inst.config_task for inst in instances])
    diff = target_xy[:, None, :] - robot_xy[None, :, :]
    d = np.hypot(diff[..., 0], diff[..., 1])
    looked_at = np.array([inst.ability is Ability.SENSE for inst in instances])
    # An instance only some robots can do this cycle (a search part no other robot can
    # aim at from where it stands): the others cannot take it, and are not tested.
    possible = np.ones((n_i, n_r), dtype=bool)
    limited = [i for i, inst in enumerate(instances) if inst.takers is not None]
    if limited:
        # gathered, then set at once (a warehouse's thousands of search parts)
        column = {r.id: j for j, r in enumerate(robots)}
        ii, jj = [], []
        for i in limited:
            for t in instances[i].takers or ():
                if t in column:
                    ii.append(i)
                    jj.append(column[t])
        possible[limited] = False
        possible[ii, jj] = True
    occluded = np.zeros((n_i, n_r), dtype=bool)
    for sense, radius, graze_ in ((False, robot_radius, graze), (True, LINE_OF_SIGHT, 0.0)):
        rows = looked_at == sense
        if rows.any() and possible[rows].any():
            some = {} if possible[rows].all() else {"pairs": possible[rows]}
            occluded[rows] = occlusion_matrix(robot_xy, target_xy[rows], occluders,
                                              robot_radius=radius, graze=graze_, **some)
    alpha = np.where(occluded, alpha_occluded, 1.0)
    return WeightTerms(task_term, -(C1 * alpha * d), possible)


def weight_matrix(
    instances: Sequence[TaskInstance],
    robots: Sequence[RobotState],
    c_num: Mapping[str, float],
    occluders: Sequence[BaseGeometry],
    *,
    C0: float,  # the paper's symbols
    C1: float,
    alpha_occluded: float,
    robot_radius: float,
    graze: float = 0.05,
) -> np.ndarray:
    """w_ij of Sec. III-C for every instance i (rows) and robot j (columns):
    w_ij = C0 * C_num,i * C_config-task,i - C1 * alpha_ij * d_ij, the sum of
    `weight_terms` (-inf for a robot not among the instance's takers)."""
    return weight_terms(instances, robots, c_num, occluders, C0=C0, C1=C1,
                        alpha_occluded=alpha_occluded, robot_radius=robot_radius,
                        graze=graze).weights()
