"""The group's knowledge: the timer grid, the merged obstacle map, robots and object as reported.

Step 2 of the cycle (Sec. II-A): "Integration of the environmental information received
from each robot." The planner uses nothing else about the world.
"""

from __future__ import annotations

import math
from collections.abc import Collection
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np
import shapely
import shapely.affinity
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from cotransport.driver import Point, Pose
from cotransport.geometry import (
    formation_hull,
    path_swept_area,
    rect_polygon,
    swept_area,
)
from cotransport.planner.cache import PlanCache
from cotransport.planner.obstacles import (  # re-exported: the belief's parts
    KnownObstacle,
    ObstacleMap,
    ObstacleView,
    beyond_cut,
    classify_removable,
    fits_box,
)
from cotransport.planner.team import RobotState, RobotView
from cotransport.planner.timer_grid import TimerGrid

__all__ = ["Belief", "KnownObstacle", "ObstacleMap", "ObstacleView", "RobotState",
           "RobotView", "TimerGrid", "beyond_cut", "classify_removable", "fits_box"]


@dataclass
class Belief:
    """All the planner knows at the start of a cycle, about one handling object (with
    several objects, one `Belief` per object shares the robots, the timer grid and the
    obstacle map with the others: `cotransport.planner.core`)."""

    t: float
    cycle: int
    world_size: tuple[float, float]
    object_pose: Pose
    object_size: tuple[float, float]
    goal: Point
    robots: dict[str, RobotState]
    timer: TimerGrid
    obstacles: ObstacleMap | ObstacleView  # the map itself, or one object's view of it
    subgoals: list[Point] = field(default_factory=list)  # the handling path, goal last
    events: list[str] = field(default_factory=list)
    grasp_positions: tuple[Point, ...] = ()  # object frame
    robot_radius: float = 0.0
    #: Other robots are obstacles to a robot's path within this distance of it
    #: (`robot.plan_horizon`; `robot_discs` with `near`).
    robot_horizon: float = math.inf
    _formation: dict[Pose, Polygon] = field(default_factory=dict, repr=False, compare=False)
    _path_sweep: tuple[Any, BaseGeometry] | None = field(default=None, repr=False,
                                                         compare=False)
    #: Unheard robot id -> the subgoal list when it went unheard (see `hear`).
    _silence_subgoals: dict[str, list[Point]] = field(default_factory=dict, repr=False,
                                                      compare=False)
    #: Which object this is (its index and name among the scenario's objects).
    index: int = 0
    name: str = "o1"
    #: Every object's belief (this one included), when there are several; else empty.
    group: list[Belief] = field(default_factory=list, repr=False, compare=False)
    #: Still to be delivered (a delivered object generates no task instances).
    active: bool = True
    #: The run's kept answers (`cotransport.planner.cache`): the planner hands every
    #: object's belief its one cache, and says when the robots have moved.
    cache: PlanCache = field(default_factory=PlanCache, repr=False, compare=False)

    def robot_discs(self, radius: float, quad_segs: int, but: str | None = None,
                    near: Point | None = None, within: float | None = None
                    ) -> list[Polygon]:
        """Every robot's disc (`shapely.Point(position).buffer(radius, quad_segs)`), in
        the order of `robots`, robot `but`'s left out: the other robots as obstacles to a
        robot's path or standing room (Sec. II-A, "plan each robot's motion"). With
        `near`, only the robots whose centres lie within `within` of it (by default
        `robot_horizon`, the other robots that can matter to a path from there).

        Built once for all the calls of a cycle and all objects' beliefs (the run's
        `cache`), vectorised, and rebuilt when a robot's pose has been set: built per
        call, as the motion planners did, the discs were a quadratic part of every cycle
        (a disc per robot for each of the team's paths). The same GEOS buffer, so the
        same discs."""
        cache = self.cache
        ids = tuple(self.robots)
        hit = cache.discs.get((radius, quad_segs))
        # No pose set since (`PlanCache.moved`): the same poses, without reading them all
        # for each of a cycle's thousands of calls (quadratic in the team).
        if hit is None or hit[0] != ids or hit[1] != cache.poses:
            poses = [r.pose for r in self.robots.values()]
            xy = np.array([p[:2] for p in poses], dtype=float).reshape(-1, 2)
            # (Points' buffers: an array of polygons, one per row of `xy`.)
            discs = cast(np.ndarray,
                         shapely.buffer(shapely.points(xy), radius, quad_segs=quad_segs))
            hit = (ids, cache.poses, list(discs), {rid: k for k, rid in enumerate(ids)},
                   xy)
            cache.discs[(radius, quad_segs)] = hit
        discs, where = hit[2], hit[3]
        k = where.get(but) if but is not None else None
        within = self.robot_horizon if within is None else within
        if near is not None and math.isfinite(within):
            xy = hit[4]
            d2 = (xy[:, 0] - near[0]) ** 2 + (xy[:, 1] - near[1]) ** 2
            return [discs[j] for j in np.flatnonzero(d2 <= within * within).tolist() if j != k]
        return list(discs) if k is None else [*discs[:k], *discs[k + 1:]]

    def claims(self, x: np.ndarray, y: np.ndarray) -> np.ndarray | None:
        """Which of the points lie nearer this object's centre than any other object
        still to be delivered (ties go to the first listed): the part of the search's
        limited area that is this object's (Sec. IV-A "the limited area around the
        transport object", one area per object, not searched twice). None with one."""
        others = [b for b in self.group if b is not self and b.active]
        if not others:
            return None
        ox, oy = self.object_position
        mine = (x - ox) ** 2 + (y - oy) ** 2
        keep = np.ones(np.shape(x), dtype=bool)
        if not keep.size:
            return keep
        # Only an object within twice the farthest point's distance can be nearer to a
        # point than this one (|p - b| >= |b - o| - |p - o|); the margin is far above the
        # rounding of the squares. All of them, for each object, was quadratic in a warehouse.
        far = 2.0 * math.sqrt(float(mine.max())) * (1 + 1e-9) + 1e-9
        xy = np.array([b.object_position for b in others], dtype=float)
        d2 = (xy[:, 0] - ox) ** 2 + (xy[:, 1] - oy) ** 2
        others = [others[k] for k in np.flatnonzero(d2 <= far * far).tolist()]
        for b in others:
            bx, by = b.object_position
            d = (x - bx) ** 2 + (y - by) ** 2
            keep &= (mine < d) if b.index < self.index else (mine <= d)
        return keep

    @property
    def object_position(self) -> Point:
        return (self.object_pose[0], self.object_pose[1])

    def object_footprint(self, at: Point | None = None) -> Polygon:
        x, y, th = self.object_pose
        if at is not None:
            x, y = at
        return rect_polygon((x, y, th), self.object_size)

    def formation_footprint(self, at: Point | None = None) -> Polygon:
        """The object with robots at all its grasp positions: what sweeps the floor when
        the group handles it, and so what a displaced box must clear."""
        x, y, th = self.object_pose
        if at is not None:
            x, y = at
        key = (x, y, th)
        cached = self._formation.get(key)
        if cached is None:
            cached = formation_hull((x, y, th), self.object_size, self.grasp_positions,
                                    lambda c: shapely.Point(c).buffer(self.robot_radius, 8))
            if len(self._formation) > 64:  # poses change every cycle: keep it small
                self._formation.clear()
            self._formation[key] = cached
        return cached

    def path_sweep(self) -> BaseGeometry:
        """What the formation sweeps from where it is along the remaining subgoal list
        (displacing's "area that can be swept by the motion of the handling object",
        Sec. IV-B; the ground spare robots keep out of). Cached on pose and subgoals:
        several tasks ask every cycle."""
        key = (tuple(self.object_pose), tuple(self.subgoals))
        if self._path_sweep is None or self._path_sweep[0] != key:
            area = path_swept_area(self.formation_footprint(),
                                   [self.object_position, *self.subgoals])
            self._path_sweep = (key, area)
        return self._path_sweep[1]

    def next_sweep(self, step: float) -> BaseGeometry:
        """What the formation sweeps if the object moves `step` metres towards its first
        subgoal in the coming cycle (the area the suppression conditions look at)."""
        here = self.formation_footprint()
        if not self.subgoals:
            return here
        (x, y), (tx, ty) = self.object_position, self.subgoals[0]
        d = math.hypot(tx - x, ty - y)
        if d < 1e-9:
            return here
        k = min(step, d) / d
        return swept_area(here, (x, y), (x + (tx - x) * k, y + (ty - y) * k))

    def hear(self, reported: Collection[str], views: list[Belief] | None = None) -> None:
        """Step 1 for the robots that did not report (Sec. II-A: "If the communication
        from a certain robot fails in Step 1, the robot is regarded as not existing").

        Called after the reports have updated the robots that did report. A robot known
        from earlier reports but not heard this cycle is dropped from the plan: not a
        holder (its grasp is unknown), not free, not commanded; the place it was last
        seen becomes an unremovable obstacle of robot size, which the motion planners
        avoid and the handling path detours around. When it reports again the obstacle
        is taken back, and so are the subgoals added since it went unheard (detours
        around it, made with a robot that may have been with the object all along); the
        handling planner detours again around whatever still blocks the way. A robot
        never heard from is not known at all. `views`: every object's belief, whose
        subgoal lists are kept and taken back alike (default: this one's).
        """
        views = views or [self]
        for rid, r in self.robots.items():
            if rid in reported:
                if r.unheard:
                    self.obstacles.remove_robot(rid)
                    for v in views:
                        before = v._silence_subgoals.pop(rid, None)
                        if before is not None and any(s not in before for s in v.subgoals):
                            v.subgoals = [s for s in v.subgoals if s in before] \
                                or v.subgoals[-1:]
                    self.events.append(f"{rid} heard again after {r.unheard} "
                                       f"cycle{'s' if r.unheard > 1 else ''}")
                    r.unheard = 0
                continue
            if r.unheard == 0:
                self.obstacles.add_robot(rid, r.position, self.robot_radius, self.t)
                for v in views:
                    v._silence_subgoals[rid] = list(v.subgoals)
                self.events.append(f"{rid} not heard: regarded as not existing; an obstacle "
                                   f"where last seen ({r.pose[0]:.2f}, {r.pose[1]:.2f})")
            r.unheard += 1
            r.grasping = None
            r.done = False

    def free_robots(self) -> list[RobotState]:
        return [r for r in self.robots.values() if r.free]

    def holders(self) -> list[RobotState]:
        return [r for r in self.robots.values() if r.grasping is not None]
