"""Push sequences planned together (`cotransport.planner.rearrange`), and the displace
task offering them one push at a time when no route is known."""

from __future__ import annotations

import math

import shapely
from shapely.geometry import Polygon, box

from cotransport.planner import rearrange as R
from cotransport.planner.belief import RobotState
from cotransport.planner.rearrange import Blocked, plan_pushes
from tests.test_handle_displace import displace_world

RADIUS = 0.2
CLEAR = 0.25
WORKSPACE = box(0.0, 0.0, 10.0, 7.0)
#: The path: a strip y in [2, 3], wall to wall. Below it a wall; above it a wall with a pocket 0.8 m
#: wide at x = 5, 2.2 m deep: the only way out of the strip for a box at x = 5.
AREA = box(0.0, 2.0, 10.0, 3.0)
WALLS = shapely.union_all([box(0.0, 1.2, 10.0, 1.75), box(0.0, 3.3, 4.6, 5.5),
                           box(5.4, 3.3, 10.0, 5.5), box(4.6, 5.5, 5.4, 5.7)])


def _box_at(x: float, y: float) -> Polygon:
    return box(x - 0.3, y - 0.2, x + 0.3, y + 0.2)


def _replay(boxes: dict[str, Polygon], steps: list[R.Push]) -> dict[str, Polygon]:
    """Apply the steps in turn, each checked free against the walls and the boxes where
    they then stand; the layout at the end."""
    inner = WORKSPACE.buffer(-1e-3)
    layout = dict(boxes)
    for step in steps:
        solid = shapely.union_all([WALLS, *[p for k, p in layout.items() if k != step.box]])
        dest = R._free_pushes(layout[step.box], [(step.axis, step.length)], solid, inner,
                              RADIUS)[0]
        assert dest is not None, f"{step} meets something"
        assert dest.equals_exact(step.destination, 1e-9)
        layout[step.box] = dest
    return layout


def test_the_box_in_the_way_of_the_only_push_moves_first() -> None:
    """A box on the path whose only way out (the pocket) holds another box: no push of
    either alone clears the path; the one in the pocket goes deeper first."""
    boxes = {"a": _box_at(5.0, 2.5), "b": _box_at(5.0, 3.6)}
    steps = plan_pushes(boxes, WALLS, WORKSPACE, AREA, CLEAR, RADIUS)
    assert steps is not None
    assert [s.box for s in steps] == ["b", "a"]
    layout = _replay(boxes, steps)
    assert all(p.distance(AREA) >= CLEAR for p in layout.values())


def test_nothing_in_the_way_needs_no_push_and_a_sealed_box_has_none() -> None:
    assert plan_pushes({"a": _box_at(5.0, 6.5)}, WALLS, WORKSPACE, AREA, CLEAR, RADIUS) == []
    sealed = shapely.union_all([WALLS, box(4.6, 3.3, 5.4, 5.5)])  # the pocket filled
    assert plan_pushes({"a": _box_at(5.0, 2.5)}, sealed, WORKSPACE, AREA, CLEAR,
                       RADIUS) is None


def test_a_layout_that_leaves_a_route_ends_the_search() -> None:
    """`routable` says when the boxes left leave the formation a route: then those still
    on the planned area stay where they are (c, which has no way out)."""
    boxes = {"a": _box_at(5.0, 2.5), "b": _box_at(5.0, 3.6), "c": _box_at(2.0, 2.5)}
    steps = plan_pushes(boxes, WALLS, WORKSPACE, AREA, CLEAR, RADIUS,
                        routable=lambda layout: layout["a"].distance(AREA) >= CLEAR)
    assert steps is not None and [s.box for s in steps] == ["b", "a"]
    assert plan_pushes(boxes, WALLS, WORKSPACE, AREA, CLEAR, RADIUS) is None


def test_the_displace_task_offers_the_first_push_beside_its_own_instances(monkeypatch) -> None:
    """No route known (`HandlingRoute.blocked`): beside the template's own instances, the
    displace task offers the sequence's first push; while a robot is bound to it, no
    other step. The sequence is planned once for a layout, again only when the boxes or
    the object have moved."""
    import cotransport.planner.tasks.displace as displace

    calls = []

    def counted(*args, **kwargs):  # type: ignore[no-untyped-def]
        calls.append(1)
        return plan_pushes(*args, **kwargs)

    monkeypatch.setattr(displace, "plan_pushes", counted)
    _, b, _, d = displace_world(((5.0, 2.5, 0.0), (0.6, 0.4)), ((5.0, 3.6, 0.0), (0.6, 0.4)))
    plain = [i.id for i in d.generate(b, [b.robots["r1"]]).instances]
    assert "d-ob2" not in plain  # out of the (straight) path: the template leaves it
    d.route.block(Blocked(AREA, ("ob1", "ob2"), WALLS, lambda layout: False))
    gen = d.generate(b, [b.robots["r1"]])
    steps = [(i.id, i.data["obstacle"], i.required) for i in gen.instances if "step" in i.data]
    assert steps == [("d-ob2", "ob2", True)]
    assert [i.id for i in gen.instances if "step" not in i.data] == plain
    assert gen.n_min == len(gen.instances)
    again = d.generate(b, [b.robots["r1"]]).instances
    assert [i.id for i in again if "step" in i.data] == ["d-ob2"]
    assert len(calls) == 1
    b.robots["r2"] = RobotState("r2", (8.0, 6.0, 0.0), bound="d-ob2")
    assert all("step" not in i.data for i in d.generate(b, [b.robots["r1"]]).instances)


def test_a_box_is_pinned_only_if_a_pusher_stood_against_it() -> None:
    """Two pushes given up reclass a box unremovable either way; only one a pusher
    touched and could not move is pinned (no push sequence counts on moving it)."""
    for touched in (False, True):
        _, b, _, d = displace_world(((5.0, 4.0, 0.0), (0.6, 0.4)))
        for _ in range(2):
            if touched:
                d._touched.add("ob1")
            d._give_up(b, "ob1", (0.0, 1.0))
        assert "ob1" in b.obstacles.unpushable
        assert ("ob1" in b.obstacles.pinned) is touched


def test_a_push_keeps_where_its_box_stood_when_it_began() -> None:
    """`_keep`: the origin is set when a push is planned and kept while the same push
    goes on, so that a box seen on the way (believed near its destination) is not
    taken for one that did not move."""
    import shapely.affinity

    from cotransport.planner.tasks.displace import PushPlan

    _, b, _, d = displace_world(((5.0, 4.0, 0.0), (0.6, 0.4)))
    ob = b.obstacles.known["ob1"]
    up = PushPlan((0.0, 1.0), 1.0, shapely.affinity.translate(ob.polygon, 0.0, 1.0))
    kept = d._keep(ob, up)
    assert kept.origin == ob.centre
    ob.polygon = shapely.affinity.translate(ob.polygon, 0.0, 0.8)  # seen on the way
    assert d._keep(ob, up).origin == kept.origin


def test_a_box_whose_outline_overlaps_another_may_be_pushed_off_it() -> None:
    """Measured outlines of boxes that stand against each other may overlap by a few
    centimetres: that overlap is not in the way of pushing one of them off the other
    (cluttered 0: a box against the holders and one overlapping it, neither pushable)."""
    a, b = _box_at(5.0, 2.5), _box_at(4.43, 2.5)  # b overlaps a by 3 cm
    assert a.intersects(b) and a.buffer(-R.SLIDE, join_style="mitre").intersects(b)

    def routable(layout: dict[str, Polygon]) -> bool:  # a route round b, once a is out
        return layout["a"].distance(AREA) >= CLEAR

    steps = plan_pushes({"a": a, "b": b}, WALLS, WORKSPACE, AREA, CLEAR, RADIUS, routable)
    assert steps is not None and [s.box for s in steps] == ["a"]
    assert steps[0].axis[1] > 0.99  # up into the pocket, off b


def test_with_no_sequence_from_where_it_stands_the_formation_backs_off_first() -> None:
    """A box against the side of the formation, with a wall on either side of it: its
    only way out of the path is straight up, and its pusher would stand inside the
    formation. From where the formation may back off to, the push is free: the displace
    task asks for the retreat (`HandlingRoute.retreat`, the first subgoal), offers no step
    until the formation is there, and then the push."""
    _, b, h, d = displace_world(((2.0, 4.75, 0.0), (0.6, 0.4)), ((1.2, 5.2, 0.0), (0.4, 1.0)),
                                ((2.8, 5.2, 0.0), (0.4, 1.0)))
    strip = box(0.0, 3.4, 12.0, 4.6)
    walls = shapely.union_all([b.obstacles.known[o].polygon for o in ("ob2", "ob3")])

    def blocked_at(at: tuple[float, float]) -> Blocked:
        formation = b.formation_footprint(at=at)
        return Blocked(strip, ("ob1",), shapely.union_all([walls, formation]),
                       lambda layout: False, blocked_at)

    here = b.object_position
    d.route.block(blocked_at(here))
    assert d._plan_sequence(b, d.route.blocked, {"ob1": b.obstacles.known["ob1"].polygon}) \
        is None
    gen = d.generate(b, [b.robots["r1"]])
    assert not [i for i in gen.instances if "step" in i.data]
    assert d.route.retreat is not None and b.subgoals[0] == d.route.retreat.to
    assert any("it backs off to" in e for e in b.events)
    to = d.route.retreat.to
    assert math.dist(to, here) > 0.7
    # The handle task moves the object there although no route is known.
    h.no_route = True
    assert h.stop_reason(b, []) != "stop_no_route"
    h.route.end_retreat()
    assert h.stop_reason(b, []) == "stop_no_route"
    # There: the push is offered.
    b.object_pose = (*to, b.object_pose[2])
    d.route.block(blocked_at(to))
    steps = [i.data["obstacle"] for i in d.generate(b, [b.robots["r1"]]).instances
             if "step" in i.data]
    assert steps == ["ob1"]
