"""The obstacle map's kept lists and the several-object passes stay what they replace:
each is compared with the pass over everything it stands for, after the
changes that must renew it."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from cotransport.geometry import rect_polygon
from cotransport.planner.belief import (
    KnownObstacle,
    ObstacleMap,
    ObstacleView,
    RobotState,
)
from cotransport.planner.cache import PlanCache


def _plain(obs: ObstacleMap | ObstacleView) -> tuple[list, list, list]:
    """What `polygons`, `fixed` and `movable` stand for, computed afresh."""
    known = list(obs.known.values())
    polys = [o.extent for o in known]
    fixed = [o for o in known if not (o.removable or obs.maybe_removable(o))]
    movable = [o for o in known if o.removable or obs.maybe_removable(o)]
    return polys, fixed, movable


def _check(obs: ObstacleMap | ObstacleView) -> None:
    polys, fixed, movable = _plain(obs)
    assert obs.polygons() == polys
    assert obs.polygons(removable=True) == [o.extent for o in obs.known.values() if o.removable]
    got_fixed, extents, robots = obs.fixed()
    assert got_fixed == fixed and extents == [o.extent for o in fixed]
    assert robots == any(o.robot is not None for o in fixed)
    assert obs.movable() == movable
    bounds = obs.polygon_bounds()
    assert bounds.shape == (len(polys), 4)
    if polys:
        assert np.array_equal(bounds, shapely.bounds(np.asarray(polys, dtype=object)))


@pytest.mark.parametrize("view", [False, True])
def test_kept_lists_follow_every_change(view: bool) -> None:
    base = ObstacleMap((0.4, 0.4), 0.05, 0.3)
    obs: ObstacleMap | ObstacleView = ObstacleView(base) if view else base
    _check(obs)
    with pytest.raises(TypeError):  # read-only: the map's methods count the changes
        base.known["w1"] = KnownObstacle("w1", rect_polygon((2, 2, 0.0), (3, 0.2)), False)
    base.add(KnownObstacle("w1", rect_polygon((2, 2, 0.0), (3, 0.2)), False))
    obs.add(KnownObstacle("b1", rect_polygon((5, 5, 0.0), (0.4, 0.4)), True))  # a view's too
    _check(obs)
    obs.polygons()
    base.reclass_unremovable("b1", "pushes did not move it")
    _check(obs)
    base.known["b1"].polygon = rect_polygon((6, 5, 0.0), (0.4, 0.4))  # moved by a push
    base.changed()  # ... which its pusher says
    _check(obs)
    part = KnownObstacle("p1", rect_polygon((8, 8, 0.0), (0.3, 0.3)), False, complete=False,
                         cuts=shapely.LineString([(8.15, 7.8), (8.15, 8.2)]))
    base.add(part)  # seen in part, of box size: maybe removable
    _check(obs)
    assert part in obs.movable()
    base.unpushable["p1"] = "no push clears it"  # reclassed for good
    _check(obs)
    assert part in obs.fixed()[0]
    base.add_robot("r1", (1.0, 1.0), 0.2, 0.0)
    _check(obs)
    assert obs.fixed()[2]
    base.remove("w1")
    _check(obs)
    base.remove_robot("r1")
    _check(obs)
    base.integrate(rect_polygon((3, 8, 0.0), (0.4, 0.4)).exterior.coords[:-1], 1.0, "r2")
    _check(obs)
    if view:
        assert isinstance(obs, ObstacleView)
        truck = KnownObstacle("o2-object", rect_polygon((4, 1, 0.0), (1, 1)), False)
        obs.extra = {"o2-object": truck}
        _check(obs)
        obs.extra = {}
        _check(obs)
    returned = obs.polygons()
    returned.clear()  # a caller's list is its own
    _check(obs)


def test_claims_equal_the_comparison_with_every_object() -> None:
    """`Belief.claims` compares a cell only with the objects near enough to be nearer:
    the same cells as against every other object, ties to the first listed."""
    from types import SimpleNamespace

    from cotransport.planner.belief import Belief

    rng = np.random.default_rng(3)
    for trial in range(20):
        n = int(rng.integers(2, 40))
        spread = float(rng.choice([3.0, 30.0, 300.0]))
        centres = rng.uniform(0, spread, (n, 2))
        if trial % 4 == 0:  # exact ties between objects
            centres[1] = centres[0] + [1.0, 0.0]
            centres[2 % n] = centres[0] - [1.0, 0.0]
        group = [SimpleNamespace(index=k, active=bool(rng.random() > 0.2),
                                 object_position=(float(x), float(y)))
                 for k, (x, y) in enumerate(centres)]
        me = group[int(rng.integers(0, n))]
        me.active = True
        me.group = group
        x = me.object_position[0] + rng.uniform(-4, 4, 60)
        y = me.object_position[1] + rng.uniform(-4, 4, 60)
        x[:3], y[:3] = group[0].object_position[0], group[0].object_position[1]
        got = Belief.claims(me, x, y)  # type: ignore[arg-type]
        others = [b for b in group if b is not me and b.active]
        if not others:
            assert got is None
            continue
        ox, oy = me.object_position
        mine = (x - ox) ** 2 + (y - oy) ** 2
        want = np.ones(x.shape, dtype=bool)
        for b in others:
            bx, by = b.object_position
            d = (x - bx) ** 2 + (y - by) ** 2
            want &= (mine < d) if b.index < me.index else (mine <= d)
        assert np.array_equal(got, want)


def test_positions_follow_every_pose_set() -> None:
    """`PlanCache.positions` is the array the robots' positions give, whichever robots
    are asked and after any of them moves (said by `moved`); it is read-only, as it is
    shared."""
    cache = PlanCache()
    team = [RobotState(f"r{k}", (0.1 * k, 0.2 * k, 0.0)) for k in range(6)]

    def fresh(robots: list[RobotState]) -> np.ndarray:
        return np.array([r.position for r in robots], dtype=float).reshape(-1, 2)

    for robots in (team, team[1:4], team[::-1], []):
        assert np.array_equal(cache.positions(robots), fresh(robots))
    first = cache.positions(team)
    assert cache.positions(iter(team)) is first  # the same robots: the kept array
    with pytest.raises(ValueError):
        first[0, 0] = 9.0
    team[2].pose = (5.0, 6.0, 1.0)
    cache.moved()
    assert cache.positions(team)[2].tolist() == [5.0, 6.0] and first[2].tolist() == [0.2, 0.4]
    other = [RobotState("r0", team[0].pose), *team[1:]]  # another robot, the same pose
    assert np.array_equal(cache.positions(other), fresh(other))
    assert np.array_equal(PlanCache().positions(team), fresh(team))  # another run's: its own


def test_robot_discs_follow_every_pose_set() -> None:
    """`Belief.robot_discs`: every robot's disc but one's, rebuilt after the poses are
    set (`PlanCache.moved`), and only the near ones with `near`."""
    from cotransport.planner.belief import Belief, TimerGrid

    team = {f"r{k}": RobotState(f"r{k}", (1.0 + k, 2.0, 0.0)) for k in range(5)}
    b = Belief(t=0.0, cycle=0, world_size=(10.0, 10.0), object_pose=(5.0, 8.0, 0.0),
               object_size=(1.2, 0.6), goal=(9.0, 8.0), robots=team,
               timer=TimerGrid((10.0, 10.0), 0.5), obstacles=ObstacleMap((0.6, 0.4), 0.05, 0.3))

    def centres(discs: list) -> list[tuple[float, float]]:
        return [(round(d.centroid.x, 6), round(d.centroid.y, 6)) for d in discs]

    assert centres(b.robot_discs(0.2, 2, but="r1")) == [(1.0, 2.0), (3.0, 2.0), (4.0, 2.0),
                                                        (5.0, 2.0)]
    team["r0"].pose = (1.0, 6.0, 0.0)
    b.cache.moved()
    assert centres(b.robot_discs(0.2, 2, but="r1"))[0] == (1.0, 6.0)
    assert centres(b.robot_discs(0.2, 2, near=(4.5, 2.0), within=1.0)) == [(4.0, 2.0),
                                                                           (5.0, 2.0)]
