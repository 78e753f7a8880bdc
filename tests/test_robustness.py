"""What the probe of worlds nobody tuned for found, each as a test that
fails on the 0.1.0 planner (walls of any polygon, teams of any size, spare robots, search
viewpoints, the truck's believed pose, the formation's route)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import shapely
from shapely.geometry import Polygon

from cotransport.planner.belief import Belief, ObstacleMap, RobotState, TimerGrid
from cotransport.planner.clearing import formation_path, make_way, viewpoint
from cotransport.planner.instances import Ability, TaskInstance
from cotransport.planner.route import FormationPlanner, footprint_vertices
from cotransport.planner.tasks.base import Assigned
from cotransport.planner.tasks.handle import HandleObject
from cotransport.planner.tasks.search import SearchAround
from cotransport.routing import visibility_path
from cotransport.scenario import scenario_from_dict
from cotransport.simulation import Simulation
from tests.test_handle_displace import PARAMS


def _belief(robots: dict[str, RobotState] | None = None, pose=(2.0, 4.0, 0.0)) -> Belief:
    return Belief(
        t=0.0, cycle=0, world_size=(12.0, 8.0), object_pose=pose, object_size=(1.2, 0.6),
        goal=(10.0, 4.0), robots=robots or {}, timer=TimerGrid((12.0, 8.0), 0.2),
        obstacles=ObstacleMap((0.6, 0.4), 0.1, PARAMS["merge_radius"]),
        grasp_positions=tuple(tuple(g) for g in PARAMS["object.grasp_positions"]),
        robot_radius=PARAMS["robot.radius"],
    )


def _run(data: dict, cycles: int) -> Simulation:
    sim = Simulation(scenario_from_dict(data), keep_records=True)
    for _ in range(cycles):
        if sim.done:
            break
        sim.step()
    return sim


def _star(cx: float, cy: float, n: int) -> list[list[float]]:
    a = np.linspace(0.0, 2.0 * math.pi, n, endpoint=False)
    r = 0.6 + 0.25 * np.sin(7 * a)
    return [[float(cx + r[k] * math.cos(a[k])), float(cy + r[k] * math.sin(a[k]))]
            for k in range(n)]


def test_walls_of_any_polygon_run_past_the_first_sensor_shot() -> None:
    """A triangle (the scenario module's own example), a concave pentagon with a repeated
    vertex and a 10,000-vertex star: 0.1.0 crashed at the first shot."""
    data = {
        "name": "polygons", "duration": 30,
        "world": {"size": [12.0, 8.0]},
        "object": {"pose": [2.0, 4.0, 0.0], "goal": [10.0, 4.0]},
        "robots": {"count": 4},
        "obstacles": [
            {"type": "wall", "polygon": [[3.2, 2.6], [4.2, 2.6], [3.7, 3.3]]},
            {"type": "wall", "polygon": [[3, 5], [4, 5], [4, 6], [3.5, 5.5], [3, 6], [3, 6]]},
            {"type": "wall", "polygon": _star(6.0, 6.5, 10_000)},
        ],
    }
    sim = _run(data, 4)
    assert sim.cycle == 4 and sim.status is None
    seen = {o.id for o in sim.records[-1].known_obstacles}
    assert seen, "the walls beside the start are seen"


def test_a_team_of_forty_listed_robots_starts() -> None:
    """One collision-filter bit per robot capped 0.1.0's teams at 29 (a crash at start)."""
    robots = [{"pose": [1.0 + (k % 10) * 1.8, 12.0 + (k // 10) * 1.5, 0.0]} for k in range(40)]
    data = {"name": "forty", "duration": 9, "world": {"size": [20.0, 20.0]},
            "object": {"pose": [3.0, 8.0, 0.0], "goal": [10.0, 8.0]}, "robots": robots}
    sim = _run(data, 2)
    assert len(sim.records[-1].robots) == 40


def test_formation_route_goes_round_concave_walls_or_says_there_is_none() -> None:
    planner = FormationPlanner((12.0, 8.0))
    footprint = footprint_vertices(shapely.box(-0.7, -0.5, 0.7, 0.5), (0.0, 0.0), 0.1)
    u_wall = Polygon([(4, 1), (8, 1), (8, 6), (4, 6), (4, 5), (7, 5), (7, 2), (4, 2)])
    route = planner.route((2.0, 4.0), (10.0, 4.0), [u_wall], footprint)
    assert route is not None and route[0] == (2.0, 4.0) and route[-1] == (10.0, 4.0)
    # The formation swept along the route never meets the wall.
    placed = shapely.Polygon(footprint)
    for a, b in itertools.pairwise(route):
        leg = shapely.union_all([shapely.affinity.translate(placed, *a),
                                 shapely.affinity.translate(placed, *b)]).convex_hull
        assert not leg.intersects(u_wall)
    # A wall across the whole workspace: no route, and it says so.
    across = shapely.box(5.0, -1.0, 5.5, 9.0)
    assert planner.route((2.0, 4.0), (10.0, 4.0), [across], footprint) is None


def test_visibility_path_bends_only_at_corners() -> None:
    wall = shapely.box(4.0, 2.0, 6.0, 6.0)
    path = visibility_path((2.0, 4.0), (8.0, 4.0), wall, shapely.box(0, 0, 12, 8))
    assert path is not None and len(path) == 4
    assert sum(math.dist(a, b) for a, b in itertools.pairwise(path)) \
        < 2 * math.hypot(2.0, 2.0) + 2.0 + 1e-3


def test_an_unremovable_obstacle_in_the_way_reroutes_the_handling_path() -> None:
    b = _belief()
    h = HandleObject(PARAMS)
    h.observe(b)
    assert b.subgoals == [(10.0, 4.0)]
    b.obstacles.integrate(tuple(map(tuple, _star(6.0, 4.2, 200))), 0.0, "r1")
    h.observe(b)
    assert len(b.subgoals) > 1 and b.subgoals[-1] == (10.0, 4.0)
    assert not formation_path(b).intersects(b.obstacles.known["ob1"].polygon)


def test_a_spare_robot_in_the_formations_path_makes_way() -> None:
    spare = RobotState("r5", (4.0, 4.0, 0.0))
    b = _belief({"r5": spare})
    HandleObject(PARAMS).observe(b)
    path = make_way(b, spare, PARAMS["robot.radius"])
    assert path, "a robot standing on the path is sent out of it"
    end = shapely.Point(path[-1])
    assert end.distance(formation_path(b)) >= PARAMS["robot.radius"]
    beside = RobotState("r6", (4.0, 6.5, 0.0))
    assert make_way(b, beside, PARAMS["robot.radius"]) is None


def test_a_search_instance_brings_a_far_robot_within_range() -> None:
    """Table I gives the search task a motion planner: a robot out of range of its part
    walks to a viewpoint; one holding the object does not (its acting is handling's)."""
    far = RobotState("r3", (9.0, 7.0, 0.0))
    b = _belief({"r3": far})
    s = SearchAround(PARAMS)
    HandleObject(PARAMS).observe(b)
    # A part cut for another robot's view (r1), 6 m from this one.
    inst = TaskInstance("s0-0", "search", Ability.SENSE, 1, True, (3.0, 5.0),
                        data={"viewer": "r1"})
    parts = s.plan(b, [Assigned(inst, far)], moving=False)
    path = parts["r3"].path
    assert path and math.dist(path[-1], inst.target) <= PARAMS["sensor.range"]
    spot = viewpoint(b, far, inst.target, 0.8 * PARAMS["sensor.range"],
                     PARAMS["robot.radius"], formation_path(b))
    assert spot is not None
    far.grasping = 0
    assert not s.plan(b, [Assigned(inst, far)], moving=False)["r3"].path


def test_a_shoved_unheld_truck_is_believed_where_it_is_seen() -> None:
    """An unheld truck shoved and turned: the landmark readings move the belief, heading
    included, and the holes follow."""
    data = {"name": "shove", "duration": 60, "world": {"size": [10.0, 8.0]},
            "object": {"pose": [3.0, 4.0, 0.0], "goal": [8.0, 4.0]},
            "robots": [{"pose": [2.0, 4.8, 0.0]}, {"pose": [2.0, 3.2, 0.0]}]}
    sim = Simulation(scenario_from_dict(data), keep_records=True)
    sim.step()
    truck = sim.fleet.world.truck
    truck.position = (3.5, 4.3)
    truck.angle = math.radians(12.0)
    for _ in range(12):
        sim.step()
        pose = sim.planner.belief.object_pose
        if math.dist(pose[:2], (3.5, 4.3)) < 0.1:
            break
    true = sim.fleet.world.truck_pose()
    assert math.dist(pose[:2], true[:2]) < 0.1, (pose, true)
    assert abs(math.degrees(pose[2] - true[2])) < 2.0, (pose, true)
    assert any("object seen at" in e for r in sim.records for e in r.events)


def test_holders_turn_a_turned_object_back() -> None:
    robots = {f"r{k + 1}": RobotState(f"r{k + 1}", (0.0, 0.0, 0.0)) for k in range(2)}
    b = _belief(robots)
    h = HandleObject(PARAMS)
    h.observe(b)  # the start heading, 0
    b.object_pose = (2.0, 4.0, math.radians(10.0))
    holes = h.grasp_world(b)
    for k, r in enumerate(robots.values()):
        r.pose, r.grasping = (*holes[k], 0.0), k
    gen = h.generate(b, list(robots.values()))
    parts = h.plan(b, [Assigned(gen.instances[k], r) for k, r in enumerate(robots.values())],
                   moving=False)
    (v0x, v0y), (v1x, v1y) = parts["r1"].velocity, parts["r2"].velocity
    # Opposite corners move in opposite directions: a turn, clockwise (back towards 0).
    w0 = (holes[0][0] - 2.0) * v0y - (holes[0][1] - 4.0) * v0x
    w1 = (holes[1][0] - 2.0) * v1y - (holes[1][1] - 4.0) * v1x
    assert w0 < 0 and w1 < 0
    b.object_pose = (2.0, 4.0, math.radians(0.5))  # inside the dead band: no turn
    parts = h.plan(b, [Assigned(gen.instances[k], r) for k, r in enumerate(robots.values())],
                   moving=False)
    assert parts["r1"].velocity == (0.0, 0.0)


# --- found by the benchmark: the map, robot paths beside the truck ------------


def test_a_box_being_pushed_does_not_take_the_detection_of_a_box_standing_still() -> None:
    obs = ObstacleMap((0.6, 0.4), 0.1, PARAMS["merge_radius"])
    ring = lambda x, y: tuple(map(tuple, np.asarray(  # noqa: E731
        Polygon([(x - 0.3, y - 0.2), (x + 0.3, y - 0.2), (x + 0.3, y + 0.2),
                 (x - 0.3, y + 0.2)]).exterior.coords[:-1])))
    obs.integrate(ring(6.3, 0.9), 0.0, "r1")
    obs.integrate(ring(6.3, 1.36), 0.0, "r1")  # against it, 0.46 m away
    obs.moving, obs.moving_gate = {"ob2"}, 0.9  # ob2 is being pushed: a wide gate
    obs.integrate(ring(6.3, 0.9), 3.0, "r2")  # ob1 seen again where it stands
    assert np.allclose(obs.known["ob1"].centre, (6.3, 0.9))
    assert np.allclose(obs.known["ob2"].centre, (6.3, 1.36))  # not moved onto ob1
    assert len(obs.known) == 2


def test_a_robot_beside_a_corner_finds_its_way_round_it() -> None:
    """A mitred inflation reaches further than the margin at a corner: over a robot
    standing 0.28 m from it, which then saw nothing and drove straight through."""
    from cotransport.geometry import crosses
    from cotransport.routing import shortest_path

    truck = shapely.Polygon([(3.16, 0.98), (4.11, 0.25), (4.48, 0.72), (3.53, 1.45)])
    start, goal = (2.884, 0.966), (3.903, 1.579)
    assert truck.distance(shapely.Point(start)) > 0.22
    path = shortest_path(start, goal, [truck], clearance=0.22, bounds=(0.0, 0.0, 9.6, 6.3))
    assert len(path) > 2 and not crosses(path, truck)
    assert shapely.LineString(path).distance(truck) > 0.2


def test_crosses_tells_a_path_through_a_body_from_one_along_or_off_it() -> None:
    from cotransport.geometry import crosses

    body = shapely.box(0.0, 0.0, 1.0, 1.0)
    assert crosses([(-1.0, 0.5), (2.0, 0.5)], body)
    assert not crosses([(-1.0, 1.0), (2.0, 1.0)], body)  # along its edge
    assert not crosses([(-1.0, 2.0), (2.0, 2.0)], body)
    assert not crosses([(0.5, 1.0)], body)  # no motion
