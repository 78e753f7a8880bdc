"""The handle and displace tasks on hand-made beliefs (no physics)."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import pytest
import shapely
import yaml

from cotransport.geometry import rect_polygon, rect_ring, swept_area, translate
from cotransport.planner.belief import Belief, ObstacleMap, RobotState, TimerGrid
from cotransport.planner.pushes import PushPlan
from cotransport.planner.rearrange import SLIDE, pusher_start
from cotransport.planner.tasks.base import Assigned
from cotransport.planner.tasks.displace import DisplaceMovable
from cotransport.planner.tasks.handle import HandleObject

PARAMS = {k: v["value"] for k, v in yaml.safe_load(
    (Path(__file__).parents[1] / "configs" / "paper.yaml").read_text()).items()}


def belief(robots: dict[str, RobotState] | None = None, pose=(2.0, 4.0, 0.0)) -> Belief:
    return Belief(
        t=0.0, cycle=0, world_size=(12.0, 8.0), object_pose=pose, object_size=(1.2, 0.6),
        goal=(10.0, 4.0), robots=robots or {}, timer=TimerGrid((12.0, 8.0), 0.2),
        obstacles=ObstacleMap((0.6, 0.4), 0.1, PARAMS["merge_radius"]),
    )


def displace_world(*rects: tuple[tuple[float, float, float], tuple[float, float]],
                   robot: tuple[float, float, float] = (2.3, 4.5, 0.0)
                   ) -> tuple[RobotState, Belief, HandleObject, DisplaceMovable]:
    """A robot r1, the belief with the subgoal list started, and the obstacles
    `rects` ((x, y, heading), (length, width)) mapped as ob1, ob2, ... in order. The two
    tasks share one handling route, as the planner's tasks of one object do."""
    r = RobotState("r1", robot)
    b = belief({"r1": r})
    h = HandleObject(PARAMS)
    h.observe(b)
    for pose, size in rects:
        b.obstacles.integrate(rect_ring(pose, size), 0.0, "r1")
    d = DisplaceMovable(PARAMS)
    d.route = h.route
    return r, b, h, d


#: Walls above and below y = 4, 0.8 m apart, from x = 2.3 to 5.3: a corridor on the path.
CORRIDOR = (((3.8, 5.2, 0.0), (3.0, 1.6)), ((3.8, 2.8, 0.0), (3.0, 1.6)))


def test_goal_is_first_subgoal_and_wall_in_the_beeline_adds_a_detour() -> None:
    b = belief()
    h = HandleObject(PARAMS)
    h.observe(b)
    assert b.subgoals == [(10.0, 4.0)]
    b.obstacles.integrate(rect_ring((6.0, 4.1, 0.0), (1.0, 2.0)), 0.0, "r1")
    assert not b.obstacles.known["ob1"].removable
    h.observe(b)
    assert len(b.subgoals) == 3 and b.subgoals[-1] == (10.0, 4.0)
    assert any("subgoal added" in e for e in b.events)
    # The new path's swept area clears the wall.
    wall = b.obstacles.known["ob1"].polygon
    pts = [b.object_position, *b.subgoals]
    fp = b.object_footprint()
    for a, c in itertools.pairwise(pts):
        leg = swept_area(shapely.affinity.translate(fp, a[0] - 2.0, a[1] - 4.0), a, c)
        assert not leg.intersects(wall)


def _at_the_grasps() -> tuple[dict[str, RobotState], Belief, HandleObject]:
    """Four robots r1-r4 each at one of the object's grasp positions, not grasping."""
    robots = {f"r{k + 1}": RobotState(f"r{k + 1}", (0.0, 0.0, 0.0)) for k in range(4)}
    b = belief(robots)
    h = HandleObject(PARAMS)
    h.observe(b)
    grasps = h.grasp_world(b)
    for k, r in enumerate(robots.values()):
        r.pose = (*grasps[k], 0.0)
    return robots, b, h


def test_handle_instances_need_two_holders_to_move() -> None:
    robots, b, h = _at_the_grasps()
    gen = h.generate(b, list(robots.values()))
    assert len(gen.instances) == 4 and gen.n_min == 2
    assert all(i.required for i in gen.instances)
    one = [Assigned(gen.instances[0], robots["r1"])]
    robots["r1"].grasping = 0
    assert h.stop_reason(b, one) == "stop_waiting"
    robots["r2"].grasping = 1
    two = [Assigned(gen.instances[0], robots["r1"]), Assigned(gen.instances[1], robots["r2"])]
    assert h.stop_reason(b, two) is None
    parts = h.plan(b, two, moving=True)
    vx, vy = parts["r1"].velocity
    assert abs(vx - 0.1) < 1e-9 and abs(vy) < 1e-9


def test_a_free_robot_where_the_object_goes_next_stops_it_and_one_beside_does_not(
        ) -> None:
    """Held and moving, the object waits for a free robot in the ground it would newly
    cover this cycle (the first such robot is named), not for one a radius and more off
    that ground's bounds (only those are tested)."""
    robots, b, h = _at_the_grasps()
    for k, r in enumerate(robots.values()):
        r.grasping = k
    gen = h.generate(b, list(robots.values()))
    held = [Assigned(i, r) for i, r in zip(gen.instances, robots.values(), strict=True)]
    assert h.stop_reason(b, held) is None
    ahead = b.next_sweep(PARAMS["robot.speed_handling"] * PARAMS["cycle_s"]).difference(
        b.formation_footprint())
    x0, y0, x1, y1 = ahead.bounds
    radius = PARAMS["robot.radius"]
    b.robots["r7"] = RobotState("r7", (x1 + radius + 0.01, 0.5 * (y0 + y1), 0.0))
    assert h.stop_reason(b, held) is None
    b.robots["r8"] = RobotState("r8", (x1 + 0.5 * radius, 0.5 * (y0 + y1), 0.0))
    assert h.stop_reason(b, held) == "stop_waiting" and h.stop_why.startswith("r8 ")
    del b.robots["r8"]
    b.robots["r5"] = RobotState("r5", (0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.0))
    b.robots["r6"] = RobotState("r6", (0.5 * (x0 + x1), 0.5 * (y0 + y1) + 0.01, 0.0))
    assert h.stop_reason(b, held) == "stop_waiting"
    assert h.stop_why.startswith("r5 stands where the object goes next cycle")


def test_box_in_path_inside_R_c_gives_a_required_indefinite_instance() -> None:
    r = RobotState("r1", (2.3, 4.5, 0.0))
    b = belief({"r1": r})
    HandleObject(PARAMS).observe(b)
    d = DisplaceMovable(PARAMS)
    b.obstacles.integrate(rect_ring((3.5, 4.1, 0.0), (0.6, 0.4)), 0.0, "r1")  # in the way
    b.obstacles.integrate(rect_ring((3.5, 6.5, 0.0), (0.6, 0.4)), 0.0, "r1")  # beside
    b.obstacles.integrate(rect_ring((9.0, 4.0, 0.0), (0.6, 0.4)), 0.0, "r1")  # beyond R_c
    gen = d.generate(b, [r])
    assert [i.data["obstacle"] for i in gen.instances] == ["ob1"]
    assert gen.n_min == 1 and gen.instances[0].term == "indefinite"
    parts = d.plan(b, [Assigned(gen.instances[0], r)], moving=False)
    path = parts["r1"].path
    # Pushed perpendicular to the path, out of the swept corridor, towards the near side.
    push = d.box("ob1").push
    assert push is not None and abs(push.n[0]) < 1e-9 and push.n[1] > 0
    # The state is read through copies: changing one changes nothing in the task.
    d.box("ob1").push = None
    d.boxes["ob1"].push = None
    assert d.box("ob1").push == push and list(d.boxes) == ["ob1"]
    corridor = swept_area(b.object_footprint(), (2.0, 4.0), (10.0, 4.0))
    assert push.destination.distance(corridor) >= PARAMS["displace.clearance"] - 1e-6
    assert parts["r1"].done_at_end and parts["r1"].sensor_target == b.obstacles.known["ob1"].centre
    assert path[-2][1] > 4.1 and path[-1][1] < path[-2][1]  # pushes towards +y, steps back


def test_two_boxes_get_destinations_that_do_not_overlap() -> None:
    r1, r2 = RobotState("r1", (2.3, 4.5, 0.0)), RobotState("r2", (2.3, 3.5, 0.0))
    b = belief({"r1": r1, "r2": r2})
    HandleObject(PARAMS).observe(b)
    d = DisplaceMovable(PARAMS)
    b.obstacles.integrate(rect_ring((3.8, 4.05, 0.0), (0.6, 0.4)), 0.0, "r1")
    b.obstacles.integrate(rect_ring((3.8, 4.6, 0.0), (0.6, 0.4)), 0.0, "r1")
    gen = d.generate(b, [r1, r2])
    assert gen.n_min == 2
    both = [Assigned(gen.instances[0], r1), Assigned(gen.instances[1], r2)]
    d.plan(b, both, moving=False)
    # Each blocks the other's pusher on one side: ob1 goes up, shoving ob2 ahead of it
    # (a chain push); ob2, whose pusher has no room below it and which may not be pushed
    # down through a box being pushed, waits to be seen where it ends up.
    assert d.box("ob1").push.n[1] > 0
    assert d.box("ob2").push is None and d.box("ob2").boxed
    # Seen again clear of ob1's destination, it gets a push that does not overlap it.
    b.obstacles.known["ob2"].polygon = rect_polygon((3.8, 5.6, 0.0), (0.6, 0.4))
    b.obstacles.changed()
    d.plan(b, both, moving=False)
    a, c = d.box("ob1").push.destination, d.box("ob2").push.destination
    assert not a.intersects(c)


def test_box_whose_every_push_another_box_blocks_waits() -> None:
    r1 = RobotState("r1", (2.3, 4.5, 0.0))
    b = belief({"r1": r1})
    HandleObject(PARAMS).observe(b)
    d = DisplaceMovable(PARAMS)
    b.obstacles.integrate(rect_ring((3.8, 4.0, 0.0), (0.6, 0.4)), 0.0, "r1")  # on the path
    # Boxes all round it: no room for a pusher on any side.
    for x, y in ((3.8, 4.45), (3.8, 3.55), (3.15, 4.45), (3.15, 3.55), (4.45, 4.45),
                 (4.45, 3.55), (3.15, 4.0), (4.45, 4.0)):
        b.obstacles.integrate(rect_ring((x, y, 0.0), (0.6, 0.4)), 0.0, "r1")
    gen = d.generate(b, [r1])
    inst = next(i for i in gen.instances if i.data["obstacle"] == "ob1")
    d.plan(b, [Assigned(inst, r1)], moving=False)
    assert d.box("ob1").push is None and d.box("ob1").boxed
    assert b.obstacles.known["ob1"].removable


def test_box_under_a_wall_is_pushed_along_it_then_aside() -> None:
    # A wall right above a box on the path: the pusher cannot stand between them to push
    # it down, nor the box go up. Ahead along the path the wall ends: the box is pushed
    # ahead (sliding along the wall) to where a push aside clears the path.
    r, b, _, d = displace_world(((3.8, 4.3, 0.0), (0.6, 0.4)), ((3.8, 5.6, 0.0), (3.0, 1.6)))
    gen = d.generate(b, [r])
    d.plan(b, [Assigned(gen.instances[0], r)], moving=False)
    push = d.box("ob1").push
    assert push.staged and not push.aside
    assert push.n == pytest.approx((1.0, 0.0))  # along the path leg, to the goal
    wall = b.obstacles.known["ob2"].polygon
    assert push.destination.buffer(-0.02).disjoint(wall)
    r.done = True
    assert d.finished(b, gen.instances[0], r)  # the first push of two
    r.done = False
    ob = b.obstacles.known["ob1"]
    assert ob.removable and d.in_the_way(b, ob, d.path_area(b))  # still in the way
    d.plan(b, [Assigned(gen.instances[0], r)], moving=False)  # offered again, from there
    second = d.box("ob1").push
    assert not second.staged and not second.aside
    assert second.destination.distance(d.path_area(b)) >= PARAMS["displace.clearance"]


def test_box_walled_in_is_pushed_aside_or_gone_round() -> None:
    # A wall above the box and one across the path just ahead of it: no push clears the
    # path, nor one ahead. The box goes as far aside as there is room (a third less of it
    # on the path at least), then it is gone round.
    r, b, _, d = displace_world(((3.8, 4.3, 0.0), (0.6, 0.4)), ((3.8, 5.6, 0.0), (3.0, 1.6)),
                                ((4.9, 4.0, 0.0), (0.4, 1.6)))
    gen = d.generate(b, [r])
    d.plan(b, [Assigned(gen.instances[0], r)], moving=False)
    push = d.box("ob1").push
    area = d.path_area(b)
    box = b.obstacles.known["ob1"].polygon
    assert push.aside and push.length >= 0.3 - 1e-9
    assert push.destination.intersection(area).area <= 2 / 3 * box.intersection(area).area
    # Up against the wall at most (a box may slide along what it touches).
    assert push.destination.buffer(-SLIDE).disjoint(b.obstacles.known["ob2"].polygon)
    r.done = True
    assert d.finished(b, gen.instances[0], r)
    assert not b.obstacles.known["ob1"].removable
    assert any("pushed as far aside" in e for e in b.events)
    r.done = False
    # A corridor with a dead end: walls above, below and ahead. No push clears the path,
    # ahead or aside; it is reclassed unremovable for good, and a re-detection does not
    # make it removable again.
    r, b2, _, d2 = displace_world(((3.8, 4.0, 0.0), (0.6, 0.4)), *CORRIDOR,
                                  ((4.6, 4.0, 0.0), (0.4, 1.0)))
    gen = d2.generate(b2, [r])
    d2.plan(b2, [Assigned(gen.instances[0], r)], moving=False)
    assert not b2.obstacles.known["ob1"].removable
    b2.obstacles.integrate(rect_ring((3.81, 4.0, 0.0), (0.6, 0.4)), 3.0, "r1")
    assert not b2.obstacles.known["ob1"].removable
    assert d2.generate(b2, [r]).n_min == 0


def test_corridor_box_is_pushed_ahead_along_it() -> None:
    # Walls above and below, 0.8 m apart, open ahead: no push aside where the box stands
    # clears the formation's path, so ahead first.
    r, b, _, d = displace_world(((3.8, 4.0, 0.0), (0.6, 0.4)), *CORRIDOR)
    gen = d.generate(b, [r])
    d.plan(b, [Assigned(gen.instances[0], r)], moving=False)
    push = d.box("ob1").push
    assert push.staged and push.n == pytest.approx((1.0, 0.0))
    assert push.destination.bounds[0] > 5.3 - 0.3  # out past the corridor's end, or nearly
    assert b.obstacles.known["ob1"].removable


def test_displacing_robot_in_the_next_sweep_stops_the_object() -> None:
    r = RobotState("r1", (2.9, 4.0, 0.0))
    b = belief({"r1": r})
    HandleObject(PARAMS).observe(b)
    d = DisplaceMovable(PARAMS)
    b.obstacles.integrate(rect_ring((3.4, 4.0, 0.0), (0.6, 0.4)), 0.0, "r1")
    gen = d.generate(b, [r])
    assert d.stop_reason(b, [Assigned(gen.instances[0], r)]) == "stop_displacing"
    far = RobotState("r1", (3.5, 6.5, 0.0))
    b2 = belief({"r1": far})
    HandleObject(PARAMS).observe(b2)
    b2.obstacles.integrate(rect_ring((3.9, 4.0, 0.0), (0.6, 0.4)), 0.0, "r1")
    gen2 = d.generate(b2, [far])
    assert d.stop_reason(b2, [Assigned(gen2.instances[0], far)]) is None
    assert rect_polygon((3.9, 4.0, 0.0), (0.6, 0.4)).distance(d.next_sweep(b2)) > 0.15


def test_a_displacing_robot_that_makes_no_progress_gives_up() -> None:
    """The progress monitor of Sec. VI-B: a robot that comes no nearer the end of its
    push for displace.stall_cycles lets go; one that stands still (against a box that
    does not move, or with no way to it) lets go after STILL_CYCLES."""
    from cotransport.planner.tasks.displace import STILL_CYCLES

    def run(wobble: bool) -> tuple[list[bool], list[str]]:
        r = RobotState("r1", (2.3, 4.5, 0.0))
        b = belief({"r1": r})
        HandleObject(PARAMS).observe(b)
        d = DisplaceMovable(PARAMS)
        b.obstacles.integrate(rect_ring((3.5, 4.1, 0.0), (0.6, 0.4)), 0.0, "r1")
        inst = d.generate(b, [r]).instances[0]
        d.plan(b, [Assigned(inst, r)], moving=False)
        out = []
        for k in range(PARAMS["displace.stall_cycles"] + 1):
            if wobble:  # back and forth across the push line, no nearer its end
                r.pose = (2.3, 4.5 + (0.1 if k % 2 else 0.0), 0.0)
            out.append(d.finished(b, inst, r))
        return out, b.events

    still, events = run(wobble=False)
    # The first cycle is where it stands; it has then stood still for STILL_CYCLES more.
    assert still[:STILL_CYCLES] == [False] * STILL_CYCLES and still[STILL_CYCLES]
    assert any("gave up displacing ob1: stood still" in e for e in events)
    moving, events = run(wobble=True)
    n = PARAMS["displace.stall_cycles"]
    assert moving[:-1] == [False] * n and moving[-1]
    assert any("gave up displacing ob1: no progress" in e for e in events)


# --- obstacles seen only in part ------------------------------------------------------------


def _cut(poly: shapely.Polygon, keep: shapely.Polygon) -> tuple:
    """The measured piece of `poly` inside `keep`, and its cut (as the sensor gives it)."""
    piece = poly.intersection(keep)
    cut = piece.exterior.difference(poly.exterior.buffer(1e-6))
    segs = []
    for line in shapely.get_parts(cut):
        xy = list(line.coords)
        segs += list(itertools.pairwise(xy))
    return tuple(piece.exterior.coords[:-1]), tuple(segs)


def test_a_partly_seen_obstacle_is_classed_only_once_its_whole_outline_is_seen() -> None:
    obs = ObstacleMap((0.6, 0.4), 0.1, PARAMS["merge_radius"])
    box = rect_polygon((5.0, 4.0, 0.0), (0.6, 0.4))
    left = _cut(box, shapely.box(0.0, 0.0, 5.05, 8.0))
    ev = obs.integrate(*left[:1], 0.0, "r1", left[1])
    assert "partly seen: size unknown" in ev
    ob = obs.known["ob1"]
    assert not ob.complete and not ob.removable and obs.maybe_removable(ob)
    right = _cut(box, shapely.box(4.95, 0.0, 12.0, 8.0))
    assert obs.integrate(right[0], 3.0, "r2", right[1]) == "ob1 outline seen whole: removable"
    assert ob.complete and ob.removable and ob.polygon.area == pytest.approx(0.24)


def test_a_partly_seen_wall_is_never_taken_for_a_box() -> None:
    obs = ObstacleMap((0.6, 0.4), 0.1, PARAMS["merge_radius"])
    wall = rect_polygon((5.0, 4.0, 0.0), (3.0, 0.3))
    a = _cut(wall, shapely.box(0.0, 0.0, 4.0, 8.0))  # 0.5 m of it: could be a box
    assert "size unknown" in obs.integrate(a[0], 0.0, "r1", a[1])
    b = _cut(wall, shapely.box(3.8, 0.0, 4.6, 8.0))  # the next piece: now more than a box
    assert obs.integrate(b[0], 3.0, "r1", b[1]) == "ob1 seen larger than a box: unremovable"
    ob = obs.known["ob1"]
    assert not ob.removable and not obs.maybe_removable(ob)
    c = _cut(wall, shapely.box(4.5, 0.0, 9.0, 8.0))  # the rest: whole, and no box
    assert obs.integrate(c[0], 6.0, "r1", c[1]) == "ob1 outline seen whole: unremovable"


def test_a_wall_of_box_size_that_is_no_rectangle_is_not_taken_for_a_box() -> None:
    # Sec. IV: the obstacles' shape is an attribute the robots judge by. A box-sized L,
    # triangle or star is a wall; a rectangle of box size (or smaller) may be a box.
    obs = ObstacleMap((0.6, 0.4), 0.1, PARAMS["merge_radius"])
    shapes = {
        "box": (rect_polygon((2.0, 2.0, 0.3), (0.6, 0.4)), "removable"),
        "small box": (rect_polygon((4.0, 2.0, 0.0), (0.3, 0.2)), "removable"),
        "L": (shapely.Polygon([(6, 2), (6.6, 2), (6.6, 2.1), (6.1, 2.1), (6.1, 2.4), (6, 2.4)]),
              "unremovable"),
        "triangle": (shapely.Polygon([(2, 5), (2.6, 5), (2, 5.4)]), "unremovable"),
        "star": (shapely.Polygon([(4.3 + (0.3 if k % 2 == 0 else 0.1) * math.cos(k * math.pi / 5),
                                   5.2 + (0.2 if k % 2 == 0 else 0.07) * math.sin(k * math.pi / 5))
                                  for k in range(10)]), "unremovable"),
        "big rectangle": (rect_polygon((7.0, 5.0, 0.0), (1.0, 0.4)), "unremovable"),
    }
    for name, (poly, kind) in shapes.items():
        ev = obs.integrate(tuple(poly.exterior.coords[:-1]), 0.0, "r1")
        assert f"detected {kind} obstacle" in ev, name


def test_an_obstacle_that_may_be_a_box_is_approached_and_looked_at_not_pushed() -> None:
    robots = {"r1": RobotState("r1", (3.0, 6.0, 0.0))}
    b = belief(robots)
    HandleObject(PARAMS).observe(b)
    box = rect_polygon((4.0, 4.0, 0.0), (0.6, 0.4))  # in the beeline
    piece, cut = _cut(box, shapely.box(0.0, 0.0, 3.9, 8.0))
    b.obstacles.integrate(piece, 0.0, "r1", cut)
    d = DisplaceMovable(PARAMS)
    gen = d.generate(b, list(robots.values()))
    assert [i.data["obstacle"] for i in gen.instances] == ["ob1"]
    part = d.plan(b, [Assigned(gen.instances[0], robots["r1"])], moving=False)["r1"]
    assert not part.done_at_end  # no push: its size is unknown
    assert part.sensor_target[0] > 3.9  # turned past where the outline was cut off
    # Not seen whole after the progress monitor's cycles: gone round, never offered again.
    for _ in range(int(PARAMS["displace.stall_cycles"]) + 1):
        if d.finished(b, gen.instances[0], robots["r1"]):
            break
    assert "ob1" in b.obstacles.unpushable
    assert d.generate(b, list(robots.values())).instances == []


def test_formation_backs_off_to_give_the_pusher_room() -> None:
    # A corridor just wider than the formation; a box against the truck's front. No push
    # aside can clear the path, and the push ahead needs its pusher where the truck is:
    # the formation backs off first, waits there, and then the box is pushed.
    r, b, h, d = displace_world(((2.95, 4.0, math.pi / 2), (0.6, 0.4)),
                                ((2.5, 5.25, 0.0), (3.0, 0.8)), ((2.5, 2.75, 0.0), (3.0, 0.8)),
                                robot=(3.6, 3.6, 0.0))
    assert b.obstacles.known["ob1"].removable
    gen = d.generate(b, [r])
    inst = gen.instances[0]
    # With fewer holders than handle.n_min the formation cannot back off: it would wait
    # for the pusher, and the pusher for it.
    b.robots["r2"] = RobotState("r2", (1.2, 3.75, 0.0), grasping=0)
    d.plan(b, [Assigned(inst, r)], moving=False)
    assert not any("backs off" in e for e in b.events)
    d = DisplaceMovable(PARAMS)
    b.events.clear()
    b.obstacles.unpushable.clear()
    b.obstacles.known["ob1"].removable = True
    b.obstacles.changed()
    b.robots["r3"] = RobotState("r3", (1.2, 4.25, 0.0), grasping=1)
    d.plan(b, [Assigned(inst, r)], moving=False)
    assert any("backs off" in e for e in b.events)
    room = b.subgoals[0]
    assert room[0] < 2.0 - 0.5 and b.subgoals[-1] == (10.0, 4.0)
    assert b.obstacles.known["ob1"].removable and d.box("ob1").push is None
    # Backing away from the box it touches: the box does not stop it.
    assert d.stop_reason(b, [Assigned(inst, r)]) is None
    # There: it waits for the push, which now has room.
    b.object_pose = (room[0], room[1], 0.0)
    h.observe(b)
    assert room not in b.subgoals
    assert d.stop_reason(b, [Assigned(inst, r)]) == "stop_displacing"
    assert "backed off" in d.stop_why
    d.plan(b, [Assigned(inst, r)], moving=False)
    assert d.box("ob1").push is not None and b.obstacles.known["ob1"].removable


def test_a_box_where_a_robot_or_the_object_stands_is_removed() -> None:
    om = ObstacleMap((0.6, 0.4), 0.1, PARAMS["merge_radius"])
    om.integrate(rect_ring((3.0, 3.0, 0.0), (0.6, 0.4)), 0.0, "r1")  # ob1: r2 stands in it
    om.integrate(rect_ring((5.0, 3.0, 0.0), (0.6, 0.4)), 0.0, "r1")  # ob2: r3 beside it
    om.integrate(rect_ring((7.0, 3.0, 0.0), (0.6, 0.4)), 0.0, "r1")  # ob3: being pushed
    om.integrate(rect_ring((9.0, 3.0, 0.0), (0.6, 0.4)), 0.0, "r1")  # ob4: under the truck
    om.moving = {"ob3"}
    disc = lambda x, y: shapely.Point(x, y).buffer(0.2)  # noqa: E731
    events = om.clear_occupied({
        "the object": rect_polygon((9.1, 3.0, 0.0), (1.2, 0.6)),
        "r2": disc(3.05, 3.0), "r3": disc(5.0, 3.39), "r4": disc(7.0, 3.0)})
    assert sorted(om.known) == ["ob2", "ob3"]
    assert any("ob1 cannot be" in e and "r2 stands there" in e for e in events)
    assert any("ob4 cannot be" in e and "the object" in e for e in events)


def test_the_back_off_point_to_read_the_landmark_is_on_the_floor_and_clear() -> None:
    """A robot that missed its hole backs off `RETRY_BACK_OFF` straight out from the truck
    to read the landmark; beside the workspace's edge that point is off the floor, and the
    robot backed off a few centimetres and missed again. The point is then turned towards
    the truck's sides until it is on the floor and clear of what is known."""
    from cotransport.planner.tasks.handle import RETRY_BACK_OFF, _back_off_point

    radius = PARAMS["robot.radius"]
    centre, hole = (1.2, 4.0), (0.35, 4.0)  # a hole 0.35 m from the left edge
    truck = rect_polygon((*centre, 0.0), (1.2, 0.6))
    p = _back_off_point(hole, centre, [truck], radius, (12.0, 8.0))
    assert radius <= p[0] and math.dist(p, hole) == pytest.approx(RETRY_BACK_OFF)
    assert shapely.Point(p).buffer(radius).disjoint(truck)
    # In the open, straight out from the centre through the hole.
    hole = (5.0, 4.0)
    p = _back_off_point(hole, (5.85, 4.0), [], radius, (12.0, 8.0))
    assert p == pytest.approx((5.0 - RETRY_BACK_OFF, 4.0))


def _pocket(closed: bool) -> tuple[RobotState, Belief, DisplaceMovable]:
    """ob1 on the path at the bottom of a pocket open upwards (walls ob4, ob5 beside it,
    floor ob6), ob3 below it where its pusher would stand, ob2 above it, out of the
    path; `closed`: a wall ob7 over the pocket, on ob2. Its one push (up) waits for the
    other boxes. Planned once: the state the template then reads."""
    rects = [((3.8, 4.0, 0.0), (0.6, 0.4)), ((3.8, 5.2, 0.0), (0.6, 0.4)),
             ((3.8, 3.5, 0.0), (0.6, 0.4)), ((3.175, 4.2, 0.0), (0.55, 2.6)),
             ((4.425, 4.2, 0.0), (0.55, 2.6)), ((3.8, 3.05, 0.0), (1.8, 0.3))]
    if closed:
        rects.append(((3.8, 5.75, 0.0), (1.8, 0.4)))
    r, b, _, d = displace_world(*rects, robot=(2.3, 4.6, 0.0))
    inst = next(i for i in d.generate(b, [r]).instances if i.data["obstacle"] == "ob1")
    events = d.plan(b, [Assigned(inst, r)], moving=False)["r1"].events
    assert events == ["r1 waits: other boxes block every push of ob1"]
    return r, b, d


def _clearing(d: DisplaceMovable, b: Belief, r: RobotState) -> list:
    """The instances the template makes for boxes in the way of another box's push."""
    return [i for i in d.generate(b, [r]).instances if "clears" in i.data]


def test_a_box_in_the_way_of_another_box_s_push_is_displaced_out_of_that_push_s_way() -> None:
    """Fig. 5, extended (docs/decisions.md, "Boxes in the way of a push are displaced
    first"): a box whose every push other boxes block waits for them (`Boxed`: the push
    that would do, and what it sweeps). Each box in that sweep gets an instance "for"
    it, whose push clears the boxed box's push, not the path; a box reclassed unremovable
    for want of a push that clears the path counts too; one found to have no such push
    is not offered again."""
    r, b, d = _pocket(closed=False)
    wait = d.box("ob1")
    assert wait.boxed and wait.push is None and wait.wanted is not None
    assert wait.wanted.push.n == pytest.approx((0.0, 1.0))  # up, out of the pocket
    blocker = b.obstacles.known["ob2"]
    assert wait.wanted.sweep.intersects(blocker.polygon.buffer(PARAMS["displace.clearance"]))
    # ob3 is in the sweep too, but on the path: the template's own instance has it.
    made = _clearing(d, b, r)
    assert [(i.id, i.data) for i in made] == [("d-ob2", {"obstacle": "ob2", "clears": "ob1"})]
    # Reclassed unremovable for the path's sake, it is still a box to move for a push.
    b.obstacles.reclass_unremovable("ob2", "test")
    assert [i.id for i in _clearing(d, b, r)] == ["d-ob2"]
    d.plan(b, [Assigned(made[0], r)], moving=False)
    push = d.box("ob2").push
    assert push is not None
    assert push.destination.distance(wait.wanted.sweep) >= PARAMS["displace.clearance"]
    # No push of it clears the way (the pocket closed over it): not offered again while
    # ob1 waits.
    r, b, d = _pocket(closed=True)
    made = _clearing(d, b, r)
    assert [i.id for i in made] == ["d-ob2"]
    part = d.plan(b, [Assigned(made[0], r)], moving=False)["r1"]
    assert part.events == ["no push of ob2 clears the way for a push of ob1"]
    assert d.box("ob2").push is None and d.box("ob1").no_clear == {"ob2"}
    assert _clearing(d, b, r) == []


@pytest.mark.parametrize("size", [(0.6, 0.4), (3.0, 0.2), (0.2, 2.5)])
@pytest.mark.parametrize("heading", [0.0, 0.4, math.pi / 4, 2.0])
def test_every_push_tested_lies_within_the_push_reach(size, heading) -> None:
    # `PushSearch.plan` unites only what comes within `push_reach` of the box: everything a
    # push may test (the box moved, its sweep, the pusher from behind it to the push's
    # end, the disc where it stands) must lie there, for any axis and any length the
    # search may try (a long thin box pushed at a slant starts its pusher outside the box's
    # bounds).
    from shapely.geometry import LineString

    from cotransport.planner.pushes import FAR_PUSH, FORWARD_MAX, PUSH_STEPS, push_reach

    radius = PARAMS["robot.radius"]
    box = rect_polygon((5.0, 5.0, heading), size)
    lengths = [0.4, 2.7, 5.5]
    (x0, y0, x1, y1), pad = push_reach(box, lengths, radius)
    reach = shapely.box(x0 - pad, y0 - pad, x1 + pad, y1 + pad)
    c = box.centroid.coords[0]
    longest = max(FAR_PUSH, FORWARD_MAX, *lengths) + 0.1 * (PUSH_STEPS - 1)
    for k in range(24):
        a = 2 * math.pi * k / 24
        axis = (math.cos(a), math.sin(a))
        behind = pusher_start(box, axis, radius)
        for dist in (0.0, 1.0, longest):
            dest = translate(box, axis[0] * dist, axis[1] * dist)
            end = (behind[0] + axis[0] * dist, behind[1] + axis[1] * dist)
            tested = [dest, swept_area(box, c, dest.centroid.coords[0]),
                      LineString([behind, end]).buffer(radius, quad_segs=4),
                      shapely.Point(behind).buffer(radius, quad_segs=4)]
            assert all(reach.contains(g) for g in tested)


def _first_push_one_at_a_time(ob, options, workspace, taken, solid, pusher_solid, radius,
                              seen, steps):
    """`pushes.first_push` as it was before its candidates were tested at once:
    one candidate at a time, in order (the reference the vectorised search is held to)."""
    c = ob.centre
    inner = workspace.buffer(-1e-3)
    shapely.prepare(inner)
    shapely.prepare(solid)
    shapely.prepare(pusher_solid)
    # What depends on the axis alone, once per axis (the same tests, in the same order,
    # as when each candidate made them anew): where the pusher stands, and whether it
    # has room there.
    behind_of: dict = {}
    crowded: dict = {}
    for extra_steps in range(0, steps):
        for axis, dist in options:
            dist = max(dist, 0.0) + 0.1 * extra_steps
            dest = translate(ob.polygon, axis[0] * dist, axis[1] * dist)
            if not workspace.contains(dest):
                continue
            if any(dest.intersects(t) for t in taken):
                continue
            if seen is not None and not seen(dest):
                continue
            # Into free space: the box's sweep, and the pusher's from behind the box
            # to where the push ends, must meet nothing known.
            behind = behind_of.get(axis)
            if behind is None:
                behind = behind_of[axis] = pusher_start(ob.polygon, axis, radius)
            end = (behind[0] + axis[0] * dist, behind[1] + axis[1] * dist)
            pusher = shapely.LineString([behind, end]).buffer(radius, quad_segs=4)
            # What holds the pusher holds its inward buffer: that buffer only when not.
            if not inner.contains(pusher) and not inner.contains(pusher.buffer(-0.02)):
                continue
            # The pusher needs room behind the box; what it then sweeps, the boxes it
            # shoves ahead of it have left.
            # A box may slide along what it touches (a box against a wall, pushed
            # along it): only a sweep into something, past `SLIDE`, is blocked.
            if axis not in crowded:
                crowded[axis] = shapely.Point(behind).buffer(
                    radius, quad_segs=4).intersects(pusher_solid)
            if crowded[axis] or pusher.intersects(solid):
                continue
            sweep = swept_area(ob.polygon, c, dest.centroid.coords[0])
            if sweep.buffer(-SLIDE, join_style="mitre").intersects(solid):
                continue
            return PushPlan(axis, dist, dest)
    return None


@pytest.mark.parametrize("seed", range(6))
def test_the_vectorised_first_push_is_the_push_tried_one_at_a_time(seed: int) -> None:
    # `first_push` tests each length's candidates at once; the reference one by one, in
    # order. Among random walls, destinations taken and seen space, boxes with a hole or
    # none, every search gives the same push (axis, length, destination's coordinates),
    # or none from both.
    import numpy as np

    from cotransport.planner.belief import KnownObstacle
    from cotransport.planner.pushes import first_push

    rng = np.random.default_rng(seed)
    radius = PARAMS["robot.radius"]
    workspace = shapely.box(0.0, 0.0, 12.0, 8.0)
    found = 0
    for _ in range(40):
        # near the workspace's edge or among many walls, half the time
        edge = rng.random() < 0.5
        x = float(rng.uniform(0.35, 0.9)) if edge else float(rng.uniform(1, 11))
        box = rect_polygon((x, float(rng.uniform(1, 7)), float(rng.uniform(0, math.pi))),
                           (0.6, 0.4))
        if rng.random() < 0.25:  # a box with a hole: its coordinates are moved too
            box = box.difference(box.centroid.buffer(0.1, quad_segs=2))
        ob = KnownObstacle("ob1", box, True)
        cx, cy = box.centroid.x, box.centroid.y
        walls = [rect_polygon((cx + float(rng.uniform(-2.5, 2.5)),
                               cy + float(rng.uniform(-2.5, 2.5)),
                               float(rng.uniform(0, math.pi))),
                              (float(rng.uniform(0.2, 2.0)), float(rng.uniform(0.1, 0.6))))
                 for _ in range(int(rng.integers(0, 14)))]
        walls = [w for w in walls if not w.intersects(box)]
        solid = shapely.union_all(walls)
        pusher_solid = shapely.union_all([solid, *walls[:1]])
        taken = [rect_polygon((float(rng.uniform(0, 12)), float(rng.uniform(0, 8)), 0.0),
                              (0.6, 0.4)) for _ in range(int(rng.integers(0, 3)))]
        options = []
        for _ in range(int(rng.integers(1, 8))):
            a = float(rng.uniform(0, 2 * math.pi))
            options.append(((math.cos(a), math.sin(a)), float(rng.uniform(-0.5, 3.0))))
        seen = None if rng.random() < 0.7 else (lambda g: g.centroid.x < 6.0)
        steps = int(rng.choice([1, 12]))
        got = first_push(ob.polygon, options, workspace, taken, solid, pusher_solid, radius,
                         seen, steps)
        want = _first_push_one_at_a_time(ob, options, workspace, taken, solid, pusher_solid,
                                         radius, seen, steps)
        assert (got is None) == (want is None)
        if want is not None:
            found += 1
            assert got.n == want.n and got.length == want.length
            assert got.destination.equals_exact(want.destination, 0.0)
    assert found > 0


def test_the_batched_clearing_distance_is_the_first_length_that_clears() -> None:
    # `clearing_distance` tests its 5 cm steps a batch at a time: the length is the
    # first step, one at a time, whose box stands the clearance off the area.
    import numpy as np

    from cotransport.planner.pushes import clearing_distance

    def one_at_a_time(box, axis, area, clearance, longest, shortest):
        for k in range(round(shortest / 0.05) + 1, round(longest / 0.05) + 1):
            d = 0.05 * k
            if translate(box, axis[0] * d, axis[1] * d).distance(area) >= clearance:
                return d
        return None

    rng = np.random.default_rng(3)
    area = swept_area(rect_polygon((2.0, 4.0, 0.0), (1.6, 1.0)), (2.0, 4.0), (9.0, 4.0))
    answers = set()
    for _ in range(200):
        box = rect_polygon((float(rng.uniform(1, 10)), float(rng.uniform(2.5, 5.5)),
                            float(rng.uniform(0, math.pi))), (0.6, 0.4))
        a = float(rng.uniform(0, 2 * math.pi))
        axis = (math.cos(a), math.sin(a))
        clearance = float(rng.uniform(0.0, 0.6))
        longest, shortest = float(rng.choice([2.0, 4.0])), float(rng.choice([0.0, 2.0]))
        got = clearing_distance(box, axis, area, clearance, longest, shortest)
        assert got == one_at_a_time(box, axis, area, clearance, longest, shortest)
        answers.add(got is None)
    assert answers == {True, False}
