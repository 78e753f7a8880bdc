"""The geometry of sensor shots: the search template's radial histogram, its cut of the
gray area into one-shot parts, lines of sight, and the search budget (Sec. IV-A, Fig. 4).

Pure geometry on numpy arrays: no belief, no task. `cotransport.planner.tasks.search`
builds its instances from these, and warns from the budget (`cotransport.advice`).

The search budget (paper-reading.md; `search_budget` computes the first four lines
from the parameters; tests/test_search.py runs the kinematic check behind the rest). With
configs/paper.yaml (R_s 1.6 m, T_old 90 s, 0.2 m cells, a 1.2 x 0.6 m object moving
0.3 m a cycle, sensor 1.5 m / 20 deg, two holders):

- the limited area holds ~183 cells (the 8.0 m^2 disc minus the 0.72 m^2 object);
- one shot covers (20/360) pi 1.5^2 / 0.04 = 9.8 cells, but from a holder standing
  0.58 m from the object centre only ~4-7 of them fall inside the disc;
- a 0.3 m move uncovers 2 R_s 0.3 / 0.04 = 24 cells, a crescent over the leading 180 deg;
- the whole area expires every T_old / cycle_s = 30 cycles: 183 / 30 = 6 cells a cycle to
  refresh, well under the ~12 that two sensors refresh (T_old = 15 s would need 37);
- at the start the whole disc is never-seen: 17 (holders on one side) to 28 (opposite
  sides) one-shot parts, 11-13 cycles of two sensors before the first move;
- then each move brings a crescent of new cells, partly searched beforehand by the
  look-ahead: the object moves ~26% (opposite sides) to ~47% (same side) of the cycles
  after its first move (the kinematic check, 90 cycles; 27-38% before the cover by
  shots and the look-ahead ahead). With T_old of 15-30 s the object never moves
  (bankruptcy).
"""

from __future__ import annotations

import math
from bisect import bisect_left, bisect_right
from collections.abc import Mapping, Sequence
from typing import Any, cast

import numpy as np

# --- the radial histogram (Fig. 4(a), (b)) and the cuts (Fig. 4(c)) ---------------------


def circular_closing(bits: np.ndarray, gap: int) -> np.ndarray:
    """Morphological closing of a circular 0/1 sequence: dilate, then erode.

    Fig. 4(b): "the histogram is converted into a sequence of 1 or 0, and the contraction
    and extraction operation is executed". With a flat structuring element of `gap` + 1
    bins, a run of at most `gap` zeros between ones is filled and longer runs are kept as
    they are; np.roll makes the sequence wrap around 0/360 degrees.
    """
    b = np.asarray(bits, dtype=bool)
    if gap <= 0 or b.all() or not b.any():
        return b.copy()
    dil = np.zeros_like(b)
    for s in range(gap + 1):
        dil |= np.roll(b, s)  # dil[i] = OR b[i - s]: each run grows forward by `gap`
    ero = np.ones_like(b)
    for s in range(gap + 1):
        ero &= np.roll(dil, -s)  # ero[i] = AND dil[i + s]: and shrinks back
    return ero


def circular_runs(bits: np.ndarray) -> list[tuple[int, int]]:
    """Runs of ones of a circular sequence as (start, length); a run may wrap past the end.

    A sequence of all ones is one run (0, n): a fully gray ring is a single group.
    """
    b = np.asarray(bits, dtype=bool)
    n = b.size
    if n == 0 or not b.any():
        return []
    if b.all():
        return [(0, n)]
    z = int(np.flatnonzero(~b)[0])  # scan from a zero, so that no run is cut in two
    runs: list[tuple[int, int]] = []
    start, length = -1, 0
    for k in range(1, n + 1):
        i = (z + k) % n
        if b[i]:
            if length == 0:
                start = i
            length += 1
        elif length:
            runs.append((start, length))
            length = 0
    if length:
        runs.append((start, length))
    return runs


def group_labels(bearing_deg: np.ndarray, bin_deg: float, closing_bins: int) -> np.ndarray:
    """Fig. 4(a), (b): the group (run of the closed radial histogram) of each point.

    The bin count is 360 / bin_deg rounded, so that the bins tile the circle. Closing
    never clears a bin, so every point gets a group, numbered 0, 1, ... in scan order.
    """
    b = np.mod(np.asarray(bearing_deg, dtype=float), 360.0)
    label = np.full(b.size, -1)
    if b.size == 0:
        return label
    nbins = max(1, round(360.0 / bin_deg))
    bins = np.minimum((b * (nbins / 360.0)).astype(int), nbins - 1)
    closed = circular_closing(np.bincount(bins, minlength=nbins) > 0, closing_bins)
    of_bin = np.full(nbins, -1)
    for g, (start, length) in enumerate(circular_runs(closed)):
        of_bin[np.mod(np.arange(start, start + length), nbins)] = g
    return cast(np.ndarray, of_bin[bins])


def group_members(labels: np.ndarray) -> list[np.ndarray]:
    """Index arrays of the points of each label 0, 1, ..., in label order."""
    if labels.size == 0:
        return []
    order = np.argsort(labels, kind="stable")
    return np.split(order, np.flatnonzero(np.diff(labels[order])) + 1)


def bearing_groups(bearing_deg: np.ndarray, bin_deg: float, closing_bins: int) -> list[np.ndarray]:
    """Fig. 4(a), (b): index arrays of the points of each group."""
    return group_members(group_labels(bearing_deg, bin_deg, closing_bins))


def mean_of(values: Sequence[float], idx: Sequence[int]) -> float:
    """`np.mean` of the array values[idx], bit for bit, without numpy's overhead for the
    few values a window or a part holds: numpy adds fewer than 8 values one after the
    other (its pairwise summation starts at blocks of 8), then divides by the count."""
    if len(idx) < 8:
        s = 0.0
        for j in idx:
            s += values[j]
        return s / len(idx)
    return float(np.mean(np.array([values[j] for j in idx])))


def _window(angle_deg: np.ndarray, dist: np.ndarray, width_deg: float,
            aim_tol: float) -> tuple[list[int], float, list[float]]:
    """`best_window` as (the indices of the cells the shot holds, ascending; the aim,
    degrees; `dist` as a list). Empty indices when no cell fits a window."""
    n = angle_deg.size
    d = dist.tolist()
    if n == 0:
        return [], 0.0, d
    ang = angle_deg.tolist()
    tol = np.degrees(np.arctan2(aim_tol, np.maximum(dist, 1e-9))).tolist()
    # The view is opened at its widest empty gap, so that no window wraps past it (the
    # first widest gap in the stable sort by angle; one cell: its own angle).
    if n == 1:
        base = ang[0]
    else:
        order = sorted(range(n), key=ang.__getitem__)
        s = [ang[k] for k in order]
        gaps = [s[k + 1] - s[k] for k in range(n - 1)]
        gaps.append((s[0] + 360.0) - s[-1])
        base = ang[order[(max(range(n), key=gaps.__getitem__) + 1) % n]]
    a = [(x - base) % 360.0 for x in ang]  # Python's % on floats is np.mod's
    lo = [x - t for x, t in zip(a, tol, strict=True)]
    hi = [x + t for x, t in zip(a, tol, strict=True)]
    # Candidate windows start at each cell's lower bound; window i, [lo_i, lo_i + w],
    # holds cell j iff lo_j >= lo_i - 1e-9 and hi_j <= lo_i + w + 1e-9 (the same float
    # expressions as the n x n test this replaces). As lo_j <= hi_j, those cells are
    # among the lo_j in [lo_i - 1e-9, lo_i + w + 1e-9]: a slice of the cells sorted by lo.
    by_lo = sorted(range(n), key=lo.__getitem__)
    los = [lo[j] for j in by_lo]
    most, top = 0, []
    for i in range(n):
        l0 = lo[i] - 1e-9
        l1 = lo[i] + width_deg + 1e-9
        held = [j for j in by_lo[bisect_left(los, l0):bisect_right(los, l1)] if hi[j] <= l1]
        if len(held) > most:
            most, top = len(held), [held]
        elif held and len(held) == most:
            top.append(held)
    if most == 0:  # no cell fits a window at all (all too near)
        return [], 0.0, d
    # Ties: the nearer cells on average, then the first window in cell order.
    top = [sorted(held) for held in top]
    if len(top) == 1:
        inner = top[0]
    else:
        means = [mean_of(d, held) for held in top]
        inner = top[means.index(min(means))]
    mid = (min(lo[j] for j in inner) + max(hi[j] for j in inner)) / 2
    return inner, (base + mid + 180.0) % 360.0 - 180.0, d


def best_window(angle_deg: np.ndarray, dist: np.ndarray, width_deg: float,
                aim_tol: float) -> tuple[np.ndarray, float]:
    """The shot of one robot that holds the most of the given cells, seen from it at
    `angle_deg` and `dist`: (mask of the cells it holds, the angle to aim at, degrees).

    A shot is a window of `width_deg` of the view. The robot's pose is known to `aim_tol`
    metres, so a cell d metres away must lie atan(aim_tol / d) inside the window's
    edges: a cell next to the robot cannot be aimed at (at 0.2 m, 2 cm of pose error
    turn it by 6 degrees). Ties: the nearer cells on average. The aim is the middle of
    what the window must hold.
    """
    inner, mid, _ = _window(angle_deg, dist, width_deg, aim_tol)
    mask = np.zeros(angle_deg.size, dtype=bool)
    mask[inner] = True
    return mask, mid


def shot_cover(sight: np.ndarray, angle_deg: np.ndarray, dist: np.ndarray,
               width_deg: float, aim_tol: float) -> list[tuple[int, np.ndarray]]:
    """Divide cells into parts each of which one robot sees in one shot (Fig. 4(c)).

    `sight[k, c]` says whether robot k sees cell c from where it stands, `angle_deg[k, c]`
    at which angle, `dist[k, c]` how far. A greedy set cover: each part is the
    `best_window` of one robot over the cells not yet in a part (ties: the nearer cells
    on average, then the lower robot), until every cell that some robot can aim at is in
    one; greedy cover is within a factor ln(n) + 1 of the fewest parts. Returns (robot,
    indices of its cells) per part.
    """
    left = cast(np.ndarray, sight.any(axis=0))  # (sight is 2-D: an array)
    out: list[tuple[int, np.ndarray]] = []
    # Each robot's best window is recomputed only when a part took cells it sees: the
    # others' windows over unchanged cells are the same (the cover is the plain greedy).
    cache: dict[int, tuple[tuple[int, float, int], np.ndarray]] = {}
    dirty = set(np.flatnonzero(sight.any(axis=1)).tolist())
    while left.any():
        for k in dirty:
            idx = np.flatnonzero(sight[k] & left)
            if idx.size == 0:
                cache.pop(k, None)
                continue
            inner, _, d = _window(angle_deg[k, idx], dist[k, idx], width_deg, aim_tol)
            if not inner:
                cache.pop(k, None)
                continue
            cache[k] = ((len(inner), -mean_of(d, inner), -k), idx[inner])
        if not cache:  # what is left is too near every robot that sees it
            break
        k = max(cache, key=lambda j: cache[j][0])
        cells = cache[k][1]
        left[cells] = False
        out.append((k, cells))
        dirty = set(np.flatnonzero(sight[:, cells].any(axis=1)).tolist())
    return out


def crossed(apex: np.ndarray, px: np.ndarray, py: np.ndarray,
             e0: np.ndarray, e1: np.ndarray) -> np.ndarray:
    """Whether the segment apex -> (px, py) properly crosses any edge e0[k] -> e1[k]."""
    ax, ay = float(apex[0]), float(apex[1])
    qx, qy = px[:, None], py[:, None]
    x0, y0, x1, y1 = e0[:, 0], e0[:, 1], e1[:, 0], e1[:, 1]
    d1 = (qx - ax) * (y0 - ay) - (qy - ay) * (x0 - ax)  # which side of the sight line
    d2 = (qx - ax) * (y1 - ay) - (qy - ay) * (x1 - ax)  # each edge end lies on
    d3 = (x1 - x0) * (ay - y0) - (y1 - y0) * (ax - x0)  # and which side of the edge
    d4 = (x1 - x0) * (qy - y0) - (y1 - y0) * (qx - x0)  # the apex and the cell lie on
    return cast(np.ndarray, ((d1 * d2 < 0) & (d3 * d4 < 0)).any(axis=1))


def segment_distance(p: np.ndarray, e0: np.ndarray, e1: np.ndarray) -> np.ndarray:
    """Distance from point p to each segment e0[k] -> e1[k]."""
    d = e1 - e0
    t = np.clip(((p - e0) * d).sum(axis=1) / np.maximum((d * d).sum(axis=1), 1e-18), 0.0, 1.0)
    q = e0 + t[:, None] * d - p
    return cast(np.ndarray, np.hypot(q[:, 0], q[:, 1]))


def grown_outline(coords: np.ndarray, by: float) -> np.ndarray:
    """A convex outline pushed out by about `by` (each vertex away from the centroid)."""
    d = coords - coords.mean(axis=0)
    return cast(np.ndarray,
                coords + d / np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-12)[:, None] * by)


# --- the search budget ------------------------------------------------------------------


def search_budget(params: Mapping[str, Any]) -> dict[str, float]:
    """The search budget of these parameters (paper-reading.md, "The search budget"):
    cells of the limited area, cells of one full shot, never-seen cells a 0.3 m move
    (one cycle at handling speed) brings, and cells to refresh a cycle to keep the
    whole area fresher than T_old."""
    p = params
    cycle_s = float(p["cycle_s"])
    cell2 = float(p["grid.cell"]) ** 2
    r_s = float(p["search.R_s"])
    length, width = (float(v) for v in p["object.size"])
    area = (math.pi * r_s**2 - length * width) / cell2
    step = float(p["robot.speed_handling"]) * cycle_s
    return {
        "area_cells": area,
        "shot_cells": math.radians(float(p["sensor.angle_deg"])) / 2
        * float(p["sensor.range"]) ** 2 / cell2,
        "new_cells_per_move": 2 * r_s * step / cell2,
        "refresh_cells_per_cycle": area * cycle_s / float(p["search.T_old"]),
    }


def search_refresh_s(params: Mapping[str, Any], robots: int) -> float:
    """About how long (s) `robots` robots need to see every cell of the searched disc once
    (math.inf when a shot from a grasp position cannot reach past the object's disc).

    A cell of the disc of search.R_s around the object needs searching again T_old after
    it was last seen. The estimate: the disc less the object, over what the team sees
    per cycle, each robot `sensor.shots_per_cycle` shots of the sector, clipped where it
    leaves the disc (a robot stands at a grasp position, so a shot turned outwards sees
    up to R_s minus that distance). It puts sim1 (four robots) at 30 s and sim2 (two) at
    61 s; runs there deadlock at T_old 35 s and 50 s, and reach the goal at 40 s and
    55 s (docs/decisions.md)."""
    r_s = float(params["search.R_s"])
    width, height = (float(v) for v in params["object.size"])
    disc = max(0.0, math.pi * r_s * r_s - width * height)
    stand = min(math.hypot(float(x), float(y)) for x, y in params["object.grasp_positions"])
    reach = min(float(params["sensor.range"]), r_s - stand)
    if reach <= 0 or robots <= 0:
        return math.inf
    shot = 0.5 * math.radians(float(params["sensor.angle_deg"])) * reach * reach
    per_cycle = robots * int(params["sensor.shots_per_cycle"]) * shot
    return disc / per_cycle * float(params["cycle_s"])


def search_warning(params: Mapping[str, Any], robots: int) -> str | None:
    """A warning when search.T_old is shorter than `search_refresh_s` for the team: the
    gray area regrows faster than it is searched, the object waits for it (stop1) and the
    run ends in deadlock, the "bankruptcy of the task assignment system" of Sec. I-A.2."""
    p, n = params, robots
    need = search_refresh_s(p, n)
    t_old = float(p["search.T_old"])
    if t_old >= need:
        return None
    about = "the time (a shot cannot reach past the object)" if math.isinf(need) \
        else f"the ~{need:.0f} s"
    shots = int(p["sensor.shots_per_cycle"])
    return (f"search.T_old = {t_old:g} s is shorter than {about} that {n} "
            f"robot{'s' if n != 1 else ''} need to see the disc of search.R_s = "
            f"{float(p['search.R_s']):g} m once ({'one' if shots == 1 else shots} "
            f"{float(p['sensor.angle_deg']):g}-degree "
            f"shot{'s' if shots != 1 else ''} each per {float(p['cycle_s']):g} s cycle): the "
            "gray area may regrow faster "
            "than it is searched, and the object stop for good (deadlock); see "
            "docs/decisions.md, \"T_old = 90 s\"")
