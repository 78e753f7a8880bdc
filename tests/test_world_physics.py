"""The pymunk ground truth: walls stop robots, boxes slide only while pushed, the truck
moves only when robots holding it drive, and the grasp keeps within the hand's compliance."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from shapely.geometry import Point, Polygon

from cotransport.driver import Pose, RobotCommand
from cotransport.geometry import rect_ring
from cotransport.spec import ObstacleSpec, RobotSpec, Scenario
from cotransport.world.fleet import SimFleet
from cotransport.world.physics import PhysicsWorld

PAPER = Path(__file__).resolve().parents[1] / "configs" / "paper.yaml"


def paper_params(**over: Any) -> dict[str, Any]:
    raw = yaml.safe_load(PAPER.read_text())
    params = {k: v["value"] for k, v in raw.items()}
    params.update({k.replace("__", "."): v for k, v in over.items()})
    return params


def make_scenario(robots: list[Pose], obstacles: tuple[ObstacleSpec, ...] = (),
                  object_pose: Pose = (5.0, 5.0, 0.0), seed: int = 0, **over: Any) -> Scenario:
    return Scenario(
        name="test", world_size=(10.0, 10.0), object_pose=object_pose, goal=(8.0, 5.0),
        robots=tuple(RobotSpec(f"r{i + 1}", p) for i, p in enumerate(robots)),
        obstacles=obstacles, params=paper_params(**over), seed=seed,
    )


def rect_obstacle(oid: str, kind: str, pose: Pose, size: tuple[float, float]) -> ObstacleSpec:
    return ObstacleSpec(oid, kind, rect_ring(pose, size), pose, size)  # type: ignore[arg-type]


def run(world: PhysicsWorld, steps: int, each: Any = None) -> None:
    for _ in range(steps):
        world.step()
        if each is not None:
            each()


def test_robot_pushing_into_a_wall_never_penetrates_it() -> None:
    wall = rect_obstacle("w1", "wall", (5.0, 4.2, 0.0), (3.0, 0.3))
    world = PhysicsWorld(make_scenario([(5.0, 3.0, 0.0)], (wall,)))
    poly = Polygon(wall.polygon)
    gaps: list[float] = []
    world.set_velocity("r1", 0.05, 0.2)  # obliquely into the wall, for 6 s
    run(world, 360, lambda: gaps.append(poly.distance(Point(world.robot_position("r1")))))
    assert min(gaps) > 0.2 - 3e-3  # radius minus a few millimetres of contact slop
    assert gaps[-1] < 0.2 + 2e-3  # it did reach the wall and press on it
    assert world.robot_position("r1")[0] > 5.2  # and slid along it


def test_robot_stops_at_the_workspace_border() -> None:
    world = PhysicsWorld(make_scenario([(0.5, 5.0, 0.0)]))
    xs: list[float] = []
    world.set_velocity("r1", -0.2, 0.0)
    run(world, 240, lambda: xs.append(world.robot_position("r1")[0]))
    assert min(xs) > 0.2 - 3e-3
    assert xs[-1] < 0.2 + 2e-3


def test_robots_do_not_pass_through_each_other() -> None:
    world = PhysicsWorld(make_scenario([(2.0, 2.0, 0.0), (3.0, 2.0, 0.0)]))
    d: list[float] = []
    world.set_velocity("r1", 0.2, 0.0)
    world.set_velocity("r2", -0.2, 0.0)
    run(world, 240, lambda: d.append(math.dist(world.robot_position("r1"),
                                                world.robot_position("r2"))))
    assert min(d) > 0.4 - 4e-3
    assert d[-1] < 0.4 + 2e-3


def test_pushed_box_moves_and_stops_when_the_push_stops() -> None:
    box = rect_obstacle("b1", "box", (3.0, 5.0, 0.0), (0.6, 0.4))
    world = PhysicsWorld(make_scenario([(2.4, 5.0, 0.0)], (box,)))
    start = world.box_pose("b1")
    run(world, 60)  # nobody pushes: floor friction holds it exactly
    assert world.box_pose("b1") == start
    world.set_velocity("r1", 0.2, 0.0)
    run(world, 180)
    moved = world.box_pose("b1")
    assert 0.4 < moved[0] - start[0] < 0.65  # pushed along at about the robot's speed
    assert abs(moved[1] - start[1]) < 0.03
    world.set_velocity("r1", 0.0, 0.0)
    run(world, 30)
    settled = world.box_pose("b1")
    run(world, 60)
    assert world.box_pose("b1") == pytest.approx(settled, abs=1e-9)  # stopped: friction
    assert settled[0] - moved[0] < 0.03  # and it did not coast far
    ring = world.box_rings()["b1"]
    assert Polygon(ring).area == pytest.approx(0.24)
    assert Polygon(ring).centroid.x == pytest.approx(settled[0])


def test_a_robot_cannot_push_a_box_through_a_wall() -> None:
    box = rect_obstacle("b1", "box", (3.0, 5.0, 0.0), (0.6, 0.4))
    wall = rect_obstacle("w1", "wall", (3.6, 5.0, 0.0), (0.2, 2.0))
    world = PhysicsWorld(make_scenario([(2.4, 5.0, 0.0)], (box, wall)))
    world.set_velocity("r1", 0.2, 0.0)
    run(world, 240)
    ring = world.box_rings()["b1"]
    assert ring[:, 0].max() < 3.5 + 3e-3  # the wall's face
    assert world.robot_position("r1")[0] < 2.9 - 0.2 + 4e-3  # behind the stopped box


def hole(world: PhysicsWorld, g: int) -> tuple[float, float]:
    return world.grasp_world(g)


def test_truck_does_not_move_without_robots() -> None:
    world = PhysicsWorld(make_scenario([(2.0, 2.0, 0.0), (8.0, 8.0, 0.0)]))
    start = world.truck_pose()
    run(world, 180)
    assert world.truck_pose() == start


def partner(world: PhysicsWorld, layout: str) -> int:
    """The hole beside hole 0 on the same long side, or the one diagonally across."""
    x0, y0 = world.grasp_local[0]
    for g, (x, y) in enumerate(world.grasp_local):
        if (layout == "same_side" and y == y0 and x != x0) or (
                layout == "diagonal" and x == -x0 and y == -y0):
            return g
    raise AssertionError(layout)


@pytest.mark.parametrize("layout", ["same_side", "diagonal"])
def test_two_robots_holding_move_the_truck_at_handling_speed(layout: str) -> None:
    world = PhysicsWorld(make_scenario([(2.0, 2.0, 0.0), (8.0, 8.0, 0.0)]))
    holes = (0, partner(world, layout))
    # Put the robots exactly on their holes, then grasp.
    for rid, g in zip(("r1", "r2"), holes, strict=True):
        world.robots[rid].body.position = hole(world, g)
        assert world.grasp(rid, g)
    start = world.truck_pose()
    off: list[float] = []

    def record() -> None:
        for rid, g in zip(("r1", "r2"), holes, strict=True):
            off.append(math.dist(world.robot_position(rid), hole(world, g)))

    world.set_velocity("r1", 0.1, 0.0)
    world.set_velocity("r2", 0.1, 0.0)
    run(world, 180, record)
    end = world.truck_pose()
    assert 0.24 < end[0] - start[0] < 0.31  # ~0.3 m in 3 s, less the compliance slack
    assert abs(end[1] - start[1]) < 0.01
    assert abs(end[2] - start[2]) < 0.04  # not turning much (within the compliance)
    assert max(off) < 0.025 + 0.1 / 60 + 1e-4  # the hand's +-25 mm stroke holds (+ v dt)


def test_grasp_keeps_a_pulling_robot_within_compliance_and_release_frees_it() -> None:
    world = PhysicsWorld(make_scenario([(2.0, 2.0, 0.0)]))
    world.robots["r1"].body.position = hole(world, 0)
    assert world.grasp("r1", 0) and world.grasping("r1") == 0
    off: list[float] = []
    side = 1.0 if world.grasp_local[0][1] > 0 else -1.0
    world.set_velocity("r1", 0.0, 0.1 * side)  # pull away from the truck at handling speed
    run(world, 180, lambda: off.append(math.dist(world.robot_position("r1"), hole(world, 0))))
    # The slide joint acts once stretched: it may overshoot by one step's travel (v dt).
    assert 0.02 < max(off) < 0.025 + 0.1 / 60 + 1e-4
    assert side * (world.truck_pose()[1] - 5.0) > 0.2  # one robot (60 N) drags it (20 N)
    assert world.release("r1") and world.grasping("r1") is None
    assert not world.release("r1")
    y = world.truck_pose()[1]
    run(world, 120)
    assert side * (world.robot_position("r1")[1] - hole(world, 0)[1]) > 0.2  # free
    assert world.truck_pose()[1] == pytest.approx(y, abs=0.01)


def test_grasping_robot_overlaps_the_truck_without_collision() -> None:
    world = PhysicsWorld(make_scenario([(2.0, 2.0, 0.0)]))
    g = hole(world, 0)
    inward = -0.02 if world.grasp_local[0][1] > 0 else 0.02
    world.robots["r1"].body.position = (g[0], g[1] + inward)  # 2 cm into the truck
    assert world.grasp("r1", 0)
    run(world, 30)
    assert world.truck_pose() == pytest.approx((5.0, 5.0, 0.0), abs=1e-3)


def test_a_hole_takes_one_robot() -> None:
    world = PhysicsWorld(make_scenario([(2.0, 2.0, 0.0), (8.0, 8.0, 0.0)]))
    assert world.grasp("r1", 0)
    assert not world.grasp("r2", 0)


def test_ground_truth_is_json_ready() -> None:
    obstacles = (rect_obstacle("b1", "box", (3.0, 3.0, 0.2), (0.6, 0.4)),
                 rect_obstacle("w1", "wall", (7.0, 2.0, 0.0), (2.0, 0.3)))
    fleet = SimFleet(make_scenario([(2.0, 2.0, 0.5)], obstacles))
    fleet.drivers["r1"].send(RobotCommand("r1", path=((2.5, 2.0),)))
    fleet.advance(1.0)
    gt = json.loads(json.dumps(fleet.ground_truth().to_dict()))
    assert gt["object_poses"][0] == pytest.approx([5.0, 5.0, 0.0])
    assert gt["robots"][0]["id"] == "r1"
    assert gt["robots"][0]["pose"][2] == pytest.approx(0.5)  # the omni base does not turn
    assert [o["id"] for o in gt["obstacles"]] == ["b1", "w1"]
    assert [o["type"] for o in gt["obstacles"]] == ["box", "wall"]
    b1 = np.array(gt["obstacles"][0]["polygon"])
    assert b1.shape == (4, 2)
    assert np.allclose(b1, np.array(rect_ring((3.0, 3.0, 0.2), (0.6, 0.4))), atol=1e-9)


def test_non_convex_wall_blocks_in_its_notch() -> None:
    ring = ((6.0, 6.0), (8.0, 6.0), (8.0, 8.0), (7.7, 8.0), (7.7, 6.3), (6.0, 6.3))  # an L
    wall = ObstacleSpec("w1", "wall", ring)
    world = PhysicsWorld(make_scenario([(7.0, 7.5, 0.0)], (wall,)))
    world.set_velocity("r1", 0.0, -0.2)
    run(world, 240)
    assert world.robot_position("r1")[1] > 6.3 + 0.2 - 3e-3


def test_releasing_from_inside_the_compliance_does_not_kick_the_truck() -> None:
    world = PhysicsWorld(make_scenario([(2.0, 2.0, 0.0)]))
    g = hole(world, 0)
    side = 1.0 if world.grasp_local[0][1] > 0 else -1.0
    world.robots["r1"].body.position = (g[0], g[1] - side * 0.024)  # base overlaps truck
    assert world.grasp("r1", 0)
    run(world, 30)
    world.release("r1")
    world.set_velocity("r1", 0.0, 0.1 * side)  # back off, as a released robot does
    run(world, 120)
    assert world.truck_pose() == pytest.approx((5.0, 5.0, 0.0), abs=1e-6)
    # Once apart, the robot collides with the truck again.
    world.set_velocity("r1", 0.0, -0.1 * side)
    gaps: list[float] = []
    run(world, 240, lambda: gaps.append(
        Polygon(world.truck_ring()).distance(Point(world.robot_position("r1")))))
    assert min(gaps) > 0.2 - 3e-3
    assert world.truck_pose()[1] * side < 5.0 * side - 0.1  # pushed, not passed through


def test_a_grasp_from_within_reach_does_not_jerk_the_truck_and_then_tightens() -> None:
    world = PhysicsWorld(make_scenario([(2.0, 2.0, 0.0)]))
    g = hole(world, 0)
    side = 1.0 if world.grasp_local[0][1] > 0 else -1.0
    world.robots["r1"].body.position = (g[0], g[1] + 0.05 * side)  # 5 cm out
    assert world.grasp("r1", 0)
    run(world, 30)
    assert world.truck_pose() == pytest.approx((5.0, 5.0, 0.0), abs=1e-9)
    world.set_velocity("r1", 0.0, -0.1 * side)  # into the hole ...
    run(world, 30)
    world.set_velocity("r1", 0.0, 0.1 * side)  # ... and pull: the stroke is back to 25 mm
    off: list[float] = []
    run(world, 60, lambda: off.append(math.dist(world.robot_position("r1"), hole(world, 0))))
    assert 0.02 < max(off) < 0.025 + 0.1 / 60 + 1e-4
