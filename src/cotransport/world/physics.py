"""The ground truth: a top-down pymunk world of walls, boxes, the truck and the robots.

Table II fixes the shapes (a 1.2 x 0.6 m object, 0.6 x 0.4 m boxes, robots as circles of
0.2 m radius); Sec. IV-C: "an object is put on a truck and ... robots handle the object by
pushing or pulling it, generating adequate strength of two-dimensional force in a
horizontal plane"; Sec. VI-A: the ZEN hand grasps by inserting a stick slider into a hole
of the object, through a compliance unit with a stroke of +-25 mm.

Everything here is the world the planner cannot see; the planner only hears of it through
`cotransport.world.zen.SimZenDriver`. Forces, not positions, move things: a robot is
velocity-controlled through a force-limited joint (the pymunk "tank" pattern), so it can
push a box (floor friction) or, with a partner, the truck (rolling resistance), but never
a wall.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, cast

import numpy as np
import pymunk
import shapely
from shapely.geometry import Polygon

from cotransport.driver import Point, Pose
from cotransport.geometry import convex_parts
from cotransport.spec import ObstacleSpec, Scenario

G = 9.81  # m/s^2, for floor friction mu * m * g

# Collision categories (for queries) and collision types (for the handler that lets a
# holding robot's base overlap the truck: the stick slider sits in the hole). One type for
# all robots, not a category bit per robot: a 32-bit mask would cap the team at 29.
CAT_STATIC = 1
CAT_BOX = 2
CAT_TRUCK = 4
CAT_ROBOT = 8
COLL_TRUCK = 1
COLL_ROBOT = 2

#: Contact friction between bodies (robot on box, box on wall). Open: a small value keeps a
#: pushed box from squirting sideways without letting robots stick to walls they graze.
CONTACT_FRICTION = 0.2
#: Penetration allowed before contacts push back. Pymunk's default (0.1) is meant for
#: pixels; here units are metres, so a millimetre.
COLLISION_SLOP = 1e-3
BORDER_THICKNESS = 0.05
#: After a release, the robot and the truck ignore each other until they are apart, or at
#: most this long (s): the stick slider comes out of the hole without the base, which the
#: compliance let overlap the truck by up to its stroke, kicking the truck away.
RELEASE_GRACE = 1.0
#: What `bodies_near` asks pymunk's index for: the moving bodies (walls are indexed apart).
_MOVING = pymunk.ShapeFilter(mask=CAT_BOX | CAT_TRUCK | CAT_ROBOT)


def _mean_radius(local: np.ndarray, n: int = 24) -> float:
    """Mean distance from the centroid over a footprint: the lever arm of floor friction.

    Uniform pressure over the footprint gives a maximal friction torque of mu*m*g times
    this mean radius (the rotational analogue of the sliding friction force).
    """
    poly = Polygon(local)
    x0, y0, x1, y1 = poly.bounds
    xs, ys = np.meshgrid(
        np.linspace(x0, x1, n + 2)[1:-1], np.linspace(y0, y1, n + 2)[1:-1]
    )
    inside = shapely.contains_xy(poly, xs, ys)
    c = poly.centroid
    r = np.hypot(xs[inside] - c.x, ys[inside] - c.y)
    return float(r.mean()) if r.size else 0.0


def _floor_friction(space: pymunk.Space, body: pymunk.Body, force: float, lever: float
                    ) -> tuple[pymunk.PivotJoint, pymunk.GearJoint]:
    """Coulomb-like floor friction: joints to the static body that only resist velocity.

    max_bias = 0 makes the joints correct no position error, only motion; their max force
    (max torque) is the friction force (torque). A body so held slides only while pushed
    with more than `force`, and stops as soon as the push stops.
    """
    pivot = pymunk.PivotJoint(space.static_body, body, (0.0, 0.0), (0.0, 0.0))
    pivot.max_bias = 0.0
    pivot.max_force = force
    gear = pymunk.GearJoint(space.static_body, body, 0.0, 1.0)
    gear.max_bias = 0.0
    gear.max_force = force * lever
    space.add(pivot, gear)
    return pivot, gear


class _Robot:
    """One robot base: the body, its kinematic control body and the force-limited drive."""

    __slots__ = ("body", "control", "drive", "grasp", "holding", "id", "shape")

    def __init__(self, rid: str, body: pymunk.Body, shape: pymunk.Circle,
                 control: pymunk.Body, drive: pymunk.PivotJoint) -> None:
        self.id = rid
        self.body = body
        self.shape = shape
        self.control = control
        self.drive = drive
        self.grasp: tuple[int, pymunk.SlideJoint] | None = None
        self.holding = 0  # the truck (index) of the grasp, when grasping


class _Truck:
    """One handling object on its truck: body, shape, corners and holes (body frame)."""

    __slots__ = ("body", "grasp_local", "local", "name", "shape", "size")

    def __init__(self, name: str, body: pymunk.Body, shape: pymunk.Poly,
                 size: tuple[float, float], grasp_local: list[Point]) -> None:
        self.name = name
        self.body = body
        self.shape = shape
        self.size = size
        hl, hw = size[0] / 2.0, size[1] / 2.0
        self.local = np.array([(-hl, -hw), (hl, -hw), (hl, hw), (-hl, hw)])
        self.grasp_local = grasp_local


class PhysicsWorld:
    """Pymunk space of the scenario's ground truth, stepped at 1 / physics_hz.

    Walls are static, boxes and the truck are dynamic with floor friction, robots are
    dynamic discs with infinite moment (the omnidirectional ZEN base does not turn) driven
    by velocity control with a force limit of `robot.max_force`.
    """

    def __init__(self, scenario: Scenario) -> None:
        p: Mapping[str, Any] = scenario.params
        self.scenario = scenario
        self.dt = 1.0 / float(p["physics_hz"])
        self.time = 0.0
        self.world_size = (float(scenario.world_size[0]), float(scenario.world_size[1]))
        self.robot_radius = float(p["robot.radius"])
        self.compliance = float(p["robot.compliance"])
        space = pymunk.Space()
        space.gravity = (0.0, 0.0)
        space.collision_slop = COLLISION_SLOP
        self.space = space

        self._add_border()
        self.wall_ids: list[str] = []
        self.wall_rings: dict[str, np.ndarray] = {}
        #: Convex pieces of every wall, world frame (static: computed once).
        self.wall_pieces: list[np.ndarray] = []
        #: Wall id -> the indices of its pieces in `wall_pieces`.
        self.wall_piece_index: dict[str, tuple[int, ...]] = {}
        self.box_ids: list[str] = []
        self._boxes: dict[str, tuple[pymunk.Body, np.ndarray]] = {}
        self._box_order: dict[pymunk.Shape, int] = {}  # box shape -> index in box_ids
        #: Footprints by body (box id, truck index), with the pose they were computed at
        #: (reused while it holds).
        self._rings: dict[str | int, tuple[tuple[float, float, float], np.ndarray]] = {}
        for ob in scenario.obstacles:
            if ob.type == "wall":
                self._add_wall(ob)
            else:
                self._add_box(ob, float(p["box.mass"]), float(p["box.friction"]))

        # One truck body per object, each of its spec's size and holes; the first is
        # `truck` (and its size `object_size`, its holes `grasp_local`).
        self.trucks: list[_Truck] = []
        for spec in scenario.objects:
            body, shape = self._add_truck(spec.pose, spec.size, float(p["object.mass"]),
                                          float(p["object.rolling_friction"]))
            self.trucks.append(_Truck(spec.name, body, shape, spec.size,
                                      [(float(g[0]), float(g[1])) for g in spec.grasp_positions]))
        self.truck = self.trucks[0].body
        self.truck_shape = self.trucks[0].shape
        self.truck_local = self.trucks[0].local
        self._truck_of_shape: dict[pymunk.Shape, int] = {
            t.shape: k for k, t in enumerate(self.trucks)}
        self.object_size: tuple[float, float] = self.trucks[0].size
        self.grasp_local: list[Point] = self.trucks[0].grasp_local
        self.robots: dict[str, _Robot] = {}
        #: Released robot -> (time of release, the truck it let go of).
        self._separating: dict[str, tuple[float, int]] = {}
        self._seating: set[str] = set()  # grasps still looser than the compliance
        #: (robot shape, truck index) pairs that pass through each other: holders and
        #: robots just released, each through its own truck only.
        self._through: set[tuple[pymunk.Shape, int]] = set()
        #: Robots that broke down (a fault): passive bodies, seen by the others' sensors.
        self.broken: set[str] = set()
        for rspec in scenario.robots:
            self.robots[rspec.id] = self._add_robot(
                rspec.id, rspec.pose, float(p["robot.mass"]), float(p["robot.max_force"]),
            )
        space.on_collision(COLL_ROBOT, COLL_TRUCK, pre_solve=self._robot_truck)
        self._robot_ids = list(self.robots)
        self._robot_order: dict[pymunk.Shape, int] = {
            r.shape: k for k, r in enumerate(self.robots.values())}
        #: The largest bounding radius of a moving body (about its vertices' mean, as the
        #: sensor's reach test takes it; robots as the sensor's circumscribed 12-gon).
        self.moving_radius = max([self.robot_radius / math.cos(math.pi / 12.0),
                                  *(_bounding_radius(t.local) for t in self.trucks),
                                  *(_bounding_radius(local) for _, local in self._boxes.values())]
                                 ) + 1e-6
        self._index_walls()

    # --- construction --------------------------------------------------------------------

    def _add_border(self) -> None:
        w, h = self.world_size
        r = BORDER_THICKNESS
        corners = [(-r, -r), (w + r, -r), (w + r, h + r), (-r, h + r)]
        for a, b in zip(corners, corners[1:] + corners[:1], strict=True):
            seg = pymunk.Segment(self.space.static_body, a, b, r)  # inner face on the border
            seg.friction = CONTACT_FRICTION
            seg.filter = pymunk.ShapeFilter(categories=CAT_STATIC)
            self.space.add(seg)

    def _add_wall(self, ob: ObstacleSpec) -> None:
        self.wall_ids.append(ob.id)
        self.wall_rings[ob.id] = np.asarray(ob.polygon, dtype=float)
        # Pymunk's shapes must be convex, and so must the sensor model's occluders.
        for piece in convex_parts(Polygon(ob.polygon)):
            shape = pymunk.Poly(self.space.static_body, [tuple(v) for v in piece])
            shape.friction = CONTACT_FRICTION
            shape.filter = pymunk.ShapeFilter(categories=CAT_STATIC)
            self.space.add(shape)
            self.wall_piece_index[ob.id] = (*self.wall_piece_index.get(ob.id, ()),
                                            len(self.wall_pieces))
            self.wall_pieces.append(piece)

    def _add_box(self, ob: ObstacleSpec, mass: float, mu: float) -> None:
        # A box is convex (the hull guards typos); footprints are kept counter-clockwise.
        # (The hull of a box's footprint, which has an area, is a polygon.)
        poly = cast(Polygon, shapely.orient_polygons(Polygon(ob.polygon).convex_hull))
        c = poly.centroid
        angle = float(ob.pose[2]) if ob.pose is not None else 0.0
        ca, sa = math.cos(-angle), math.sin(-angle)
        world = np.asarray(poly.exterior.coords[:-1], dtype=float) - (c.x, c.y)
        local = world @ np.array([[ca, sa], [-sa, ca]])  # rotate by -angle into body frame
        body = pymunk.Body(mass, pymunk.moment_for_poly(mass, [tuple(v) for v in local]))
        body.position = (c.x, c.y)
        body.angle = angle
        shape = pymunk.Poly(body, [tuple(v) for v in local])
        shape.friction = CONTACT_FRICTION
        shape.filter = pymunk.ShapeFilter(categories=CAT_BOX)
        self.space.add(body, shape)
        _floor_friction(self.space, body, mu * mass * G, _mean_radius(local))
        self._box_order[shape] = len(self.box_ids)
        self.box_ids.append(ob.id)
        self._boxes[ob.id] = (body, local)

    def _index_walls(self) -> None:
        """STRtrees of the static walls for the sensor: the bounding circle of each convex
        piece (as the sensor's reach test takes it) and the bounds of each whole wall."""
        circles = []
        for piece in self.wall_pieces:
            c = piece.mean(axis=0)
            r = float(np.hypot(*(piece - c).T).max()) + 1e-6
            circles.append(shapely.box(c[0] - r, c[1] - r, c[0] + r, c[1] + r))
        self._piece_tree = shapely.STRtree(circles)
        self._wall_tree = shapely.STRtree([shapely.box(*ring.min(axis=0), *ring.max(axis=0))
                                           for ring in self.wall_rings.values()])

    def _add_truck(self, pose: Pose, size: tuple[float, float], mass: float,
                   resistance: float) -> tuple[pymunk.Body, pymunk.Poly]:
        size = (float(size[0]), float(size[1]))
        body = pymunk.Body(mass, pymunk.moment_for_box(mass, size))
        body.position = (float(pose[0]), float(pose[1]))
        body.angle = float(pose[2])
        shape = pymunk.Poly.create_box(body, size)
        shape.friction = CONTACT_FRICTION
        shape.filter = pymunk.ShapeFilter(categories=CAT_TRUCK)
        shape.collision_type = COLL_TRUCK
        self.space.add(body, shape)
        hl, hw = size[0] / 2.0, size[1] / 2.0
        # Rolling resistance acts at the casters, one under each corner: turning the truck
        # about its centre drags each caster along its own circle, so the lever of the
        # resisting torque is the half-diagonal (not the mean radius of sliding friction).
        _floor_friction(self.space, body, resistance, math.hypot(hl, hw))
        return body, shape

    def _add_robot(self, rid: str, pose: Pose, mass: float, max_force: float) -> _Robot:
        body = pymunk.Body(mass, math.inf)  # infinite moment: the omni base never turns
        body.position = (float(pose[0]), float(pose[1]))
        body.angle = float(pose[2])
        shape = pymunk.Circle(body, self.robot_radius)
        shape.friction = CONTACT_FRICTION
        shape.filter = pymunk.ShapeFilter(categories=CAT_ROBOT)
        shape.collision_type = COLL_ROBOT
        control = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        control.position = body.position
        # The "tank" pattern: the control body carries the commanded velocity; the pivot
        # drags the robot along with at most max_force, so obstacles can stop it.
        drive = pymunk.PivotJoint(control, body, (0.0, 0.0), (0.0, 0.0))
        drive.max_bias = 0.0
        drive.max_force = max_force
        self.space.add(body, shape, control, drive)
        return _Robot(rid, body, shape, control, drive)

    # --- stepping and control -------------------------------------------------------------

    def step(self) -> None:
        """Advance the world by one fixed time step."""
        self.space.step(self.dt)
        self.time += self.dt
        if self._separating:
            self._check_separated()
        if self._seating:
            self._seat()

    def _seat(self) -> None:
        # Ratchet a fresh grasp's slack down to the compliance as the base closes in.
        for rid in list(self._seating):
            robot = self.robots[rid]
            if robot.grasp is None:
                self._seating.discard(rid)
                continue
            joint = robot.grasp[1]
            truck = self.trucks[robot.holding].body
            d = (robot.body.position - truck.local_to_world(joint.anchor_b)).length
            joint.max = max(self.compliance, min(joint.max, d))
            if joint.max <= self.compliance:
                self._seating.discard(rid)

    def _check_separated(self) -> None:
        done = []
        for rid, (t0, k) in self._separating.items():
            q = self.trucks[k].shape.point_query(self.robots[rid].body.position)
            if q.distance >= self.robot_radius - COLLISION_SLOP or self.time - t0 > RELEASE_GRACE:
                done.append(rid)
        if done:
            for rid in done:
                del self._separating[rid]
            self._update_truck_mask()

    def set_velocity(self, robot_id: str, vx: float, vy: float) -> None:
        """Command a robot base's velocity (world frame); the drive force does the rest."""
        self.robots[robot_id].control.velocity = (vx, vy)

    def grasp(self, robot_id: str, g: int, obj: int = 0) -> bool:
        """Insert robot's stick slider into hole g: a slide joint of the hand's compliance.

        Sec. VI-A: "a compliance unit for the robot's hand ... A stroke of the compliance
        unit is +-25 [mm]": the robot centre may wander up to `robot.compliance` from the
        grasp position before the joint pulls. A grasp made from farther away (within the
        driver's reach) starts as loose as the distance and tightens as the base closes
        in, so that finding the hole does not jerk the truck. Returns False when the hole
        is taken. `obj` is the truck (index among the scenario's objects).
        """
        robot = self.robots[robot_id]
        if robot.grasp is not None:
            if robot.grasp[0] == g and robot.holding == obj:
                return True
            self.release(robot_id)
        if any(r.grasp is not None and r.grasp[0] == g and r.holding == obj
               for r in self.robots.values()):
            return False
        truck = self.trucks[obj]
        gx, gy = self.grasp_world(g, obj)
        d = math.hypot(robot.body.position.x - gx, robot.body.position.y - gy)
        joint = pymunk.SlideJoint(robot.body, truck.body, (0.0, 0.0), truck.grasp_local[g],
                                  0.0, max(self.compliance, d))
        self.space.add(joint)
        robot.grasp = (g, joint)
        robot.holding = obj
        if d > self.compliance:
            self._seating.add(robot_id)
        self._update_truck_mask()
        return True

    def release(self, robot_id: str) -> bool:
        """Take the stick slider out of its hole. Returns False if nothing was held."""
        robot = self.robots[robot_id]
        if robot.grasp is None:
            return False
        self.space.remove(robot.grasp[1])
        robot.grasp = None
        self._separating[robot_id] = (self.time, robot.holding)
        self._update_truck_mask()
        return True

    def _update_truck_mask(self) -> None:
        through: set[tuple[pymunk.Shape, int]] = {
            (r.shape, r.holding) for r in self.robots.values() if r.grasp is not None}
        through |= {(self.robots[rid].shape, k) for rid, (_, k) in self._separating.items()}
        self._through = through

    def _robot_truck(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        a, b = arbiter.shapes
        robot, truck = (a, b) if b in self._truck_of_shape else (b, a)
        if (robot, self._truck_of_shape.get(truck, -1)) in self._through:
            arbiter.process_collision = False

    # --- true state -------------------------------------------------------------------

    def grasping(self, robot_id: str) -> int | None:
        g = self.robots[robot_id].grasp
        return None if g is None else g[0]

    def holding(self, robot_id: str) -> int:
        """The truck (index) the robot grasps; 0 when it grasps none."""
        r = self.robots[robot_id]
        return r.holding if r.grasp is not None else 0

    def robot_position(self, robot_id: str) -> Point:
        x, y = self.robots[robot_id].body.position
        return (x, y)

    def robot_pose(self, robot_id: str) -> Pose:
        b = self.robots[robot_id].body
        x, y = b.position
        return (x, y, b.angle)

    def truck_pose(self, k: int = 0) -> Pose:
        body = self.trucks[k].body
        x, y = body.position
        return (x, y, body.angle)

    def truck_ring(self, k: int = 0) -> np.ndarray:
        """Truck k's footprint corners, world frame, counter-clockwise (read-only)."""
        t = self.trucks[k]
        return self._ring(k, t.body, t.local)

    def _ring(self, key: str | int, body: pymunk.Body, local: np.ndarray) -> np.ndarray:
        # Cached per body while its pose holds: boxes at rest (most of them) and the
        # truck between pushes cost one pose read per shot, not a transform.
        x, y = body.position
        pose = (x, y, body.angle)
        hit = self._rings.get(key)
        if hit is not None and hit[0] == pose:
            return hit[1]
        ring = _to_world(body, local)
        ring.flags.writeable = False
        self._rings[key] = (pose, ring)
        return ring

    def box_ring(self, box_id: str) -> np.ndarray:
        """One box's footprint corners, world frame, counter-clockwise (read-only)."""
        body, local = self._boxes[box_id]
        return self._ring(box_id, body, local)

    def grasp_world(self, g: int, k: int = 0) -> Point:
        """Grasp position g of truck k (body frame) in the world frame."""
        t = self.trucks[k]
        x, y = t.body.local_to_world(t.grasp_local[g])
        return (x, y)

    def box_pose(self, box_id: str) -> Pose:
        body = self._boxes[box_id][0]
        x, y = body.position
        return (x, y, body.angle)

    def box_rings(self) -> dict[str, np.ndarray]:
        """Every box's footprint corners, world frame, counter-clockwise."""
        return {bid: self._ring(bid, b, local) for bid, (b, local) in self._boxes.items()}

    # --- spatial queries (for the sensor) -------------------------------------------------

    def bodies_near(self, x: float, y: float, half: float
                    ) -> tuple[list[str], list[str], list[int]]:
        """The robots, boxes and trucks whose shapes' bounding boxes meet the square of
        half-side `half` about (x, y), each in the world's order (robots as in `robots`,
        boxes as in `box_ids`, trucks by index). Pymunk's own index answers, with the
        bounding boxes of the last step (pymunk updates them as it moves the bodies; a
        body placed by hand is found after the next step)."""
        shapes = self.space.bb_query(pymunk.BB(x - half, y - half, x + half, y + half), _MOVING)
        robots = sorted(k for sh in shapes if (k := self._robot_order.get(sh)) is not None)
        boxes = sorted(k for sh in shapes if (k := self._box_order.get(sh)) is not None)
        trucks = sorted(k for sh in shapes if (k := self._truck_of_shape.get(sh)) is not None)
        return [self._robot_ids[k] for k in robots], [self.box_ids[k] for k in boxes], trucks

    def wall_pieces_near(self, x: float, y: float, reach: float) -> list[int]:
        """Indices (ascending) of the wall pieces in `wall_pieces` whose bounding circle may
        come within `reach` of (x, y): a superset of those the sensor's reach test keeps."""
        hits = self._piece_tree.query(shapely.box(x - reach, y - reach, x + reach, y + reach))
        return sorted(int(k) for k in hits)

    def walls_near(self, x: float, y: float, reach: float) -> list[str]:
        """Ids (in `wall_ids`'s order) of the walls whose bounds come within `reach` of
        (x, y) (a superset of those any point of which does)."""
        hits = self._wall_tree.query(shapely.box(x - reach, y - reach, x + reach, y + reach))
        return [self.wall_ids[k] for k in sorted(int(k) for k in hits)]

    def obstacle_rings(self) -> dict[str, tuple[str, np.ndarray]]:
        """Every obstacle's (type, footprint), in the scenario's order."""
        boxes = self.box_rings()
        out: dict[str, tuple[str, np.ndarray]] = {}
        for ob in self.scenario.obstacles:
            if ob.type == "wall":
                out[ob.id] = ("wall", self.wall_rings[ob.id])
            else:
                out[ob.id] = ("box", boxes[ob.id])
        return out


def _bounding_radius(local: np.ndarray) -> float:
    return float(np.hypot(*(local - local.mean(axis=0)).T).max())


def _to_world(body: pymunk.Body, local: np.ndarray) -> np.ndarray:
    x, y = body.position
    c, s = math.cos(body.angle), math.sin(body.angle)
    return local @ np.array([[c, s], [-s, c]]) + (x, y)
