"""The search's limited area and who sees what in it (Sec. IV-A, Fig. 4(c)).

"From the limited area around the transport object, we take out cells whose timer shows
time exceeding a threshold [gray cells in Fig. 4(c)]": `limited_area` gives the cells of
one cycle's area as compact arrays (steps 1-2 of `cotransport.planner.tasks.search`),
with the edges that can block a line of sight (the object, the known obstacles, the
robots' bodies). "Adjusted to robots' searchable area": `who_sees` tells which free robot
sees which of those cells from where it stands, leaving out the cells a shot of that
robot from there turned to and did not see (the caller's memory of failed shots).

Numpy on the `TimerGrid` arrays, once per cycle; no task state.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, cast

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.polygon import orient

from cotransport.driver import Point
from cotransport.geometry import geometries_near, rect_ring
from cotransport.planner.belief import Belief, RobotState
from cotransport.planner.cache import PlanCache
from cotransport.planner.shots import crossed, grown_outline, segment_distance

# Cell centres this close to the truck's edge count as under it (metres): a grid line can
# run exactly along its side.
EDGE_TOL = 1e-6

# The look-ahead also covers the disc where the object will be after this many moves: the
# strip that a move brings into the limited area is searched before it gets there.
AHEAD_CYCLES = 3

# Occluders are grown by this much (metres) for the line-of-sight test, so that a line
# grazing a corner counts as blocked, as it would be for a sensor with any pose error.
GRAZE = 0.01


@dataclass(slots=True)
class Area:
    """The limited area of one cycle, as compact arrays over its cells, and the edges
    that can block a line of sight (the object, known obstacles, robots' bodies)."""

    key: tuple[Any, ...]
    flat: np.ndarray  # flat indices into the timer grid
    x: np.ndarray
    y: np.ndarray
    age: np.ndarray
    bearing: np.ndarray  # degrees in [0, 360) from the object centre
    gray: np.ndarray  # gray cells of the limited area (the disc; never `ahead`)
    ahead: np.ndarray  # cells outside the disc that it will cover after the next moves
    e0: np.ndarray  # (m, 2) edge starts
    e1: np.ndarray  # (m, 2) edge ends
    edge_robot: np.ndarray  # (m,) index into robot_ids of the body an edge belongs to, or -1
    edge_obstacle: np.ndarray  # (m,) index into obstacles, or -1
    robot_ids: list[str]
    obstacles: list[Polygon]
    sight_key: tuple[Any, ...] | None = None
    sight: np.ndarray | None = None  # robots x cells: which free robot sees which cell


class ObstacleUnion:
    """The union of the known obstacles near the area, kept while they do not change."""

    def __init__(self) -> None:
        self._of: tuple[Polygon, ...] = ()
        self._geom: Any = None

    def __call__(self, obstacles: list[Polygon]) -> Any:
        same = len(obstacles) == len(self._of) and all(
            p is q for p, q in zip(obstacles, self._of, strict=True))
        if not same:  # holding the polygons keeps their identities from being reused
            self._of, self._geom = tuple(obstacles), shapely.union_all(obstacles)
            shapely.prepare(self._geom)
        return self._geom


def under_object(belief: Belief, x: np.ndarray, y: np.ndarray, tol: float) -> np.ndarray:
    """Whether points lie on or under the object's footprint (in its body frame)."""
    ox, oy, th = belief.object_pose
    c, s = math.cos(th), math.sin(th)
    dx, dy = x - ox, y - oy
    half_l, half_w = belief.object_size[0] / 2 + tol, belief.object_size[1] / 2 + tol
    return cast(np.ndarray,
                (np.abs(c * dx + s * dy) <= half_l) & (np.abs(-s * dx + c * dy) <= half_w))


def ahead_centre(belief: Belief, speed: float, cycle_s: float) -> Point:
    """Where the object's centre will be after `AHEAD_CYCLES` moves along its path at
    `speed` (its centre now when it has no path): the look-ahead's disc is centred there."""
    here = belief.object_position
    left = AHEAD_CYCLES * speed * cycle_s
    for nxt in belief.subgoals:
        d = math.dist(here, nxt)
        if d >= left:
            f = left / d if d > 0 else 0.0
            return (here[0] + f * (nxt[0] - here[0]), here[1] + f * (nxt[1] - here[1]))
        left -= d
        here = nxt
    return here


def limited_area(belief: Belief, key: tuple[Any, ...], *, r_s: float, radius: float,
                 reach: float, t_old: float, object_tol: float, ahead: Point,
                 union: ObstacleUnion) -> Area:
    """Steps 1-2 of the search (`cotransport.planner.tasks.search`): the cells of the
    disc of radius `r_s` round the object and of the disc round `ahead` (the look-ahead's,
    `ahead_centre`), inside the workspace, not under the object (to `object_tol`), in a
    known obstacle or under a robot (of `radius`); gray when older than `t_old` (in the
    first disc only). With the edges that can hide a cell from a robot within `reach`.
    `key` is kept with it (`Area.key`), so the caller can keep it for a cycle."""
    timer = belief.timer
    ox, oy = belief.object_position
    cell = timer.cell
    rr = radius
    fx, fy = ahead
    i0 = max(0, math.floor((min(ox, fx) - r_s) / cell))
    i1 = max(i0, min(timer.nx, math.floor((max(ox, fx) + r_s) / cell) + 1))
    j0 = max(0, math.floor((min(oy, fy) - r_s) / cell))
    j1 = max(j0, min(timer.ny, math.floor((max(oy, fy) + r_s) / cell) + 1))
    cx = timer.cx[i0:i1, j0:j1].ravel()
    cy = timer.cy[i0:i1, j0:j1].ravel()
    flat = (np.arange(i0, i1)[:, None] * timer.ny + np.arange(j0, j1)[None, :]).ravel()
    w, h = belief.world_size
    disc = (cx - ox) ** 2 + (cy - oy) ** 2 <= r_s * r_s
    ahead = ~disc & ((cx - fx) ** 2 + (cy - fy) ** 2 <= r_s * r_s)
    # Centres on the workspace's edge are never inside a (clipped) sector: out.
    keep = (disc | ahead) & (cx < w - EDGE_TOL) & (cy < h - EDGE_TOL)
    # The believed pose may be off by the hands' compliance: cells that close to the
    # truck's edge may lie under it, and no shot would ever see them.
    keep &= ~under_object(belief, cx, cy, object_tol)
    mine = belief.claims(cx, cy)  # several objects: the cells nearest this one
    if mine is not None:
        keep &= mine
    # Only what lies near the area can cover a cell of it or hide one from a robot
    # that can see it: the rest of the floor is left out here, before any work per
    # obstacle or robot (built from every one, each object's area cost the whole
    # warehouse). `sight` keeps the edges within 2 x reach of the area's
    # box; these are all of them, so the same robots see the same cells.
    box = (cx.min(), cy.min(), cx.max(), cy.max()) if len(cx) else (ox, oy, ox, oy)
    every = belief.obstacles.polygons()
    if every and keep.any():
        # The known-obstacle mask, once per cycle, for the whole area at once.
        covering = [every[k] for k in geometries_near(every, box, 1e-9)]
        if covering:
            keep &= ~shapely.intersects_xy(union(covering), cx, cy)
    pad = 2 * (reach * (1.0 + 1e-9) + 1e-9) + GRAZE + 1e-9
    obstacles = [every[k] for k in geometries_near(every, box, pad)]
    team = list(belief.robots.values())
    pos = belief.cache.positions(team)
    if team and len(cx):
        # Only a robot within its radius of a cell stands on it: those near the area.
        r = rr * (1.0 + 1e-9) + 1e-9
        on = pos[(pos[:, 0] >= cx.min() - r) & (pos[:, 0] <= cx.max() + r)
                 & (pos[:, 1] >= cy.min() - r) & (pos[:, 1] <= cy.max() + r)]
        d2 = (cx[:, None] - on[None, :, 0]) ** 2 + (cy[:, None] - on[None, :, 1]) ** 2
        keep &= (d2 > rr * rr).all(axis=1)
    flat, cx, cy, ahead = flat[keep], cx[keep], cy[keep], ahead[keep]
    age = timer.age.ravel()[flat]

    # What can block a line of sight, as one stack of edges.
    size = (belief.object_size[0] + 2 * GRAZE, belief.object_size[1] + 2 * GRAZE)
    outlines = [np.array(rect_ring(belief.object_pose, size))]
    owners: list[tuple[int, int]] = [(-1, -1)]
    for k, poly in enumerate(obstacles):
        ccw = orient(poly, 1.0)
        outlines.append(grown_outline(np.asarray(ccw.exterior.coords)[:-1], GRAZE))
        owners.append((-1, k))
    octagon = np.array([(math.cos(k * math.pi / 4), math.sin(k * math.pi / 4))
                        for k in range(8)]) * ((rr + GRAZE) / math.cos(math.pi / 8))
    grown = (rr + GRAZE) / math.cos(math.pi / 8)
    close = ((pos[:, 0] >= box[0] - pad - grown) & (pos[:, 0] <= box[2] + pad + grown)
             & (pos[:, 1] >= box[1] - pad - grown) & (pos[:, 1] <= box[3] + pad + grown))
    robots = [r for r, c in zip(team, close.tolist(), strict=True) if c]
    pos = pos[close]
    # The robots' octagons at once (the same sums as one robot at a time).
    e0 = np.vstack([*outlines, (octagon[None] + pos[:, None]).reshape(-1, 2)])
    e1 = np.vstack([*(np.concatenate((o[1:], o[:1])) for o in outlines),
                    (np.roll(octagon, -1, axis=0)[None] + pos[:, None]).reshape(-1, 2)])
    owners += [(k, -1) for k in range(len(robots))]
    counts = [len(o) for o in outlines] + [len(octagon)] * len(robots)
    return Area(
        key=key, flat=flat, x=cx, y=cy,
        age=age, bearing=np.mod(np.degrees(np.arctan2(cy - oy, cx - ox)), 360.0),
        gray=(age > t_old) & ~ahead, ahead=ahead, e0=e0, e1=e1,
        edge_robot=np.repeat([o[0] for o in owners], counts),
        edge_obstacle=np.repeat([o[1] for o in owners], counts),
        robot_ids=[r.id for r in robots], obstacles=obstacles)


def who_sees(cache: PlanCache, a: Area, free: Sequence[RobotState], *, reach: float,
             radius: float, cell: float, tried: Mapping[int, Mapping[str, Point]],
             tried_version: int) -> np.ndarray:
    """Fig. 4(c), "Adjusted to robots' searchable area": which free robot sees which
    cell of the area from where it stands (bool, robots x cells): within
    `sensor.range`, and no edge of the object, of a known obstacle or of another
    robot's body crosses the line of sight.

    A robot does not count as seeing a cell that its last shot turned to it could not
    see, as long as it stands where it stood then (within half a cell): the line of
    sight is blocked by something the map does not know yet (or the shot's pose was
    off), and the same shot from the same place would fail again. `cache` is the run's
    (`Belief.cache`): the robots' positions, and whether a pose was set since.
    """
    # The same robots (the same objects: tuples compare by identity first) and no
    # pose set since (the run's cache says): the same sight, without reading every
    # robot's pose per call.
    key = (tuple(free), cache, cache.poses, tried_version)
    if a.sight is not None and a.sight_key == key:
        return a.sight
    rr = radius
    half_cell2 = (cell / 2) ** 2
    sight = np.zeros((len(free), a.x.size), dtype=bool)
    robot_xy = cache.positions(free)
    body_xy = a.e0[a.edge_robot >= 0].reshape(-1, 8, 2).mean(axis=1)  # robot centres
    # Only robots within `reach` of the area's bounding box can see a cell of it, and
    # only edges within 2 x reach of that box can come within reach of such a robot
    # (what the loop below tests): the rest of the team and the floor are left out
    # before the loop, which made every object's area cost the whole team's edges.
    # The same robots see the same cells through the same edges.
    if len(a.x):
        bx0, by0, bx1, by1 = a.x.min(), a.y.min(), a.x.max(), a.y.max()
    else:
        bx0 = by0 = bx1 = by1 = 0.0
    pad = reach * (1.0 + 1e-9) + 1e-9
    near = np.flatnonzero((robot_xy[:, 0] >= bx0 - pad) & (robot_xy[:, 0] <= bx1 + pad)
                          & (robot_xy[:, 1] >= by0 - pad) & (robot_xy[:, 1] <= by1 + pad))
    lo, hi = np.minimum(a.e0, a.e1), np.maximum(a.e0, a.e1)
    keep = ((hi[:, 0] >= bx0 - 2 * pad) & (lo[:, 0] <= bx1 + 2 * pad)
            & (hi[:, 1] >= by0 - 2 * pad) & (lo[:, 1] <= by1 + 2 * pad))
    e0, e1 = a.e0[keep], a.e1[keep]
    edge_robot, edge_obstacle = a.edge_robot[keep], a.edge_obstacle[keep]
    d = e1 - e0
    inside = np.zeros((len(free), len(a.obstacles)), dtype=bool)
    for k, poly in enumerate(a.obstacles):
        inside[near, k] = shapely.contains_xy(poly, robot_xy[near, 0], robot_xy[near, 1])
    for k in near.tolist():
        robot = free[k]
        apex = robot_xy[k]
        d2 = (a.x - apex[0]) ** 2 + (a.y - apex[1]) ** 2
        idx = np.flatnonzero(d2 <= reach * reach)
        if idx.size == 0:
            continue
        failed = [f for f, who in tried.items() for rid, (px, py) in who.items()
                  if rid == robot.id
                  and (px - apex[0]) ** 2 + (py - apex[1]) ** 2 <= half_cell2]
        if failed:
            idx = idx[~np.isin(a.flat[idx], failed)]
        # Not its own body, nor one it overlaps, nor an obstacle it stands in (a box
        # it is pushing, as measured): those hide nothing from where it stands. Nor
        # an edge out of range: it cannot cross a line of sight shorter than that.
        skip_robot = np.append(np.hypot(*(body_xy - apex).T) < rr, False)
        skip_obstacle = np.append(inside[k], False)
        use = ~skip_robot[edge_robot] & ~skip_obstacle[edge_obstacle]
        use &= segment_distance(apex, e0, e1) <= reach
        # A sight line enters a body through an edge that faces the apex (outlines
        # run anticlockwise): the edges facing away need no test.
        use &= d[:, 0] * (apex[1] - e0[:, 1]) - d[:, 1] * (apex[0] - e0[:, 0]) < 0
        if idx.size and use.any():
            idx = idx[~crossed(apex, a.x[idx], a.y[idx], e0[use], e1[use])]
        sight[k, idx] = True
    a.sight_key, a.sight = key, sight
    return sight
