"""The planner: Steps 1-6 of the cycle of Sec. II-A, repeated every `cycle_s` seconds.

 Step 1) Confirmation of the number of robots that are available for a new assignment.
 Step 2) Integration of the environmental information received from each robot.
 Step 3) Task-instance generation by inputting environmental information into the task
         template.
 Step 4) Task assignment based on dynamic priority.
 Step 5) Motion planning for each task.
 Step 6) Deletion of unassigned task instances.
(Step 7, execution, belongs to the fleet: `cotransport.simulation`.)

The planner knows the world only through `RobotReport`s and sends only `RobotCommand`s;
it imports neither physics nor plotting.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, cast

import shapely
import shapely.affinity
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from cotransport.driver import Point, Pose, RobotCommand, RobotReport
from cotransport.geometry import body_to_world
from cotransport.planner.assigners import DEFAULT as DEFAULT_ASSIGNER
from cotransport.planner.assigners import Assigner, make_assigner
from cotransport.planner.assignment import Assignment
from cotransport.planner.belief import Belief
from cotransport.planner.cache import PlanCache
from cotransport.planner.clearing import formation_path, look_ahead, make_way
from cotransport.planner.handling import HandlingRoute
from cotransport.planner.instances import TaskInstance
from cotransport.planner.obstacles import KnownObstacle, ObstacleMap, ObstacleView
from cotransport.planner.recording import build_record, progress_key, sensor_shot
from cotransport.planner.tasks import DEFAULT as DEFAULT_TASKS
from cotransport.planner.tasks.base import (
    Assigned,
    CommandPart,
    Generated,
    Task,
    registered_tasks,
)
from cotransport.planner.team import RobotState, RobotView
from cotransport.planner.timer_grid import TimerGrid
from cotransport.planner.weights import c_num, weight_terms
from cotransport.record import CycleRecord, SensorShot
from cotransport.spec import ObjectSpec

#: Two landmark fixes past `odometry.max_correction` that agree within this (m) are taken:
#: the robot's dead reckoning has drifted that far (a misreading would not repeat).
CONFIRM_FIX = 0.1


@dataclass
class PlannerSetup:
    """What the robot group is given before the start (Sec. VI-B: "after being given the
    map"): the workspace, the objects and their goals, and the parameters."""

    world_size: tuple[float, float]
    #: Every handling object (one or more), each with its start, goal, size and holes.
    objects: Sequence[ObjectSpec]
    params: Mapping[str, Any]
    tasks: Sequence[str] = DEFAULT_TASKS
    #: Step 4's method (`cotransport.planner.assigners`), its parameters and random stream.
    assigner: str = DEFAULT_ASSIGNER
    assigner_params: Mapping[str, Any] = field(default_factory=dict)
    assigner_rng: Any = None  # a numpy Generator; None: seeded 0


@dataclass
class CyclePlan:
    """The output of one planning cycle: the commands, and the record for the trace."""

    commands: dict[str, RobotCommand]
    record: CycleRecord
    status: str
    change_key: tuple[Any, ...] = field(default=())


#: A turn of the object (deg) taken from the holders' positions when no reading says it.
HOLDER_SLACK_DEG = 3.0


def _holder_heading(holders: Sequence[tuple[RobotState, int]],
                    grasps: Sequence[Sequence[float]], th: float) -> tuple[float, float]:
    """The heading that best maps the holders' grasp positions (object frame) onto their
    reported positions (2-D Procrustes), and the largest spread of the grasp positions.
    `holders`: each with its hole."""
    local = [grasps[hole] for _, hole in holders]
    lx = sum(g[0] for g in local) / len(local)
    ly = sum(g[1] for g in local) / len(local)
    wx = sum(r.pose[0] for r, _ in holders) / len(holders)
    wy = sum(r.pose[1] for r, _ in holders) / len(holders)
    num = den = 0.0
    for g, (r, _) in zip(local, holders, strict=True):
        ax, ay = g[0] - lx, g[1] - ly
        bx, by = r.pose[0] - wx, r.pose[1] - wy
        num += ax * by - ay * bx
        den += ax * bx + ay * by
    spread = max(math.dist(a, c) for a in local for c in local)
    return (math.atan2(num, den) if num or den else th), spread


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


class Planner:
    """The task-assignment planner of Fig. 2 (the "one robot plans for all" style, Sec. V-A)."""

    def __init__(self, setup: PlannerSetup) -> None:
        self.params = setup.params
        p = self.params
        available = registered_tasks()
        unknown = [t for t in setup.tasks if t not in available]
        if unknown:
            raise ValueError(f"unknown task(s) {unknown}; known: {sorted(available)}")
        objects = list(setup.objects)
        if not objects:
            raise ValueError("nothing to plan for: the setup lists no object")
        # One belief and one template of every task per object, sharing the robots, the
        # timer grid and the obstacle map; one assignment program a cycle for all. One
        # object is the case N = 1 of the same path.
        self.robots: dict[str, RobotState] = {}
        #: This run's kept answers, shared by every object's belief (and nothing else).
        self.cache = PlanCache()
        self.obstacle_map = ObstacleMap(tuple(p["box.size"]), p["removable_tolerance"],
                                        p["merge_radius"], p["sensor.position_noise"])
        # The setup's sizes, poses and points as tuples, whatever sequences it was given.
        timer = TimerGrid(cast(tuple[float, float], tuple(setup.world_size)), p["grid.cell"])
        self.beliefs: list[Belief] = []
        self.task_sets: list[list[Task]] = []
        for k, o in enumerate(objects):
            self.beliefs.append(Belief(
                t=0.0,
                cycle=0,
                world_size=cast(tuple[float, float], tuple(setup.world_size)),
                object_pose=cast(Pose, tuple(o.pose)),
                object_size=cast(tuple[float, float], tuple(o.size)),
                goal=cast(Point, tuple(o.goal)),
                robots=self.robots,
                timer=timer,
                obstacles=ObstacleView(self.obstacle_map),
                grasp_positions=cast(tuple[Point, ...],
                                     tuple(tuple(g) for g in o.grasp_positions)),
                robot_radius=p["robot.radius"],
                robot_horizon=p["robot.plan_horizon"],
                index=k,
                name=o.name,
                cache=self.cache,
            ))
            # Each object's templates read its own size and holes as the parameters.
            own = {**p, "object.size": list(o.size),
                   "object.grasp_positions": [list(g) for g in o.grasp_positions]}
            tasks = [available[name](own) for name in setup.tasks]
            #: The object's handling route, shared by its tasks (`HandlingRoute`).
            route = HandlingRoute()
            for task in tasks:
                task.route = route
            self.task_sets.append(tasks)
        for b in self.beliefs:
            b.group = self.beliefs
        self.belief = self.beliefs[0]
        self.tasks: list[Task] = self.task_sets[0]
        #: When several tasks would keep an object still, the status of the lowest rank
        #: its task declares names the cycle's (`Capabilities.stops`); an undeclared
        #: one ranks after all declared ones, ties by name.
        self._stop_rank = {status: rank for name in setup.tasks
                           for status, rank in available[name].capabilities.stops}
        #: The tasks whose command parts carry the object's velocity, in order.
        self._movers = [name for name in setup.tasks
                        if available[name].capabilities.moves_object]
        #: When each object reached its goal (None: not yet).
        self.reached_at: list[float | None] = [None] * len(objects)
        self.assigner: Assigner = make_assigner(setup.assigner, setup.assigner_params,
                                                setup.assigner_rng)
        self.bound: dict[str, TaskInstance] = {}  # robot id -> its indefinite instance
        #: Instance id (as assigned) -> the instance as its template made it (with
        #: several objects ids are prefixed by the object's name; tasks see their own).
        self._local: dict[str, TaskInstance] = {}
        self.correction: dict[str, Point] = {}  # robot id -> odometry offset (landmarks)
        #: This cycle's landmark readings by object (`_sightings`), with the reports read.
        self._sighted: tuple[Mapping[str, RobotReport], dict[int, list[tuple[str, Pose]]]] \
            | None = None
        self._far_fix: dict[str, Point] = {}  # robot id -> a fix past max_correction, unconfirmed
        #: object index -> (its holders and holes, how far their heading fit was off the
        #: last landmark reading with those holders): `_estimate_object`.
        self._fit_bias: dict[int, tuple[tuple[tuple[str, int | None], ...], float]] = {}
        self.last_shot: dict[str, SensorShot] = {}  # for the trace only
        # Whether the record carries each weight's terms (`CycleRecord.terms`): a run that
        # writes a light trace and keeps no records turns it off (nothing would read them).
        self.record_terms = True
        self._reported: set[str] = set()  # robots heard from this cycle

    def _generate(self, view: Belief, tasks: Sequence[Task], free: Sequence[RobotState]
                  ) -> list[Generated]:
        """Step 3: each template's instances and N_min, in the order of `tasks`.

        Generated a priority level at a time, the highest first: a robot that is the only
        possible taker of a required sensing instance of a higher level (its landmark
        fix) has its sensor claimed (`RobotState.sensor_claimed`) for the levels below,
        which then do not count it among the robots that can sense at once. (Each robot
        has one sensing instance a cycle; counted twice, the lower level's N_min row
        could not be met, and the relaxation of Sec. III-C would drop it and every level
        below it for nothing.)"""
        states = [r.state if isinstance(r, RobotView) else r for r in free]
        # Set and cleared only where it changes: every free robot's flag written for
        # every object and level was a million writes a cycle at a thousand robots.
        for r in states:
            if r.sensor_claimed:
                r.sensor_claimed = False
        by_id = {r.id: r for r in states}
        out: dict[int, Generated] = {}
        levels = sorted({task.priority for task in tasks})
        for level in levels:
            claims: set[str] = set()
            for k, task in enumerate(tasks):
                if task.priority != level:
                    continue
                out[k] = task.generate(view, free)
                claims |= {rid for inst in out[k].instances
                           if inst.required and inst.ability.senses
                           and inst.takers is not None and len(inst.takers) == 1
                           for rid in inst.takers}
            for rid in claims:
                state = by_id.get(rid)
                if state is not None and not state.sensor_claimed:
                    state.sensor_claimed = True
        return [out[k] for k in range(len(tasks))]

    def task(self, name: str, owner: int = 0) -> Task:
        """Task `name` of object `owner` (the first by default)."""
        return next(t for t in self.task_sets[owner] if t.name == name)

    def name_of(self, view: Belief) -> str | None:
        """The name events and instance ids give object `view`: None when it is the only
        one (its events say "the object", its instances keep their templates' ids and its
        delivery ends the run, as before several objects existed)."""
        return view.name if len(self.beliefs) > 1 else None

    def _view_robot(self, owner: int, rid: str) -> RobotState:
        """Robot `rid` as object `owner`'s planners see it."""
        return self.beliefs[owner].robots[rid]

    def _refresh_views(self) -> None:
        """After Step 2: each object's view of the robots (holding another object is not
        holding this one) and of the other objects (their trucks are unremovable
        obstacles; their holders are robots, as any other: a robot at a hole touches the
        truck, so its paths go round it, never through it). A view with nothing to add
        is what it views: one object sees the robots and the map as they are."""
        # Only a robot that holds an object needs a view (of another object it is not
        # holding); the others are seen as they are: a view for every robot of every
        # object was a quadratic part of each cycle. Who holds what is final for the
        # cycle here (Step 2's reports and `hear`), so the choice stays right.
        holding = {rid: r for rid, r in self.robots.items() if r.grasping is not None}
        for b in self.beliefs:
            others = [(rid, r) for rid, r in holding.items() if r.holding != b.index]
            if not others:
                b.robots = self.robots
                continue
            b.robots = dict(self.robots)
            for rid, r in others:
                # (A view reads through to the robot's state, and the planners read it
                # as one: it stands in for it.)
                b.robots[rid] = cast(RobotState, RobotView(r, b.index))
        # One obstacle per truck, shared by every other object's view (all beliefs have
        # the cycle's t, and nothing writes to these): one per object and view was
        # quadratic, 62 thousand a refresh at 250 objects. One object sees no other.
        trucks = [(b.name, KnownObstacle(f"{b.name}-object", b.object_footprint(), False, 1,
                                         b.t, b.t)) for b in self.beliefs] \
            if len(self.beliefs) > 1 else []
        for b in self.beliefs:
            # (Each belief's obstacles are its own view of the map: made so above.)
            cast(ObstacleView, b.obstacles).extra = {
                truck.id: truck for name, truck in trucks if name != b.name}

    # --- Step 1 and 2 --------------------------------------------------------------------

    def _pose(self, robot_id: str, pose: Pose) -> Pose:
        dx, dy = self.correction.get(robot_id, (0.0, 0.0))
        return (pose[0] + dx, pose[1] + dy, pose[2])

    def _integrate(self, reports: Mapping[str, RobotReport], t: float, first: bool) -> None:
        """Step 2: robot states, the object's pose, the timer grid and the obstacle map."""
        b = self.belief
        p = self.params
        if not first:
            b.timer.tick(p["cycle_s"])
        b.robots = self.robots  # the robots' own states, written here
        for rid, rep in reports.items():
            b.events.extend(rep.events)
            state = b.robots.get(rid) or RobotState(rid, rep.pose)
            state.grasping = rep.grasping
            state.holding = rep.holding if rep.grasping is not None else 0
            state.done = rep.done
            state.pose = self._pose(rid, rep.pose)
            b.robots[rid] = state
        self.cache.moved()
        # Those not heard from: not holders, not free, obstacles.
        b.hear(reports, self.beliefs)
        self._refresh_views()
        for view in self.beliefs:
            held = self._estimate_object(reports, view)
            if p["odometry.landmark_correction"] and held:
                self._correct_odometry(reports, view)
        self._refresh_views()
        # Obstacles being displaced may have moved up to one cycle's push since last seen.
        b.obstacles.moving = {str(inst.data["obstacle"]) for inst in self.bound.values()
                              if "obstacle" in inst.data}
        b.obstacles.moving_gate = p["robot.speed_alone"] * p["cycle_s"]
        for rid, rep in reports.items():
            dx, dy = self.correction.get(rid, (0.0, 0.0))
            if rep.shots:
                last = rep.shots[-1]
                self.last_shot[rid] = sensor_shot(last.apex, last.visible, dx, dy)
            for shot in rep.shots:
                regions = [Polygon(ring) for ring in shot.visible if len(ring) >= 3]
                visible = shapely.union_all(regions) if regions else Polygon()
                if dx or dy:
                    visible = shapely.affinity.translate(visible, dx, dy)
                b.timer.observe(visible)
                for det in shot.detections:
                    ring = tuple((x + dx, y + dy) for x, y in det.polygon)
                    cut = tuple(((a[0] + dx, a[1] + dy), (c[0] + dx, c[1] + dy))
                                for a, c in det.cut)
                    event = b.obstacles.integrate(ring, t, rid, cut)
                    if event:
                        b.events.append(event)
                b.events.extend(b.obstacles.clear_unseen(visible, t))
        radius = p["robot.radius"]
        bodies: dict[str, BaseGeometry] = {
            "the object" if (name := self.name_of(o)) is None else f"object {name}":
            o.object_footprint() for o in self.beliefs}
        bodies.update({rid: shapely.Point(b.robots[rid].position).buffer(radius, quad_segs=4)
                       for rid in reports})
        b.events.extend(b.obstacles.clear_occupied(bodies))

    def _sightings(self, reports: Mapping[str, RobotReport], index: int = 0) -> list[Pose]:
        """The object's pose as each landmark reading of this cycle gives it, moved from
        the reader's odometry frame into the group's by that robot's correction."""
        # The readings grouped by object once per cycle's reports, not every robot's report
        # read for every object; the correction is read here, as another object's landmark
        # fix may just have changed it.
        if self._sighted is None or self._sighted[0] is not reports:
            by: dict[int, list[tuple[str, Pose]]] = {}
            for rid, rep in reports.items():
                for s in rep.shots:
                    if s.landmark is not None:
                        by.setdefault(s.landmark_object, []).append((rid, s.landmark))
            self._sighted = (reports, by)
        out = []
        for rid, mark in self._sighted[1].get(index, []):
            dx, dy = self.correction.get(rid, (0.0, 0.0))
            out.append((mark[0] + dx, mark[1] + dy, mark[2]))
        return out

    def _estimate_object(self, reports: Mapping[str, RobotReport],
                         view: Belief | None = None) -> bool:
        """Step 2, the object's pose: heading from the landmark readings when there are
        any, else from a fit to the holders' positions when it says the object turned by
        more than the compliance explains (and 3 degrees); position from the holders
        (each pose minus its grasp offset, averaged), else from the landmark readings.
        With neither, nothing has moved it that the group knows of: the last estimate
        stands. Returns whether some robot holds it. `view`: which object (the first)."""
        b = self.belief if view is None else view
        grasps = b.grasp_positions
        # The holders that reported, each with its hole.
        holders = [(r, r.grasping) for r in b.robots.values()
                   if r.grasping is not None and r.id in reports]
        seen = self._sightings(reports, b.index)
        what = "object" if (name := self.name_of(b)) is None else f"object {name}"
        x, y, th = b.object_pose
        # Readings are taken only when they say more than their noise: a sub-degree or
        # centimetre jitter would only shake the grasp positions from cycle to cycle.
        # The holders' fit is biased by their dead-reckoning errors: the last landmark
        # reading with the same holders in the same holes measures that bias, and the
        # fit is taken less it. Uncorrected, a fit 4-5 degrees off the reading turned
        # the believed truck back and forth between the two every other cycle (noisy
        # 16), and cells at its ends went in and out of the searched area for ever.
        who = tuple(sorted((r.id, hole) for r, hole in holders))
        if seen:
            mean = math.atan2(sum(math.sin(s[2]) for s in seen),
                              sum(math.cos(s[2]) for s in seen))
            if abs(_wrap(mean - th)) > math.radians(1.5):
                th = mean
            if len(holders) >= 2:
                fit, _ = _holder_heading(holders, grasps, th)
                self._fit_bias[b.index] = (who, _wrap(fit - mean))
        elif len(holders) >= 2:
            # Beside the truck the holders cannot read the mark; their positions tell a
            # turn once it is well beyond what the compliance (and some drift) explains.
            fit, baseline = _holder_heading(holders, grasps, th)
            held, bias = self._fit_bias.get(b.index, ((), 0.0))
            if held == who:
                fit = _wrap(fit - bias)
            slack = max(2.0 * float(self.params["robot.compliance"]) / max(baseline, 1e-6),
                        math.radians(HOLDER_SLACK_DEG))
            if abs(_wrap(fit - th)) > slack:
                th = fit
        if holders:
            xs, ys = [], []
            for r, hole in holders:
                gx, gy = body_to_world((0.0, 0.0, th), grasps[hole])
                xs.append(r.pose[0] - gx)
                ys.append(r.pose[1] - gy)
            x, y = sum(xs) / len(xs), sum(ys) / len(ys)
        elif seen:
            sx, sy = sum(s[0] for s in seen) / len(seen), sum(s[1] for s in seen) / len(seen)
            if math.dist((sx, sy), (x, y)) > 0.05:
                x, y = sx, sy
        if math.dist((x, y), b.object_pose[:2]) > 0.05 and not holders:
            b.events.append(f"{what} seen at ({x:.2f}, {y:.2f}), "
                            f"{math.dist((x, y), b.object_pose[:2]):.2f} m from where it was "
                            "believed")
        if abs(_wrap(th - b.object_pose[2])) > math.radians(2.0):
            b.events.append(f"{what} heading now {math.degrees(th):.1f} deg")
        b.object_pose = (x, y, th)
        return bool(holders)

    def _correct_odometry(self, reports: Mapping[str, RobotReport],
                          view: Belief | None = None) -> None:
        """The landmark gives the object's pose in a robot's odometry frame; the object's
        pose is known from its holders, so the difference is that robot's dead-reckoning
        error, kept as a per-robot offset (Sec. VI-B, Fig. 12(e)). `view`: which object (the
        first)."""
        b = self.belief if view is None else view
        p = self.params
        ox, oy = b.object_pose[0], b.object_pose[1]
        for rid, rep in reports.items():
            state = self.robots[rid]
            if rep.grasping is not None:
                continue
            for shot in rep.shots:
                if shot.landmark is None or shot.landmark_object != b.index:
                    continue
                old = self.correction.get(rid, (0.0, 0.0))
                new = (ox - shot.landmark[0], oy - shot.landmark[1])
                jump = math.hypot(new[0] - old[0], new[1] - old[1])
                if jump > p["odometry.max_correction"]:
                    # A misreading is a one-off; dead reckoning that has drifted that far
                    # gives the same offset again. A fix confirmed by the next one (within
                    # CONFIRM_FIX) is taken: else a robot that once drifted past the
                    # bound could never be corrected again.
                    seen = self._far_fix.get(rid)
                    self._far_fix[rid] = new
                    if seen is None or math.hypot(new[0] - seen[0], new[1] - seen[1]) \
                            > CONFIRM_FIX:
                        b.events.append(f"{rid} ignored a landmark fix {jump:.2f} m off")
                        continue
                    b.events.append(f"{rid} took a landmark fix {jump:.2f} m off: the "
                                    "reading before said the same")
                self._far_fix.pop(rid, None)
                if jump > 0.01:
                    b.events.append(f"{rid} corrected its odometry by {jump:.3f} m "
                                    "from the landmark on the object")
                self.correction[rid] = new
                state.landmark_fixes += 1
            state.pose = self._pose(rid, rep.pose)
        self.cache.moved()

    def _release_finished(self) -> None:
        """Step 1: robots whose indefinite instance is complete become free again."""
        b = self.belief
        for rid, inst in list(self.bound.items()):
            robot = self.robots[rid]
            task = self.task(inst.task, inst.owner)
            view = self.beliefs[inst.owner]
            if robot.unheard >= self.params["unheard_release_cycles"]:
                # Not lost for ever with its silent robot: the template may offer the
                # instance (e.g. the box) to someone else. One lost report is not enough.
                del self.bound[rid]
                robot.bound = None
                b.events.append(f"{rid} released from {inst.task} {inst.id}: not heard "
                                f"for {robot.unheard} cycles")
            elif task.finished(view, self._local.get(inst.id, inst),
                               self._view_robot(inst.owner, rid)):
                del self.bound[rid]
                robot.bound = None
                b.events.append(f"{rid} finished {inst.task} {inst.id}")
            else:
                robot.bound = self._local.get(inst.id, inst).id

    # --- the cycle -----------------------------------------------------------------------

    def cycle(self, reports: Mapping[str, RobotReport], t: float) -> CyclePlan:
        """Steps 1-6 for the cycle starting at `t`, given the robots' latest reports."""
        t0 = time.perf_counter()
        p = self.params
        b = self.belief
        first = not self.robots
        events: list[str] = []
        for view in self.beliefs:
            view.t = t
            view.events = events
            view.cycle = b.cycle
        self._reported = set(reports)
        self._integrate(reports, t, first)
        active = [view for view in self.beliefs if view.active]
        for view in active:
            for task in self.task_sets[view.index]:
                task.observe(view)
        self._release_finished()
        # The parts of the planning time (the trace's `wall`, docs/trace.md): cheap clocks.
        t1 = time.perf_counter()
        # Sec. II-A: "If the communication from a certain robot fails in Step 1, the robot
        # is regarded as not existing" for this cycle.
        free = [r for r in self.robots.values() if r.free and r.id in reports]
        free_ids = [r.id for r in free]

        # Step 3: the templates, of every object still to be delivered; one program for
        # all, with each task's N_min summed over the objects (docs/decisions.md).
        instances: list[TaskInstance] = []
        n_min: dict[str, int] = {}
        kept = {bound.id for bound in self.bound.values()}
        local = {iid: inst for iid, inst in self._local.items() if iid in kept}
        for view in active:
            mine = [view.robots[r.id] for r in free]
            tasks = self.task_sets[view.index]
            name = self.name_of(view)
            for task, gen in zip(tasks, self._generate(view, tasks, mine), strict=True):
                need = gen.n_min
                for inst in gen.instances:
                    iid = inst.id if task.shared or name is None else f"{name}:{inst.id}"
                    if iid in local:  # the same box or robot, from another object
                        need -= inst.required
                        continue
                    local[iid] = inst
                    if iid != inst.id or inst.owner != view.index:
                        inst = dataclasses.replace(inst, id=iid, owner=view.index)
                    instances.append(inst)
                n_min[task.name] = n_min.get(task.name, 0) + max(need, 0)
        for task in self.tasks:
            n_min.setdefault(task.name, 0)
        self._local = local
        c_nums = {task.name: c_num(task.C_surp, task.C_lack, len(free), n_min[task.name])
                  for task in self.tasks}
        t2 = time.perf_counter()

        # Step 4: weights and the 0-1 program with priority relaxation.
        occluders = [view.object_footprint() for view in self.beliefs]
        occluders += self.obstacle_map.polygons()
        terms = weight_terms(
            instances, free, c_nums, occluders,
            C0=p["C0"], C1=p["C1"], alpha_occluded=p["alpha_occluded"],
            robot_radius=p["robot.radius"],
        )
        weights = terms.weights()
        t3 = time.perf_counter()
        result = self.assigner.assign(instances, free_ids, weights, n_min,
                                      time_limit=p["solver_time_limit"])
        t4 = time.perf_counter()

        # Step 5: suppression, object by object, then each task's motion planner.
        by_id = {i.id: i for i in instances}
        per_task: list[dict[str, list[Assigned]]] = [
            {task.name: [] for task in tasks} for tasks in self.task_sets]
        for iid, rid in result.robot_of.items():
            inst = by_id[iid]
            per_task[inst.owner][inst.task].append(
                Assigned(local.get(iid, inst), self._view_robot(inst.owner, rid)))
            if inst.term == "indefinite":
                self.bound[rid] = inst
                self.robots[rid].bound = local.get(iid, inst).id
                b.events.append(f"{rid} assigned {inst.task} {inst.id}")
        for rid, inst in self.bound.items():
            if inst.id not in result.robot_of:  # still bound from an earlier cycle
                per_task[inst.owner][inst.task].append(
                    Assigned(local.get(inst.id, inst), self._view_robot(inst.owner, rid)))
        statuses: list[str] = []
        whys: list[str] = []
        for view in self.beliefs:
            if not view.active:
                statuses.append("reached")
                whys.append("delivered")
                continue
            tasks = self.task_sets[view.index]
            given = per_task[view.index]
            stops = {task.name: task.stop_reason(view, given[task.name]) for task in tasks}
            reasons = {s for s in stops.values() if s is not None}
            status = min(reasons, key=lambda s: (self._stop_rank.get(s, math.inf), s)) \
                if reasons else "move"
            statuses.append(status)
            whys.append("; ".join(task.stop_why for task in tasks
                                  if stops[task.name] == status and task.stop_why))
        parts: list[dict[str, dict[str, CommandPart]]] = []
        for view, status in zip(self.beliefs, statuses, strict=True):
            parts.append({task.name: task.plan(view, per_task[view.index][task.name],
                                               status == "move")
                          for task in self.task_sets[view.index]} if view.active else {})
        commands = self._commands(result, by_id, parts, [s == "move" for s in statuses])
        # Step 6: unassigned instances are simply not kept; only bound ones persist.
        t5 = time.perf_counter()
        planning_time = t5 - t0
        parts_s = {"integration_s": t1 - t0, "templates_s": t2 - t1, "weights_s": t3 - t2,
                   "assignment_s": t4 - t3, "motion_s": t5 - t4}

        for view, status in zip(self.beliefs, statuses, strict=True):
            if status == "reached" and self.reached_at[view.index] is None:
                self.reached_at[view.index] = t
                name = self.name_of(view)
                if name is not None:
                    # One of several delivered: it is planned for no more, and its robots
                    # go on to the others (the only one's delivery ends the run).
                    view.active = False
                    b.events.append(f"object {name} reached its goal")
        left = [s for s in statuses if s != "reached"]
        overall = left[0] if left else "reached"
        record = build_record(self, t, statuses, whys, instances, result, weights, free_ids,
                              n_min, planning_time, parts_s,
                              terms=terms if self.record_terms else None)
        change_key = progress_key(self)
        for view in self.beliefs:
            view.cycle += 1
        return CyclePlan(commands, record, overall, change_key)

    def _commands(self, result: Assignment, by_id: Mapping[str, TaskInstance],
                  parts: Sequence[Mapping[str, Mapping[str, CommandPart]]],
                  moving: Sequence[bool]) -> dict[str, RobotCommand]:
        """Merge each robot's acting half and sensing half into one command. `parts` and
        `moving` are per object (the owner of each instance planned its part)."""
        velocity = []
        for mine in parts:
            v = (0.0, 0.0)
            for part in (part for name in self._movers for part in mine.get(name, {}).values()):
                if part.velocity is not None:
                    v = part.velocity
                    break
            velocity.append(v)
        commands = {}
        ways: dict[int, Any] = {}  # formation paths, computed once when a robot must leave one
        for rid, robot in self.robots.items():
            if rid not in self._reported:
                continue
            bound = self.bound.get(rid)
            act_inst = bound or by_id.get(result.act.get(rid, ""))
            sense_inst = bound or by_id.get(result.sense.get(rid, ""))
            act = parts[act_inst.owner][act_inst.task].get(rid) if act_inst else None
            sense = parts[sense_inst.owner][sense_inst.task].get(rid) if sense_inst else None
            grasp_object = act_inst.owner if act_inst else robot.holding
            if act is None:
                # No acting instance: a holder keeps holding (moving along with the
                # others when the object moves) and lets go of an object delivered; a
                # robot whose sensing instance needs a viewpoint goes there; anyone else
                # keeps out of the formation's way.
                if robot.grasping is not None and not self.beliefs[robot.holding].active:
                    act = CommandPart(release=True)
                elif robot.grasping is not None:
                    h = robot.holding
                    act = CommandPart(velocity=velocity[h] if moving[h] else (0.0, 0.0),
                                      grasp=robot.grasping)
                    grasp_object = h
                elif sense is not None and sense.path:
                    act = CommandPart(path=sense.path, speed=sense.speed)
                else:
                    act = CommandPart()
                    for view in self.beliefs:
                        if not view.active:
                            continue
                        if view.index not in ways:
                            ways[view.index] = formation_path(view)
                        out = make_way(view, self._view_robot(view.index, rid),
                                       float(self.params["robot.radius"]), ways[view.index])
                        if out:
                            act = CommandPart(path=tuple(out),
                                              speed=float(self.params["robot.speed_alone"]),
                                              sensor_target=look_ahead(robot.position, out,
                                                                       out[-1], 0.0))
                            name = self.name_of(view)
                            self.belief.events.append(f"{rid} makes way for the object"
                                                      + ("" if name is None else f" {name}"))
                            break
            sensor_target = (sense.sensor_target if sense is not None else None) \
                or act.sensor_target
            if act.needs_sensor and act.sensor_target is not None and sense is not None \
                    and sense_inst is not None and not sense_inst.required \
                    and sense_inst is not act_inst:
                # An optional search yields the sensor to a landmark the act needs read.
                sensor_target = act.sensor_target
            for piece in (act, sense) if sense is not act else (act,):
                if piece is not None:
                    self.belief.events.extend(piece.events)
            # A holder sent to another object's hole lets go of the one it holds first.
            switch = (robot.grasping is not None and act.grasp is not None
                      and grasp_object != robot.holding)
            # Plans are in the group's frame; the robot steers by its own odometry, which
            # its landmark correction says is off by (dx, dy): send targets in its frame.
            dx, dy = self.correction.get(rid, (0.0, 0.0))
            commands[rid] = RobotCommand(
                robot_id=rid,
                task=act_inst.task if act_inst else None,
                path=tuple((x - dx, y - dy) for x, y in act.path or ()),
                speed=act.speed or 0.0,
                velocity=act.velocity,
                sensor_target=None if sensor_target is None
                else (sensor_target[0] - dx, sensor_target[1] - dy),
                grasp=act.grasp,
                release=(act.release and robot.grasping is not None and act.grasp is None)
                or switch,
                done_at_end=act.done_at_end,
                grasp_object=grasp_object if act.grasp is not None else 0,
            )
        return commands
