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

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
import shapely.affinity
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from cotransport.driver import Point, Pose, RobotCommand, RobotReport
from cotransport.geometry import body_to_world, ring_of
from cotransport.planner.assigners import DEFAULT as DEFAULT_ASSIGNER
from cotransport.planner.assigners import Assigner, make_assigner
from cotransport.planner.assignment import Assignment
from cotransport.planner.belief import Belief, ObstacleMap, RobotState, TimerGrid
from cotransport.planner.clearing import formation_path, look_ahead, make_way
from cotransport.planner.instances import TaskInstance
from cotransport.planner.tasks.base import Assigned, CommandPart, Task, registered_tasks
from cotransport.planner.weights import c_num, weight_matrix

#: When several tasks would keep the object still, the status names the first of these.
STOP_PRECEDENCE = ("reached", "stop_no_route", "stop_waiting", "stop_displacing", "stop_unsearched")


@dataclass
class PlannerSetup:
    """What the robot group is given before the start (Sec. VI-B: "after being given the
    map"): the workspace, the object and its goal, and the parameters."""

    world_size: tuple[float, float]
    object_pose: Pose
    goal: Point
    params: Mapping[str, Any]
    tasks: Sequence[str] = ("search", "displace", "handle")
    #: Step 4's method (`cotransport.planner.assigners`), its parameters and random stream.
    assigner: str = DEFAULT_ASSIGNER
    assigner_params: Mapping[str, Any] = field(default_factory=dict)
    assigner_rng: Any = None  # a numpy Generator; None: seeded 0


@dataclass
class CyclePlan:
    """The output of one planning cycle: the commands, and the record for the trace."""

    commands: dict[str, RobotCommand]
    record: dict[str, Any]
    status: str
    change_key: tuple[Any, ...] = field(default=())


def _r(x: float, nd: int = 4) -> float:
    return round(float(x), nd)


def _pt(p: Sequence[float]) -> list[float]:
    return [_r(v) for v in p]


def sparse_weights(instances: Sequence[TaskInstance], robot_ids: Sequence[str], weights: Any,
                   considered: np.ndarray | None) -> dict[str, dict[str, float]]:
    """The trace's `weights` (format 4): `{instance: {robot: w}}` for the pairs Step 4
    considered (`Assignment.considered`; None: every pair), a non-finite weight never (no
    possible pair). Instances and robots keep their order; an instance without a pair is
    left out. The other pairs are in no optimal solution, so the trace drops them: at 64
    robots they are about half of all pairs (docs/trace.md)."""
    w = np.asarray(weights, dtype=float).reshape(len(instances), len(robot_ids))
    keep = np.isfinite(w)
    if considered is not None:
        keep &= np.asarray(considered, dtype=bool).reshape(w.shape)
    out: dict[str, dict[str, float]] = {}
    for k, j in zip(*np.nonzero(keep), strict=True):  # row-major: instance, then robot
        out.setdefault(instances[k].id, {})[robot_ids[j]] = _r(w[k, j], 3)
    return out


#: A turn of the object (deg) taken from the holders' positions when no reading says it.
HOLDER_SLACK_DEG = 3.0


def _holder_heading(holders: Sequence[RobotState], grasps: Sequence[Sequence[float]],
                    th: float) -> tuple[float, float]:
    """The heading that best maps the holders' grasp positions (object frame) onto their
    reported positions (2-D Procrustes), and the largest spread of the grasp positions."""
    local = [grasps[r.grasping] for r in holders]  # type: ignore[index]
    lx = sum(g[0] for g in local) / len(local)
    ly = sum(g[1] for g in local) / len(local)
    wx = sum(r.pose[0] for r in holders) / len(holders)
    wy = sum(r.pose[1] for r in holders) / len(holders)
    num = den = 0.0
    for g, r in zip(local, holders, strict=True):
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
        self.tasks: list[Task] = [available[name](p) for name in setup.tasks]
        self.assigner: Assigner = make_assigner(setup.assigner, setup.assigner_params,
                                                setup.assigner_rng)
        self.belief = Belief(
            t=0.0,
            cycle=0,
            world_size=tuple(setup.world_size),  # type: ignore[arg-type]
            object_pose=tuple(setup.object_pose),  # type: ignore[arg-type]
            object_size=tuple(p["object.size"]),  # type: ignore[arg-type]
            goal=tuple(setup.goal),  # type: ignore[arg-type]
            robots={},
            timer=TimerGrid(tuple(setup.world_size), p["grid.cell"]),  # type: ignore[arg-type]
            obstacles=ObstacleMap(tuple(p["box.size"]), p["removable_tolerance"],  # type: ignore[arg-type]
                                  p["merge_radius"], p["sensor.position_noise"]),
            grasp_positions=tuple(tuple(g) for g in p["object.grasp_positions"]),  # type: ignore[misc]
            robot_radius=p["robot.radius"],
        )
        self.bound: dict[str, TaskInstance] = {}  # robot id -> its indefinite instance
        self.correction: dict[str, Point] = {}  # robot id -> odometry offset (landmarks)
        self.last_shot: dict[str, dict[str, Any]] = {}  # for the trace only
        self._reported: set[str] = set()  # robots heard from this cycle

    def task(self, name: str) -> Task:
        return next(t for t in self.tasks if t.name == name)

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
        for rid, rep in reports.items():
            b.events.extend(rep.events)
            state = b.robots.get(rid) or RobotState(rid, rep.pose)
            state.grasping = rep.grasping
            state.done = rep.done
            state.pose = self._pose(rid, rep.pose)
            b.robots[rid] = state
        b.hear(reports)  # those not heard from: not holders, not free, obstacles
        held = self._estimate_object(reports)
        if p["odometry.landmark_correction"] and held:
            self._correct_odometry(reports)
        # Obstacles being displaced may have moved up to one cycle's push since last seen.
        b.obstacles.moving = {str(inst.data["obstacle"]) for inst in self.bound.values()
                              if "obstacle" in inst.data}
        b.obstacles.moving_gate = p["robot.speed_alone"] * p["cycle_s"]
        for rid, rep in reports.items():
            dx, dy = self.correction.get(rid, (0.0, 0.0))
            if rep.shots:
                last = rep.shots[-1]
                self.last_shot[rid] = {
                    "apex": _pt((last.apex[0] + dx, last.apex[1] + dy, last.apex[2])),
                    "visible": [[_pt((x + dx, y + dy)) for x, y in ring] for ring in last.visible],
                }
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
        bodies: dict[str, BaseGeometry] = {"the object": b.object_footprint()}
        bodies.update({rid: shapely.Point(b.robots[rid].position).buffer(radius, quad_segs=4)
                       for rid in reports})
        b.events.extend(b.obstacles.clear_occupied(bodies))

    def _sightings(self, reports: Mapping[str, RobotReport]) -> list[Pose]:
        """The object's pose as each landmark reading of this cycle gives it, moved from
        the reader's odometry frame into the group's by that robot's correction."""
        out = []
        for rid, rep in reports.items():
            dx, dy = self.correction.get(rid, (0.0, 0.0))
            out += [(s.landmark[0] + dx, s.landmark[1] + dy, s.landmark[2])
                    for s in rep.shots if s.landmark is not None]
        return out

    def _estimate_object(self, reports: Mapping[str, RobotReport]) -> bool:
        """Step 2, the object's pose: heading from the landmark readings when there are
        any, else from a fit to the holders' positions when it says the object turned by
        more than the compliance explains (and 3 degrees); position from the holders
        (each pose minus its grasp offset, averaged), else from the landmark readings.
        With neither, nothing has moved it that the group knows of: the last estimate
        stands. Returns whether some robot holds it."""
        b = self.belief
        grasps = self.params["object.grasp_positions"]
        holders = [r for r in b.robots.values() if r.grasping is not None and r.id in reports]
        seen = self._sightings(reports)
        x, y, th = b.object_pose
        # Readings are taken only when they say more than their noise: a sub-degree or
        # centimetre jitter would only shake the grasp positions from cycle to cycle.
        if seen:
            mean = math.atan2(sum(math.sin(s[2]) for s in seen),
                              sum(math.cos(s[2]) for s in seen))
            if abs(_wrap(mean - th)) > math.radians(1.5):
                th = mean
        elif len(holders) >= 2:
            # Beside the truck the holders cannot read the mark; their positions tell a
            # turn once it is well beyond what the compliance (and some drift) explains.
            fit, baseline = _holder_heading(holders, grasps, th)
            slack = max(2.0 * float(self.params["robot.compliance"]) / max(baseline, 1e-6),
                        math.radians(HOLDER_SLACK_DEG))
            if abs(_wrap(fit - th)) > slack:
                th = fit
        if holders:
            xs, ys = [], []
            for r in holders:
                gx, gy = body_to_world((0.0, 0.0, th), grasps[r.grasping])
                xs.append(r.pose[0] - gx)
                ys.append(r.pose[1] - gy)
            x, y = sum(xs) / len(xs), sum(ys) / len(ys)
        elif seen:
            sx, sy = sum(s[0] for s in seen) / len(seen), sum(s[1] for s in seen) / len(seen)
            if math.dist((sx, sy), (x, y)) > 0.05:
                x, y = sx, sy
        if math.dist((x, y), b.object_pose[:2]) > 0.05 and not holders:
            b.events.append(f"object seen at ({x:.2f}, {y:.2f}), "
                            f"{math.dist((x, y), b.object_pose[:2]):.2f} m from where it was "
                            "believed")
        if abs(_wrap(th - b.object_pose[2])) > math.radians(2.0):
            b.events.append(f"object heading now {math.degrees(th):.1f} deg")
        b.object_pose = (x, y, th)
        return bool(holders)

    def _correct_odometry(self, reports: Mapping[str, RobotReport]) -> None:
        """The landmark gives the object's pose in a robot's odometry frame; the object's
        pose is known from its holders, so the difference is that robot's dead-reckoning
        error, kept as a per-robot offset (Sec. VI-B, Fig. 12(e))."""
        b = self.belief
        p = self.params
        ox, oy = b.object_pose[0], b.object_pose[1]
        for rid, rep in reports.items():
            state = b.robots[rid]
            if rep.grasping is not None:
                continue
            for shot in rep.shots:
                if shot.landmark is None:
                    continue
                old = self.correction.get(rid, (0.0, 0.0))
                new = (ox - shot.landmark[0], oy - shot.landmark[1])
                jump = math.hypot(new[0] - old[0], new[1] - old[1])
                if jump > p["odometry.max_correction"]:
                    b.events.append(f"{rid} ignored a landmark fix {jump:.2f} m off")
                    continue
                if jump > 0.01:
                    b.events.append(f"{rid} corrected its odometry by {jump:.3f} m "
                                    "from the landmark on the object")
                self.correction[rid] = new
                state.landmark_fixes += 1
            state.pose = self._pose(rid, rep.pose)

    def _release_finished(self) -> None:
        """Step 1: robots whose indefinite instance is complete become free again."""
        b = self.belief
        for rid, inst in list(self.bound.items()):
            robot = b.robots[rid]
            task = self.task(inst.task)
            if robot.unheard >= self.params["unheard_release_cycles"]:
                # Not lost for ever with its silent robot: the template may offer the
                # instance (e.g. the box) to someone else. One lost report is not enough.
                del self.bound[rid]
                robot.bound = None
                b.events.append(f"{rid} released from {inst.task} {inst.id}: not heard "
                                f"for {robot.unheard} cycles")
            elif task.finished(b, inst, robot):
                del self.bound[rid]
                robot.bound = None
                b.events.append(f"{rid} finished {inst.task} {inst.id}")
            else:
                robot.bound = inst.id

    # --- the cycle -----------------------------------------------------------------------

    def cycle(self, reports: Mapping[str, RobotReport], t: float) -> CyclePlan:
        """Steps 1-6 for the cycle starting at `t`, given the robots' latest reports."""
        t0 = time.perf_counter()
        p = self.params
        b = self.belief
        first = not b.robots
        b.t = t
        b.events = []
        self._reported = set(reports)
        self._integrate(reports, t, first)
        for task in self.tasks:
            task.observe(b)
        self._release_finished()
        # Sec. II-A: "If the communication from a certain robot fails in Step 1, the robot
        # is regarded as not existing" for this cycle.
        free = [r for r in b.free_robots() if r.id in reports]
        free_ids = [r.id for r in free]

        # Step 3: the templates.
        instances: list[TaskInstance] = []
        n_min: dict[str, int] = {}
        c_nums: dict[str, float] = {}
        for task in self.tasks:
            gen = task.generate(b, free)
            instances.extend(gen.instances)
            n_min[task.name] = gen.n_min
            c_nums[task.name] = c_num(task.C_surp, task.C_lack, len(free), gen.n_min)

        # Step 4: weights and the 0-1 program with priority relaxation.
        occluders = [b.object_footprint(), *b.obstacles.polygons()]
        weights = weight_matrix(
            instances, free, c_nums, occluders,
            C0=p["C0"], C1=p["C1"], alpha_occluded=p["alpha_occluded"],
            robot_radius=p["robot.radius"],
        )
        result = self.assigner.assign(instances, free_ids, weights, n_min,
                                      time_limit=p["solver_time_limit"])

        # Step 5: suppression, then each task's motion planner.
        by_id = {i.id: i for i in instances}
        per_task: dict[str, list[Assigned]] = {task.name: [] for task in self.tasks}
        for iid, rid in result.robot_of.items():
            inst = by_id[iid]
            per_task[inst.task].append(Assigned(inst, b.robots[rid]))
            if inst.term == "indefinite":
                self.bound[rid] = inst
                b.robots[rid].bound = inst.id
                b.events.append(f"{rid} assigned {inst.task} {inst.id}")
        for rid, inst in self.bound.items():
            if inst.id not in result.robot_of:  # still bound from an earlier cycle
                per_task[inst.task].append(Assigned(inst, b.robots[rid]))
        stops = {task.name: task.stop_reason(b, per_task[task.name]) for task in self.tasks}
        reasons = set(stops.values()) - {None}
        status = next((s for s in STOP_PRECEDENCE if s in reasons),
                      min(reasons) if reasons else "move")  # type: ignore[type-var]
        why = "; ".join(task.stop_why for task in self.tasks
                        if stops[task.name] == status and task.stop_why)
        moving = status == "move"
        parts: dict[str, dict[str, CommandPart]] = {}
        for task in self.tasks:
            parts[task.name] = task.plan(b, per_task[task.name], moving)
        commands = self._commands(result, by_id, parts, moving)
        # Step 6: unassigned instances are simply not kept; only bound ones persist.
        planning_time = time.perf_counter() - t0

        record = self._record(t, status, instances, result, weights, free_ids, n_min,
                              planning_time)
        record["object"]["why"] = why
        # Progress, for deadlock detection: where things are (to 5 cm), who holds, what is
        # known, who is bound to what; not the one-cycle assignments, which may flicker.
        change_key = (
            tuple(round(v * 20) for v in b.object_pose[:2]),
            tuple((r.id, round(r.pose[0] * 20), round(r.pose[1] * 20), r.grasping)
                  for r in b.robots.values()),
            tuple(sorted((o.id, o.removable, tuple(round(v * 20) for v in o.centre))
                         for o in b.obstacles.known.values())),
            tuple(sorted((rid, inst.id) for rid, inst in self.bound.items())),
        )
        b.cycle += 1
        return CyclePlan(commands, record, status, change_key)

    def _commands(self, result: Assignment, by_id: Mapping[str, TaskInstance],
                  parts: Mapping[str, Mapping[str, CommandPart]], moving: bool
                  ) -> dict[str, RobotCommand]:
        """Merge each robot's acting half and sensing half into one command."""
        b = self.belief
        velocity = (0.0, 0.0)
        handle_parts = parts.get("handle", {})
        for part in handle_parts.values():
            if part.velocity is not None:
                velocity = part.velocity
                break
        commands = {}
        way = None  # the formation's path, computed once when a robot must leave it
        for rid, robot in b.robots.items():
            if rid not in self._reported:
                continue
            bound = self.bound.get(rid)
            act_inst = bound or by_id.get(result.act.get(rid, ""))
            sense_inst = bound or by_id.get(result.sense.get(rid, ""))
            act = parts[act_inst.task].get(rid) if act_inst else None
            sense = parts[sense_inst.task].get(rid) if sense_inst else None
            if act is None:
                # No acting instance: a holder keeps holding (moving along with the
                # others when the object moves); a robot whose sensing instance needs a
                # viewpoint goes there; anyone else keeps out of the formation's way.
                if robot.grasping is not None:
                    act = CommandPart(velocity=velocity if moving else (0.0, 0.0),
                                      grasp=robot.grasping)
                elif sense is not None and sense.path:
                    act = CommandPart(path=sense.path, speed=sense.speed)
                else:
                    if way is None:
                        way = formation_path(b)
                    out = make_way(b, robot, float(self.params["robot.radius"]), way)
                    act = CommandPart()
                    if out:
                        act = CommandPart(path=tuple(out),
                                          speed=float(self.params["robot.speed_alone"]),
                                          sensor_target=look_ahead(robot.position, out,
                                                                   out[-1], 0.0))
                        b.events.append(f"{rid} makes way for the object")
            sensor_target = (sense.sensor_target if sense is not None else None) \
                or act.sensor_target
            for part in (act, sense) if sense is not act else (act,):
                if part is not None:
                    b.events.extend(part.events)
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
                release=act.release and robot.grasping is not None and act.grasp is None,
                done_at_end=act.done_at_end,
            )
        return commands

    # --- the trace record ----------------------------------------------------------------

    def _record(self, t: float, status: str, instances: Sequence[TaskInstance],
                result: Assignment, weights: Any, free_ids: Sequence[str],
                n_min: Mapping[str, int], planning_time: float) -> dict[str, Any]:
        b = self.belief
        robots = []
        for rid, r in b.robots.items():
            bound = self.bound.get(rid)
            act = bound.id if bound else result.act.get(rid)
            sense = bound.id if bound else result.sense.get(rid)
            act_task = next((i.task for i in instances if i.id == act), None) if act else None
            robots.append({
                "id": rid, "pose": _pt(r.pose), "free": rid in free_ids,
                "sense": sense, "act": act,
                "task": bound.task if bound else act_task,
                "grasping": r.grasping,
                "heard": r.heard,
                "sensor": self.last_shot.get(rid),
            })
        rows = []
        for i in instances:
            rows.append({
                "id": i.id, "task": i.task, "ability": str(i.ability), "priority": i.priority,
                "required": i.required, "target": _pt(i.target),
                "assigned": result.robot_of.get(i.id),
            })
        w = sparse_weights(instances, free_ids, weights, result.considered)
        record: dict[str, Any] = {
            "cycle": b.cycle,
            "t": _r(t, 3),
            "object": {
                "pose": _pt(b.object_pose), "status": status,
                "subgoals": [_pt(s) for s in b.subgoals],
                "holders": [r.id for r in b.robots.values() if r.grasping is not None],
            },
            "robots": robots,
            "instances": rows,
            "weights": w,
            "n_min": dict(n_min),
            # Each task's priority level P (1 the highest): what `relaxed` drops, lowest first.
            "priority": {task.name: task.priority for task in self.tasks},
            "relaxed": list(result.relaxed),
            "objective": _r(result.objective, 3),
            "solver": {"status": result.status},
            # Wall-clock times, the only fields two runs of one seed may differ in.
            "wall": {"planning_time_s": _r(planning_time, 6),
                     "solver_time_s": _r(result.time_s, 6)},
            "known_obstacles": [
                {"id": o.id, "polygon": [_pt(c) for c in ring_of(o.polygon)],
                 "removable": o.removable, **({"robot": o.robot} if o.robot else {}),
                 **({"partial": True} if not o.complete else {})}
                for o in b.obstacles.known.values()
            ],
            "events": list(b.events),
        }
        for task in self.tasks:
            record.update(task.trace_fields(b))
        return record
