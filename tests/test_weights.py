"""w_ij of Sec. III-C: C_num, the distance term and the occlusion factor alpha (Table I(f))."""

from __future__ import annotations

import dataclasses
import math
from unittest import mock

import numpy as np
import pytest
import shapely
import shapely.affinity
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, box
from shapely.geometry import Point as SPoint

from cotransport.geometry import rect_polygon
from cotransport.planner import weights
from cotransport.planner.belief import RobotState
from cotransport.planner.instances import Ability, TaskInstance
from cotransport.planner.weights import c_num, occlusion_matrix, weight_matrix

R = 0.2
KW = {"C0": 100.0, "C1": 1.0, "alpha_occluded": 10.0, "robot_radius": R}
OBJECT = rect_polygon((0.0, 0.0, 0.0), (1.2, 0.6))
GRASPS = [(0.3, 0.5), (-0.3, 0.5), (0.3, -0.5), (-0.3, -0.5)]


def robot(rid: str, x: float, y: float) -> RobotState:
    return RobotState(rid, (x, y, 0.0))


def inst(iid: str, target: tuple[float, float], task: str = "handle",
         ability: Ability = Ability.ACT, config: float = 1.0) -> TaskInstance:
    return TaskInstance(iid, task, ability, 3, True, target, config)


def test_c_num_switches_when_free_robots_exceed_n_min() -> None:
    assert c_num(4.0, 1.0, n_free=3, n_min=2) == 4.0
    assert c_num(4.0, 1.0, n_free=2, n_min=2) == 1.0  # "otherwise": not strictly more
    assert c_num(1.0, 8.0, n_free=1, n_min=2) == 8.0


def test_weight_value_and_nearer_robot_weighs_more() -> None:
    w = weight_matrix([inst("h", (5.0, 0.0), config=2.0)],
                      [robot("near", 4.0, 0.0), robot("far", 1.0, 0.0)],
                      {"handle": 4.0}, [], **KW)
    assert w.shape == (1, 2)
    assert w[0, 0] == pytest.approx(100.0 * 4.0 * 2.0 - 1.0)
    assert w[0, 1] == pytest.approx(800.0 - 4.0)
    assert w[0, 0] > w[0, 1]


def test_wall_between_robot_and_target_sets_alpha_10() -> None:
    wall = box(2.0, -1.0, 2.2, 1.0)
    insts = [inst("t", (4.0, 0.0))]
    robots = [robot("behind", 0.0, 0.0), robot("beside", 4.0, 3.0)]
    w = weight_matrix(insts, robots, {"handle": 1.0}, [wall], **KW)
    assert w[0, 0] == pytest.approx(100.0 - 10.0 * 4.0)
    assert w[0, 1] == pytest.approx(100.0 - 3.0)
    free = weight_matrix(insts, robots, {"handle": 1.0}, [], **KW)
    assert free[0, 0] == pytest.approx(100.0 - 4.0)


def test_corridor_clipping_a_corner_by_more_than_the_graze_is_occluded() -> None:
    # The segment passes 0.1 m from the wall's corner: the 0.2 m robot would hit it.
    wall = box(1.9, -2.0, 2.1, -0.1)
    occ = occlusion_matrix(np.array([[0.0, 0.0]]), np.array([[4.0, 0.0]]), [wall],
                           robot_radius=R)
    assert occ[0, 0]
    far_wall = box(1.9, -2.0, 2.1, -0.25)  # 0.25 m clear: no contact
    occ = occlusion_matrix(np.array([[0.0, 0.0]]), np.array([[4.0, 0.0]]), [far_wall],
                           robot_radius=R)
    assert not occ[0, 0]


def test_robot_holding_the_object_is_not_occluded_by_it_for_its_own_grasp() -> None:
    insts = [inst(f"h{g}", p) for g, p in enumerate(GRASPS)]
    robots = [robot("at", *GRASPS[0]), robot("pressed", 0.31, 0.46)]
    occ = occlusion_matrix(np.array([r.position for r in robots]),
                           np.array([i.target for i in insts]), [OBJECT], robot_radius=R)
    assert not occ[0, 0] and not occ[0, 1]  # its own grasp
    assert not occ[1, 0] and not occ[1, 1]  # the neighbour on the same side: a graze
    assert occ[2, 0] and occ[3, 0]  # the far side: straight through the object
    w = weight_matrix(insts, robots, {"handle": 1.0}, [OBJECT], **KW)
    assert w[0, 0] == pytest.approx(100.0)
    assert w[0, 1] == pytest.approx(100.0 - math.hypot(0.01, 0.04))


def test_approach_to_a_grasp_position_from_outside_is_free() -> None:
    occ = occlusion_matrix(np.array([[0.3, 2.0], [2.0, 1.5]]), np.array([GRASPS[0]]),
                           [OBJECT], robot_radius=R)
    assert not occ.any()


def test_box_to_displace_does_not_occlude_its_own_instance() -> None:
    box_poly = box(2.7, -0.2, 3.3, 0.2)  # the instance's target is its centre
    wall = box(1.4, -1.0, 1.6, 1.0)
    d = TaskInstance("d", "displace", Ability.BOTH, 2, True, (3.0, 0.0))
    other = TaskInstance("s", "search", Ability.SENSE, 1, True, (5.0, 0.0))
    robots = [robot("a", 0.0, 0.0), robot("b", 3.0, 2.0), robot("c", 2.0, 0.0)]
    occ = occlusion_matrix(np.array([r.position for r in robots]),
                           np.array([d.target, other.target]), [box_poly, wall],
                           robot_radius=R)
    assert occ[0, 0]  # the wall still occludes robot a
    assert not occ[0, 1] and not occ[0, 2]  # b and c come straight at the box to push
    assert occ[1, 2]  # for a target behind the box, the box occludes


def test_robot_inside_an_occluder_ignores_it() -> None:
    ob = box(-0.5, -0.5, 0.5, 0.5)
    occ = occlusion_matrix(np.array([[0.1, 0.0], [-2.0, 0.0]]), np.array([[3.0, 0.0]]),
                           [ob], robot_radius=R)
    assert not occ[0, 0] and occ[0, 1]


def test_empty_inputs() -> None:
    assert weight_matrix([], [robot("a", 0, 0)], {}, [OBJECT], **KW).shape == (0, 1)
    assert weight_matrix([inst("h", (1, 1))], [], {"handle": 1.0}, [], **KW).shape == (1, 0)
    occ = occlusion_matrix(np.zeros((2, 2)), np.ones((3, 2)), [], robot_radius=R)
    assert occ.shape == (3, 2) and not occ.any()


def _reference(robot_xy: np.ndarray, target_xy: np.ndarray, occluders: list,
               graze: float) -> tuple[np.ndarray, np.ndarray]:
    """The module's rule, pair by pair with exact shapely distances; also the margin."""
    occ = np.zeros((len(target_xy), len(robot_xy)), dtype=bool)
    margin = np.full(occ.shape, np.inf)
    for i, q in enumerate(target_xy):
        for j, p in enumerate(robot_xy):
            d = math.dist(p, q)
            if d <= 2 * R:
                continue
            u = (q - p) / d
            seg = LineString([p + R * u, q - R * u])
            for ob in occluders:
                if ob.contains(SPoint(q)) or ob.contains(SPoint(p)):
                    continue
                gap = seg.distance(ob) - (R - graze)
                margin[i, j] = min(margin[i, j], abs(gap))
                occ[i, j] |= gap < 0
    return occ, margin


def test_vectorised_rule_matches_pairwise_reference() -> None:
    rng = np.random.default_rng(7)
    for k in range(5):
        robots = rng.uniform(-4, 4, (12, 2))
        targets = rng.uniform(-4, 4, (20, 2))
        targets[:4] = [GRASPS[0], GRASPS[3], (2.0, 2.0), (-2.0, 1.0)]  # a grasp, box centres
        obs = [OBJECT, box(1.7, 1.8, 2.3, 2.2), box(-2.3, 0.8, -1.7, 1.2),
               shapely.Polygon([(0, -3), (1, -2.5), (0.5, -2)]),
               shapely.affinity.rotate(box(2.6, -1.4, 3.6, -1.0), 30 * k),
               shapely.Polygon([(-4, -4), (-1.5, -4), (-1.5, -1.5), (-4, -1.5)],
                               [[(-3.5, -3.5), (-2, -3.5), (-2, -2), (-3.5, -2)]]),
               shapely.MultiPolygon([box(3.0, 2.5, 3.3, 3.0), box(3.5, 2.5, 3.8, 3.0)]),
               LineString([(-3.5, 2.5), (-2.5, 3.5), (-1.5, 3.0)]), SPoint(0.5, 3.5)]
        got = occlusion_matrix(robots, targets, obs, robot_radius=R)
        want, margin = _reference(robots, targets, obs, graze=0.05)
        # exact distances on both sides: only a tie at exactly R - graze could differ
        assert (got == want).all(), margin[got != want]


def _world(seed: int, n_r: int, n_occ: int, n_i: int, side: float) -> tuple:
    """A random world: robots, instances of every ability (some at grasp positions, some
    inside boxes, some with named takers) and occluders of every kind the module takes."""
    rng = np.random.default_rng(seed)
    robots = [robot(f"r{j}", *rng.uniform(0, side, 2)) for j in range(n_r)]
    occ: list = []
    for k in range(n_occ):
        c = rng.uniform(0, side, 2)
        kind = k % 7
        if kind < 3:
            w, h = rng.uniform(0.1, 2.0, 2)
            occ.append(box(c[0] - w, c[1] - h, c[0] + w, c[1] + h))
        elif kind == 3:
            occ.append(shapely.affinity.rotate(box(c[0], c[1], c[0] + 1.5, c[1] + 0.4),
                                               float(rng.uniform(0, 180))))
        elif kind == 4:
            occ.append(shapely.MultiPolygon([box(c[0], c[1], c[0] + 0.3, c[1] + 0.5),
                                             box(c[0] + 0.5, c[1], c[0] + 0.8, c[1] + 0.5)]))
        elif kind == 5:
            occ.append(LineString([tuple(c), tuple(c + rng.uniform(-2, 2, 2))]))
        else:
            occ.append(SPoint(*c) if k % 2 else
                       shapely.Polygon([(c[0] - 2, c[1] - 2), (c[0] + 2, c[1] - 2),
                                        (c[0] + 2, c[1] + 2), (c[0] - 2, c[1] + 2)],
                                       [[(c[0] - 1, c[1] - 1), (c[0] + 1, c[1] - 1),
                                         (c[0] + 1, c[1] + 1), (c[0] - 1, c[1] + 1)]]))
    insts = []
    abilities = (Ability.ACT, Ability.SENSE, Ability.BOTH)
    for i in range(n_i):
        kind = i % 5
        if kind == 0 and occ:  # on an occluder's side, a robot radius out, or inside it
            x0, y0, x1, y1 = occ[i % len(occ)].bounds
            target = (float(rng.uniform(x0, x1)), float(y1 + R * rng.integers(0, 2)))
        elif kind == 1 and robots:  # at a robot, or within two radii of one
            p = robots[i % n_r].position
            target = (p[0] + float(rng.uniform(-2 * R, 2 * R)), p[1])
        else:
            target = tuple(float(x) for x in rng.uniform(-1, side + 1, 2))
        takers = None
        if i % 11 == 0:
            takers = frozenset(f"r{j}" for j in rng.choice(n_r + 3, size=3, replace=False))
        insts.append(TaskInstance(f"i{i}", ("handle", "search", "displace")[i % 3],
                                  abilities[i % 3], 1 + i % 3, bool(i % 2), target,
                                  float(rng.uniform(0.5, 5)), takers=takers))
    if occ and robots:  # a robot inside an occluder, one on a corner, one on an edge
        x0, y0, x1, y1 = occ[0].bounds
        robots[0] = robot("r0", 0.5 * (x0 + x1), 0.5 * (y0 + y1))
        if n_r > 2:
            robots[1] = robot("r1", x1 + R - 0.05, y1)
            robots[2] = robot("r2", x0 - R, 0.5 * (y0 + y1))
    return insts, robots, occ


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n_r=st.integers(1, 90), n_occ=st.integers(0, 60),
       n_i=st.integers(1, 200), side=st.sampled_from([3.0, 12.0, 40.0]),
       snap=st.booleans())
def test_weight_matrix_equals_the_reference_bit_for_bit(seed: int, n_r: int, n_occ: int,
                                                         n_i: int, side: float,
                                                         snap: bool) -> None:
    """The indexed occlusion test gives every w_ij (and every -inf) of the
    implementation it replaced, on worlds denser and sparser than the scenarios; `snap`
    puts every point on a quarter-metre grid (ties: targets on edges, aligned pairs)."""
    from tests.helpers import weights_reference as ref

    insts, robots, occ = _world(seed, n_r, n_occ, n_i, side)
    if snap:
        robots = [robot(r.id, *(round(4 * c) / 4 for c in r.position[:2])) for r in robots]
        insts = [dataclasses.replace(i, target=tuple(round(4 * c) / 4 for c in i.target))
                 for i in insts]
    cn = {"handle": 4.0, "search": 1.0, "displace": 8.0}
    for graze in (0.05, 0.0, R):
        kw = {**KW, "graze": graze}
        got = weight_matrix(insts, robots, cn, occ, **kw)

        def every_pair(*args: object, pairs: np.ndarray | None = None, **kws: object
                       ) -> np.ndarray:  # the reference tests all pairs, impossible ones too
            return ref.occlusion_matrix(*args, **kws)

        with mock.patch.object(weights, "occlusion_matrix", every_pair):
            want = weight_matrix(insts, robots, cn, occ, **kw)
        assert got.shape == want.shape
        assert np.array_equal(got.view(np.int64), want.view(np.int64))  # -inf, -0.0 too
        xy = np.array([r.position[:2] for r in robots])
        tg = np.array([i.target for i in insts])
        full = occlusion_matrix(xy, tg, occ, robot_radius=R, graze=graze)
        assert np.array_equal(full, ref.occlusion_matrix(xy, tg, occ, robot_radius=R,
                                                         graze=graze))
        # Some pairs only (the possible ones): the same answer on them, none elsewhere.
        mask = np.random.default_rng(seed).random(full.shape) < 0.5
        some = occlusion_matrix(xy, tg, occ, robot_radius=R, graze=graze, pairs=mask)
        assert np.array_equal(some, full & mask)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_weight_terms_are_the_summands_of_the_weight(seed: int) -> None:
    """`weight_terms` (what the trace records as `terms`): config_task = C0 C_num
    C_config-task, the same for every robot; config_rob = -C1 alpha d, alpha 1 or
    alpha_occluded; their sum is w_ij exactly, as the planner always computed it
    (task - C1 alpha d), -inf for an impossible pair."""
    insts, robots, occ = _world(seed, 14, 12, 60, 12.0)
    cn = {"handle": 4.0, "search": 1.0, "displace": 8.0}
    kw = {**KW, "C1": 1.5}
    terms = weights.weight_terms(insts, robots, cn, occ, **kw)
    w = weight_matrix(insts, robots, cn, occ, **kw)
    assert terms.NAMES == ("config_task", "config_rob")
    want_task = np.array([100.0 * (cn[i.task] * i.config_task) for i in insts])
    assert np.array_equal(terms.config_task, want_task)
    xy = np.array([r.position[:2] for r in robots])
    tg = np.array([i.target for i in insts])
    d = np.hypot(*(tg[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))
    alpha = -terms.config_rob / (1.5 * np.where(d > 0, d, 1.0))
    far = d > 1e-9
    assert np.all(np.isclose(alpha[far], 1.0) | np.isclose(alpha[far], 10.0))
    assert np.isclose(alpha[far], 10.0).any() and np.isclose(alpha[far], 1.0).any()
    old = np.where(terms.possible, want_task[:, None] - 1.5 * np.where(
        np.isclose(alpha, 10.0) & far, 10.0, 1.0) * d, -np.inf)
    assert np.array_equal(w.view(np.int64), old.view(np.int64))  # bit for bit
    assert np.array_equal(terms.weights().view(np.int64), w.view(np.int64))
    assert (~terms.possible).any() and np.all(np.isneginf(w[~terms.possible]))
    empty = weights.weight_terms([], robots, cn, occ, **kw)
    assert empty.weights().shape == (0, len(robots))
