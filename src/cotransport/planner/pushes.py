"""Where one box is pushed: the push geometry of the displace task (Sec. IV-B, Fig. 5).

"A robot first approaches a removable object, and then displaces it vertically to the
path of the handling object ... If there are several removable obstacles, the removing
path is adjusted so that the final destinations do not overlap with each other (Fig. 5)."

`PushSearch` plans one box's push: perpendicular to the path leg nearest the box, far
enough to clear what the formation sweeps, off the destinations of the other boxes being
pushed, the box and its pusher sweeping only free space; failing that oblique pushes,
chain pushes (the box shoves others ahead of it), a wait for the boxes in the way
(`Boxed`), a push ahead along the path to where a push aside clears it, a longer push,
and last a push as far aside as there is room. `first_push` is the search's inner test,
over many candidates at once. `back_off_point` is where the formation may back off to so
that a box found against it can be pushed.

Pure geometry on the belief and on what the caller passes in (the pushes being made,
the directions in which pushes of the box stalled, whether a wait is hopeless): the
displace task (`cotransport.planner.tasks.displace`) keeps that state per box. Push
sequences planned together, for boxes that block one another, are `rearrange`'s.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import cast

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from cotransport.driver import Point
from cotransport.geometry import (
    crosses,
    distance,
    geometries_near,
    path_swept_area,
    swept_area,
    translate,
    translated,
)
from cotransport.planner.belief import Belief, KnownObstacle, RobotState, TimerGrid
from cotransport.planner.handling import ROUTE_MARGIN
from cotransport.planner.rearrange import (
    GAP,
    SLIDE,
    Blocked,
    Push,
    plan_pushes,
    project,
    push_sweep,
    pusher_start,
)
from cotransport.routing import shortest_path

BACK_OFF = 0.3  # m the robot steps back from a box it has pushed into place
PUSH_MARGIN = 0.1  # m a box is pushed beyond the clearance the template asks for
ASIDE_MIN = 0.3  # m: the least a box is pushed aside when no push clears the path
ASIDE_GAIN = 2.0 / 3.0  # ... and what may stay of its overlap with the path, at most
COS_30 = math.cos(math.radians(30.0))
#: How far (m) a box may be pushed along the path, ahead of the formation, to where a
#: push aside clears the path (a box in a corridor between walls).
FORWARD_MAX = 3.0
FORWARD_STEP = 0.3
#: The longest oblique push (m) tried first; pushes up to `FAR_PUSH` only when no shorter
#: push clears the path, not even once other boxes have moved (a box in a pocket whose
#: only way out is a long one, past the goal).
NEAR_PUSH = 2.0
FAR_PUSH = 4.0
#: How many push lengths `clearing_distance` tests at once.
CLEARING_BATCH = 8
#: `first_push` tries each push this many times, 0.1 m longer each time.
PUSH_STEPS = 12
#: What `push_reach` adds to its bound, far above any rounding.
REACH_SLACK = 0.5


@dataclass(frozen=True, slots=True)
class PushPlan:
    """Where one box goes: along the unit normal `n` to the path, by `length` metres."""

    n: Point
    length: float
    destination: Polygon
    #: No push clears the path: the box goes as far aside as there is room, and is then
    #: gone round (reclassed unremovable where it stands).
    aside: bool = False
    #: Along the path to where a push aside will clear it (`PushSearch.forward`): the
    #: box stays in the way and is offered again from there.
    staged: bool = False
    #: Where the box stood when its pusher set out (kept by the displace task).
    origin: Point | None = None


@dataclass(frozen=True, slots=True)
class Boxed:
    """Every push of a box is blocked by other boxes, for now: `push` would do with them
    gone, and `sweep` is what it needs clear (the box's sweep and its pusher's)."""

    push: PushPlan
    sweep: BaseGeometry


@dataclass(frozen=True, slots=True)
class Lane:
    """What a push must clear: the handling path (the formation along the subgoals) or,
    for a box in the way of another box's push, that push (the box and its pusher)."""

    waypoints: tuple[Point, ...]
    footprint: Callable[[Point], BaseGeometry]  # what moves along it, standing at a point
    area: BaseGeometry  # what it sweeps


@dataclass(frozen=True, slots=True)
class PusherWay:
    """A pusher's way for a push: where it stands behind the box (touching), where the
    push ends, the step back after it, and whether a robot `at` a given place is on the
    push line already (at or past the contact point)."""

    behind: Point
    end: Point
    back: Point
    in_contact: bool


def push_clearance(clearance: float, position_noise: float) -> float:
    """How far clear of what it must clear a box is pushed: the template's clearance and
    a margin, so that it is out of the way for certain (at least two standard deviations
    of the sensor's position noise: a noisy sighting of the displaced box does not put it
    back in the way)."""
    margin = max(PUSH_MARGIN, 2.0 * float(position_noise))
    return clearance + margin


def path_lane(belief: Belief) -> Lane:
    """The handling path: the formation along the subgoal list."""
    return Lane((belief.object_position, *belief.subgoals),
                lambda at: belief.formation_footprint(at=at), belief.path_sweep())


def push_lane(ob: KnownObstacle, wait: Boxed, radius: float) -> Lane:
    """The push `ob` waits for as a lane: the box and its pusher along it."""
    c = ob.centre
    push = wait.push
    body = shapely.union_all([ob.polygon, shapely.Point(pusher_start(ob.polygon, push.n, radius))
                              .buffer(radius, quad_segs=4)])

    def at(p: Point) -> BaseGeometry:
        return translate(body, p[0] - c[0], p[1] - c[1])

    # (A centroid's coordinates: its x, y.)
    return Lane((c, cast(Point, push.destination.centroid.coords[0])), at, wait.sweep)


def plan_sweep(box: Polygon, push: PushPlan, radius: float) -> BaseGeometry:
    """What a push of `box` sweeps: the box to its destination, and its pusher from
    behind the box to where the push ends (what `first_push` checks)."""
    return push_sweep(box, push.n, push.length, radius,
                      to=cast(Point, push.destination.centroid.coords[0]))  # (its x, y)


def pusher_way(box: Polygon, push: PushPlan, radius: float, at: Point) -> PusherWay:
    """The pusher's way for `push` of `box` (see `PusherWay`), for a robot at `at`."""
    n = push.n
    cc = box.centroid
    c = (float(cc.x), float(cc.y))
    b_lo, _ = project(box, c, n)
    # Contact point behind the box, on the line through its centre along n.
    behind = pusher_start(box, n, radius)
    d_cd = distance(push.destination.centroid.coords[0], c)
    remaining = max(0.0, d_cd)
    end = (behind[0] + n[0] * remaining, behind[1] + n[1] * remaining)
    # Step back after the push, so the last shot of the cycle sees the whole face
    # of the box where it now stands (the sector is narrow next to the sensor).
    back = (end[0] - n[0] * BACK_OFF, end[1] - n[1] * BACK_OFF)
    rel = (at[0] - c[0], at[1] - c[1])
    along_n = rel[0] * n[0] + rel[1] * n[1]
    lateral = abs(rel[0] * -n[1] + rel[1] * n[0])
    # On the push line at or past the contact point: keep pushing. (Past it is
    # normal: the box ahead has moved since it was last seen.)
    in_contact = (lateral < 0.12
                  and along_n >= b_lo - radius - 0.03 - 0.1
                  and along_n < b_lo - radius - 0.03 + remaining)
    return PusherWay(behind, end, back, in_contact)


@dataclass(frozen=True, slots=True)
class PusherPath:
    """A pusher's command path for a push (`pusher_path`): empty when it knows no way to
    the box but through the truck (`no_way`); `in_contact` when it stands on the push
    line already."""

    path: list[Point]
    in_contact: bool
    no_way: bool


def pusher_path(belief: Belief, robot: RobotState, ob: KnownObstacle, push: PushPlan,
                radius: float) -> PusherPath:
    """The pusher's path: to the contact point behind the box (round the object, the
    known obstacles and the robots near it), along the push to its end, and a step back."""
    w, h = belief.world_size
    way = pusher_way(ob.polygon, push, radius, robot.position)
    behind, end, back = way.behind, way.end, way.back
    if way.in_contact:
        return PusherPath([end, back], True, False)
    robots = belief.robot_discs(radius, 2, but=robot.id, near=robot.position)
    obstacles = [belief.object_footprint(), *belief.obstacles.polygons(), *robots]
    route = shortest_path(robot.position, behind, obstacles,
                          clearance=radius + 0.03, bounds=(0.0, 0.0, w, h),
                          cache=belief.cache.geometry)
    path = [*route[1:], end, back]
    # No way to the box but through the truck: wait where it stands (the progress
    # monitor bounds the wait); it would shove the truck along.
    if crosses([robot.position, *path], belief.object_footprint()):
        return PusherPath([], False, True)
    return PusherPath(path, False, False)


def clearing_distance(box: Polygon, axis: Point, area: BaseGeometry, clearance: float,
                      longest: float = NEAR_PUSH, shortest: float = 0.0) -> float | None:
    """How far `box` must be pushed along `axis` to stand `clearance` clear of `area`
    (to 5 cm), or None if no push longer than `shortest` and up to `longest` metres
    does it.

    The lengths are tried `CLEARING_BATCH` at a time with shapely's vectorised distance
    (`translated`: the push search asks this of a dozen axes for every push plan)."""
    ks = list(range(round(shortest / 0.05) + 1, round(longest / 0.05) + 1))
    for at in range(0, len(ks), CLEARING_BATCH):
        ds = [0.05 * k for k in ks[at:at + CLEARING_BATCH]]
        moved = translated(box, [(axis[0] * d, axis[1] * d) for d in ds])
        far = shapely.distance(moved, area) >= clearance
        if far.any():
            return ds[int(np.argmax(far))]
    return None


def push_reach(box: Polygon, lengths: Sequence[float], radius: float
               ) -> tuple[tuple[float, float, float, float], float]:
    """`box`'s bounds and a pad (`geometries_near`) within which lies all that the push
    search (`PushSearch.plan`) tests for it: the box moved by up to the longest push it
    may try (`lengths`, the far, staged and aside pushes' bounds, and 0.1 m for each
    further step of `first_push`), and its pusher from behind it (a robot's diameter and
    the gap beyond where the box ends on the axis through its centroid, which lies within
    the box's diagonal of its bounds)."""
    x0, y0, x1, y1 = box.bounds
    longest = max([FAR_PUSH, FORWARD_MAX, ASIDE_MIN, *lengths]) + 0.1 * PUSH_STEPS
    pad = longest + 2.0 * (radius + GAP) + math.hypot(x1 - x0, y1 - y0) + REACH_SLACK
    return (x0, y0, x1, y1), pad


def oblique(box: Polygon, n: Point, area: BaseGeometry, clearance: float, longest: float,
            shortest: float = 0.0) -> list[tuple[Point, float]]:
    """Pushes at 30, 60 and 90 degrees either way from the normals `n` and -n, each as
    far as it must go to clear `area` (longer than `shortest`, at most `longest`),
    shortest first."""
    out = []
    for sign in (1.0, -1.0):
        for deg in (30.0, 60.0, 90.0):
            t = math.radians(deg) * sign
            for base in (n, (-n[0], -n[1])):
                axis = (base[0] * math.cos(t) - base[1] * math.sin(t),
                        base[0] * math.sin(t) + base[1] * math.cos(t))
                d = clearing_distance(box, axis, area, clearance, longest, shortest)
                if d is not None:
                    out.append((axis, d))
    out.sort(key=lambda o: o[1])
    return out


def seen_by(timer: TimerGrid) -> Callable[[BaseGeometry], bool]:
    """Whether the group has ever seen (most of) the cells under a footprint."""

    def seen(geom: BaseGeometry) -> bool:
        x0, y0, x1, y1 = geom.bounds
        i0, i1 = max(0, int(x0 / timer.cell)), min(timer.nx, int(x1 / timer.cell) + 1)
        j0, j1 = max(0, int(y0 / timer.cell)), min(timer.ny, int(y1 / timer.cell) + 1)
        if i1 <= i0 or j1 <= j0:
            return False
        inside = shapely.contains_xy(geom, timer.cx[i0:i1, j0:j1], timer.cy[i0:i1, j0:j1])
        if not inside.any():
            return True  # smaller than a cell: nothing to tell
        ages = timer.age[i0:i1, j0:j1][inside]
        return bool(np.isfinite(ages).mean() >= 0.8)

    return seen


def blocked_now(belief: Belief, ob: KnownObstacle, push: PushPlan) -> bool:
    """Whether a wall is now known where the box `ob` sweeps to its push's destination."""
    walls = [o.extent for o in belief.obstacles.known.values()
             if o.id != ob.id and not o.removable]
    if not walls:
        return False
    sweep = swept_area(ob.polygon, ob.centre,
                       cast(Point, push.destination.centroid.coords[0]))  # (its x, y)
    return any(w.intersects(sweep) for w in walls)


def first_push(box: Polygon, options: list[tuple[Point, float]], workspace: Polygon,
               taken: list[Polygon], solid: BaseGeometry, pusher_solid: BaseGeometry,
               radius: float, seen: Callable[[BaseGeometry], bool] | None = None,
               steps: int = PUSH_STEPS) -> PushPlan | None:
    """The first push, in the order of `options` tried `steps` times 0.1 m longer each
    time (all options at each length before the next), whose box stays in the
    workspace off the `taken` destinations (and, with `seen`, in seen space), whose
    pusher has room behind the box and sweeps nothing `solid`, and whose box sweeps
    into nothing `solid` past `SLIDE`.

    The candidates of a length, then of all the longer ones, are tested at once with
    shapely's vectorised calls on the same geometries (the coordinates `translate`
    gives, the buffers the geometry methods make) that a search one candidate at a
    time tests, so the first that passes is the same push (tests/test_handle_displace
    .py compares the two). A push plan in a warehouse tests a hundred thousand
    candidates in some cycles."""
    cc = box.centroid
    c = (float(cc.x), float(cc.y))
    inner = workspace.buffer(-1e-3)
    for g in (inner, solid, pusher_solid):
        shapely.prepare(g)
    behind_of: dict[Point, np.ndarray] = {}
    crowded: dict[Point, bool] = {}

    def behind(axis: Point) -> np.ndarray:
        if axis not in behind_of:
            behind_of[axis] = np.asarray(pusher_start(box, axis, radius))
            crowded[axis] = shapely.Point(behind_of[axis]).buffer(
                radius, quad_segs=4).intersects(pusher_solid)
        return behind_of[axis]

    for lo, hi in ((0, 1), (1, steps)):
        cand = [(axis, max(dist, 0.0) + 0.1 * extra)
                for extra in range(lo, hi) for axis, dist in options]
        if not cand:
            continue
        u = np.array([a for a, _ in cand], dtype=float)
        d = np.array([x for _, x in cand], dtype=float)
        dests = translated(box, u * d[:, None])
        ok = shapely.contains(workspace, dests)
        for t in taken:
            ok[ok] &= ~shapely.intersects(dests[ok], t)
        idx = np.flatnonzero(ok)
        if seen is not None:
            idx = np.array([i for i in idx if seen(dests[i])], dtype=np.int64)
        if not len(idx):
            continue
        # The pusher from behind the box to where the push ends: room for it, and
        # nothing solid on its way or where it stands.
        b = np.array([behind(cand[i][0]) for i in idx])
        end = b + u[idx] * d[idx, None]
        # (From an array of segments, an array of their buffers: the stubs allow one too.)
        pushers = cast(np.ndarray, shapely.buffer(shapely.linestrings(np.stack([b, end], axis=1)),
                                                  radius, quad_segs=4))
        room = shapely.contains(inner, pushers)
        if not room.all():  # what holds the pusher holds its inward buffer
            room[~room] = shapely.contains(
                inner, shapely.buffer(pushers[~room], -0.02, quad_segs=16))
        free = room & ~np.array([crowded[cand[i][0]] for i in idx], dtype=bool)
        free[free] = ~shapely.intersects(pushers[free], solid)
        idx = idx[free]
        if not len(idx):
            continue
        # A box may slide along what it touches: only a sweep into something, past
        # `SLIDE`, is blocked.
        to = shapely.get_coordinates(shapely.centroid(dests[idx]))
        moved = translated(box, np.stack([to[:, 0] - c[0], to[:, 1] - c[1]], axis=1))
        sweeps = shapely.convex_hull(shapely.union(box, moved))
        into = shapely.intersects(shapely.buffer(sweeps, -SLIDE, quad_segs=16,
                                                 join_style="mitre"), solid)
        if (~into).any():
            i = int(idx[np.flatnonzero(~into)[0]])
            return PushPlan(cand[i][0], cand[i][1], dests[i])
    return None


def aside(box: Polygon, opts: list[tuple[Point, float]], workspace: Polygon,
          taken: list[Polygon], solid: BaseGeometry, pusher_solid: BaseGeometry,
          radius: float, area: BaseGeometry) -> PushPlan | None:
    """No push into free space clears the path (a box in a corridor, or hemmed in by
    walls): push it as far aside as there is room, at least `ASIDE_MIN`, along the
    direction that needs the least (shoving other boxes ahead of it if need be), so
    that the route can go round it where it then stands. None when there is no room
    for even that."""
    # Aside means out of the way by much: a third less of it on the path.
    most = ASIDE_GAIN * box.intersection(area).area
    for axis, need in sorted(opts, key=lambda o: o[1]):
        dist = max(need, ASIDE_MIN)
        while dist >= ASIDE_MIN - 1e-9:
            plan = first_push(box, [(axis, dist)], workspace, taken, solid, pusher_solid,
                              radius, None, steps=1)
            if plan is not None and plan.destination.intersection(area).area <= most:
                return PushPlan(plan.n, plan.length, plan.destination, aside=True)
            dist -= 0.1
    return None


class PushSearch:
    """One box's push plan over `belief`, given what the caller keeps between cycles:
    `planned`, the destinations of the pushes being made by box id (taken: no other
    box goes there; their boxes are fixed, not shoved along), `failed`, the directions
    in which pushes of this box stalled (not tried again, within 30 degrees), and
    `hopeless(box, wait)`, whether waiting for the boxes in the way of `wait`'s push is
    waiting for nothing. `clearance` is how far clear a push takes the box
    (`push_clearance`), `radius` the robots'."""

    def __init__(self, belief: Belief, *, clearance: float, radius: float,
                 planned: Mapping[str, Polygon], failed: Sequence[Point],
                 hopeless: Callable[[KnownObstacle, Boxed], bool]) -> None:
        self.belief = belief
        self.clearance = clearance
        self.radius = radius
        self.planned = planned
        self.failed = failed
        self.hopeless = hopeless

    def plan(self, ob: KnownObstacle, shift: Point = (0.0, 0.0), forward: bool = True,
             lane: Lane | None = None) -> PushPlan | Boxed | None:
        """Push perpendicular to the path leg nearest the box, towards the nearer edge of
        the swept area, far enough to clear it; further if the destination would overlap
        another box's destination or a known obstacle (Fig. 5). The box and its pusher
        must sweep only free space (a box against a wall or another box is pushed the
        other way); `Boxed` when only other boxes are in the way of every push (boxes
        reclassed unremovable for want of a push that clears the path count as boxes
        here), None when walls are. Pushes longer than `NEAR_PUSH` (up to `FAR_PUSH`)
        come only after the staged push ahead (`forward`), before a push aside. `shift`:
        the push as it would be with the formation (object and holders) moved by that
        much. `lane`: what the push must clear, the handling path by default; for any
        other (the push of a box this one is in the way of) only the passes, no push
        ahead, longer or aside."""
        belief = self.belief
        along_path = lane is None
        lane = lane or path_lane(belief)
        waypoints = list(lane.waypoints)
        c = ob.centre
        best_leg, best_d = (waypoints[0], waypoints[-1]), float("inf")
        for a, b in itertools.pairwise(waypoints):
            d = shapely.LineString([a, b]).distance(shapely.Point(c)) if a != b else distance(a, c)
            if d < best_d:
                best_leg, best_d = (a, b), d
        a, b = best_leg
        length = distance(a, b)
        u = ((b[0] - a[0]) / length, (b[1] - a[1]) / length) if length > 1e-9 else (1.0, 0.0)
        n = (-u[1], u[0])
        footprint = lane.footprint(a)
        f_lo, f_hi = project(footprint, a, n)
        b_lo, b_hi = project(ob.polygon, a, n)
        clearance = self.clearance
        # Distance to push along +n (box's low edge past the footprint's high edge) or -n.
        options = [(n, f_hi + clearance - b_lo), ((-n[0], -n[1]), b_hi - (f_lo - clearance))]
        options.sort(key=lambda o: o[1])
        w, h = belief.world_size
        workspace = Polygon([(0, 0), (w, 0), (w, h), (0, h)])
        taken = [p for k, p in self.planned.items() if k != ob.id]
        radius = self.radius
        # The paper's push is perpendicular to the path; where walls or the workspace
        # leave no room for it (a box against a wall), oblique pushes, up to along the
        # path, each as far as it must go to clear the path's swept area.
        area = lane.area
        slanted = oblique(ob.polygon, n, area, clearance, NEAR_PUSH)
        # Only what comes within reach of the box is united below: every push tested here
        # (`first_push`, `forward`, `aside`) moves the box and its pusher within it, so
        # nothing farther can meet them, and the tests are the same (these unions took
        # every rack of a warehouse, for each push plan).
        near = push_reach(ob.polygon, [d for _, d in options + slanted], radius)
        known = [o for o in belief.obstacles.known.values() if o.id != ob.id]
        known = [known[k] for k in geometries_near(
            [o.polygon if o.removable else o.extent for o in known], *near)]
        walls = [o.extent for o in known if not o.removable]
        boxes = [o.polygon for o in known if o.removable]
        # First among everything known. Failing that, a chain push: the box may shove
        # other boxes ahead of it, but its pusher must find room behind it. Failing that,
        # if a push would do with the other boxes gone, wait for them (`Boxed`); if even
        # that fails, only walls and the workspace are in the way: no push will do (None).
        # A box another robot is pushing is not there to be shoved along: fixed too.
        pushed = [o.polygon for o in known if o.id in self.planned]
        # The holders stay with the formation; a holder bound to another instance (a box
        # of its own to push) lets go this cycle and is no part of it.
        holders = [shapely.Point(r.position[0] + shift[0], r.position[1] + shift[1])
                   .buffer(radius, quad_segs=4)
                   for r in belief.robots.values() if r.grasping is not None and r.bound is None]
        x, y = belief.object_position
        walled = shapely.union_all([*walls, *holders,
                                    belief.object_footprint(at=(x + shift[0], y + shift[1]))])
        fixed = shapely.union_all([walled, *pushed])
        everything = shapely.union_all([fixed, *boxes])
        # Boxes that are unremovable only for want of a push that cleared the path may
        # yet move out of this one's way: they are no walls to wait on.
        unpushable = belief.obstacles.unpushable
        walls_only = shapely.union_all([
            *[o.extent for o in known if not o.removable and o.id not in unpushable],
            *holders, belief.object_footprint(at=(x + shift[0], y + shift[1]))])
        # Not again the way a push already stalled (within 30 degrees).
        failed = self.failed

        def fresh(opts: list[tuple[Point, float]]) -> list[tuple[Point, float]]:
            return [o for o in opts if all(o[0][0] * f[0] + o[0][1] * f[1] < COS_30
                                           for f in failed)]

        options, slanted = fresh(options), fresh(slanted)
        # Once a push of this box has stalled (something unseen stopped it), into space
        # the group has seen first, then into any space not known to be taken.
        checks = (seen_by(belief.timer), None) if failed else (None,)
        for sweep_solid, pusher_solid, boxed in ((everything, everything, False),
                                                 (fixed, everything, False),
                                                 (walls_only, walls_only, True)):
            # The paper's perpendicular pushes first, then oblique ones.
            for opts in (options, slanted):
                for seen in checks:
                    plan = first_push(ob.polygon, opts, workspace, taken, sweep_solid,
                                      pusher_solid, radius, seen)
                    if plan is None:
                        continue
                    if not boxed:
                        return plan
                    wait = Boxed(plan, plan_sweep(ob.polygon, plan, radius))
                    if not self.hopeless(ob, wait):
                        return wait
        if not along_path:
            return None
        if forward:
            staged = self.forward(ob, u, shift, workspace, taken, fixed, everything)
            if staged is not None:
                return staged
            # Walls leave no push up to NEAR_PUSH, nor one ahead: a longer one into free
            # space, if any, before a push aside. (Not for the second push of a staged
            # one: a push ahead is worth it only if a short one then clears the path.)
            far = fresh(oblique(ob.polygon, n, area, clearance, FAR_PUSH, shortest=NEAR_PUSH))
            for seen in checks:
                plan = first_push(ob.polygon, far, workspace, taken, everything, everything,
                                  radius, seen)
                if plan is not None:
                    return plan
        return aside(ob.polygon, [*options, *slanted], workspace, taken, fixed, everything,
                     radius, area)

    def forward(self, ob: KnownObstacle, u: Point, shift: Point, workspace: Polygon,
                taken: list[Polygon], solid: BaseGeometry, pusher_solid: BaseGeometry
                ) -> PushPlan | None:
        """No push aside clears the path where the box stands (walls on both sides, as
        in a corridor): push it ahead along the path leg `u`, the shortest way (in steps
        of `FORWARD_STEP`, up to `FORWARD_MAX`) to where a push aside into free space
        will clear the path. The first push of two: the box is then offered again."""
        for k in range(1, int(FORWARD_MAX / FORWARD_STEP) + 1):
            plan = first_push(ob.polygon, [(u, FORWARD_STEP * k)], workspace, taken, solid,
                              pusher_solid, self.radius, None, steps=1)
            if plan is None:
                return None  # the box's sweep only grows: a longer push meets it too
            moved = dataclasses.replace(ob, polygon=plan.destination, _extent=None)
            then = self.plan(moved, shift, forward=False)
            if isinstance(then, PushPlan) and not then.aside:
                return PushPlan(plan.n, plan.length, plan.destination, staged=True)
        return None


def back_off_tries(here: Point, away_from: Point, ahead: Point, radius: float
                   ) -> list[tuple[float, Point]]:
    """Where the formation may back off to, as (distance, unit direction) in the order
    to try: away from `away_from` (the box, or the boxes' centre), back from `ahead`,
    between the two, then to either side of the box (the pusher then finds room beside
    the truck, when a wall or the workspace's edge is behind the formation too); by two
    robot diameters, then three."""
    def unit(v: Point) -> Point | None:
        n = math.hypot(*v)
        return (v[0] / n, v[1] / n) if n > 1e-9 else None
    away = unit((here[0] - away_from[0], here[1] - away_from[1]))
    back = unit((here[0] - ahead[0], here[1] - ahead[1]))
    both = unit((away[0] + back[0], away[1] + back[1])) if away and back else None
    sides = [(-away[1], away[0]), (away[1], -away[0])] if away else []
    return [(dist, u) for group in ((away, both, back), sides)
            for dist in (4.0 * radius, 6.0 * radius) for u in group if u is not None]


def back_off_point(belief: Belief, ob: KnownObstacle, radius: float, tolerance: float,
                   clears_from: Callable[[Point], bool]) -> Point | None:
    """Where the formation may back off to so that `ob` can be pushed out of the path
    (or ahead along it), when the formation itself stands where the pusher would (a box
    found against the truck, its far side a wall or the workspace's edge): away from the
    box, back along the way it came, or to either side of the box, by two robot
    diameters or three (`back_off_tries`), through what is known to be free, and with
    no wall on the way on from there. `clears_from(shift)`: whether a push that clears
    the path (not one aside) exists with the formation moved by `shift`. The point aims
    `tolerance` (the goal tolerance) further, as the object stops within it of a
    subgoal. None when no place will do."""
    here = belief.object_position
    ahead = belief.subgoals[0] if belief.subgoals else belief.goal
    tries = back_off_tries(here, ob.centre, ahead, radius)
    w, h = belief.world_size
    inner = Polygon([(0, 0), (w, 0), (w, h), (0, h)]).buffer(-1e-3)
    formation = belief.formation_footprint()
    tol = tolerance
    # What is tested below lies in the bounds of the formation backed off by up to
    # the longest try and of the formation at `ahead`: only what comes that near
    # is united (not every rack on a warehouse's floor).
    x0, y0, x1, y1 = formation.bounds
    back = max((d for d, _ in tries), default=0.0) + tol
    ax, ay = ahead[0] - here[0], ahead[1] - here[1]
    box = (min(x0 - back, x0 + ax), min(y0 - back, y0 + ay),
           max(x1 + back, x1 + ax), max(y1 + back, y1 + ay))
    pad = ROUTE_MARGIN + REACH_SLACK
    known = [o for o in belief.obstacles.known.values() if o.id != ob.id]
    solids = [o.polygon if o.removable else o.extent for o in known]
    solid = shapely.union_all([solids[k] for k in geometries_near(solids, box, pad)])
    shapely.prepare(solid)
    # Nor may the way on from there run into a wall: the handling path would be
    # planned anew (`HandleObject._path_blocked`) and the point lost.
    walls = [o.extent for o in known if not o.removable]
    walls = [walls[k] for k in geometries_near(walls, box, pad)]
    walls_near = shapely.union_all(walls).buffer(ROUTE_MARGIN) if walls else None
    for dist, u in tries:
        to = (here[0] + u[0] * (dist + tol), here[1] + u[1] * (dist + tol))
        sweep = swept_area(formation, here, to)
        if not inner.contains(sweep) or sweep.intersects(solid):
            continue
        if walls_near is not None:
            onward = path_swept_area(belief.formation_footprint(at=to), [to, ahead])
            new = shapely.union_all([sweep, onward]).difference(
                formation.buffer(-ROUTE_MARGIN))
            if new.intersects(walls_near):
                continue
        if clears_from((u[0] * dist, u[1] * dist)):
            return to
    return None


def plan_sequence(belief: Belief, blocked: Blocked, boxes: dict[str, Polygon],
                  clearance: float, radius: float) -> list[Push] | None:
    """`plan_pushes` on `blocked` (the formation where it stands, or where it may back
    off to) in the belief's workspace, up to `FAR_PUSH`."""
    w, h = belief.world_size
    return plan_pushes(boxes, blocked.fixed, Polygon([(0, 0), (w, 0), (w, h), (0, h)]),
                       blocked.area, clearance, radius, blocked.routable, longest=FAR_PUSH)


def sequence_retreat(belief: Belief, blocked: Blocked, boxes: dict[str, Polygon],
                     in_way: Sequence[str], clearance: float, radius: float,
                     tolerance: float) -> tuple[Point, list[Push]] | None:
    """No push sequence from where the formation stands (a box next to it may have no
    push at all: its pusher would stand inside the formation): where it may back off
    to, through what is known to be free, so that a sequence (`plan_sequence`) leaves it
    a route from there, and that sequence. The places `back_off_point` tries for one
    box, away from the boxes `in_way` and back from the goal; each aims `tolerance`
    further, as the object stops within it of a subgoal. None when no place will do."""
    assert blocked.moved is not None
    here = belief.object_position
    c = shapely.MultiPoint([boxes[o].centroid for o in in_way]).centroid
    tries = back_off_tries(here, (c.x, c.y), belief.goal, radius)
    w, h = belief.world_size
    inner = Polygon([(0, 0), (w, 0), (w, h), (0, h)]).buffer(-1e-3)
    formation = belief.formation_footprint()
    solid = shapely.union_all([o.polygon if o.removable else o.extent
                               for o in belief.obstacles.known.values()
                               if o.robot is None])
    tol = tolerance
    for dist, u in tries:
        # Plan from where it will stand.
        stand = (here[0] + u[0] * dist, here[1] + u[1] * dist)
        to = (here[0] + u[0] * (dist + tol), here[1] + u[1] * (dist + tol))
        sweep = swept_area(formation, here, to)
        if not inner.contains(sweep):
            continue
        # Only the ground it newly covers: what the formation overlaps where it
        # stands (a box found against a holder) does not stop it backing off.
        if sweep.difference(formation).intersection(solid).area > 1e-4:
            continue
        there = blocked.moved(stand)
        if there is None:
            continue
        steps = plan_sequence(belief, there, boxes, clearance, radius)
        if steps:
            return to, steps
    return None
