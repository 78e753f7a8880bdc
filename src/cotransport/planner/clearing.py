"""Where a robot may stand: out of the formation's way, clear of what is known.

Sec. II-A: "Continuity and consistency of the physical motion of the robot group is
basically considered and guaranteed in the motion planners." A robot whose acting ability
no instance uses this cycle (a spare robot of a team larger than the grasp positions, or
one that only searches) must not stand where the formation is going: it steps out of the
area the formation sweeps along its subgoal list, so that the object never waits for a
robot that nothing would move.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import shapely
import shapely.ops
from shapely.geometry import Point as SPoint
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from cotransport.driver import Point
from cotransport.geometry import boxes_near
from cotransport.planner.belief import Belief, RobotState
from cotransport.routing import shortest_path

#: How far (m) beyond a robot's radius it keeps from the formation's path.
MARGIN = 0.15


def formation_path(belief: Belief) -> BaseGeometry:
    """What the formation sweeps from where it is along the remaining subgoal list."""
    return belief.path_sweep()


def standing_room(belief: Belief, robot: RobotState, keep_out: BaseGeometry,
                  radius: float, within: BaseGeometry | None = None) -> BaseGeometry:
    """Where `robot`'s centre may stand: inside the workspace, clear of known obstacles,
    of the object, of `keep_out`, and of the other robots.

    With `within`, only the part of the room inside it is wanted (the caller intersects
    with it): only what blocks some of `within` is taken out, so that a robot's room
    costs what stands near it, not the whole floor (in a warehouse every robot's
    viewpoint took out every robot and every rack). The room's part inside `within` is the same
    point set either way."""
    w, h = belief.world_size
    room: BaseGeometry = shapely.box(radius, radius, w - radius, h - radius)
    disc = 2 * radius + 0.05
    if within is None:
        others = belief.robot_discs(disc, 4, but=robot.id)
        taken = [*belief.obstacles.polygons(), belief.object_footprint()]
    else:
        # A disc or a buffered obstacle that misses `within` takes nothing out of it.
        # Only those whose boxes come near `within`'s are tested (the test over every
        # robot and rack, for each robot's room, was quadratic in the team): the discs
        # whose centres lie within half `within`'s box diagonal and a disc radius of its
        # centre, the obstacles whose bounds come within the gap; the same ones pass.
        x0, y0, x1, y1 = within.bounds
        centre = (0.5 * (x0 + x1), 0.5 * (y0 + y1))
        others = belief.robot_discs(disc, 4, but=robot.id, near=centre,
                                    within=0.5 * math.hypot(x1 - x0, y1 - y0) + disc + 1e-6)
        others = [others[k] for k in np.flatnonzero(shapely.intersects(others, within))] \
            if others else others
        polys = belief.obstacles.polygons()
        gap = radius + 0.05
        taken = [*(polys[k] for k in boxes_near(belief.obstacles.polygon_bounds(),
                                                within.bounds, gap + 1e-6).tolist()),
                 belief.object_footprint()]
        taken = [taken[k] for k in np.flatnonzero(shapely.dwithin(taken, within, gap))]
    blocked = [g.buffer(radius + 0.05, quad_segs=2) for g in taken]
    if not keep_out.is_empty:
        blocked.append(keep_out.buffer(radius + MARGIN, quad_segs=4))
    return room.difference(shapely.union_all([*blocked, *others]))


def nearest_in(room: BaseGeometry, p: Point) -> Point | None:
    """The point of `room` nearest `p` (p itself when inside), a hair inside."""
    if room.is_empty:
        return None
    if room.contains(SPoint(p)):
        return p
    near = shapely.ops.nearest_points(room, SPoint(p))[0]
    # Step a little into the room, towards the interior of the part it lies on.
    part = min(shapely.get_parts(room), key=lambda g: g.distance(near))
    inner = part.buffer(-0.02)
    if not inner.is_empty:
        near = shapely.ops.nearest_points(inner, near)[0]
    return (float(near.x), float(near.y))


def route(belief: Belief, robot: RobotState, to: Point, radius: float) -> list[Point]:
    """A path for `robot` to `to` round the object, the known obstacles and the other
    robots within `robot.plan_horizon` of it (`Belief.robot_discs`)."""
    w, h = belief.world_size
    robots = belief.robot_discs(radius, 2, but=robot.id, near=robot.position)
    obstacles: Sequence[Polygon] = [belief.object_footprint(), *belief.obstacles.polygons(),
                                    *robots]
    path = shortest_path(robot.position, to, obstacles, clearance=radius + 0.02,
                         bounds=(0.0, 0.0, w, h), cache=belief.cache.geometry)
    return path[1:]


def make_way(belief: Belief, robot: RobotState, radius: float,
             area: BaseGeometry | None = None) -> list[Point] | None:
    """A path out of the formation's path for a robot standing in it, or None when it
    does not stand in it (or there is nowhere to go)."""
    area = formation_path(belief) if area is None else area
    here = SPoint(robot.position)
    if area.is_empty or here.distance(area) >= radius + MARGIN * 0.5:
        return None
    room = standing_room(belief, robot, area, radius)
    spot = nearest_in(room, robot.position)
    if spot is None or math.dist(spot, robot.position) < 1e-3:
        return None
    return route(belief, robot, spot, radius)


def viewpoint(belief: Belief, robot: RobotState, target: Point, reach: float,
              radius: float, keep_out: BaseGeometry) -> Point | None:
    """A place within `reach` of `target` with a clear line of sight to it, out of
    `keep_out` and clear of everything known, as near to the robot as possible."""
    ring = SPoint(target).buffer(reach, quad_segs=16).difference(
        SPoint(target).buffer(min(0.5, reach / 2), quad_segs=8))
    room = standing_room(belief, robot, keep_out, radius, within=ring).intersection(ring)
    if room.is_empty:
        return None
    # Lines of sight end at the target and start inside the ring: only what comes
    # within `reach` of the target can block them.
    polys = belief.obstacles.polygons()
    sight = [*(polys[k] for k in boxes_near(belief.obstacles.polygon_bounds(),
                                            (*target, *target), reach + 1e-6).tolist()),
             belief.object_footprint()]
    sight = [sight[k] for k in np.flatnonzero(shapely.dwithin(sight, SPoint(target), reach))]
    blockers = shapely.union_all([g.buffer(-0.01) for g in sight]) if sight else None
    # Candidates: the nearest point of the room, then points on rays from the target.
    cands: list[Point] = []
    near = nearest_in(room, robot.position)
    if near is not None:
        cands.append(near)
    for a in np.linspace(0.0, 2.0 * math.pi, 24, endpoint=False):
        for d in (0.8 * reach, 0.6 * reach):
            cands.append((target[0] + d * math.cos(a), target[1] + d * math.sin(a)))
    cands.sort(key=lambda c: math.dist(c, robot.position))
    for c in cands:
        if not room.contains(SPoint(c)) and c is not near:
            continue
        if blockers is not None and shapely.LineString([c, target]).intersects(blockers):
            continue
        return c
    return None


def look_ahead(position: Point, path: Sequence[Point], target: Point, reach: float,
               distance: float = 1.0) -> Point:
    """Where a moving robot turns its sensor: at `target` once it is within `reach` of
    it, else `distance` metres ahead along its path, so that what stands in its way is
    seen before it runs into it (a robot looking at the object it walks back to would
    press for ever against a wall it never saw)."""
    if math.dist(position, target) <= reach or not path:
        return target
    left = distance
    here = position
    for p in path:
        d = math.dist(here, p)
        if d >= left and d > 1e-9:
            k = left / d
            return (here[0] + (p[0] - here[0]) * k, here[1] + (p[1] - here[1]) * k)
        left -= d
        here = p
    return path[-1] if math.dist(position, path[-1]) > 1e-6 else target
