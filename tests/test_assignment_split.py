"""Shortcut 6 of `assignment`: the program split into its independent parts and each part
pruned and solved alone gives the objective of the whole program solved in one milp."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from unittest import mock

import numpy as np
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import Bounds, LinearConstraint, milp

from cotransport.planner import assignment as assignment_mod
from cotransport.planner import lp_stage, shortcuts
from cotransport.planner import milp as milp_mod
from cotransport.planner.assignment import Assignment, assign
from cotransport.planner.instances import Ability, TaskInstance

S, A, B = Ability.SENSE, Ability.ACT, Ability.BOTH


def whole_milp(insts: Sequence[TaskInstance], n_r: int, w: np.ndarray,
               n_min: Mapping[str, int], prio: Mapping[str, int]
               ) -> tuple[float, tuple[str, ...]] :
    """The whole program in one milp per relaxation level (no shortcut): one X_ij per
    possible pair (w_ij > -inf), the capacity, instance and N_min rows; levels dropped,
    largest P first, while HiGHS says infeasible. Returns PI and the relaxed tasks."""
    n_i = len(insts)
    ii, jj = np.nonzero(np.isfinite(w))
    v = np.arange(len(ii))
    senses = np.array([x.ability.senses for x in insts], dtype=bool)[ii]
    acts = np.array([x.ability.acts for x in insts], dtype=bool)[ii]
    rows = [jj[senses], n_r + jj[acts], 2 * n_r + ii]
    cols = [v[senses], v[acts], v]
    cap = sp.csr_array((np.ones(sum(len(c) for c in cols)),
                        (np.concatenate(rows), np.concatenate(cols))),
                       shape=(2 * n_r + n_i, len(ii)))
    constrained = {k: n for k, n in n_min.items() if n > 0}
    levels = sorted({prio[k] for k in constrained}, reverse=True)  # lowest priority first
    for drop in range(len(levels) + 1):
        relaxed = tuple(k for lv in levels[:drop] for k in sorted(constrained)
                        if prio[k] == lv)
        kept = [k for k in constrained if k not in relaxed]
        cons = [LinearConstraint(cap, -np.inf, 1.0)]
        if kept:
            task_rows = np.zeros((len(kept), len(ii)))
            for r, k in enumerate(kept):
                counted = np.array([x.task == k and x.required for x in insts], dtype=bool)
                task_rows[r] = counted[ii]
            cons.append(LinearConstraint(task_rows, [constrained[k] for k in kept], np.inf))
        if len(ii) == 0:
            if not kept:
                return 0.0, relaxed
            continue
        res = milp(-w[ii, jj], integrality=np.ones(len(ii)), bounds=Bounds(0.0, 1.0),
                   constraints=cons, options={"mip_rel_gap": 0.0, "presolve": True})
        if res.status == 0:
            return -float(res.fun), relaxed
        assert res.status == 2, res.message
    raise AssertionError("with every level relaxed the empty assignment is feasible")


def check(res: Assignment, insts: Sequence[TaskInstance], ids: Sequence[str], w: np.ndarray,
          n_min: Mapping[str, int]) -> None:
    """A feasible assignment on possible pairs whose `objective` is its PI."""
    row = {x.id: k for k, x in enumerate(insts)}
    col = {r: k for k, r in enumerate(ids)}
    by_id = {x.id: x for x in insts}
    sense: set[str] = set()
    act: set[str] = set()
    value = 0.0
    for iid, rid in res.robot_of.items():
        assert np.isfinite(w[row[iid], col[rid]]), f"impossible pair {iid} {rid}"
        value += w[row[iid], col[rid]]
        if by_id[iid].ability.senses:
            assert rid not in sense
            sense.add(rid)
        if by_id[iid].ability.acts:
            assert rid not in act
            act.add(rid)
    assert math.isclose(value, res.objective, rel_tol=1e-12, abs_tol=1e-9)
    for task, n in n_min.items():
        if n > 0 and task not in res.relaxed:
            got = sum(1 for iid in res.robot_of
                      if by_id[iid].task == task and by_id[iid].required)
            assert got >= n, f"{task}: {got} < {n}"


@st.composite
def multi_object_problems(draw: st.DrawFn) -> tuple:
    """Several objects on a floor, each with its handling (act), search (sense) and
    displacing (sense+act) instances around it, robots spread over the floor; a pair is
    possible only within a reach (so the program falls into parts, and some parts share a
    task's N_min row), weights from the distance or small integers (ties)."""
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    n_obj = draw(st.integers(1, 6))  # at least one instance below, see `kinds`
    n_r = draw(st.integers(1, 24))
    side = draw(st.floats(4.0, 30.0))
    reach = draw(st.floats(1.0, 12.0))
    ints = draw(st.booleans())
    prio = {"search": draw(st.integers(1, 3)), "displace": draw(st.integers(1, 3)),
            "handle": draw(st.integers(1, 3))}
    insts: list[TaskInstance] = []
    req = {"search": 0, "displace": 0, "handle": 0}
    for o in range(n_obj):
        c = rng.uniform(0, side, 2)
        kinds = [("handle", A)] * int(rng.integers(1, 5)) + \
            [("search", S)] * int(rng.integers(0, 4)) + [("displace", B)] * int(rng.integers(0, 2))
        for k, (task, ab) in enumerate(kinds):
            required = bool(rng.random() < 0.7)
            req[task] += required
            xy = c + rng.uniform(-1.0, 1.0, 2)
            insts.append(TaskInstance(f"o{o}.{task}{k}", task, ab, prio[task], required,
                                      (float(xy[0]), float(xy[1])),
                                      float(rng.integers(1, 4))))
    robots = rng.uniform(0, side, (n_r, 2))
    n_i = len(insts)
    target = np.array([x.target for x in insts]).reshape(n_i, 2)
    d = np.hypot(*(target[:, None, :] - robots[None, :, :]).transpose(2, 0, 1))
    if ints:
        w = rng.integers(-3, 6, (n_i, n_r)).astype(float)
    else:
        w = np.array([10.0 * x.config_task for x in insts])[:, None] - d
    w[d > reach] = -np.inf
    n_min = {}
    for task, n in req.items():  # tight (all required), loose, or over (to be relaxed)
        mode = draw(st.sampled_from(["tight", "loose", "over", "none"]))
        n_min[task] = {"tight": n, "loose": max(0, n // 2), "over": n + 1, "none": 0}[mode]
    return insts, [f"r{j}" for j in range(n_r)], w, n_min, prio


@settings(max_examples=250, deadline=None)
@given(multi_object_problems())
def test_split_and_prune_equals_the_whole_program(problem: tuple) -> None:
    insts, ids, w, n_min, prio = problem
    ref, relaxed = whole_milp(insts, len(ids), w, n_min, prio)
    res = assign(insts, ids, w, n_min, priorities=prio, time_limit=30.0)
    assert res.status == "optimal"
    assert set(res.relaxed) == set(relaxed)
    assert math.isclose(res.objective, ref, rel_tol=1e-9, abs_tol=1e-6)
    check(res, insts, ids, w, n_min)
    with mock.patch.object(milp_mod, "SPLIT", False):
        whole = assign(insts, ids, w, n_min, priorities=prio, time_limit=30.0)
    assert whole.relaxed == res.relaxed
    assert math.isclose(whole.objective, res.objective, rel_tol=1e-9, abs_tol=1e-6)


def three_rooms() -> tuple[list[TaskInstance], list[str], np.ndarray, dict[str, int]]:
    """Three objects far apart: two robots by each of the first two, one robot by the
    third (only a search there); a handling row N_min = 3 across the first two rooms.
    Each of them alone holds one handling instance (the second is a loss), so the union
    of the rooms' optima holds 2 < 3: the row must merge those two rooms."""
    insts = [TaskInstance(f"h{o}.{k}", "handle", A, 3, True, (10.0 * o, 0.0))
             for o in range(2) for k in range(2)]
    insts += [TaskInstance(f"s{o}", "search", S, 1, False, (10.0 * o, 0.0)) for o in range(3)]
    ids = ["r0", "r1", "r2", "r3", "r4"]
    w = np.full((7, 5), -np.inf)
    for o in range(2):
        rs = [2 * o, 2 * o + 1]
        w[2 * o, rs] = [5.0, 1.0]  # h{o}.0
        w[2 * o + 1, rs] = [-2.0, -1.0]  # h{o}.1: a loss, only worth it for N_min
        w[4 + o, rs] = [1.0, 1.0]
    w[6, 4] = 2.0
    return insts, ids, w, {"handle": 3}


def test_a_row_violated_by_the_parts_merges_them() -> None:
    insts, ids, w, n_min = three_rooms()
    groups: list[int] = []
    real = milp_mod._solve_group

    def spy(prob: object, prog: object, parts: list, gs: list, *args: object) -> object:
        groups.append(len(gs))
        return real(prob, prog, parts, gs, *args)

    with mock.patch.object(milp_mod, "_solve_group", spy):
        res = assign(insts, ids, w, n_min)
    assert groups == [1, 1, 1, 2]  # each room alone, then the first two with the row
    with mock.patch.object(milp_mod, "SPLIT", False):
        whole = assign(insts, ids, w, n_min)
    assert res.status == whole.status == "optimal"
    assert res.objective == whole.objective == whole_milp(insts, 5, w, n_min,
                                                          {"handle": 3, "search": 1})[0]
    assert res.objective == 6.0 + 6.0 + 2.0 - 1.0  # one room holds its loss-making h.1
    check(res, insts, ids, w, n_min)


def test_a_part_that_cannot_meet_a_tight_row_relaxes_its_level() -> None:
    # Room 0 has two required searches and one robot; counting over the whole program
    # (three robots) says feasible, the part says no: the level is dropped as the whole
    # program's solver would.
    insts = [TaskInstance(f"s{k}", "search", S, 1, True, (0.0, 0.0)) for k in range(2)]
    insts.append(TaskInstance("h", "handle", A, 3, False, (9.0, 0.0)))
    w = np.array([[3.0, -np.inf, -np.inf], [2.0, -np.inf, -np.inf], [-np.inf, 4.0, 1.0]])
    res = assign(insts, ["r0", "r1", "r2"], w, {"search": 2})
    assert res.status == "optimal" and res.relaxed == ("search",)
    assert res.robot_of == {"s0": "r0", "h": "r1"}
    assert whole_milp(insts, 3, w, {"search": 2}, {"search": 1, "handle": 3}) == (7.0,
                                                                                  ("search",))


def test_parts_of_a_sparse_problem_are_solved_separately() -> None:
    insts, ids, w, _ = three_rooms()
    calls: list[int] = []
    real = milp_mod._solve_program

    def spy(prob: object, *args: object) -> object:
        calls.append(len(prob.ids))  # type: ignore[attr-defined]
        return real(prob, *args)  # type: ignore[arg-type]

    # assign calls it for the whole program, the parts' solver for each part
    with mock.patch.object(assignment_mod, "_solve_program", spy), \
            mock.patch.object(milp_mod, "_solve_program", spy):
        assign(insts, ids, w, {"handle": 2})  # one per room meets it: no merge
    assert calls == [7, 3, 3, 1]


@settings(max_examples=250, deadline=None)
@given(multi_object_problems())
def test_each_robot_its_best_gives_the_lp_stages_assignment(problem: tuple) -> None:
    """Shortcut 7 returns the very assignment the LP stage (or the branch-and-bound) does:
    the same pairs in the same order, hence the same objective to the last bit."""
    insts, ids, w, n_min, prio = problem
    calls = []
    each_best = milp_mod._each_best

    def spy(*args: object) -> object:
        out = each_best(*args)
        calls.append(out is not None)
        return out

    with mock.patch.object(milp_mod, "_each_best", spy):
        res = assign(insts, ids, w, n_min, priorities=prio, time_limit=30.0)
    with mock.patch.object(milp_mod, "EACH_BEST", False):
        ref = assign(insts, ids, w, n_min, priorities=prio, time_limit=30.0)
    assert list(res.robot_of.items()) == list(ref.robot_of.items())
    assert (res.objective, res.relaxed, res.status) == (ref.objective, ref.relaxed, ref.status)
    assert (res.considered is None) == (ref.considered is None)
    if res.considered is not None:
        assert np.array_equal(res.considered, ref.considered)


def test_each_robot_its_best_decides_when_the_bests_are_apart() -> None:
    """Four robots, two required searches only the first can aim at (-inf for the rest),
    look-ahead and handling: each robot's best is clear and they do not collide."""
    insts = [TaskInstance(f"s{k}", "search", S, 1, True, (0.0, 0.0)) for k in range(2)]
    insts += [TaskInstance(f"la{k}", "search", S, 1, False, (0.0, 0.0)) for k in range(2)]
    insts += [TaskInstance(f"h{k}", "handle", A, 3, True, (0.0, 0.0)) for k in range(4)]
    inf = -np.inf
    w = np.array([[4715.6, inf, inf, inf], [4619.6, inf, inf, inf],
                  [98.6, inf, inf, inf], [inf, inf, inf, 98.7],
                  [400.0, 388.3, 399.4, 390.0], [388.4, 400.0, 389.9, 399.4],
                  [399.4, 390.0, 400.0, 388.3], [390.1, 399.4, 388.2, 400.0]])
    ids = ["r1", "r2", "r3", "r4"]
    with mock.patch.object(lp_stage, "linprog", side_effect=AssertionError("no LP")), \
            mock.patch.object(milp_mod, "milp", side_effect=AssertionError("no MILP")):
        res = assign(insts, ids, w, {"search": 1, "handle": 2})
    assert res.status == "optimal"
    assert res.robot_of == {"s0": "r1", "la1": "r4", "h0": "r1", "h1": "r2", "h2": "r3",
                            "h3": "r4"}
    with mock.patch.object(milp_mod, "EACH_BEST", False):
        ref = assign(insts, ids, w, {"search": 1, "handle": 2})
    assert list(ref.robot_of.items()) == list(res.robot_of.items())


def test_colliding_bests_are_settled_by_the_two_matchings() -> None:
    """Both robots' best search and best grasp are the same: shortcut 7b (a matching per
    ability) gives the LP stage's assignment without calling HiGHS."""
    insts = [TaskInstance(f"s{k}", "search", S, 1, k == 0, (0.0, 0.0)) for k in range(2)]
    insts += [TaskInstance(f"h{k}", "handle", A, 3, True, (0.0, 0.0)) for k in range(2)]
    w = np.array([[50.0, 40.0], [20.0, 5.0], [400.0, 399.0], [390.0, 380.0]])
    ids = ["r1", "r2"]
    with mock.patch.object(lp_stage, "linprog", side_effect=AssertionError("no LP")), \
            mock.patch.object(milp_mod, "milp", side_effect=AssertionError("no MILP")):
        res = assign(insts, ids, w, {"search": 1, "handle": 2})
    assert res.robot_of == {"s0": "r2", "s1": "r1", "h0": "r2", "h1": "r1"}
    with mock.patch.object(milp_mod, "EACH_BEST", False):
        ref = assign(insts, ids, w, {"search": 1, "handle": 2})
    assert list(ref.robot_of.items()) == list(res.robot_of.items())
    assert ref.objective == res.objective


def test_union_find_parts_are_scipys_components() -> None:
    """`_components` (small graphs) partitions the nodes as scipy's connected_components."""
    from scipy.sparse.csgraph import connected_components

    rng = np.random.default_rng(3)
    for _ in range(300):
        n, m = int(rng.integers(1, 30)), int(rng.integers(0, 40))
        a, b = rng.integers(0, n, m), rng.integers(0, n, m)
        mine = shortcuts._components(n, a.tolist(), b.tolist())
        _, ref = connected_components(sp.coo_array((np.ones(m), (a, b)), shape=(n, n)),
                                      directed=False)
        for x in range(n):
            for y in range(n):
                assert (mine[x] == mine[y]) == (ref[x] == ref[y])
