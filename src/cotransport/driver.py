"""The door between the planner and a robot: commands in, reports out.

Sec. VI-A: "Each robot controls itself on the basis of the received command (task and
target position) and then reports the environmental information it has acquired."

These messages are plain, immutable data, so that the simulated ZEN driver
(`cotransport.world.zen`) and a real robot's driver can stand in each other's place. This
module imports neither physics nor plotting: the planning core depends on it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Protocol

from cotransport.record import Motion, Truth

Point = tuple[float, float]
Pose = tuple[float, float, float]  # x (m), y (m), heading (rad)
Ring = tuple[Point, ...]  # a polygon's exterior, counter-clockwise, not closed


@dataclass(frozen=True, slots=True)
class RobotCommand:
    """One robot's orders for the next cycle.

    The acting part moves the base: either follow `path` (waypoints, world frame) at up to
    `speed`, or, while holding the object, drive at the constant `velocity` (the object's
    velocity: handling is a translation without turning, Sec. IV-C). The sensing part turns
    the sensor head towards `sensor_target`. An empty path and no velocity holds the base
    still.

    Grasping (the ZEN stick slider, Sec. VI-A): `grasp=g` takes hold of grasp position g on
    arrival within reach (and keeps holding it if already held); `release=True` lets go.
    Neither keeps the current grasp state. `done_at_end` asks the robot to declare "done"
    when it reaches the final waypoint (the displacing task's completion, Sec. IV-B).
    """

    robot_id: str
    task: str | None = None  # the acting (or sense+act) task, for the driver's log
    path: tuple[Point, ...] = ()
    speed: float = 0.0
    velocity: Point | None = None
    sensor_target: Point | None = None
    grasp: int | None = None
    release: bool = False
    done_at_end: bool = False
    #: Which object's grasp position `grasp` names (its index among the scenario's
    #: objects); 0, the first, when there is one.
    grasp_object: int = 0


@dataclass(frozen=True, slots=True)
class Detection:
    """What a sensor saw of one obstacle: its footprint as measured (world frame).

    Sec. IV: "robots can detect the attributes of a nearby obstacle (distance to obstacles,
    obstacles' shape) inside the limited stretch of their sensing area". Occlusion decides
    whether an obstacle is seen at all; the footprint carries the measurement noise of the
    sensor, if any. The planner, not the driver, decides what it is and merges repeats.
    """

    polygon: Ring
    #: Where the measured outline runs into unseen or occluded space (segments of
    #: `polygon`'s boundary that are not the obstacle's outline): empty when the whole
    #: footprint was in the sensor's field, so its size is known.
    cut: tuple[tuple[Point, Point], ...] = ()

    @property
    def complete(self) -> bool:
        return not self.cut


@dataclass(frozen=True, slots=True)
class SensorShot:
    """One exposure of the sensor: where it was, what it could see, and what it found.

    `visible` is the sector (range, interior angle) minus the shadows of every body in it,
    as one or more polygons; the timer grid resets the cells whose centres lie inside.
    `landmark` is the object's pose as measured from its landmark, when the landmark on
    the handling object was in view (used to correct odometry, Sec. VI-B).
    """

    apex: Pose  # sensor position and the heading of the sector's axis (odometry frame)
    visible: tuple[Ring, ...]
    detections: tuple[Detection, ...] = ()
    landmark: Pose | None = None
    #: Which object's landmark `landmark` is (its index among the objects).
    landmark_object: int = 0


@dataclass(frozen=True, slots=True)
class RobotReport:
    """What a robot tells the planner at the end of a cycle."""

    robot_id: str
    pose: Pose  # odometry estimate
    grasping: int | None  # index of the grasp position held, if any
    holding: int = 0  # ... of which object (its index among the objects), when grasping
    shots: tuple[SensorShot, ...] = ()
    done: bool = False  # reached the end of a `done_at_end` path during the last cycle
    events: tuple[str, ...] = field(default=())  # readable driver-level events


class RobotDriver(Protocol):
    """One robot, simulated or real."""

    robot_id: str

    def send(self, command: RobotCommand) -> None:
        """Take the orders for the next cycle (replacing the previous ones)."""

    def report(self) -> RobotReport | None:
        """Report pose, grasp state and what was sensed since the last report; None when
        nothing is heard from the robot (a breakdown, a real robot's time-out)."""


class Fleet(Protocol):
    """The robots together with whatever makes time pass for them.

    The simulated fleet steps pymunk for `duration` seconds; a real one would wait for the
    wall clock (the pattern of simpy's RealtimeEnvironment: only the time driver differs).

    `drivers` and `advance` are what every fleet has. The rest are capabilities a fleet
    may have, for the trace only (the planner never reads them): a fleet that subclasses
    `Fleet` gets the defaults here, "nothing to tell", and overrides what it can tell.
    """

    drivers: Mapping[str, RobotDriver]

    def advance(self, duration: float) -> None:
        """Let the robots execute their commands for `duration` seconds (Step 7)."""

    def drain_faults(self) -> list[str]:
        """The injected faults that happened since the last call, readable (the trace's
        `faults`, with the communication link's); a fleet that injects none: none."""
        return []

    def ground_truth(self) -> Truth | None:
        """The true state (the trace's `truth`: docs/trace.md); None when the fleet does
        not know it (real robots)."""
        return None

    def drain_motion(self) -> Motion | None:
        """The true poses sampled during the last `advance` (the trace's `truth.motion`);
        None when the fleet samples none."""
        return None
