"""The simulated RIKEN ZEN: an omnidirectional base, a stick-slider hand, a sensor head.

Sec. VI-A: "Each robot controls itself on the basis of the received command (task and
target position) and then reports the environmental information it has acquired." and
"Each robot inserts its stick slider into one of the holes of the object to 'grasp' and
takes it out of there to 'release'." Table II: 0.2 m/s running alone, 0.1 m/s handling.
Sec. VI-B: dead-reckoning error, corrected "by measuring the landmark put on the handling
object".

`send` and `report` are the planner's only door (`cotransport.driver.RobotDriver`); a real
ZEN's driver would implement just those two. Everything else here (`begin_cycle`,
`control`, `after_step`, `true_pose`) is how the simulated fleet makes time pass.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from cotransport.driver import Point, Pose, RobotCommand, RobotReport, SensorShot
from cotransport.world.physics import PhysicsWorld
from cotransport.world.sensing import (
    MIN_VISIBLE_OUTLINE,
    detections,
    disc,
    outline_pieces,
    rings_of,
    sector_shadows,
    unshadowed,
    visible_outline,
)

#: Gain of the final approach, 1/s: v = K d. K * dt << 1 and the deceleration it asks for
#: (K * v <= 0.6 m/s^2) is far below what the drive gives (60 N / 20 kg), so the robot
#: settles on the last waypoint without overshoot.
APPROACH_GAIN = 3.0
#: Truck outline that must be in view for its landmark to be measured (m).
LANDMARK_OUTLINE = 0.3
_NORMALS_BLOCK = 4096


class SimZenDriver:
    """One simulated ZEN robot, implementing `cotransport.driver.RobotDriver`.

    Acting: follow `cmd.path` (odometry frame, which is what the robot believes to be the
    world frame) at min(cmd.speed, limit), the limit being `robot.speed_handling` while
    grasping and `robot.speed_alone` otherwise; or, while grasping, drive at the constant
    `cmd.velocity` capped at the handling speed. A grasp made during a command ends that
    command's approach: the base goes straight to the path's end if that is the hole, and
    holds still otherwise. Sensing: the head aims at
    `cmd.sensor_target` and takes `sensor.shots_per_cycle` shots per cycle, the last at
    the cycle's end. Odometry: the reported pose is the true pose plus a random-walk
    dead-reckoning error; everything the robot measures relative to itself (visible
    region, detections, landmark) is expressed in that same odometry frame.
    """

    def __init__(
        self,
        robot_id: str,
        world: PhysicsWorld,
        params: Mapping[str, Any],
        odometry_rng: np.random.Generator,
        sensing_rng: np.random.Generator,
        miss_p: float = 0.0,
        miss_rng: np.random.Generator | None = None,
    ) -> None:
        self.robot_id = robot_id
        self.world = world
        self._odo_rng = odometry_rng
        self._sense_rng = sensing_rng
        # Faults (cotransport.faults): each shot lost with probability miss_p.
        self._miss_p = miss_p if miss_rng is not None else 0.0
        self._miss_rng = miss_rng
        self.broken = False
        self.speed_alone = float(params["robot.speed_alone"])
        self.speed_handling = float(params["robot.speed_handling"])
        self.grasp_reach = float(params["robot.grasp_reach"])
        self.tolerance = float(params["robot.arrive_tolerance"])
        self.radius = float(params["robot.radius"])
        self.range = float(params["sensor.range"])
        self.angle_deg = float(params["sensor.angle_deg"])
        self.shots_per_cycle = int(params["sensor.shots_per_cycle"])
        self.position_noise = float(params["sensor.position_noise"])
        self.detect_fraction = float(params["sensor.detect_fraction"])
        self.drift = float(params["odometry.drift"])
        self.landmark_correction = bool(params["odometry.landmark_correction"])
        self.landmark_noise = float(params["sensor.landmark_noise"])
        self.partial_outlines = bool(params["sensor.partial_outlines"])
        self.bounds = (0.0, 0.0, world.world_size[0], world.world_size[1])

        self._base = world.robots[robot_id]  # body, drive and grasp of this robot
        x, y, th = world.robot_pose(robot_id)
        self._pos: Point = (x, y)  # true position, read lazily after each physics step
        self._stale = False
        self._vel: Point = (0.0, 0.0)  # last velocity commanded to the drive
        self._angle = th  # the base never turns (infinite moment)
        self._err = [0.0, 0.0]  # accumulated dead-reckoning error, world frame (m)
        self._normals: list[float] = []
        self._heading = th  # sensor head heading (rad)
        self._target: Point | None = None

        self._cmd: RobotCommand | None = None
        self._fresh = False  # a command arrived since the last cycle began
        self._wp = 0
        self._reached = False
        self._release_pending = False
        self._arrived = False  # grasped during this command, away from its path's end

        self._step = 0
        self._shot_steps: frozenset[int] = frozenset()
        self._shots: list[SensorShot] = []
        self._events: list[str] = []
        self._done = False

    # --- the planner's door -------------------------------------------------------------

    def send(self, command: RobotCommand) -> None:
        """Take the orders for the next cycle, replacing the previous ones."""
        if command.robot_id != self.robot_id:
            raise ValueError(f"command for {command.robot_id} sent to {self.robot_id}")
        if self.broken:
            return  # nobody is listening
        self._cmd = command
        self._fresh = True
        self._wp = 0
        self._reached = False
        self._arrived = False
        self._release_pending = command.release
        self._target = command.sensor_target  # None: the head keeps its heading

    def report(self) -> RobotReport | None:
        """Pose (odometry), grasp state, and the shots, events and completion since the
        previous report; the buffers are cleared. None once broken down: it sends nothing."""
        if self.broken:
            return None
        ox, oy = self._odom_position()
        rep = RobotReport(
            robot_id=self.robot_id,
            pose=(ox, oy, self._angle),
            grasping=self.world.grasping(self.robot_id),
            holding=self.world.holding(self.robot_id),
            shots=tuple(self._shots),
            done=self._done,
            events=tuple(self._events),
        )
        self._shots.clear()
        self._events.clear()
        self._done = False
        return rep

    # --- the simulated clock's side -----------------------------------------------------

    def begin_cycle(self, n_steps: int) -> None:
        """Spread the cycle's shots over its `n_steps` physics steps, the last at its end."""
        cmd = self._cmd
        if not self._fresh and cmd is not None and cmd.velocity is not None:
            # No new orders (a lost command): a velocity is an order for one cycle, so the
            # robot stops there, keeping its grasp; a path is followed to its end.
            self._cmd = RobotCommand(self.robot_id, task=cmd.task, grasp=cmd.grasp,
                                     sensor_target=cmd.sensor_target,
                                     grasp_object=cmd.grasp_object)
        self._fresh = False
        k = max(self.shots_per_cycle, 0)
        self._step = 0
        self._shot_steps = frozenset(
            max(1, round(i * n_steps / k)) for i in range(1, k + 1)
        ) if n_steps > 0 else frozenset()

    def control(self, dt: float) -> None:
        """Set the base's velocity for the coming physics step (and grasp or release)."""
        cmd = self._cmd
        if cmd is None:
            return
        world, rid = self.world, self.robot_id
        if self._release_pending:
            self._release_pending = False
            if world.release(rid):
                self._events.append(f"{rid} released the object")
        grasp = self._base.grasp
        held = None if grasp is None else (grasp[0], self._base.holding)
        g = cmd.grasp
        if g is not None and held != (g, cmd.grasp_object):
            gx, gy = world.grasp_world(g, cmd.grasp_object)
            px, py = self._true_xy()
            # The stick slider finds the hole by contact: true positions, not odometry.
            if math.hypot(gx - px, gy - py) <= self.grasp_reach:
                if held is not None and world.release(rid):
                    self._events.append(f"{rid} released the object")
                if world.grasp(rid, g, cmd.grasp_object):
                    held = (g, cmd.grasp_object)
                    self._on_grasp(cmd, (gx, gy))
                    self._events.append(f"{rid} grasped the object at position {g}")

        if cmd.velocity is not None and held is not None:
            vx, vy = cmd.velocity
            v = math.hypot(vx, vy)
            if v > self.speed_handling:
                vx, vy = vx * self.speed_handling / v, vy * self.speed_handling / v
            self._drive(vx, vy)
        elif cmd.path and not self._arrived:
            limit = self.speed_handling if held is not None else self.speed_alone
            # A command without a speed means "as fast as allowed" (RobotCommand's default
            # of 0 would otherwise leave the robot standing).
            speed = min(cmd.speed, limit) if cmd.speed > 0.0 else limit
            self._follow(cmd, speed)
        else:
            self._drive(0.0, 0.0)

    def _on_grasp(self, cmd: RobotCommand, hole: Point) -> None:
        """The stick slider is in: the path was the approach to the hole. Go straight to
        its end if that is the hole (seating the hand), else stop: following the rest
        would drag the truck about."""
        if not cmd.path:
            return
        end = cmd.path[-1]
        ox, oy = self._odom_position()
        px, py = self._true_xy()
        # The end in true terms: where the robot believes it is relative to it.
        tx, ty = end[0] - ox + px, end[1] - oy + py
        if math.hypot(tx - hole[0], ty - hole[1]) <= self.grasp_reach:
            self._wp = len(cmd.path) - 1
        else:
            self._arrived = True

    def _drive(self, vx: float, vy: float) -> None:
        # Only touch pymunk when the command changes: a held velocity costs nothing.
        if (vx, vy) != self._vel:
            self._vel = (vx, vy)
            self._base.control.velocity = (vx, vy)

    def _true_xy(self) -> Point:
        if self._stale:
            x, y = self._base.body.position
            self._pos = (x, y)
            self._stale = False
        return self._pos

    def _follow(self, cmd: RobotCommand, speed: float) -> None:
        path = cmd.path
        px, py = self._true_xy()
        ox = px + self._err[0]
        oy = py + self._err[1]
        last = len(path) - 1
        while True:
            wx, wy = path[self._wp]
            dx, dy = wx - ox, wy - oy
            d = math.hypot(dx, dy)
            if self._wp < last and d <= self.tolerance:
                self._wp += 1
                continue
            break
        if self._wp == last:
            if d <= self.tolerance and not self._reached:
                self._reached = True
                if cmd.done_at_end:
                    self._done = True
            v = min(speed, APPROACH_GAIN * d)
        else:
            v = speed
        if d > 1e-9:
            self._drive(v * dx / d, v * dy / d)
        else:
            self._drive(0.0, 0.0)

    def after_step(self) -> None:
        """Integrate odometry over the step just taken; take a shot if one is due."""
        if self.drift > 0.0:
            x, y = self._base.body.position
            d = math.hypot(x - self._pos[0], y - self._pos[1])
            if d > 0.0:
                # Random walk whose variance grows with the distance travelled: after L
                # metres the error has std drift x sqrt(L x 1 m), whatever the step rate.
                if len(self._normals) < 2:
                    self._normals = self._odo_rng.standard_normal(_NORMALS_BLOCK).tolist()
                s = self.drift * math.sqrt(d)
                self._err[0] += s * self._normals.pop()
                self._err[1] += s * self._normals.pop()
            self._pos = (x, y)
        else:
            self._stale = True  # without drift, read the position only when it is needed
        self._step += 1
        if self._step in self._shot_steps and not self.broken:
            if self._miss_p > 0.0 and self._miss_rng.random() < self._miss_p:  # type: ignore[union-attr]
                self._aim()  # the head still turns; the exposure is lost whole
            else:
                self._shots.append(self.shoot())

    # --- sensing ------------------------------------------------------------------------

    def _odom_position(self) -> Point:
        px, py = self._true_xy()
        return (px + self._err[0], py + self._err[1])

    def _aim(self) -> None:
        if self._target is not None:
            ox, oy = self._odom_position()
            tx, ty = self._target[0] - ox, self._target[1] - oy
            if tx * tx + ty * ty > 1e-12:
                self._heading = math.atan2(ty, tx)

    def shoot(self) -> SensorShot:
        """One exposure: aim the head, compute the visible region, find obstacles.

        The sector is cast from the true position; what it finds is expressed in the
        odometry frame, i.e. shifted by the current dead-reckoning error.
        """
        world = self.world
        ox, oy = self._odom_position()
        self._aim()
        px, py = self._true_xy()
        # Only the bodies near the sensor (not every body in the world, as a shot once
        # looked at): those the reach test of `sector_shadows` can keep, a superset of them
        # from pymunk's index (moving bodies) and an STRtree (walls), each kind in the
        # world's order. The shot is the one the whole world gives: far bodies cast no
        # shadow (the reach test drops them), show no outline (the visible region lies
        # within the range) and draw no noise; the lists keep the whole lists' order.
        reach = self.range
        near_robots, near_boxes, near_trucks = world.bodies_near(
            px, py, reach + 2.0 * world.moving_radius)
        others = [rid for rid in near_robots if rid != self.robot_id]
        truck_ids = [0, *(k for k in near_trucks if k > 0)]  # the first one always
        trucks = [world.truck_ring(k) for k in truck_ids]
        boxes = [world.box_ring(bid) for bid in near_boxes]
        pieces_near = world.wall_pieces_near(px, py, reach)
        occluders = [disc(world.robots[rid].body.position, self.radius) for rid in others]
        first_box = len(occluders) + 1
        occluders += [trucks[0], *boxes, *(world.wall_pieces[k] for k in pieces_near),
                      *trucks[1:]]
        view, cast = sector_shadows((px, py, self._heading), reach, self.angle_deg,
                                    occluders, self.bounds)
        vis = unshadowed(view, cast)
        err = (self._err[0], self._err[1])
        # Boxes and walls are detected; working robots and the truck are known to the planner.
        # A robot that broke down is a passive body like any other: seen, it is mapped
        # (the planner does not know it is a robot; by its size it may be pushed aside).
        broken = sorted(rid for rid in others if rid in world.broken)
        walls = world.walls_near(px, py, reach + 0.01)
        obstacles = [*boxes, *(world.wall_rings[wid] for wid in walls),
                     *(disc(world.robots[rid].body.position, self.radius) for rid in broken)]
        n_trucks = len(trucks)
        lengths, perimeters = visible_outline(vis, [*obstacles, *trucks])
        need = np.minimum(self.detect_fraction * perimeters[:-n_trucks], MIN_VISIBLE_OUTLINE)
        mask = lengths[:-n_trucks] >= need - 1e-12
        # What is measured of each seen obstacle (with sensor.partial_outlines; else
        # every footprint whole, as Sec. IV assumes). A box carries a mark that gives its
        # model (Sec. VI-A: "we put a mark on the side of a movable object and give
        # robots its size ... beforehand"): seen, its whole footprint is known. Of
        # anything else only the part in the sensor's field is, cut off where the field
        # ends or another body hides it.
        pieces: list[np.ndarray] = list(obstacles)
        cuts: list[tuple[tuple[Point, Point], ...]] = [()] * len(obstacles)
        unmarked = mask.copy()
        unmarked[: len(boxes)] = False
        if self.partial_outlines and cast is not None and unmarked.any():
            # Each obstacle's own occluders (its shadow does not hide its shape), as
            # indices into this shot's `occluders`.
            first_piece = first_box + len(boxes)
            slot = {k: first_piece + i for i, k in enumerate(pieces_near)}
            owners = [frozenset({first_box + k}) for k in range(len(boxes))]
            owners += [frozenset(slot[k] for k in world.wall_piece_index[wid] if k in slot)
                       for wid in walls]
            owners += [frozenset({others.index(rid)}) for rid in broken]
            idx = np.flatnonzero(unmarked)
            for k, (piece, cut) in zip(idx, outline_pieces(
                    view, cast, [obstacles[k] for k in idx], [owners[k] for k in idx]),
                    strict=True):
                pieces[k], cuts[k] = piece, cut
        dets = detections(pieces, mask, self._sense_rng, self.position_noise, offset=err,
                          cuts=cuts)
        landmark: Pose | None = None
        # The first object whose mark is in view (the head reads one mark a shot).
        seen = [truck_ids[k] for k in range(n_trucks)
                if lengths[len(obstacles) + k] >= LANDMARK_OUTLINE]
        which = seen[0] if seen else 0
        if seen:
            # Sec. VI-B: the landmark on the object gives its pose relative to the robot,
            # heading included; whether the planner corrects odometry with it is its
            # choice (odometry.landmark_correction), the measurement is always made.
            bx, by, bth = world.truck_pose(which)
            # The mark is measured at close range, far better than an obstacle's shape.
            if self.landmark_noise > 0.0:
                nx, ny, nth = self._sense_rng.normal(0.0, self.landmark_noise, 3)
            else:
                nx = ny = nth = 0.0
            # Heading error: the position error across the object's length.
            landmark = (bx + err[0] + float(nx), by + err[1] + float(ny),
                        bth + float(nth) / float(world.trucks[which].size[0]))
        return SensorShot(apex=(ox, oy, self._heading), visible=rings_of(vis, err),
                          detections=dets, landmark=landmark, landmark_object=which)

    # --- for the simulation (not the planner) ----------------------------------------

    def break_down(self) -> bool:
        """The breakdown fault: stop for good, let go of the object, never report again.

        The body stays in the world, braked (the drive holds zero velocity with its force
        limit), a passive obstacle. Returns whether the robot was holding the object.
        """
        if self.broken:
            return False
        self.broken = True
        self.world.broken.add(self.robot_id)
        held = self.world.release(self.robot_id)
        self._cmd = None
        self._release_pending = False
        self._drive(0.0, 0.0)
        self._shots.clear()
        self._events.clear()
        self._done = False
        return held

    def true_pose(self) -> Pose:
        """Ground truth of the base, for the fleet's ground truth and for tests."""
        px, py = self._true_xy()
        return (px, py, self._angle)

    @property
    def odometry_error(self) -> Point:
        return (self._err[0], self._err[1])

    @property
    def sensor_heading(self) -> float:
        return self._heading
