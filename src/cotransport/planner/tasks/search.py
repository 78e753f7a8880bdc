"""The "search around" task (Sec. IV-A, Fig. 4, Table I first column).

"If the working environment changes, newer information about a certain area is credible
and preferable. [...] a work area is divided into small cells and a timer is set to each
cell. [...] From the limited area around the transport object, we take out cells whose
timer shows time exceeding a threshold [gray cells in Fig. 4(c)]. The cells are divided
into several groups that can be searched by one robot in one cycle and one task instance
will be generated for each group."

The template, step by step (numpy on the `TimerGrid` arrays, once per cycle):

1. The limited area: cells whose centres lie in the disc of radius `search.R_s` around the
   object centre and inside the workspace, minus those under the object's footprint,
   inside a known obstacle, or under a robot's body. (A robot stands on those last cells:
   no sensor sees them, and left in, the cells under the holders would stay gray for as
   long as they hold and stop the object for ever.)
2. Gray cells: timer > `search.T_old` ("When the information is older than T_old").
3. Fig. 4(a), (b): "we divide the limited area around the transport object in a radial
   pattern and generate the histogram by counting the number of the included gray cells.
   [...] the histogram is converted into a sequence of 1 or 0, and the contraction and
   extraction operation is executed": bins of `search.bin_deg` of bearing from the object
   centre, a closing (dilate, then erode) on the *circular* sequence that bridges gaps of
   up to `search.closing_bins` empty bins (across 0/360 deg too). Each run of ones is a
   group; a fully gray ring is one 360-deg group.
4. Fig. 4(c), "Adjusted to robots' searchable area", in three cuts, so that each piece is
   one that "can be searched by one robot in one cycle":
   a. each group is cut into equal bearing pieces no wider than `search.max_span_deg`;
   b. a gray cell is kept only if a free robot can see it from where it stands: within
      `sensor.range`, and no edge of the object, of a known obstacle or of another robot
      crosses the line of sight. Each kept cell goes to its *viewer*, the nearest free
      robot that sees it, and a piece is cut by viewer. A cell no free robot can see can
      only be searched by moving, not by stopping: demanding it would stop the object for
      ever (e.g. the far side of the truck when both holders stand on one side). This
      also drops the cells farther than any sensor can reach;
   c. a piece is cut again, by the angle at which its viewer sees its cells, into equal
      parts no wider than `sensor.angle_deg`: one shot of the 20-degree sector turned to
      the part's centroid then covers most of it (a 45-degree piece seen from beside the
      object needs two to four shots; one would leave it "unsearched" every cycle).
   One required instance per part: target = centroid of its cells (the sensor is turned
   to it, d_ij is measured to it, Table I(f)); C_config-task = the "average timer count"
   of its cells (in cycles when `search.unit_cycles`); N_min = the number of parts.
5. Look-ahead (Table I(b), N_max = N_min + N_freerob), when `search.lookahead`: up to
   N_freerob optional instances over the area's cells that have not expired and were not
   seen in the last cycle, grouped and cut the same way, the oldest first, preferring
   the direction of travel (towards the first subgoal: ahead weighs three times behind).
   They keep idle sensors useful and never count toward N_min.

Never-seen cells (timer +inf) count as `max(t, T_old + cycle_s)` seconds old: a cell not
seen since the start is at least as old as the run, so never-seen cells rank at least as
high as any cell seen before ("searching an area that was previously checked by someone
else is different from observing an area that has never been observed", Sec. I-A.1); and
it is gray, so at least one cycle past T_old: weights are positive and finite from t = 0.

Suppressing motion (Sec. IV-C, condition 2): the object stays still in the next cycle "if
any part of the area that should be searched remains unsearched in a 'search around' task
executed in the previous cycle". `observe`, called after the next cycle's reports are
integrated, decides it: a previous required instance was left unsearched when it was not
assigned, or when more than half of its still observable cells (not now inside a known
obstacle, under the object or a robot) were not seen during the last cycle. Half, not
all: a shot that saw most of its part searched it, and the few cells it missed are gray
again next cycle as a smaller part; "all" would let a single cell nobody can see (an
unknown obstacle's shadow, an odometry error) stop the object for ever. Before the first
cycle nothing has been searched: the first cycle is "stop_unsearched" (Fig. 13 shows
stop1 from the start).

The search budget (paper-reading.md; `SearchAround.budget` computes these numbers from
the parameters; the kinematic check behind the last line is in tests/test_search.py).
With the defaults of configs/paper.yaml (R_s 1.6 m, T_old 15 s, 0.2 m cells, object
1.2 x 0.6 m moving 0.3 m a cycle, sensor 1.5 m / 20 deg):

- the limited area holds ~183 cells (the 8.0 m^2 disc minus the 0.72 m^2 object);
- one shot covers (20/360) pi 1.5^2 / 0.04 = 9.8 cells, but from a holder standing
  0.58 m from the object centre only ~4-7 of them fall inside the disc;
- a 0.3 m move brings 2 R_s 0.3 / 0.04 = 24 never-seen cells, a crescent over the leading
  180 deg: about 4-6 one-shot parts, i.e. 2-3 cycles of two robots' sensing;
- the whole area expires every T_old / cycle_s = 5 cycles: 183 / 5 = 37 cells a cycle to
  refresh, three times what two robots refresh (~12 a cycle).

So with the defaults the 2-robot group goes bankrupt: N_min stays far above 2 and the
object never moves (and the 4-robot group barely moves). Keeping the expiry demand
(area / (T_old / cycle_s)) under half of what the group can refresh needs a smaller disc
or a longer T_old; see the final report to the lead for the suggested values.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Polygon

from cotransport.driver import Point
from cotransport.planner.belief import Belief, RobotState
from cotransport.planner.instances import Ability, TaskInstance
from cotransport.planner.tasks.base import (
    Assigned,
    CommandPart,
    Generated,
    Task,
    register_task,
)

STOP_UNSEARCHED = "stop_unsearched"

# A cell reset during the last cycle has age <= cycle_s; the tolerance absorbs the float
# sum of many physics sub-step ticks.
_SEEN_TOL = 1e-6

# Cell centres this close to a footprint's edge count as under it (metres).
_EDGE_TOL = 1e-6

# Occluders are grown by this much (metres) for the line-of-sight test, so that a line
# grazing a corner counts as blocked, as it would be for a sensor with any pose error.
_GRAZE = 0.01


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


def bearing_groups(bearing_deg: np.ndarray, bin_deg: float, closing_bins: int) -> list[np.ndarray]:
    """Fig. 4(a), (b): index arrays of the points of each run of the closed histogram.

    The bin count is 360 / bin_deg rounded, so that the bins tile the circle.
    """
    b = np.mod(np.asarray(bearing_deg, dtype=float), 360.0)
    if b.size == 0:
        return []
    nbins = max(1, round(360.0 / bin_deg))
    bins = np.minimum((b * (nbins / 360.0)).astype(int), nbins - 1)
    closed = circular_closing(np.bincount(bins, minlength=nbins) > 0, closing_bins)
    groups = []
    for start, length in circular_runs(closed):
        members = np.flatnonzero(np.mod(bins - start, nbins) < length)
        if members.size:
            groups.append(members)
    return groups


def angular_split(angle_deg: np.ndarray, max_span_deg: float) -> list[np.ndarray]:
    """Cut points into equal angular parts no wider than `max_span_deg` (index arrays).

    The circle is opened at the widest empty gap between the points' angles, so a group
    that wraps past 0/360 (or a full ring) is measured along itself.
    """
    a = np.mod(np.asarray(angle_deg, dtype=float), 360.0)
    n = a.size
    if n <= 1:
        return [np.arange(n)] if n else []
    s = np.sort(a)
    gaps = np.empty(n)
    gaps[:-1] = s[1:] - s[:-1]
    gaps[-1] = s[0] + 360.0 - s[-1]
    widest = int(np.argmax(gaps))
    extent = 360.0 - float(gaps[widest])  # the points' span along the circle
    parts = max(1, math.ceil(extent / max_span_deg - 1e-9))
    if parts == 1:
        return [np.arange(n)]
    u = np.mod(a - s[(widest + 1) % n], 360.0)
    label = np.minimum((u * (parts / extent)).astype(int), parts - 1)
    order = np.argsort(label, kind="stable")
    bounds = np.searchsorted(label[order], np.arange(1, parts))
    return [idx for idx in np.split(order, bounds) if idx.size]


def bearing_pieces(bearing_deg: np.ndarray, bin_deg: float, closing_bins: int,
                   max_span_deg: float) -> list[np.ndarray]:
    """Groups of Fig. 4(b), each cut into pieces no wider than `max_span_deg`."""
    b = np.asarray(bearing_deg, dtype=float)
    return [g[p] for g in bearing_groups(b, bin_deg, closing_bins)
            for p in angular_split(b[g], max_span_deg)]


def _crossed(apex: np.ndarray, px: np.ndarray, py: np.ndarray,
             e0: np.ndarray, e1: np.ndarray) -> np.ndarray:
    """Whether the segment apex -> (px, py) properly crosses any edge e0[k] -> e1[k]."""
    ax, ay = apex
    qx, qy = px[:, None], py[:, None]

    def orient(ox, oy, bx, by, cx, cy):  # sign of the turn o -> b -> c
        return (bx - ox) * (cy - oy) - (by - oy) * (cx - ox)

    d1 = orient(ax, ay, qx, qy, e0[:, 0], e0[:, 1])
    d2 = orient(ax, ay, qx, qy, e1[:, 0], e1[:, 1])
    d3 = orient(e0[:, 0], e0[:, 1], e1[:, 0], e1[:, 1], ax, ay)
    d4 = orient(e0[:, 0], e0[:, 1], e1[:, 0], e1[:, 1], qx, qy)
    return ((d1 * d2 < 0) & (d3 * d4 < 0)).any(axis=1)


# --- per-cycle state --------------------------------------------------------------------


@dataclass(slots=True)
class _Occluder:
    owner: str | None  # the robot whose body this is, if any
    coords: np.ndarray  # (k, 2) vertices of the outline grown by _GRAZE, not closed
    polygon: Polygon | None  # for the "standing inside it" test; None for the object
    ends: np.ndarray = field(init=False)  # (k, 2): the other end of each edge

    def __post_init__(self) -> None:
        self.ends = np.roll(self.coords, -1, axis=0)


@dataclass(slots=True)
class _Area:
    """The limited area of one cycle, as compact arrays over its cells."""

    key: tuple[Any, ...]
    flat: np.ndarray  # flat indices into the timer grid
    x: np.ndarray
    y: np.ndarray
    age: np.ndarray
    bearing: np.ndarray  # degrees in [0, 360) from the object centre
    gray: np.ndarray
    occluders: list[_Occluder]
    viewers_key: tuple[Any, ...] | None = None
    viewers: np.ndarray | None = None  # per cell: index into `free` of its viewer, or -1


@dataclass(frozen=True, slots=True)
class _Piece:
    cells: np.ndarray  # indices into the _Area arrays
    target: Point
    mean_age_s: float
    bearing_deg: float
    viewer: str


def a_cell(params: Mapping[str, Any]) -> float:
    return float(params["grid.cell"])


@register_task
class SearchAround(Task):
    """Search around: sensing only, one cycle, priority `search.priority` (Table I)."""

    name = "search"
    ability = Ability.SENSE

    def __init__(self, params: Mapping[str, Any]) -> None:
        super().__init__(params)
        self._area: _Area | None = None
        self._required: list[tuple[str, np.ndarray]] = []  # last cycle's (id, flat cells)
        self._assigned: dict[str, tuple[str, Point]] = {}  # id -> (robot, its position)
        # Cells a shot was turned to and did not see: flat index -> (robot, position).
        self._tried: dict[int, tuple[str, Point]] = {}
        self._tried_version = 0
        self._generated = False
        self._unsearched = True  # nothing has been searched before the first cycle
        self.unsearched_ids: list[str] = []  # why the object stops (readable)

    @property
    def cycle_s(self) -> float:
        return float(self.params["cycle_s"])

    @property
    def t_old(self) -> float:
        """T_old in seconds (Table I, "Condition to generate")."""
        return float(self.param("T_old"))

    # --- Step 3: the template ---

    def _limited_area(self, belief: Belief) -> _Area:
        """Steps 1-2 of the module docstring, cached per cycle (the trace asks again)."""
        timer = belief.timer
        key = (id(timer), belief.cycle, belief.t, tuple(belief.object_pose))
        if self._area is not None and self._area.key == key:
            return self._area
        ox, oy = belief.object_position
        r_s, cell = float(self.param("R_s")), timer.cell
        i0 = max(0, math.floor((ox - r_s) / cell))
        i1 = max(i0, min(timer.nx, math.floor((ox + r_s) / cell) + 1))
        j0 = max(0, math.floor((oy - r_s) / cell))
        j1 = max(j0, min(timer.ny, math.floor((oy + r_s) / cell) + 1))
        ii, jj = np.mgrid[i0:i1, j0:j1]
        ii, jj = ii.ravel(), jj.ravel()
        cx, cy = timer.cx[ii, jj], timer.cy[ii, jj]
        w, h = belief.world_size
        keep = ((cx - ox) ** 2 + (cy - oy) ** 2 <= r_s * r_s) & (cx <= w) & (cy <= h)
        footprint = belief.object_footprint()
        obstacles = belief.obstacles.polygons()
        rr = float(self.params["robot.radius"])
        if keep.any():
            # A centre on an edge (a grid line along the truck's side) is under it too.
            keep &= ~shapely.intersects_xy(footprint.buffer(_EDGE_TOL), cx, cy)
            if obstacles:
                # The known-obstacle mask, once per cycle, for the whole area at once.
                under = shapely.union_all(obstacles).buffer(_EDGE_TOL)
                keep &= ~shapely.intersects_xy(under, cx, cy)
            for robot in belief.robots.values():
                rx, ry = robot.position
                keep &= (cx - rx) ** 2 + (cy - ry) ** 2 > rr * rr
        ii, jj, cx, cy = ii[keep], jj[keep], cx[keep], cy[keep]
        age = timer.age[ii, jj]

        def outline(poly: Polygon) -> np.ndarray:
            grown = poly.buffer(_GRAZE, join_style="mitre")
            return np.asarray(grown.exterior.coords)[:-1]  # type: ignore[attr-defined]

        occluders = [_Occluder(None, outline(footprint), None)]
        occluders += [_Occluder(None, outline(p), p) for p in obstacles]
        octagon = np.array([(math.cos(k * math.pi / 4), math.sin(k * math.pi / 4))
                            for k in range(8)]) * ((rr + _GRAZE) / math.cos(math.pi / 8))
        occluders += [_Occluder(r.id, octagon + np.asarray(r.position), None)
                      for r in belief.robots.values()]
        self._area = _Area(
            key=key, flat=np.ravel_multi_index((ii, jj), timer.age.shape), x=cx, y=cy,
            age=age, bearing=np.mod(np.degrees(np.arctan2(cy - oy, cx - ox)), 360.0),
            gray=age > self.t_old, occluders=occluders)
        return self._area

    def gray_cells(self, belief: Belief) -> list[Point]:
        """Centres of the gray cells of the limited area (the trace's `gray_cells`):
        "cells whose timer shows time exceeding a threshold [gray cells in Fig. 4(c)]"."""
        a = self._limited_area(belief)
        return list(zip(a.x[a.gray].tolist(), a.y[a.gray].tolist(), strict=True))

    def _viewers(self, a: _Area, free: Sequence[RobotState]) -> np.ndarray:
        """Fig. 4(c), "Adjusted to robots' searchable area": for each cell of the area, the
        nearest free robot that sees it from where it stands (index into `free`), or -1.

        A robot does not count as seeing a cell that its last shot turned to it could not
        see, as long as it stands where it stood then (within half a cell): the line of
        sight is blocked by something the map does not know yet (or the shot's pose was
        off), and the same shot from the same place would fail again.
        """
        key = (tuple((r.id, r.position) for r in free), self._tried_version)
        if a.viewers is not None and a.viewers_key == key:
            return a.viewers
        reach = float(self.params["sensor.range"])
        rr = float(self.params["robot.radius"])
        half_cell2 = (float(self.params["grid.cell"]) / 2) ** 2
        viewer = np.full(a.x.shape, -1)
        best = np.full(a.x.shape, np.inf)
        for k, robot in enumerate(free):
            apex = np.asarray(robot.position, dtype=float)
            d2 = (a.x - apex[0]) ** 2 + (a.y - apex[1]) ** 2
            idx = np.flatnonzero((d2 <= reach * reach) & (d2 < best))
            if idx.size == 0:
                continue
            failed = [f for f, (rid, (px, py)) in self._tried.items() if rid == robot.id
                      and (px - apex[0]) ** 2 + (py - apex[1]) ** 2 <= half_cell2]
            if failed:
                idx = idx[~np.isin(a.flat[idx], failed)]
            e0, e1 = [], []
            for occ in a.occluders:
                if occ.owner == robot.id:
                    continue
                c = occ.coords
                if np.hypot(*(c - apex).T).min() > reach:
                    continue  # too far to hide anything in range
                if occ.owner is not None and np.hypot(*(c.mean(axis=0) - apex)) < rr:
                    continue  # overlapping another robot's body: ignore it
                if occ.polygon is not None and shapely.contains_xy(occ.polygon, *apex):
                    continue  # standing in it (pushing a box): it hides nothing from here
                e0.append(c)
                e1.append(occ.ends)
            if e0 and idx.size:
                hidden = _crossed(apex, a.x[idx], a.y[idx], np.vstack(e0), np.vstack(e1))
                idx = idx[~hidden]
            viewer[idx] = k
            best[idx] = d2[idx]
        a.viewers_key, a.viewers = key, viewer
        return viewer

    def _pieces(self, belief: Belief, a: _Area, select: np.ndarray,
                free: Sequence[RobotState]) -> list[_Piece]:
        """Fig. 4: group the selected cells by bearing, then cut them into one-shot parts
        (by viewer, by the angle the viewer sees them at, by bearing)."""
        sel = np.flatnonzero(select)
        if sel.size == 0:
            return []
        viewer = self._viewers(a, free)
        span = float(self.param("max_span_deg"))
        shot = float(self.params["sensor.angle_deg"])
        parts: list[np.ndarray] = []
        owners: list[int] = []
        for group in bearing_groups(a.bearing[sel], float(self.param("bin_deg")),
                                    int(self.param("closing_bins"))):
            cells = sel[group]
            cells = cells[viewer[cells] >= 0]  # nobody can see the others now (4b)
            for v in np.unique(viewer[cells]).tolist():
                mine = cells[viewer[cells] == v]
                vx, vy = free[v].position
                seen_at = np.degrees(np.arctan2(a.y[mine] - vy, a.x[mine] - vx))
                for sub in angular_split(seen_at, shot):
                    part = mine[sub]
                    for piece in angular_split(a.bearing[part], span):
                        parts.append(part[piece])
                        owners.append(v)
        if not parts:
            return []
        # The pieces' statistics in one pass: sums per piece label.
        label = np.repeat(np.arange(len(parts)), [p.size for p in parts])
        cells = np.concatenate(parts)
        count = np.bincount(label)
        tx = np.bincount(label, a.x[cells]) / count
        ty = np.bincount(label, a.y[cells]) / count
        cap = max(belief.t, self.t_old + self.cycle_s)  # never seen: as old as the run
        mean_age = np.bincount(label, np.minimum(a.age[cells], cap)) / count
        ox, oy = belief.object_position
        bearing = np.mod(np.degrees(np.arctan2(ty - oy, tx - ox)), 360.0)
        out = [_Piece(p, (float(x), float(y)), float(m), float(b), free[v].id)
               for p, x, y, m, b, v in zip(parts, tx, ty, mean_age, bearing, owners,
                                           strict=True)]
        out.sort(key=lambda p: p.bearing_deg)  # readable ids: anticlockwise from +x
        return out

    def _instance(self, iid: str, piece: _Piece, required: bool, a: _Area,
                  belief: Belief) -> TaskInstance:
        unit = self.cycle_s if self.param("unit_cycles") else 1.0
        ii, jj = np.unravel_index(a.flat[piece.cells], belief.timer.age.shape)
        return TaskInstance(
            id=iid, task=self.name, ability=self.ability, priority=self.priority,
            required=required, target=piece.target,
            config_task=piece.mean_age_s / unit,  # Table I(f): "Average timer count"
            term="cycle",
            data={"cells": tuple(zip(ii.tolist(), jj.tolist(), strict=True)),
                  "bearing_deg": piece.bearing_deg, "viewer": piece.viewer},
        )

    def generate(self, belief: Belief, free: Sequence[RobotState]) -> Generated:
        """Table I, "Search around": one required instance per group of gray cells that one
        robot can search in one cycle (N_min of them), plus up to N_freerob look-ahead."""
        a = self._limited_area(belief)
        pieces = self._pieces(belief, a, a.gray, free)
        instances = [self._instance(f"s{belief.cycle}-{k}", p, True, a, belief)
                     for k, p in enumerate(pieces)]
        self._required = [(inst.id, a.flat[p.cells])
                          for inst, p in zip(instances, pieces, strict=True)]
        self._assigned = {}
        self._generated = True
        if self.param("lookahead") and free:
            instances += self._lookahead(belief, a, free)
        return Generated(instances=instances, n_min=len(pieces))

    def _lookahead(self, belief: Belief, a: _Area,
                   free: Sequence[RobotState]) -> list[TaskInstance]:
        """Table I(b)'s N_freerob extra instances: the oldest cells that have not expired
        yet and were not seen in the last cycle, preferring the direction of travel.

        Only the best-scoring cells that N_freerob shots could cover are grouped and cut,
        which keeps this cheap; ahead weighs three times behind at equal age (preferred,
        never exclusive)."""
        waiting = ~a.gray & (a.age > self.cycle_s * (1 + _SEEN_TOL))
        waiting &= self._viewers(a, free) >= 0
        if not waiting.any():
            return []
        heading = None
        if belief.subgoals:
            (ox, oy), (gx, gy) = belief.object_position, belief.subgoals[0]
            if (gx, gy) != (ox, oy):
                heading = math.degrees(math.atan2(gy - oy, gx - ox))

        def ahead(bearing_deg: np.ndarray | float) -> np.ndarray | float:
            return 1.0 if heading is None else 2.0 + np.cos(np.radians(bearing_deg - heading))

        idx = np.flatnonzero(waiting)
        budget = math.ceil(len(free) * self.budget()["shot_cells"])
        if idx.size > budget:
            score = a.age[idx] * ahead(a.bearing[idx])
            idx = idx[np.argpartition(-score, budget - 1)[:budget]]
        chosen = np.zeros_like(waiting)
        chosen[idx] = True
        pieces = self._pieces(belief, a, chosen, free)
        best = sorted(pieces, key=lambda p: p.mean_age_s * ahead(p.bearing_deg),
                      reverse=True)[: len(free)]
        best.sort(key=lambda p: p.bearing_deg)
        return [self._instance(f"s{belief.cycle}-la{k}", p, False, a, belief)
                for k, p in enumerate(best)]

    # --- Step 5: the motion planner (the sensing half only) ---

    def _remember(self, assigned: Sequence[Assigned]) -> None:
        for x in assigned:
            if x.instance.task == self.name and x.instance.required:
                self._assigned[x.instance.id] = (x.robot.id, x.robot.position)

    def plan(self, belief: Belief, assigned: Sequence[Assigned],
             moving: bool) -> dict[str, CommandPart]:
        """Turn each assigned robot's sensor to its instance's target ("the time to turn
        its head to the target position", Sec. VI-A); the acting half is another task's."""
        self._remember(assigned)
        return {x.robot.id: CommandPart(sensor_target=x.instance.target)
                for x in assigned if x.instance.task == self.name}

    # --- suppressing motion (Sec. IV-C, condition 2) ---

    def observe(self, belief: Belief) -> None:
        """After Step 2: did the previous cycle's search leave a required area unsearched?

        Yes when one of its required instances was not assigned, or when more than half
        of one's still observable cells were not seen during the last cycle.
        """
        timer = belief.timer
        age = timer.age.ravel()
        limit = self.cycle_s * (1 + _SEEN_TOL)
        stale = [f for f in self._tried if age[f] <= limit]  # seen at last: forget
        for f in stale:
            del self._tried[f]
        if not self._required:
            # Before the first cycle nothing is searched yet; later, nothing was required.
            self._unsearched = not self._generated
            self.unsearched_ids = ["start"] if self._unsearched else []
            self._tried_version += bool(stale)
            return
        xs, ys = timer.cx.ravel(), timer.cy.ravel()
        under = shapely.union_all([belief.object_footprint(), *belief.obstacles.polygons()])
        under = under.buffer(_EDGE_TOL)
        rr2 = float(self.params["robot.radius"]) ** 2
        robots = np.array([r.position for r in belief.robots.values()], dtype=float)
        left: list[str] = []
        tried = len(self._tried)
        for iid, cells in self._required:
            if iid not in self._assigned:
                left.append(iid)
                continue
            px, py = xs[cells], ys[cells]
            # Cells now known to lie under something no sensor sees through do not count.
            keep = ~shapely.intersects_xy(under, px, py)
            for rx, ry in robots.reshape(-1, 2):
                keep &= (px - rx) ** 2 + (py - ry) ** 2 > rr2
            unseen = keep & (age[cells] > limit)
            if 2 * int(unseen.sum()) > int(keep.sum()):
                left.append(iid)
                who = self._assigned[iid]
                self._tried.update(dict.fromkeys(cells[unseen].tolist(), who))
        self._tried_version += bool(stale) or len(self._tried) != tried
        self.unsearched_ids = left
        self._unsearched = bool(left)

    def stop_reason(self, belief: Belief, assigned: Sequence[Assigned]) -> str | None:
        """The paper's stop1, "stop to sense remaining unsearched area" (Fig. 13), when the
        previous cycle left a required area unsearched; None lets the object move."""
        self._remember(assigned)
        return STOP_UNSEARCHED if self._unsearched else None

    # --- the numbers of the module docstring ---

    def budget(self) -> dict[str, float]:
        """The search budget of these parameters (paper-reading.md, "The search budget"):
        cells of the limited area, cells of one full shot, never-seen cells a 0.3 m move
        (one cycle at handling speed) brings, and cells to refresh a cycle to keep the
        whole area fresher than T_old."""
        p = self.params
        cell2 = float(p["grid.cell"]) ** 2
        r_s = float(self.param("R_s"))
        length, width = (float(v) for v in p["object.size"])
        area = (math.pi * r_s**2 - length * width) / cell2
        step = float(p["robot.speed_handling"]) * self.cycle_s
        return {
            "area_cells": area,
            "shot_cells": math.radians(float(p["sensor.angle_deg"])) / 2
            * float(p["sensor.range"]) ** 2 / cell2,
            "new_cells_per_move": 2 * r_s * step / cell2,
            "refresh_cells_per_cycle": area * self.cycle_s / self.t_old,
        }
