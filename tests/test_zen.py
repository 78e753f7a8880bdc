"""The simulated ZEN driver through its two doors (send / report) and the fleet's clock."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from shapely.geometry import Polygon

from cotransport.driver import Pose, RobotCommand, RobotDriver
from cotransport.geometry import rect_ring
from cotransport.spec import ObstacleSpec, RobotSpec, Scenario
from cotransport.world.fleet import SimFleet
from cotransport.world.zen import SimZenDriver

PAPER = Path(__file__).resolve().parents[1] / "configs" / "paper.yaml"
DT = 1.0 / 60.0


def make_scenario(robots: list[Pose], obstacles: tuple[ObstacleSpec, ...] = (),
                  seed: int = 0, **over: Any) -> Scenario:
    raw = yaml.safe_load(PAPER.read_text())
    params = {k: v["value"] for k, v in raw.items()}
    params.update(over)
    return Scenario(
        name="test", world_size=(10.0, 10.0), object_pose=(5.0, 5.0, 0.0), goal=(8.0, 5.0),
        robots=tuple(RobotSpec(f"r{i + 1}", p) for i, p in enumerate(robots)),
        obstacles=obstacles, params=params, seed=seed,
    )


def box(oid: str, pose: Pose, size: tuple[float, float] = (0.6, 0.4), kind: str = "box"
        ) -> ObstacleSpec:
    return ObstacleSpec(oid, kind, rect_ring(pose, size), pose, size)  # type: ignore[arg-type]


class Track:
    """Records every robot's true position after each physics step."""

    def __init__(self, fleet: SimFleet) -> None:
        self.fleet = fleet
        self.xy: dict[str, list[tuple[float, float]]] = {rid: [] for rid in fleet.drivers}

    def __call__(self) -> None:
        for rid, d in self.fleet.drivers.items():
            x, y, _ = d.true_pose()
            self.xy[rid].append((x, y))

    def max_speed(self, rid: str) -> float:
        p = np.array(self.xy[rid])
        return float(np.hypot(*np.diff(p, axis=0).T).max() / DT)


def test_the_driver_is_a_robot_driver() -> None:
    fleet = SimFleet(make_scenario([(2.0, 2.0, 0.0)]))
    driver: RobotDriver = fleet.drivers["r1"]
    assert isinstance(driver, SimZenDriver) and driver.robot_id == "r1"


def test_follows_a_path_at_running_speed_and_stops_on_the_last_waypoint() -> None:
    fleet = SimFleet(make_scenario([(2.0, 2.0, 0.0)], **{"sensor.shots_per_cycle": 0}))
    d = fleet.drivers["r1"]
    d.send(RobotCommand("r1", path=((3.0, 2.0), (3.0, 2.6)), speed=0.5, done_at_end=True))
    track = Track(fleet)
    fleet.advance(9.0, on_step=track)
    rep = d.report()
    assert math.dist(rep.pose[:2], (3.0, 2.6)) < 0.03
    assert rep.done
    assert track.max_speed("r1") <= 0.2 + 1e-6  # speed_alone caps the commanded 0.5
    assert track.max_speed("r1") > 0.19
    ys = np.array(track.xy["r1"])[:, 1]
    assert ys.max() <= 2.6 + 1e-3  # no overshoot on the final waypoint
    fleet.advance(3.0)
    assert not d.report().done  # "done" is said once per command


def test_done_only_when_asked() -> None:
    fleet = SimFleet(make_scenario([(2.0, 2.0, 0.0)]))
    d = fleet.drivers["r1"]
    d.send(RobotCommand("r1", path=((2.3, 2.0),), speed=0.2))
    fleet.advance(3.0)
    rep = d.report()
    assert not rep.done
    assert rep.pose[0] == pytest.approx(2.3, abs=0.03)


def test_unset_speed_runs_at_the_limit_and_empty_command_holds_still() -> None:
    fleet = SimFleet(make_scenario([(2.0, 2.0, 0.0)]))
    d = fleet.drivers["r1"]
    d.send(RobotCommand("r1", path=((4.0, 2.0),)))
    fleet.advance(3.0)
    x = d.report().pose[0]
    assert x - 2.0 == pytest.approx(0.6, abs=0.02)
    d.send(RobotCommand("r1"))
    fleet.advance(3.0)
    assert d.report().pose[0] - x < 0.01  # braked within a step or two


def hole(g: int) -> tuple[float, float]:
    """Grasp position g of the truck at its start pose (5, 5, 0), world frame."""
    gx, gy = make_scenario([]).params["object.grasp_positions"][g]
    return (5.0 + gx, 5.0 + gy)


def two_holders(**over: Any) -> SimFleet:
    # r1 on hole 0, r2 3 cm outside hole 1: both within grasp reach (6 cm).
    (x0, y0), (x1, y1) = hole(0), hole(1)
    out = 0.03 if y1 > 5.0 else -0.03
    return SimFleet(make_scenario([(x0, y0, 0.0), (x1, y1 + out, 0.0)], **over))


def test_grasp_in_the_first_step_and_release() -> None:
    fleet = two_holders()
    r1, r2 = fleet.drivers["r1"], fleet.drivers["r2"]
    r1.send(RobotCommand("r1", grasp=0))
    far = max(range(4), key=lambda g: math.dist(hole(g), r2.true_pose()[:2]))
    r2.send(RobotCommand("r2", grasp=far))  # across the truck: out of reach
    fleet.advance(DT)
    rep1, rep2 = r1.report(), r2.report()
    assert rep1.grasping == 0 and rep1.events == ("r1 grasped the object at position 0",)
    assert rep2.grasping is None and rep2.events == ()
    r1.send(RobotCommand("r1"))  # neither grasp nor release: keep holding
    fleet.advance(1.0)
    assert r1.report().grasping == 0
    r1.send(RobotCommand("r1", release=True))
    fleet.advance(DT)
    rep = r1.report()
    assert rep.grasping is None and rep.events == ("r1 released the object",)


def test_handling_velocity_moves_the_truck_and_is_capped() -> None:
    fleet = two_holders(**{"sensor.shots_per_cycle": 0})
    r1, r2 = fleet.drivers["r1"], fleet.drivers["r2"]
    r1.send(RobotCommand("r1", grasp=0, velocity=(0.3, 0.0)))  # over the 0.1 m/s limit
    r2.send(RobotCommand("r2", grasp=1, velocity=(0.3, 0.0)))
    track = Track(fleet)
    fleet.advance(3.0, on_step=track)
    assert [r1.report().grasping, r2.report().grasping] == [0, 1]
    x, y, th = fleet.world.truck_pose()
    # Sideways, the truck may settle anywhere within the hands' compliance.
    assert 0.24 < x - 5.0 < 0.31 and abs(y - 5.0) < 0.025 and abs(th) < 0.04
    # Once grasped, the drive never exceeds the handling speed (the first step may
    # still carry the approach).
    assert track.max_speed("r1") <= 0.1 * 1.01


def test_velocity_is_ignored_unless_grasping() -> None:
    fleet = SimFleet(make_scenario([(2.0, 2.0, 0.0)]))
    d = fleet.drivers["r1"]
    d.send(RobotCommand("r1", velocity=(0.1, 0.0)))
    fleet.advance(1.0)
    assert d.report().pose[:2] == (2.0, 2.0)


def test_approach_ends_when_the_grasp_is_made() -> None:
    x0, y0 = hole(0)
    side = 1.0 if y0 > 5.0 else -1.0
    fleet = SimFleet(make_scenario([(x0 + 1.0, y0 + 0.5 * side, 0.0)],
                                   **{"sensor.shots_per_cycle": 0}))
    d = fleet.drivers["r1"]
    # Out of the hole, back in, then (a planner's slip) on past it: the grasp ends it.
    out, past = (x0, y0 + 0.15 * side), (x0, y0 - 0.3 * side)
    d.send(RobotCommand("r1", path=(out, (x0, y0), past), grasp=0))
    fleet.advance(12.0)
    rep = d.report()
    assert rep.grasping == 0 and rep.events == ("r1 grasped the object at position 0",)
    assert math.dist(rep.pose[:2], (x0, y0)) <= 0.06  # it stopped within grasp reach
    assert fleet.world.truck_pose() == pytest.approx((5.0, 5.0, 0.0), abs=2e-3)
    # The usual approach, ending on the hole: the robot seats itself on it.
    r = SimFleet(make_scenario([(x0 + 1.0, y0 + 0.5 * side, 0.0)],
                               **{"sensor.shots_per_cycle": 0}))
    r.drivers["r1"].send(RobotCommand("r1", path=(out, (x0, y0)), grasp=0))
    r.advance(12.0)
    assert math.dist(r.drivers["r1"].report().pose[:2], (x0, y0)) < 0.01
    assert r.world.truck_pose() == pytest.approx((5.0, 5.0, 0.0), abs=2e-3)


def test_path_while_grasping_is_at_handling_speed() -> None:
    fleet = two_holders(**{"sensor.shots_per_cycle": 0})
    r1, r2 = fleet.drivers["r1"], fleet.drivers["r2"]
    r1.send(RobotCommand("r1", grasp=0))
    r2.send(RobotCommand("r2", grasp=1))
    fleet.advance(0.5)
    (x0, y0), (x1, y1) = hole(0), hole(1)
    r1.send(RobotCommand("r1", grasp=0, path=((x0 + 0.2, y0),), speed=0.2))
    r2.send(RobotCommand("r2", grasp=1, path=((x1 + 0.2, y1),), speed=0.2))
    track = Track(fleet)
    fleet.advance(3.0, on_step=track)
    assert track.max_speed("r1") <= 0.1 * 1.01  # the truck's pull may add a hair
    assert math.dist(r1.report().pose[:2], (x0 + 0.2, y0)) < 0.03
    assert fleet.world.truck_pose()[0] == pytest.approx(5.2, abs=0.03)


def test_shots_spread_over_the_cycle_and_head_aims_at_the_target() -> None:
    fleet = SimFleet(make_scenario([(2.0, 2.0, 0.0)], **{"sensor.shots_per_cycle": 3}))
    d = fleet.drivers["r1"]
    d.send(RobotCommand("r1", path=((2.6, 2.0),), speed=0.2, sensor_target=(2.0, 4.0)))
    fleet.advance(3.0)
    rep = d.report()
    assert len(rep.shots) == 3
    xs = [s.apex[0] for s in rep.shots]
    assert xs[0] < xs[1] < xs[2] == rep.pose[0]  # the last shot is at the cycle's end
    assert xs[0] == pytest.approx(2.2, abs=0.02)
    for s in rep.shots:
        assert s.apex[2] == pytest.approx(math.atan2(2.0, 2.0 - s.apex[0]))
    heading = rep.shots[-1].apex[2]
    d.send(RobotCommand("r1"))  # no target: the head keeps its heading
    fleet.advance(3.0)
    assert [s.apex[2] for s in d.report().shots] == [heading] * 3
    assert d.report().shots == ()  # the report cleared them


@pytest.mark.parametrize("partial", [False, True])
def test_detections_and_visible_region_in_a_shot(partial: bool) -> None:
    obstacles = (box("b1", (3.2, 2.0, 0.0)), box("w1", (2.0, 3.3, 0.0), (2.0, 0.2), "wall"))
    fleet = SimFleet(make_scenario([(2.0, 2.0, 0.0)], obstacles,
                                   **{"sensor.partial_outlines": partial}))
    d = fleet.drivers["r1"]
    d.send(RobotCommand("r1", sensor_target=(3.0, 2.0)))
    fleet.advance(3.0)
    (shot,) = d.report().shots
    assert len(shot.detections) == 1
    assert Polygon(shot.detections[0].polygon).centroid.x == pytest.approx(3.2)
    assert shot.detections[0].complete  # a box comes whole either way: its mark
    assert shot.landmark is None  # landmark correction is off in the paper's config
    region = Polygon(shot.visible[0])
    assert region.area < 0.39 * 0.9  # the box's shadow is cut out of the sector
    d.send(RobotCommand("r1", sensor_target=(2.0, 3.0)))
    fleet.advance(3.0)
    (shot,) = d.report().shots
    (wall,) = shot.detections
    piece = Polygon(wall.polygon)
    if not partial:  # Sec. IV: the obstacle's shape, whole
        assert wall.complete and piece.centroid.y == pytest.approx(3.3)
        assert piece.area == pytest.approx(2.0 * 0.2)
        return
    # Only the part in view, cut off where the sector ends.
    assert not wall.complete
    assert piece.within(Polygon(obstacles[1].polygon).buffer(1e-6))
    assert piece.area < 0.5 * 2.0 * 0.2
    assert sum(math.dist(a, b) for a, b in wall.cut) > 0.2


def test_zero_drift_reports_the_true_pose_exactly() -> None:
    fleet = SimFleet(make_scenario([(2.0, 2.0, 0.0)]))
    d = fleet.drivers["r1"]
    d.send(RobotCommand("r1", path=((3.0, 2.5),), speed=0.2))
    fleet.advance(3.0)
    rep = d.report()
    assert rep.pose == d.true_pose()
    assert rep.shots[0].apex[:2] == d.true_pose()[:2]


def drifting(seed: int, **over: Any) -> SimFleet:
    params = {"odometry.drift": 0.05, "odometry.landmark_correction": True,
              "sensor.landmark_noise": 0.0, **over}
    return SimFleet(make_scenario([(3.0, 5.0, 0.0)], seed=seed, **params))


def drive_and_look(fleet: SimFleet) -> tuple[tuple[float, ...], Any]:
    d = fleet.drivers["r1"]
    d.send(RobotCommand("r1", path=((3.0, 4.0), (3.8, 4.2)), sensor_target=(5.0, 5.0)))
    for _ in range(4):
        fleet.advance(3.0)
        rep = d.report()
    return rep.pose, rep.shots[-1]


def test_drift_departs_reproducibly_and_the_landmark_is_measured() -> None:
    a, b, c = drifting(1), drifting(1), drifting(2)
    pose_a, shot_a = drive_and_look(a)
    pose_b, _ = drive_and_look(b)
    pose_c, _ = drive_and_look(c)
    d = a.drivers["r1"]
    true = d.true_pose()
    err = d.odometry_error
    assert pose_a == pose_b and pose_a != pose_c  # same seed, same error
    assert math.hypot(*err) > 0.01  # about 0.05 x sqrt(1.8 m) per axis
    assert pose_a[0] - true[0] == pytest.approx(err[0])
    # The landmark: the truck's pose in the robot's odometry frame.
    assert shot_a.landmark is not None
    tx, ty, tth = a.world.truck_pose()
    assert shot_a.landmark == pytest.approx((tx + err[0], ty + err[1], tth))
    # Everything measured is shifted by the same error: the visible region too.
    assert shot_a.apex[:2] == pytest.approx(pose_a[:2])


def test_detections_land_in_the_odometry_frame() -> None:
    fleet = SimFleet(make_scenario([(3.0, 3.0, 0.0)], (box("b1", (4.2, 3.0, 0.0)),), seed=5,
                                   **{"odometry.drift": 0.2}))
    d = fleet.drivers["r1"]
    d.send(RobotCommand("r1", path=((3.0, 2.0), (3.0, 3.0)), sensor_target=(4.2, 3.0)))
    fleet.advance(12.0)
    rep = d.report()
    err = d.odometry_error
    assert math.hypot(*err) > 1e-3
    det = rep.shots[-1].detections[0]
    assert tuple(np.mean(det.polygon, axis=0)) == pytest.approx((4.2 + err[0], 3.0 + err[1]))
    apex = rep.shots[-1].apex
    region = Polygon(rep.shots[-1].visible[0])
    assert region.contains(Polygon([(apex[0] + 0.2, apex[1] - 0.01),
                                    (apex[0] + 0.3, apex[1]), (apex[0] + 0.2, apex[1] + 0.01)]))


def test_no_landmark_when_the_truck_is_out_of_view() -> None:
    fleet = drifting(1)
    d = fleet.drivers["r1"]
    d.send(RobotCommand("r1", sensor_target=(1.0, 5.0)))  # looking away
    fleet.advance(3.0)
    assert d.report().shots[0].landmark is None
