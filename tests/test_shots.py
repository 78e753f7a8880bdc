"""SimZenDriver.shoot looks only at the bodies near the sensor: every
shot must be the one the whole world gives. The reference below is the shot as it was
computed before (every robot, box and wall piece in the world), kept verbatim."""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from cotransport.driver import Point, Pose, SensorShot
from cotransport.geometry import rect_ring
from cotransport.spec import ObjectSpec, ObstacleSpec, RobotSpec, Scenario
from cotransport.world.fleet import SimFleet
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
from cotransport.world.zen import LANDMARK_OUTLINE, SimZenDriver

PAPER = Path(__file__).resolve().parents[1] / "configs" / "paper.yaml"


def whole_world_shot(self: SimZenDriver) -> SensorShot:
    """One exposure: aim the head, compute the visible region, find obstacles.

    The sector is cast from the true position; what it finds is expressed in the
    odometry frame, i.e. shifted by the current dead-reckoning error.
    """
    world = self.world
    ox, oy = self._odom_position()
    self._aim()
    px, py = self._true_xy()
    trucks = [world.truck_ring(k) for k in range(len(world.trucks))]
    boxes = list(world.box_rings().values())
    others = [rid for rid in world.robots if rid != self.robot_id]
    occluders = [disc(world.robots[rid].body.position, self.radius) for rid in others]
    first_box = len(occluders) + 1
    occluders += [trucks[0], *boxes, *world.wall_pieces, *trucks[1:]]
    view, cast = sector_shadows(
        (px, py, self._heading), self.range, self.angle_deg, occluders, self.bounds
    )
    vis = unshadowed(view, cast)
    err = (self._err[0], self._err[1])
    # Boxes and walls are detected; working robots and the truck are known to the planner.
    # A robot that broke down is a passive body like any other: seen, it is mapped
    # (the planner does not know it is a robot; by its size it may be pushed aside).
    broken = [rid for rid in sorted(world.broken) if rid != self.robot_id]
    obstacles = [
        *boxes,
        *world.wall_rings.values(),
        *(disc(world.robots[rid].body.position, self.radius) for rid in broken),
    ]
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
        # Each obstacle's own occluders (its shadow does not hide its shape).
        first_piece = first_box + len(boxes)
        owners = [frozenset({first_box + k}) for k in range(len(boxes))]
        owners += [
            frozenset(first_piece + k for k in world.wall_piece_index[wid])
            for wid in world.wall_rings
        ]
        owners += [frozenset({others.index(rid)}) for rid in broken]
        idx = np.flatnonzero(unmarked)
        for k, (piece, cut) in zip(
            idx,
            outline_pieces(view, cast, [obstacles[k] for k in idx], [owners[k] for k in idx]),
            strict=True,
        ):
            pieces[k], cuts[k] = piece, cut
    dets = detections(pieces, mask, self._sense_rng, self.position_noise, offset=err, cuts=cuts)
    landmark: Pose | None = None
    # The first object whose mark is in view (the head reads one mark a shot).
    seen = [k for k in range(n_trucks) if lengths[len(obstacles) + k] >= LANDMARK_OUTLINE]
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
        landmark = (
            bx + err[0] + float(nx),
            by + err[1] + float(ny),
            bth + float(nth) / float(world.trucks[which].size[0]),
        )
    return SensorShot(
        apex=(ox, oy, self._heading),
        visible=rings_of(vis, err),
        detections=dets,
        landmark=landmark,
        landmark_object=which,
    )


GRASPS = ((0.3, 0.5), (-0.3, -0.5), (-0.3, 0.5), (0.3, -0.5))
OBJECTS = (
    ObjectSpec("o1", (8.0, 8.0, 0.0), (12.0, 12.0), (1.2, 0.6), GRASPS),
    ObjectSpec("o2", (3.0, 3.0, 0.4), (12.0, 3.0), (1.2, 0.6), GRASPS),
    ObjectSpec("o3", (12.5, 9.0, 1.2), (3.0, 12.0), (1.6, 0.8), GRASPS, own_size=True),
)


def crowd(seed: int, n_robots: int, n_boxes: int, size: float = 16.0, **over) -> Scenario:
    """Robots, boxes and walls (an L-shaped one among them: pieces) strewn over a floor
    round three objects on their trucks."""
    rng = np.random.default_rng(seed)
    raw = yaml.safe_load(PAPER.read_text())
    params = {k: v["value"] for k, v in raw.items()}
    params.update(over)
    cells = rng.permutation(
        [
            (x, y)
            for x in range(1, int(size) - 1)
            for y in range(1, int(size) - 1)
            if all(math.dist((x, y), o.pose[:2]) > 1.5 for o in OBJECTS)
        ]
    )
    robots = tuple(
        RobotSpec(
            f"r{i + 1}", (float(x) + rng.uniform(-0.2, 0.2), float(y) + rng.uniform(-0.2, 0.2), 0.0)
        )
        for i, (x, y) in enumerate(cells[:n_robots])
    )
    obstacles = []
    for i, (x, y) in enumerate(cells[n_robots : n_robots + n_boxes]):
        pose: Pose = (float(x) + 0.5, float(y) + 0.5, float(rng.uniform(0.0, math.pi)))
        obstacles.append(
            ObstacleSpec(f"b{i + 1}", "box", rect_ring(pose, (0.6, 0.4)), pose, (0.6, 0.4))
        )
    el = ((3.0, 12.0), (7.0, 12.0), (7.0, 12.3), (3.3, 12.3), (3.3, 15.0), (3.0, 15.0))
    obstacles.append(ObstacleSpec("w1", "wall", el))
    obstacles.append(
        ObstacleSpec(
            "w2", "wall", rect_ring((12.0, 4.0, 0.3), (5.0, 0.3)), (12.0, 4.0, 0.3), (5.0, 0.3)
        )
    )
    return Scenario(
        name="crowd",
        world_size=(size, size),
        object_pose=OBJECTS[0].pose,
        goal=OBJECTS[0].goal,
        objects=OBJECTS,
        robots=robots,
        obstacles=tuple(obstacles),
        params=params,
        seed=seed,
    )


@pytest.mark.parametrize(("seed", "partial"), [(1, False), (2, True), (3, True)])
def test_shots_are_those_of_the_whole_world(seed: int, partial: bool) -> None:
    scenario = crowd(
        seed,
        60,
        40,
        **{
            "sensor.partial_outlines": partial,
            "sensor.position_noise": 0.01,
            "sensor.landmark_noise": 0.01,
        },
    )
    fleet = SimFleet(scenario)
    world = fleet.world
    rng = np.random.default_rng(seed)
    ids = list(fleet.drivers)
    for rid in ids[::7]:  # broken robots: passive bodies, seen and mapped
        fleet.drivers[rid].break_down()
    compared = seen = 0
    for _ in range(12):
        for rid in ids:  # everyone wanders (pushing boxes about), head on a random target
            d = fleet.drivers[rid]
            if not d.broken:
                world.robots[rid].control.velocity = tuple(rng.uniform(-0.3, 0.3, 2))
                d._target = tuple(rng.uniform(0.0, 16.0, 2))
        for _ in range(6):
            world.step()
        for rid in ids:
            d = fleet.drivers[rid]
            if d.broken:
                continue
            d._stale = True
            twin = copy.deepcopy(d._sense_rng)
            real_rng, d._sense_rng = d._sense_rng, twin
            want = whole_world_shot(d)
            d._sense_rng = real_rng
            got = d.shoot()
            assert got == want
            assert d._sense_rng.bit_generator.state == twin.bit_generator.state
            compared += 1
            seen += bool(got.detections)
    assert compared > 400 and seen > 50  # the comparison is not of empty shots
