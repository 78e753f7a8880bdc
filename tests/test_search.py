"""The "search around" template and its stop rule (Sec. IV-A, Fig. 4, Sec. IV-C cond. 2)."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.optimize import linear_sum_assignment
from shapely.geometry import LineString, MultiPoint, box
from shapely.geometry import Point as SPoint

from cotransport.geometry import body_to_world, rect_polygon, sector
from cotransport.planner.belief import Belief, ObstacleMap, RobotState, TimerGrid
from cotransport.planner.instances import Ability
from cotransport.planner.shots import (
    bearing_groups,
    best_window,
    circular_closing,
    circular_runs,
    group_labels,
    shot_cover,
)
from cotransport.planner.tasks.base import Assigned, registered_tasks
from cotransport.planner.tasks.search import STOP_UNSEARCHED, SearchAround

CONFIG = Path(__file__).resolve().parents[1] / "configs" / "paper.yaml"
DIAGONAL = ((0.3, 0.5), (-0.3, -0.5))  # two holders on opposite long sides
SAME_SIDE = ((0.3, 0.5), (-0.3, 0.5))


def paper_params(**over: object) -> dict[str, object]:
    raw = yaml.safe_load(CONFIG.read_text())
    params = {k: v["value"] for k, v in raw.items()}
    params.update({k.replace("__", "."): v for k, v in over.items()})
    return params


def make_belief(params: dict[str, object], *, world=(6.0, 4.0), pose=(3.0, 2.0, 0.0),
                grasps=DIAGONAL, cycle: int = 0, t: float = 0.0,
                subgoals: list | None = None) -> Belief:
    timer = TimerGrid(world, float(params["grid.cell"]))
    obstacles = ObstacleMap(tuple(params["box.size"]), float(params["removable_tolerance"]),
                            float(params["merge_radius"]))
    robots = {f"r{k}": RobotState(f"r{k}", (*body_to_world(pose, g), 0.0), grasping=k)
              for k, g in enumerate(grasps)}
    return Belief(t, cycle, world, pose, tuple(params["object.size"]), (world[0] - 0.5, pose[1]),
                  robots, timer, obstacles, subgoals=list(subgoals or []))


def next_cycle(belief: Belief, params: dict[str, object]) -> None:
    belief.timer.tick(float(params["cycle_s"]))
    belief.t += float(params["cycle_s"])
    belief.cycle += 1


def bearings(belief: Belief, cells) -> np.ndarray:
    ox, oy = belief.object_position
    xy = np.array([belief.timer.centre(i, j) for i, j in cells])
    return np.mod(np.degrees(np.arctan2(xy[:, 1] - oy, xy[:, 0] - ox)), 360.0)


def circular_extent(deg: np.ndarray) -> float:
    s = np.sort(np.mod(deg, 360.0))
    gaps = np.diff(np.append(s, s[0] + 360.0))
    return 360.0 - float(gaps.max()) if s.size > 1 else 0.0


def everything(belief: Belief):
    w, h = belief.world_size
    return box(-1.0, -1.0, w + 1.0, h + 1.0)


# --- the histogram operations (Fig. 4(a), (b)) ----------------------------------------


def test_closing_fills_a_one_bin_gap_but_not_a_wide_one() -> None:
    bits = np.zeros(24, dtype=bool)
    bits[[3, 5]] = True  # one empty bin between
    bits[[10, 14]] = True  # three empty bins between
    closed = circular_closing(bits, 1)
    assert closed[4]
    assert not closed[11:14].any()
    assert closed[[3, 5, 10, 14]].all()  # closing never clears a bin
    assert circular_runs(closed) == [(3, 3), (10, 1), (14, 1)]


def test_closing_wraps_around_bearing_zero() -> None:
    bits = np.zeros(24, dtype=bool)
    bits[[22, 0]] = True  # bin 23 (345-360 deg) empty between them
    closed = circular_closing(bits, 1)
    assert closed[23]
    assert circular_runs(closed) == [(22, 3)]  # one run across 0/360
    # The same through the bearings: 340 deg and 10 deg are one group.
    assert len(bearing_groups(np.array([340.0, 10.0]), 15.0, 1)) == 1
    assert len(bearing_groups(np.array([340.0, 10.0]), 15.0, 0)) == 2
    assert len(bearing_groups(np.array([335.0, 20.0]), 15.0, 1)) == 2  # a two-bin gap stays


def test_a_full_ring_is_one_group() -> None:
    ring = np.arange(0.0, 360.0, 5.0)
    assert set(group_labels(ring, 15.0, 1).tolist()) == {0}


# --- the template (Sec. IV-A, Table I) -----------------------------------------------------


def test_task_is_registered_as_a_sensing_task() -> None:
    assert registered_tasks()["search"] is SearchAround
    assert SearchAround.ability is Ability.SENSE


def test_all_gray_at_start_gives_one_shot_required_pieces() -> None:
    params = paper_params()
    belief = make_belief(params)
    task = SearchAround(params)
    free = list(belief.robots.values())
    gen = task.generate(belief, free)
    required = [i for i in gen.instances if i.required]
    # N_min: the most parts the two robots can take at once (one each: both are viewers).
    assert len(required) > 2 and gen.n_min == 2
    seen: set[tuple[int, int]] = set()
    ox, oy = belief.object_position
    for k, inst in enumerate(required):
        assert inst.id == f"s0-{k}"
        assert inst.task == "search" and inst.ability is Ability.SENSE
        assert inst.priority == params["search.priority"] and inst.term == "cycle"
        cells = inst.data["cells"]
        assert not seen & set(cells)  # pieces are disjoint
        seen |= set(cells)
        xy = np.array([belief.timer.centre(i, j) for i, j in cells])
        assert inst.target == pytest.approx(tuple(xy.mean(axis=0)))  # the area's centre
        assert (np.hypot(xy[:, 0] - ox, xy[:, 1] - oy) <= params["search.R_s"]).all()
        # One shot of its viewer, turned where the plan turns it, holds the whole piece,
        # each cell at least the compliance stroke inside the sector's edges.
        viewer = belief.robots[inst.data["viewer"]]
        aim = task.plan(belief, [Assigned(inst, viewer)], moving=False)[viewer.id]
        (vx, vy), (tx, ty) = viewer.position, aim.sensor_target
        shot = sector((vx, vy, math.atan2(ty - vy, tx - vx)), params["sensor.range"],
                      params["sensor.angle_deg"])
        assert all(shot.contains(SPoint(p)) for p in xy)
        d = np.hypot(xy[:, 0] - vx, xy[:, 1] - vy)
        off = np.radians(np.abs((np.degrees(np.arctan2(xy[:, 1] - vy, xy[:, 0] - vx))
                                 - math.degrees(math.atan2(ty - vy, tx - vx)) + 180.0)
                                % 360.0 - 180.0))
        inside = d * np.sin(math.radians(params["sensor.angle_deg"] / 2) - off)
        assert (inside >= 0.98 * params["robot.compliance"]).all()
    gray = set(task.gray_cells(belief))
    assert {belief.timer.centre(i, j) for i, j in seen} <= gray


def test_after_observing_the_whole_disc_nothing_is_required() -> None:
    params = paper_params()
    belief = make_belief(params)
    task = SearchAround(params)
    belief.timer.observe(everything(belief))
    next_cycle(belief, params)
    gen = task.generate(belief, list(belief.robots.values()))
    assert gen.n_min == 0
    assert not [i for i in gen.instances if i.required]
    assert task.gray_cells(belief) == []


def test_cells_under_the_object_robots_and_known_obstacles_are_never_gray() -> None:
    params = paper_params()
    belief = make_belief(params)
    ring = rect_polygon((3.0, 3.2, 0.3), (0.6, 0.4)).exterior.coords[:-1]
    belief.obstacles.integrate(tuple(ring), 0.0, "r0")
    task = SearchAround(params)
    gen = task.generate(belief, list(belief.robots.values()))
    footprint = belief.object_footprint()
    obstacle = belief.obstacles.polygons()[0]
    gray = task.gray_cells(belief)
    assert gray
    cells = [belief.timer.centre(i, j) for inst in gen.instances for i, j in inst.data["cells"]]
    for x, y in gray + cells:
        assert not footprint.intersects(SPoint(x, y))
        assert not obstacle.intersects(SPoint(x, y))
        for r in belief.robots.values():
            assert math.dist((x, y), r.position) > params["robot.radius"]
    # ...while the cells just around them are gray.
    assert any(footprint.distance(SPoint(p)) < params["grid.cell"] for p in gray)


def test_cells_no_free_robot_can_see_are_gray_but_not_required() -> None:
    params = paper_params()
    belief = make_belief(params, grasps=SAME_SIDE)  # both on the +y side of the truck
    task = SearchAround(params)
    gen = task.generate(belief, list(belief.robots.values()))
    ox, oy = belief.object_position
    # Right behind the truck, on the far side from both holders.
    hidden = [(x, y) for x, y in task.gray_cells(belief) if abs(x - ox) < 0.3 and y < oy - 0.35]
    assert hidden
    required = {belief.timer.centre(i, j) for inst in gen.instances if inst.required
                for i, j in inst.data["cells"]}
    assert not set(hidden) & required
    assert gen.n_min > 0


def test_config_task_is_the_average_timer_count_in_cycles() -> None:
    params = paper_params()
    cycle, t_old = params["cycle_s"], params["search.T_old"]
    belief = make_belief(params, t=600.0, cycle=200)
    rng = np.random.default_rng(3)
    belief.timer.age[:] = t_old + cycle * rng.integers(1, 20, belief.timer.age.shape)
    task = SearchAround(params)
    gen = task.generate(belief, list(belief.robots.values()))
    assert gen.instances
    for inst in gen.instances:
        ages = [belief.timer.age[i, j] for i, j in inst.data["cells"]]
        assert inst.config_task == pytest.approx(np.mean(ages) / cycle)
    # In seconds when unit_cycles is off.
    seconds = SearchAround(paper_params(search__unit_cycles=False))
    inst = seconds.generate(belief, list(belief.robots.values())).instances[0]
    ages = [belief.timer.age[i, j] for i, j in inst.data["cells"]]
    assert inst.config_task == pytest.approx(np.mean(ages))


def test_never_seen_cells_count_as_old_as_the_run_and_at_least_one_cycle_past_t_old() -> None:
    params = paper_params()
    cycle, t_old = params["cycle_s"], params["search.T_old"]
    for t, expected in ((0.0, (t_old + cycle) / cycle), (10 * t_old, 10 * t_old / cycle)):
        belief = make_belief(params, t=t)
        gen = SearchAround(params).generate(belief, list(belief.robots.values()))
        assert gen.instances
        assert all(i.config_task == pytest.approx(expected) for i in gen.instances)


def test_lookahead_instances_are_optional_and_at_most_one_per_free_robot() -> None:
    params = paper_params()
    cycle, t_old = params["cycle_s"], params["search.T_old"]
    belief = make_belief(params, subgoals=[(5.5, 2.0)], cycle=7, t=21.0)
    # Seen, not expired, not in the last cycle: only look-ahead material.
    belief.timer.age[:] = np.linspace(2 * cycle, t_old, belief.timer.age.size).reshape(
        belief.timer.age.shape)
    free = list(belief.robots.values())
    gen = SearchAround(params).generate(belief, free)
    assert gen.n_min == 0
    assert 0 < len(gen.instances) <= len(free)
    assert all(not i.required for i in gen.instances)
    assert [i.id for i in gen.instances] == [f"s7-la{k}" for k in range(len(gen.instances))]
    # Filler: the average timer count in units of T_old, so never above 1.
    for inst in gen.instances:
        ages = [belief.timer.age[i, j] for i, j in inst.data["cells"]]
        assert inst.config_task == pytest.approx(np.mean(ages) / t_old)
        assert inst.config_task <= 1.0
        assert min(ages) > cycle and max(ages) <= t_old  # not seen last cycle, not expired
    # ...and none at all without look-ahead, or with no free robot.
    off = SearchAround(paper_params(search__lookahead=False))
    assert off.generate(belief, free).instances == []
    assert SearchAround(params).generate(belief, []).instances == []


def test_lookahead_prefers_the_direction_of_travel() -> None:
    params = paper_params()
    belief = make_belief(params, subgoals=[(5.5, 2.0)], cycle=7, t=21.0)  # heading +x
    belief.timer.age[:] = params["search.T_old"] - 1.0  # all equally old, not expired
    gen = SearchAround(params).generate(belief, [belief.robots["r0"]])
    (inst,) = gen.instances
    assert inst.target[0] > belief.object_position[0]


def test_gray_cells_are_computed_once_per_cycle() -> None:
    params = paper_params()
    belief = make_belief(params)
    task = SearchAround(params)
    gray = task.gray_cells(belief)
    area = task.area(belief)
    task.generate(belief, list(belief.robots.values()))
    assert task.area(belief) is area and task.gray_cells(belief) == gray
    fields = task.trace_fields(belief)
    assert task.area(belief) is area
    assert fields == {"gray_cells": [[round(x, 3), round(y, 3)] for x, y in gray]}
    next_cycle(belief, params)
    assert task.area(belief) is not area


def test_plan_turns_each_assigned_sensor_to_hold_its_part() -> None:
    params = paper_params()
    belief = make_belief(params)
    task = SearchAround(params)
    gen = task.generate(belief, list(belief.robots.values()))
    assigned = [Assigned(next(i for i in gen.instances if i.required
                              and i.data["viewer"] == rid), belief.robots[rid])
                for rid in ("r0", "r1")]
    parts = task.plan(belief, assigned, moving=False)
    for x in assigned:
        part = parts[x.robot.id]
        assert part.path is None and part.velocity is None  # sensing only
        (rx, ry), (tx, ty) = x.robot.position, part.sensor_target
        shot = sector((rx, ry, math.atan2(ty - ry, tx - rx)), params["sensor.range"],
                      params["sensor.angle_deg"])
        cells = [SPoint(belief.timer.centre(i, j)) for i, j in x.instance.data["cells"]]
        assert all(shot.contains(c) for c in cells)  # the whole part, not just its centre


def test_a_part_goes_only_to_robots_that_can_search_it() -> None:
    params = paper_params()
    belief = make_belief(params)
    task = SearchAround(params)
    gen = task.generate(belief, list(belief.robots.values()))
    required = [i for i in gen.instances if i.required]
    # Both robots hold the truck: a part seen past the truck by one only is its alone.
    assert all(i.takers is not None and i.data["viewer"] in i.takers for i in required)
    assert any(i.takers == frozenset({i.data["viewer"]}) for i in required)


# --- suppressing motion (Sec. IV-C, condition 2) ----------------------------------------


def test_the_first_cycle_is_unsearched() -> None:
    params = paper_params()
    belief = make_belief(params)
    task = SearchAround(params)
    assert task.stop_reason(belief, []) == STOP_UNSEARCHED
    task.observe(belief)
    task.generate(belief, list(belief.robots.values()))
    assert task.stop_reason(belief, []) == STOP_UNSEARCHED


def test_an_unassigned_required_instance_stops_the_object() -> None:
    params = paper_params()
    belief = make_belief(params)
    task = SearchAround(params)
    gen = task.generate(belief, list(belief.robots.values()))
    first = gen.instances[0]
    task.plan(belief, [Assigned(first, belief.robots["r0"])], moving=False)
    belief.timer.observe(everything(belief))  # even if everything got seen
    next_cycle(belief, params)
    task.observe(belief)
    assert task.stop_reason(belief, []) == STOP_UNSEARCHED
    required = [i for i in gen.instances if i.required]
    assert first.id not in task.unsearched_ids
    assert len(task.unsearched_ids) == len(required) - 1  # every required part counts


def test_no_stop_once_every_required_area_was_seen() -> None:
    params = paper_params()
    belief = make_belief(params)
    task = SearchAround(params)
    gen = task.generate(belief, list(belief.robots.values()))
    robots = list(belief.robots.values())
    task.plan(belief, [Assigned(i, robots[k % 2]) for k, i in enumerate(gen.instances)
                       if i.required], moving=False)
    belief.timer.observe(everything(belief))
    next_cycle(belief, params)
    task.observe(belief)
    assert task.stop_reason(belief, []) is None
    assert task.unsearched_ids == []


def test_a_mostly_unseen_area_stops_once_and_is_then_given_up_from_there() -> None:
    params = paper_params()
    belief = make_belief(params)
    task = SearchAround(params)
    free = list(belief.robots.values())
    gen = task.generate(belief, free)
    target = next(i for i in gen.instances if i.required and i.data["viewer"] == "r0")
    others = [i for i in gen.instances if i.required and i is not target]
    task.plan(belief, [Assigned(target, belief.robots["r0"])]
              + [Assigned(i, belief.robots["r1"]) for i in others], moving=False)
    # Every cell is seen except the target's: say an unknown obstacle hid them from r0.
    belief.timer.observe(everything(belief))
    for i, j in target.data["cells"]:
        belief.timer.age[i, j] = np.inf
    next_cycle(belief, params)
    task.observe(belief)
    assert task.unsearched_ids == [target.id]
    assert task.stop_reason(belief, []) == STOP_UNSEARCHED
    # From where r0 stands the same shot would fail again: those cells are not demanded.
    gen2 = task.generate(belief, free)
    demanded = {c for i in gen2.instances if i.required and i.data["viewer"] == "r0"
                for c in i.data["cells"]}
    assert not demanded & set(target.data["cells"])


# --- the search budget (paper-reading.md): a kinematic check of the defaults ---------------


def _shadow(poly, apex):
    coords = np.asarray(poly.exterior.coords)[:-1]
    d = coords - apex
    far = apex + d / np.hypot(d[:, 0], d[:, 1])[:, None] * 20.0
    return MultiPoint(np.vstack([coords, far])).convex_hull


def _weight(params, belief, c_num, robot, inst):
    if inst.takers is not None and robot.id not in inst.takers:
        return -1e12  # w_ij = -inf: it cannot search that part from where it stands
    sight = LineString([robot.position, inst.target])  # alpha from the line of sight
    alpha = 10.0 if sight.crosses(belief.object_footprint()) else 1.0
    return (1e6 * inst.required + params["C0"] * c_num * inst.config_task
            - params["C1"] * alpha * math.dist(robot.position, inst.target))


def _run(params, grasps, cycles):
    """Two holders that only search and hold; the object moves 0.3 m along +x per cycle
    unless the search stops it. A shot is the sector minus the shadows of the truck and
    the other robots, turned to the instance's target; the assignment maximises the
    number of required instances, then w_ij = C0 C_num C_config-task - alpha d_ij."""
    world, pose = (12.0, 8.0), (2.0, 4.0, 0.0)
    belief = make_belief(params, world=world, pose=pose, grasps=grasps,
                         subgoals=[(11.0, 4.0)])
    task = SearchAround(params)
    status = []
    for _ in range(cycles):
        task.observe(belief)
        free = list(belief.robots.values())
        gen = task.generate(belief, free)
        c_num = params["search.C_surp"] if len(free) > gen.n_min else params["search.C_lack"]
        assigned = []
        if gen.instances:
            weights = np.array([[_weight(params, belief, c_num, r, i) for i in gen.instances]
                                for r in free])
            rows, cols = linear_sum_assignment(-weights)
            assigned = [Assigned(gen.instances[c], free[r]) for r, c in zip(rows, cols,
                                                                           strict=True)]
        stop = task.stop_reason(belief, assigned)
        parts = task.plan(belief, assigned, moving=stop is None)
        status.append(stop)
        if stop is None:
            x, y, th = belief.object_pose
            belief.object_pose = (x + 0.3, y, th)
            for k, r in enumerate(belief.robots.values()):
                r.pose = (*body_to_world(belief.object_pose, grasps[k]), 0.0)
            belief.cache.moved()  # as the planner's Step 2 says after setting poses
        for rid, part in parts.items():
            rx, ry = belief.robots[rid].position
            tx, ty = part.sensor_target
            seen = sector((rx, ry, math.atan2(ty - ry, tx - rx)), params["sensor.range"],
                          params["sensor.angle_deg"])
            seen = seen.difference(_shadow(belief.object_footprint(), np.array([rx, ry])))
            for other in belief.robots.values():
                if other.id != rid:
                    disc = SPoint(other.position).buffer(params["robot.radius"], quad_segs=2)
                    seen = seen.difference(_shadow(disc, np.array([rx, ry])))
            belief.timer.observe(seen)
        next_cycle(belief, params)
    return status


@pytest.mark.parametrize("grasps", [DIAGONAL, SAME_SIDE], ids=["diagonal", "same-side"])
def test_two_robots_are_not_bankrupt_with_the_default_parameters(grasps) -> None:
    params = paper_params()
    status = _run(params, grasps, 45)
    moves = [k for k, s in enumerate(status) if s is None]
    assert status[0] == STOP_UNSEARCHED
    # The whole disc is never-seen at the start: two sensors need a while ...
    assert moves and moves[0] <= 20
    # ... and then the object keeps moving, stopping to search what each move uncovers.
    assert len(moves) >= 8
    assert max(b - a for a, b in itertools.pairwise(moves)) <= 10


def _plain_cover(sight, angle, dist, width, tol):
    """The greedy cover written plainly: every robot's best window anew each step."""
    left = sight.any(axis=0)
    out = []
    while left.any():
        best = pick = None
        for k in range(sight.shape[0]):
            idx = np.flatnonzero(sight[k] & left)
            if idx.size == 0:
                continue
            inner, _ = best_window(angle[k, idx], dist[k, idx], width, tol)
            if not inner.any():
                continue
            score = (int(inner.sum()), -float(dist[k, idx[inner]].mean()), -k)
            if best is None or score > best:
                best, pick = score, (k, idx[inner])
        if pick is None:
            break
        left[pick[1]] = False
        out.append(pick)
    return out


def test_the_shot_cover_is_the_plain_greedy_cover() -> None:
    """`shot_cover` recomputes only the robots whose cells a part took; it must give the
    plain greedy's parts, in order, ties included (rounded angles and ranges tie)."""
    rng = np.random.default_rng(5)
    for _ in range(300):
        n_r, n = int(rng.integers(1, 6)), int(rng.integers(1, 50))
        sight = rng.random((n_r, n)) < rng.uniform(0.2, 1.0)
        angle = np.round(rng.uniform(-180, 180, (n_r, n)), 1)
        dist = np.round(rng.uniform(0.05, 1.5, (n_r, n)), 2)
        got = shot_cover(sight, angle, dist, 20.0, 0.025)
        want = _plain_cover(sight, angle, dist, 20.0, 0.025)
        assert [(k, c.tolist()) for k, c in got] == [(k, c.tolist()) for k, c in want]
        cells = np.concatenate([c for _, c in got]) if got else np.array([], dtype=int)
        assert len(set(cells.tolist())) == cells.size  # parts are disjoint


def _best_window_n_by_n(angle_deg, dist, width_deg, aim_tol):
    """`best_window` as it was first written: every window against every cell."""
    n = angle_deg.size
    if n == 0:
        return np.zeros(0, dtype=bool), 0.0
    tol = np.degrees(np.arctan2(aim_tol, np.maximum(dist, 1e-9)))
    order = np.argsort(angle_deg, kind="stable")
    gaps = np.diff(np.append(angle_deg[order], angle_deg[order[0]] + 360.0))
    base = float(angle_deg[order[(int(np.argmax(gaps)) + 1) % n]])
    a = np.mod(angle_deg - base, 360.0)
    lo = a - tol
    fits = (lo[None, :] >= lo[:, None] - 1e-9) \
        & (a[None, :] + tol[None, :] <= lo[:, None] + width_deg + 1e-9)
    counts = fits.sum(axis=1)
    if counts.max() == 0:
        return np.zeros(n, dtype=bool), 0.0
    top = np.flatnonzero(counts == counts.max())
    means = np.array([float(dist[fits[i]].mean()) for i in top])
    inner = fits[int(top[int(np.argmin(means))])]
    mid = (float((a[inner] - tol[inner]).min()) + float((a[inner] + tol[inner]).max())) / 2
    return inner, (base + mid + 180.0) % 360.0 - 180.0


def test_best_window_is_the_n_by_n_test() -> None:
    """The sorted sweep picks the very window (and aim) of the n x n test, ties included:
    rounded angles and ranges tie, windows hold up to 40 cells (means over 8 or more)."""
    rng = np.random.default_rng(11)
    for _ in range(3000):
        n = int(rng.integers(0, 60))
        spread = float(rng.choice([10.0, 40.0, 360.0]))
        angle = np.round(rng.uniform(-spread / 2, spread / 2, n) + rng.uniform(-180, 180),
                         int(rng.integers(0, 3)))
        angle = (angle + 180.0) % 360.0 - 180.0
        dist = np.round(rng.uniform(0.02, 1.5, n), int(rng.integers(1, 4)))
        width, tol = float(rng.choice([20.0, 5.0, 90.0])), float(rng.choice([0.025, 0.0, 0.2]))
        got = best_window(angle, dist, width, tol)
        want = _best_window_n_by_n(angle, dist, width, tol)
        assert got[0].tolist() == want[0].tolist() and got[1] == want[1]


def test_a_robot_whose_sensor_a_higher_level_claims_is_not_counted_as_a_searcher() -> None:
    """N_min of the search is what the free robots can search at once (`most_at_once`);
    a robot whose sensor a higher level's required instance needs, and only it can take
    (its landmark fix: `RobotState.sensor_claimed`, set by the core), can search nothing
    this cycle. Counted, the search row could not be met and the relaxation of Sec. III-C
    dropped every level below it."""
    import numpy as np

    from cotransport.planner.belief import RobotState
    from cotransport.planner.tasks.search import Piece, most_at_once

    r1, r2 = RobotState("r1", (1.0, 1.0, 0.0)), RobotState("r2", (2.0, 1.0, 0.0))
    pieces = [Piece(np.array([0]), (1.5, 2.0), 10.0, 90.0, "r1", ("r1",)),
              Piece(np.array([1]), (2.5, 2.0), 10.0, 90.0, "r1", ("r1", "r2"))]
    assert most_at_once(pieces, [r1, r2]) == 2
    r1.sensor_claimed = True
    assert most_at_once(pieces, [r1, r2]) == 1
