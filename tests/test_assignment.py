"""The priority-relaxed 0-1 program of Sec. III-C (eq. (1)) and its greedy fallback."""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from unittest import mock

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import Bounds, LinearConstraint, OptimizeResult, milp

from cotransport.geometry import rect_polygon
from cotransport.planner import assignment as assignment_mod
from cotransport.planner import lp_stage, program, shortcuts
from cotransport.planner import milp as milp_mod
from cotransport.planner.assignment import Assignment, assign
from cotransport.planner.belief import RobotState
from cotransport.planner.instances import Ability, TaskInstance
from cotransport.planner.weights import c_num, weight_matrix

S, A, B = Ability.SENSE, Ability.ACT, Ability.BOTH
PRIO = {"search": 1, "displace": 2, "handle": 3}


def inst(iid: str, task: str, ability: Ability, required: bool = True,
         priority: int | None = None, target: tuple[float, float] = (0.0, 0.0),
         config: float = 1.0) -> TaskInstance:
    return TaskInstance(iid, task, ability, PRIO.get(task, 1) if priority is None else priority,
                        required, target, config)


def check_feasible(res: Assignment, instances: Sequence[TaskInstance],
                   robot_ids: Sequence[str], n_min: Mapping[str, int]) -> None:
    """Capacity, sense+act on one robot, each instance once, kept N_min met."""
    by_id = {i.id: i for i in instances}
    sense: dict[str, str] = {}
    act: dict[str, str] = {}
    for iid, rid in res.robot_of.items():
        assert rid in robot_ids
        ab = by_id[iid].ability
        if ab.senses:
            assert rid not in sense, f"{rid} senses twice"
            sense[rid] = iid
        if ab.acts:
            assert rid not in act, f"{rid} acts twice"
            act[rid] = iid
    assert sense == res.sense and act == res.act
    for task, n in n_min.items():
        if task in res.relaxed or n <= 0:
            continue
        got = sum(1 for iid in res.robot_of if by_id[iid].task == task and by_id[iid].required)
        assert got >= n, f"{task}: {got} < {n}"


def pi(res: Assignment, instances: Sequence[TaskInstance], robot_ids: Sequence[str],
       w: np.ndarray) -> float:
    row = {i.id: k for k, i in enumerate(instances)}
    col = {r: k for k, r in enumerate(robot_ids)}
    return float(sum(w[row[i], col[r]] for i, r in res.robot_of.items()))


# --- unit tests ---------------------------------------------------------------------------

def test_capacity_one_sensing_and_one_acting_per_robot() -> None:
    insts = [inst("s1", "search", S, False), inst("s2", "search", S, False),
             inst("a1", "handle", A, False), inst("a2", "handle", A, False)]
    w = np.array([[5.0], [7.0], [3.0], [4.0]])
    res = assign(insts, ["r"], w, {})
    assert res.status == "optimal"
    assert res.sense == {"r": "s2"} and res.act == {"r": "a2"}
    assert res.objective == pytest.approx(11.0)


def test_each_instance_goes_to_at_most_one_robot() -> None:
    insts = [inst("s", "search", S, False)]
    res = assign(insts, ["r1", "r2"], np.array([[5.0, 6.0]]), {})
    assert res.robot_of == {"s": "r2"} and res.sense == {"r2": "s"}


def test_sense_act_instance_takes_both_abilities_of_one_robot() -> None:
    insts = [inst("d", "displace", B, False), inst("s", "search", S, False),
             inst("h", "handle", A, False)]
    res = assign(insts, ["r"], np.array([[5.0], [3.0], [3.0]]), {})
    assert res.robot_of == {"s": "r", "h": "r"} and res.objective == pytest.approx(6.0)
    res = assign(insts, ["r"], np.array([[7.0], [3.0], [3.0]]), {})
    assert res.robot_of == {"d": "r"}
    assert res.sense == {"r": "d"} and res.act == {"r": "d"}
    assert res.objective == pytest.approx(7.0)  # counted once in PI


def test_required_instance_is_assigned_despite_negative_weight() -> None:
    insts = [inst("h", "handle", A), inst("x", "handle", A, required=False)]
    res = assign(insts, ["r1", "r2"], np.array([[-100.0, -90.0], [-1.0, -2.0]]),
                 {"handle": 1})
    assert res.robot_of == {"h": "r2"} and res.objective == pytest.approx(-90.0)
    assert res.relaxed == ()


def test_relaxation_drops_handling_then_displacing_then_searching() -> None:
    def problem(n_search: int) -> tuple[list[TaskInstance], dict[str, int]]:
        insts = [inst(f"s{k}", "search", S) for k in range(n_search)]
        insts += [inst("d0", "displace", B), inst("h0", "handle", A), inst("h1", "handle", A)]
        return insts, {"search": n_search, "displace": 1, "handle": 2}

    cases = [  # (robots, required search groups) -> relaxed, lowest priority first
        (3, 1, ()),  # displace on one robot, search + handle, handle on the others
        (2, 1, ("handle",)),  # 1 (displace) + max(1, 2) = 3 > 2; without handling: 2
        (1, 1, ("handle", "displace")),
        (1, 2, ("handle", "displace", "search")),
    ]
    for n_r, n_s, relaxed in cases:
        insts, n_min = problem(n_s)
        ids = [f"r{j}" for j in range(n_r)]
        res = assign(insts, ids, np.full((len(insts), n_r), 10.0), n_min)
        assert res.relaxed == relaxed, (n_r, n_s)
        assert res.status == "optimal"
        check_feasible(res, insts, ids, n_min)


def test_relaxed_level_still_attracts_robots_by_weight() -> None:
    # Handling cannot get its N_min = 2 from one robot, yet the robot holds (C_lack).
    insts = [inst("h0", "handle", A), inst("h1", "handle", A)]
    res = assign(insts, ["r"], np.array([[50.0], [60.0]]), {"handle": 2})
    assert res.relaxed == ("handle",) and res.robot_of == {"h1": "r"}


def test_task_without_instances_is_infeasible_until_relaxed() -> None:
    insts = [inst("s", "search", S), inst("h", "handle", A)]
    w = np.array([[10.0], [10.0]])
    res = assign(insts, ["r"], w, {"search": 1, "handle": 1, "ghost": 1})
    assert res.relaxed == ("ghost",)  # unknown level: below every other level
    assert res.robot_of == {"s": "r", "h": "r"}
    res = assign(insts, ["r"], w, {"search": 1, "handle": 1, "ghost": 1},
                 priorities={"ghost": 2})
    assert res.relaxed == ("handle", "ghost")
    assert res.robot_of == {"s": "r", "h": "r"}  # relaxed, still worth taking


def test_empty_problems() -> None:
    res = assign([], ["r"], np.zeros((0, 1)), {"search": 1})
    assert res.status == "empty" and res.relaxed == ("search",) and res.robot_of == {}
    insts = [inst("s", "search", S)]
    res = assign(insts, [], np.zeros((1, 0)), {"search": 1})
    assert res.status == "empty" and res.relaxed == ("search",)
    res = assign(insts, ["r"], np.array([[-5.0]]), {})
    assert res.status == "optimal" and res.robot_of == {} and res.objective == 0.0


def test_bad_input_is_refused() -> None:
    insts = [inst("s", "search", S), inst("s", "search", S)]
    with pytest.raises(ValueError):
        assign(insts, ["r"], np.zeros((2, 1)), {})
    with pytest.raises(ValueError):
        assign([inst("a", "search", S, priority=1), inst("b", "search", S, priority=2)],
               ["r"], np.zeros((2, 1)), {})


# --- the worked example of docs/paper-reading.md, Sec. 3 --------------------------------

GRASPS = [(0.3, 0.5), (-0.3, 0.5), (0.3, -0.5), (-0.3, -0.5)]


def worked_example(n_robots: int, gray_group: bool) -> tuple[Assignment, list[TaskInstance]]:
    """2 (or 4) free robots holding the object, one gray search group, two boxes."""
    robots = [RobotState(f"r{j}", (*GRASPS[j], 0.0), grasping=j) for j in range(n_robots)]
    insts: list[TaskInstance] = []
    n_min = {"displace": 2, "handle": 2}
    if gray_group:
        insts.append(inst("s0", "search", S, True, target=(0.0, 1.6), config=8.0))
        n_min["search"] = 1
    # the look-ahead search (optional): cells about 3 cycles old
    insts.append(inst("la0", "search", S, False, target=(-1.6, 0.0), config=3.0))
    insts += [inst("d0", "displace", B, target=(2.0, 0.2)),
              inst("d1", "displace", B, target=(2.6, -0.8))]
    insts += [inst(f"h{g}", "handle", A, target=p) for g, p in enumerate(GRASPS)]
    surp_lack = {"search": (1.0, 8.0), "displace": (1.0, 8.0), "handle": (4.0, 1.0)}
    cn = {k: c_num(*surp_lack[k], n_robots, n_min.get(k, 0)) for k in surp_lack}
    boxes = [rect_polygon((2.0, 0.2, 0.0), (0.6, 0.4)), rect_polygon((2.6, -0.8, 0.0), (0.6, 0.4))]
    occluders = [rect_polygon((0.0, 0.0, 0.0), (1.2, 0.6)), *boxes]
    w = weight_matrix(insts, robots, cn, occluders, C0=100.0, C1=1.0, alpha_occluded=10.0,
                      robot_radius=0.2)
    ids = [r.id for r in robots]
    res = assign(insts, ids, w, n_min)
    check_feasible(res, insts, ids, n_min)
    assert res.status == "optimal"
    return res, insts


def test_worked_example_two_robots_one_searches_and_holds_other_displaces() -> None:
    res, _ = worked_example(2, gray_group=True)
    assert res.relaxed == ("handle", "displace")
    searcher = next(r for r, i in res.sense.items() if i == "s0")
    other = "r1" if searcher == "r0" else "r0"
    assert res.act[searcher].startswith("h")  # it keeps holding the object
    assert res.sense[other] == res.act[other] and res.act[other].startswith("d")


def test_worked_example_without_gray_group_both_displace() -> None:
    res, _ = worked_example(2, gray_group=False)
    assert res.relaxed == ("handle",)
    assert sorted(res.act.values()) == ["d0", "d1"]


def test_worked_example_four_robots_two_displace_two_hold_and_search() -> None:
    res, _ = worked_example(4, gray_group=True)
    assert res.relaxed == ()
    acts = sorted(res.act.values())
    assert acts[:2] == ["d0", "d1"] and all(a.startswith("h") for a in acts[2:])
    holders = [r for r, a in res.act.items() if a.startswith("h")]
    assert "s0" in {res.sense.get(r) for r in holders}


# --- fallback ----------------------------------------------------------------------------

def break_solvers(monkeypatch: pytest.MonkeyPatch, milp_stub: object) -> None:
    """`milp` replaced by `milp_stub`; `linprog` (the LP stage) raises, so that the program
    reaches the branch-and-bound call as it would when the LP stage cannot settle it."""
    def no_lp(*args: object, **kwargs: object) -> OptimizeResult:
        raise RuntimeError("no LP")

    monkeypatch.setattr(lp_stage, "linprog", no_lp)
    monkeypatch.setattr(milp_mod, "milp", milp_stub)


def fallback_problem() -> tuple[list[TaskInstance], list[str], np.ndarray, dict[str, int]]:
    rng = np.random.default_rng(3)
    insts = [inst(f"s{k}", "search", S, k < 2, config=5.0) for k in range(4)]
    insts += [inst(f"d{k}", "displace", B) for k in range(2)]
    insts += [inst(f"h{k}", "handle", A) for k in range(4)]
    ids = [f"r{j}" for j in range(4)]
    w = rng.uniform(-50, 500, (len(insts), len(ids)))
    return insts, ids, w, {"search": 2, "displace": 2, "handle": 3}


def test_fallback_on_solver_error(monkeypatch: pytest.MonkeyPatch) -> None:
    insts, ids, w, n_min = fallback_problem()

    def broken(*args: object, **kwargs: object) -> OptimizeResult:
        raise RuntimeError("HiGHS exploded")

    break_solvers(monkeypatch, broken)
    res = assign(insts, ids, w, n_min)
    assert res.status.startswith("fallback: solver error") and "HiGHS exploded" in res.status
    assert res.relaxed == ("handle",)  # 2 displacing + max(2 searching, 3 holding) > 4
    check_feasible(res, insts, ids, n_min)
    assert res.objective == pytest.approx(pi(res, insts, ids, w))


def test_fallback_on_time_out_without_incumbent(monkeypatch: pytest.MonkeyPatch) -> None:
    insts, ids, w, n_min = fallback_problem()
    best = assign(insts, ids, w, n_min)
    break_solvers(monkeypatch, lambda *a, **k: OptimizeResult(
        status=1, x=None, message="Time limit reached"))
    res = assign(insts, ids, w, n_min)
    assert res.status == "fallback: time limit reached; greedy"
    assert res.relaxed == best.relaxed == ("handle",)
    check_feasible(res, insts, ids, n_min)
    assert best.status == "optimal" and res.objective <= best.objective + 1e-9


def test_time_out_keeps_a_better_solver_incumbent(monkeypatch: pytest.MonkeyPatch) -> None:
    insts = [inst("h0", "handle", A), inst("h1", "handle", A)]
    ids = ["r0", "r1"]
    w = np.array([[10.0, 9.0], [9.0, 1.0]])  # greedy by weight: 10 + 1; optimum 9 + 9
    n_min = {"handle": 2}
    best = assign(insts, ids, w, n_min)
    real = milp_mod.milp
    monkeypatch.setattr(milp_mod, "EACH_BEST", False)  # shortcut 7 would decide it

    def broken(*args: object, **kwargs: object) -> OptimizeResult:
        raise RuntimeError("no solver")

    break_solvers(monkeypatch, broken)
    greedy = assign(insts, ids, w, n_min)
    assert greedy.objective < best.objective - 1e-6  # this problem fools the greedy

    def timed_out(*args: object, **kwargs: object) -> OptimizeResult:
        res = real(*args, **kwargs)  # the optimum, reported as a time-out's incumbent
        return OptimizeResult(status=1, x=res.x, message="Time limit reached")

    monkeypatch.setattr(milp_mod, "milp", timed_out)
    res = assign(insts, ids, w, n_min)
    assert res.status == "fallback: time limit reached; solver incumbent"
    assert res.objective == pytest.approx(best.objective)
    check_feasible(res, insts, ids, n_min)


def large_problem() -> tuple[list, list[str], np.ndarray, dict[str, int]]:
    rng = np.random.default_rng(11)
    n_r = 64
    insts = [inst(f"s{k}", "search", S, k < 30) for k in range(70)]
    insts += [inst(f"d{k}", "displace", B) for k in range(16)]
    insts += [inst(f"h{k}", "handle", A) for k in range(100)]
    ids = [f"r{j}" for j in range(n_r)]
    w = rng.uniform(-100, 800, (len(insts), n_r))
    return insts, ids, w, {"search": 30, "displace": 16, "handle": 2}


def test_real_time_out_on_a_large_problem_falls_back() -> None:
    insts, ids, w, n_min = large_problem()
    res = assign(insts, ids, w, n_min, time_limit=1e-4)
    assert res.status.startswith("fallback: time limit reached")
    check_feasible(res, insts, ids, n_min)


@pytest.mark.parametrize("iterations", [1, 60, 400])
def test_the_work_bound_decides_not_the_clock(monkeypatch: pytest.MonkeyPatch,
                                              iterations: int) -> None:
    """With the solver's work bounded (`LP_ITERATIONS`), a program gets the same answer
    on a clock a thousand times slower (a loaded machine): the wall clock is only the
    safety net, here far off. Under the old 1 s deadline the slow clock cut the LP stage."""
    insts, ids, w, n_min = large_problem()
    monkeypatch.setattr(assignment_mod, "LP_ITERATIONS", iterations)
    fast = assign(insts, ids, w, n_min, time_limit=600.0)
    # 400 iterations are enough for the LP stage to prove its optimum; 1 and 60 are not.
    assert fast.status.startswith("fallback: work limit reached") == (iterations < 400)
    check_feasible(fast, insts, ids, n_min)
    real = assignment_mod.time.perf_counter
    start = real()
    monkeypatch.setattr(assignment_mod.time, "perf_counter",
                        lambda: start + 1000.0 * (real() - start))
    slow = assign(insts, ids, w, n_min, time_limit=600.0)
    assert (slow.status, slow.robot_of, slow.objective) == \
        (fast.status, fast.robot_of, fast.objective)


def test_a_program_too_large_for_branch_and_bound_is_not_given_to_it(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """A program the LP stage leaves open with more than `MILP_PAIRS_MAX` pairs ends on
    its incumbent (or the greedy) without calling HiGHS's branch-and-bound."""
    insts, ids, w, n_min = large_problem()
    monkeypatch.setattr(assignment_mod, "LP_ITERATIONS", 60)
    monkeypatch.setattr(milp_mod, "MILP_PAIRS_MAX", 10)
    monkeypatch.setattr(milp_mod, "milp", lambda *a, **k: pytest.fail("milp called"))
    res = assign(insts, ids, w, n_min)
    assert res.status.startswith("fallback: work limit reached")
    check_feasible(res, insts, ids, n_min)


# --- property: optimal and relaxed exactly as an exhaustive search says ------------------

def exhaustive(abilities: Sequence[Ability], tasks: Sequence[str], required: Sequence[bool],
               w: np.ndarray, n_min: Mapping[str, int], prio: Mapping[str, int]
               ) -> tuple[float, set[str]]:
    """Enumerate every assignment (instance -> robot or none) that respects capacity;
    relax whole priority levels, largest P first, until some assignment meets the kept
    N_min; return the best PI and the relaxed tasks."""
    n_i, n_r = w.shape
    feasible: list[tuple[float, dict[str, int]]] = []
    for choice in itertools.product(range(-1, n_r), repeat=n_i):
        sense = [0] * n_r
        act = [0] * n_r
        ok = True
        for i, j in enumerate(choice):
            if j < 0:
                continue
            sense[j] += abilities[i] in (S, B)
            act[j] += abilities[i] in (A, B)
            if sense[j] > 1 or act[j] > 1:
                ok = False
                break
        if not ok:
            continue
        count: dict[str, int] = {}
        value = 0.0
        for i, j in enumerate(choice):
            if j >= 0:
                value += w[i, j]
                if required[i]:
                    count[tasks[i]] = count.get(tasks[i], 0) + 1
        feasible.append((value, count))
    constrained = {k: n for k, n in n_min.items() if n > 0}
    levels = sorted({prio[k] for k in constrained}, reverse=True)  # lowest priority first
    relaxed: set[str] = set()
    for drop in range(len(levels) + 1):
        relaxed = {k for k in constrained if prio[k] in levels[:drop]}
        kept = {k: n for k, n in constrained.items() if k not in relaxed}
        vals = [v for v, cnt in feasible if all(cnt.get(k, 0) >= n for k, n in kept.items())]
        if vals:
            return max(vals), relaxed
    raise AssertionError("with every level relaxed the empty assignment is feasible")


@st.composite
def small_problems(draw: st.DrawFn) -> tuple:
    n_r = draw(st.integers(1, 3))
    n_i = draw(st.integers(1, 5))
    task_names = ["t1", "t2", "t3", "t4"]
    prio = {k: draw(st.integers(1, 3)) for k in task_names}
    abilities = draw(st.lists(st.sampled_from([S, A, B]), min_size=n_i, max_size=n_i))
    tasks = draw(st.lists(st.sampled_from(task_names[:3]), min_size=n_i, max_size=n_i))
    required = draw(st.lists(st.booleans(), min_size=n_i, max_size=n_i))
    ints = draw(st.booleans())  # integer weights make ties
    elem = st.integers(-20, 20).map(float) if ints else st.floats(-100, 100, width=32)
    w = np.array(draw(st.lists(elem, min_size=n_i * n_r, max_size=n_i * n_r)),
                 dtype=float).reshape(n_i, n_r)
    n_min = {k: draw(st.integers(0, 3)) for k in task_names if draw(st.booleans())}
    return n_r, abilities, tasks, required, w, n_min, prio


def build(n_r: int, abilities: list, tasks: list, required: list, prio: dict
          ) -> tuple[list[TaskInstance], list[str]]:
    """The instances and robot ids of a generated problem."""
    insts = [TaskInstance(f"i{k}", tasks[k], abilities[k], prio[tasks[k]], required[k],
                          (0.0, 0.0)) for k in range(len(tasks))]
    return insts, [f"r{j}" for j in range(n_r)]


@settings(max_examples=300, deadline=None)
@given(small_problems())
def test_matches_exhaustive_search(problem: tuple) -> None:
    n_r, abilities, tasks, required, w, n_min, prio = problem
    insts, ids = build(n_r, abilities, tasks, required, prio)
    best, relaxed = exhaustive(abilities, tasks, required, w, n_min, prio)
    res = assign(insts, ids, w, n_min, priorities=prio)
    assert res.status == "optimal"
    assert set(res.relaxed) == relaxed
    assert math.isclose(res.objective, best, rel_tol=1e-9, abs_tol=1e-6)
    assert math.isclose(res.objective, pi(res, insts, ids, w), rel_tol=1e-12, abs_tol=1e-9)
    check_feasible(res, insts, ids, n_min)


@settings(max_examples=150, deadline=None)
@given(small_problems())
def test_greedy_fallback_is_feasible_for_the_same_relaxation(problem: tuple) -> None:
    n_r, abilities, tasks, required, w, n_min, prio = problem
    insts, ids = build(n_r, abilities, tasks, required, prio)
    best = assign(insts, ids, w, n_min, priorities=prio)
    with mock.patch.object(milp_mod, "milp", side_effect=MemoryError("boom")), \
            mock.patch.object(lp_stage, "linprog", side_effect=MemoryError("boom")), \
            mock.patch.object(milp_mod, "EACH_BEST", False):  # the solver must run
        res = assign(insts, ids, w, n_min, priorities=prio)
    # (with no pair worth a variable the solver is not called: status "optimal")
    assert res.status == "fallback: solver error: MemoryError: boom" or not res.robot_of
    assert res.relaxed == best.relaxed
    check_feasible(res, insts, ids, n_min)
    assert res.objective <= best.objective + 1e-6  # HiGHS's absolute gap tolerance


def literal_program(abilities: Sequence[Ability], tasks: Sequence[str],
                    required: Sequence[bool], w: np.ndarray, n_min: Mapping[str, int],
                    prio: Mapping[str, int]) -> tuple[float, set[str]]:
    """The program as Sec. III-C writes it: separate S_ij and A_ij for every pair, S = A for
    sense+act instances, PI over S of sensing and A of acting instances (sense+act once),
    the solver itself asked whether each relaxation is feasible."""
    n_i, n_r = w.shape
    s_idx = np.arange(n_i * n_r).reshape(n_i, n_r)
    a_idx = s_idx + n_i * n_r
    n_v = 2 * n_i * n_r
    c = np.zeros(n_v)
    ub = np.zeros(n_v)
    rows: list[tuple[np.ndarray, float, float]] = []
    for i, ab in enumerate(abilities):
        if ab.senses:
            ub[s_idx[i]] = 1.0
            c[s_idx[i]] = -w[i]
        if ab.acts:
            ub[a_idx[i]] = 1.0
            if ab is not B:
                c[a_idx[i]] = -w[i]
        for j in range(n_r):
            if ab is B:
                row = np.zeros(n_v)
                row[s_idx[i, j]], row[a_idx[i, j]] = 1.0, -1.0
                rows.append((row, 0.0, 0.0))
        row = np.zeros(n_v)
        row[(s_idx if ab.senses else a_idx)[i]] = 1.0
        rows.append((row, -np.inf, 1.0))
    for j in range(n_r):
        for idx in (s_idx, a_idx):
            row = np.zeros(n_v)
            row[idx[:, j]] = 1.0
            rows.append((row, -np.inf, 1.0))
    constrained = {k: n for k, n in n_min.items() if n > 0}
    levels = sorted({prio[k] for k in constrained}, reverse=True)
    for drop in range(len(levels) + 1):
        relaxed = {k for k in constrained if prio[k] in levels[:drop]}
        task_rows = []
        for k, n in constrained.items():
            if k in relaxed:
                continue
            row = np.zeros(n_v)
            for i in range(n_i):
                if tasks[i] == k and required[i]:
                    row[(s_idx if abilities[i].senses else a_idx)[i]] = 1.0
            task_rows.append((row, float(n), np.inf))
        all_rows = rows + task_rows
        res = milp(c, integrality=np.ones(n_v), bounds=Bounds(0.0, ub),
                   constraints=LinearConstraint(np.array([r[0] for r in all_rows]),
                                                [r[1] for r in all_rows],
                                                [r[2] for r in all_rows]),
                   options={"mip_rel_gap": 0.0})
        if res.status == 0:
            return -float(res.fun), relaxed
        assert res.status == 2, res.message
    raise AssertionError("with every level relaxed the empty assignment is feasible")


@st.composite
def medium_problems(draw: st.DrawFn) -> tuple:
    n_r = draw(st.integers(2, 8))
    n_i = draw(st.integers(2, 20))
    prio = {f"t{k}": draw(st.integers(1, 4)) for k in range(5)}
    abilities = draw(st.lists(st.sampled_from([S, A, B]), min_size=n_i, max_size=n_i))
    tasks = draw(st.lists(st.sampled_from(list(prio)), min_size=n_i, max_size=n_i))
    required = draw(st.lists(st.booleans(), min_size=n_i, max_size=n_i))
    seed = draw(st.integers(0, 2**32 - 1))
    w = np.random.default_rng(seed).uniform(-200, 800, (n_i, n_r)).round(1)
    n_min = {k: draw(st.integers(0, 5)) for k in prio if draw(st.booleans())}
    return n_r, abilities, tasks, required, w, n_min, prio


@settings(max_examples=100, deadline=None)
@given(medium_problems())
def test_matches_the_literal_program_on_larger_problems(problem: tuple) -> None:
    n_r, abilities, tasks, required, w, n_min, prio = problem
    insts, ids = build(n_r, abilities, tasks, required, prio)
    best, relaxed = literal_program(abilities, tasks, required, w, n_min, prio)
    res = assign(insts, ids, w, n_min, priorities=prio)
    assert res.status == "optimal"
    assert set(res.relaxed) == relaxed
    assert math.isclose(res.objective, best, rel_tol=1e-9, abs_tol=1e-6)
    check_feasible(res, insts, ids, n_min)



# --- the exact shortcuts 4 and 5 (exchange pruning, LP stage) -----------------------------

def test_forced_instances_leave_no_sensing_slot_for_optional_ones() -> None:
    # N_min = both required search instances: they take both sensing slots, so no optional
    # sensing instance can be held and shortcut 4 drops all their pairs. The one acting
    # instance never has to yield its best robot to another acting instance.
    insts = [inst("s0", "search", S), inst("s1", "search", S)]
    insts += [inst(f"o{k}", "search", S, required=False) for k in range(3)]
    insts += [inst("h0", "handle", A, required=False)]
    w = np.array([[1.0, 2.0], [3.0, 1.0], [50.0, 60.0], [40.0, 9.0], [8.0, 7.0], [5.0, 6.0]])
    ids = ["r0", "r1"]
    prob_prog: dict[str, object] = {}
    real = milp_mod._program

    def spy(*args: object) -> object:
        prob_prog["prog"] = real(*args)  # type: ignore[arg-type]
        return prob_prog["prog"]

    with mock.patch.object(milp_mod, "_program", side_effect=spy):
        res = assign(insts, ids, w, {"search": 2})
    cand = prob_prog["prog"].cand  # type: ignore[attr-defined]
    assert not cand[2:5].any() and cand[:2].all()
    assert cand[5].tolist() == [False, True]  # the only acting instance: its best robot
    assert res.robot_of == {"s0": "r1", "s1": "r0", "h0": "r1"}
    best, _ = exhaustive([S, S, S, S, S, A], ["search"] * 6, [True, True] + [False] * 4, w,
                         {"search": 2}, PRIO)
    assert res.objective == pytest.approx(best)


def test_fractional_lp_relaxation_goes_to_branch_and_bound() -> None:
    abilities = [B, B, B, A, S, B]
    tasks = ["t1", "t0", "t1", "t1", "t0", "t1"]
    required = [False, True, True, True, True, True]
    w = np.array([[6.0, 9, 6], [2, 5, 7], [-3, -4, 19], [1, 12, 17], [12, 0, 16], [-2, 6, 4]])
    insts = [TaskInstance(f"i{k}", tasks[k], abilities[k], 1, required[k], (0.0, 0.0))
             for k in range(6)]
    ids = ["r0", "r1", "r2"]
    with mock.patch.object(milp_mod, "milp", side_effect=milp) as spy:
        res = assign(insts, ids, w, {})
    assert spy.call_count == 1  # the LP stage could not settle it: its LP is fractional
    assert res.status == "optimal"
    best, _ = exhaustive(abilities, tasks, required, w, {}, {"t0": 1, "t1": 1})
    assert res.objective == pytest.approx(best) == 45.0


def test_lp_stage_failure_leaves_the_program_to_the_milp(monkeypatch: pytest.MonkeyPatch
                                                         ) -> None:
    insts, ids, w, n_min = fallback_problem()
    best = assign(insts, ids, w, n_min)

    def no_lp(*args: object, **kwargs: object) -> OptimizeResult:
        raise RuntimeError("no LP")

    monkeypatch.setattr(lp_stage, "linprog", no_lp)
    res = assign(insts, ids, w, n_min)
    assert res.status == "optimal" and res.objective == pytest.approx(best.objective)


def structured_problem(n_r: int, seed: int) -> tuple[list[TaskInstance], list[str],
                                                       np.ndarray, dict[str, int]]:
    """Like the benchmark: required and optional search, displacing, handling; weights a
    task term less a distance-like spread, so that robots compete for the same instances."""
    rng = np.random.default_rng(seed)
    n_s, n_d = max(1, 5 * n_r // 8), max(1, n_r // 4)
    insts = [inst(f"s{k}", "search", S, config=float(rng.uniform(5, 10))) for k in range(n_s)]
    insts += [inst(f"la{k}", "search", S, False, config=float(rng.uniform(1, 5)))
              for k in range(n_r)]
    insts += [inst(f"d{k}", "displace", B) for k in range(n_d)]
    insts += [inst(f"h{k}", "handle", A) for k in range(n_r)]
    term = np.array([100.0 * i.config_task * (4.0 if i.task == "handle" else 1.0)
                     for i in insts])
    w = term[:, None] - rng.uniform(0, 300, (len(insts), n_r))
    return insts, [f"r{j}" for j in range(n_r)], w, {"search": n_s, "displace": n_d,
                                                       "handle": 2}


@pytest.mark.parametrize("seed", range(4))
def test_shortcuts_agree_with_the_plain_milp_on_structured_problems(seed: int) -> None:
    insts, ids, w, n_min = structured_problem(24, seed)
    res = assign(insts, ids, w, n_min)
    with mock.patch.object(milp_mod, "LP_FIRST", False), \
            mock.patch.object(program, "EXACT_PRUNING", False):
        plain = assign(insts, ids, w, n_min)
    assert res.status == plain.status == "optimal" and res.relaxed == plain.relaxed
    assert math.isclose(res.objective, plain.objective, rel_tol=1e-9, abs_tol=1e-6)
    check_feasible(res, insts, ids, n_min)


@pytest.mark.parametrize("seed", range(4))
def test_the_matching_shortcut_bounded_by_work_gives_the_same_assignment(seed: int) -> None:
    """Shortcut 7b (`_two_matchings`) skipped for matchings larger than
    `MATCHING_EDGES_MAX`: the LP stage then finds the very assignment it would have given
    (its uniqueness test is what lets it decide). The problems are built for 7b to
    decide: each robot has one clear best instance, and some collide."""
    rng = np.random.default_rng(seed)
    n_r = 24
    insts = [inst(f"s{k}", "search", S, required=False) for k in range(n_r)] + \
        [inst(f"h{k}", "handle", A, required=False) for k in range(n_r)]
    w = rng.uniform(0, 50, (len(insts), n_r))
    for j in range(n_r):  # near ties between two instances for a robot: no shortcut 7
        w[j % (n_r // 2), j] += 500.0
        w[n_r + (j + 1) % n_r, j] += 500.0
    ids = [f"r{j}" for j in range(n_r)]
    calls = []
    real = milp_mod._two_matchings

    def counted(prob, prog):  # type: ignore[no-untyped-def]
        out = real(prob, prog)
        calls.append(out is not None)
        return out

    with mock.patch.object(milp_mod, "_two_matchings", counted), \
            mock.patch.object(shortcuts, "MATCHING_EDGES_MAX", 10**9):
        whole = assign(insts, ids, w, {})
    assert any(calls), "7b decided none of the programs: the test shows nothing"
    with mock.patch.object(shortcuts, "MATCHING_EDGES_MAX", 0):
        bounded = assign(insts, ids, w, {})
    assert whole.status == bounded.status == "optimal"
    assert whole.robot_of == bounded.robot_of and whole.sense == bounded.sense
    assert math.isclose(whole.objective, bounded.objective, rel_tol=1e-12)


@pytest.mark.parametrize("seed", range(6))
def test_large_matchings_without_the_uniqueness_test_are_optimal(seed: int) -> None:
    """Shortcut 7c: past `MATCHING_EDGES_MAX`, when the solver runs out of time, the two
    matchings are found on the sparse graph of candidate pairs and returned without the
    uniqueness test: the same PI as the whole program (no shortcut 7), feasible, with
    impossible and negative pairs, and with a kept N_min row the matchings meet (a few
    of its instances are everybody's best)."""
    rng = np.random.default_rng(seed)
    n_r = 20
    n_s, n_a = 30, 14
    insts = [inst(f"s{k}", "search", S, required=k < 4) for k in range(n_s)] + \
        [inst(f"h{k}", "handle", A, required=False) for k in range(n_a)]
    w = rng.uniform(-10, 60, (len(insts), n_r))
    w[:4] += 200.0  # the required searches are everybody's best: the row is met
    w[rng.random(w.shape) < 0.3] = -np.inf  # impossible pairs
    ids = [f"r{j}" for j in range(n_r)]
    n_min = {"search": 2} if seed % 2 else {}
    calls = []
    real = shortcuts._sparse_matching

    def counted(*args):  # type: ignore[no-untyped-def]
        calls.append(1)
        return real(*args)

    def timed_out(*args, **kwargs):  # type: ignore[no-untyped-def]
        return OptimizeResult(status=1, x=None)

    with mock.patch.object(shortcuts, "MATCHING_EDGES_MAX", 0), \
            mock.patch.object(shortcuts, "_sparse_matching", counted), \
            mock.patch.object(milp_mod, "_each_best", lambda prob, prog: None), \
            mock.patch.object(milp_mod, "LP_FIRST", False), \
            mock.patch.object(milp_mod, "_solve_milp", timed_out):
        res = assign(insts, ids, w, n_min)
    assert calls, "7c decided nothing: the test shows nothing"
    with mock.patch.object(milp_mod, "EACH_BEST", False):
        whole = assign(insts, ids, w, n_min)
    assert res.status == whole.status == "optimal" and res.relaxed == whole.relaxed == ()
    assert math.isclose(res.objective, whole.objective, rel_tol=1e-9, abs_tol=1e-6)
    check_feasible(res, insts, ids, n_min)
    assert all(np.isfinite(w[int(i[1:]) + (n_s if i[0] == "h" else 0), int(r[1:])])
               for i, r in res.robot_of.items())


@st.composite
def crowded_problems(draw: st.DrawFn) -> tuple:
    """More instances than robots and N_min often all of a task's required instances:
    where shortcut 4 prunes."""
    n_r = draw(st.integers(1, 4))
    n_i = draw(st.integers(4, 16))
    prio = {f"t{k}": draw(st.integers(1, 3)) for k in range(3)}
    abilities = draw(st.lists(st.sampled_from([S, A, B]), min_size=n_i, max_size=n_i))
    tasks = draw(st.lists(st.sampled_from(list(prio)), min_size=n_i, max_size=n_i))
    required = draw(st.lists(st.booleans(), min_size=n_i, max_size=n_i))
    seed = draw(st.integers(0, 2**32 - 1))
    w = np.random.default_rng(seed).integers(-20, 60, (n_i, n_r)).astype(float)  # ties
    n_req = {k: sum(1 for t, r in zip(tasks, required, strict=True) if t == k and r)
             for k in prio}
    n_min = {k: draw(st.integers(0, max(0, n_req[k]))) for k in prio if draw(st.booleans())}
    return n_r, abilities, tasks, required, w, n_min, prio


@settings(max_examples=80, deadline=None)
@given(crowded_problems(), st.booleans())
def test_exchange_pruning_and_a_tiny_core_keep_the_optimum(problem: tuple, lp: bool) -> None:
    """Shortcut 4 alone (MILP over the pruned pairs), or with shortcut 5 started from a
    core too small to meet the N_min rows (greedy seed, several rounds, fixing)."""
    n_r, abilities, tasks, required, w, n_min, prio = problem
    insts, ids = build(n_r, abilities, tasks, required, prio)
    best, relaxed = literal_program(abilities, tasks, required, w, n_min, prio)
    with mock.patch.object(milp_mod, "LP_FIRST", lp), \
            mock.patch.object(lp_stage, "CORE_PER_INSTANCE", 1), \
            mock.patch.object(lp_stage, "CORE_PER_ROBOT", 0):
        res = assign(insts, ids, w, n_min, priorities=prio)
    assert res.status == "optimal"
    assert set(res.relaxed) == relaxed
    assert math.isclose(res.objective, best, rel_tol=1e-9, abs_tol=1e-6)
    check_feasible(res, insts, ids, n_min)


@st.composite
def competing_problems(draw: st.DrawFn) -> tuple:
    """Up to 10 robots, 1-4 instances per robot, weights with a per-instance offset (robots
    compete for the same instances), many sense+act instances (fractional LPs)."""
    n_r = draw(st.integers(3, 10))
    n_i = draw(st.integers(n_r, 4 * n_r))
    abilities = draw(st.lists(st.sampled_from([S, A, B, B]), min_size=n_i, max_size=n_i))
    tasks = draw(st.lists(st.sampled_from(["t0", "t1", "t2"]), min_size=n_i, max_size=n_i))
    required = draw(st.lists(st.booleans(), min_size=n_i, max_size=n_i))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    w = rng.integers(-50, 200, (n_i, n_r)) + 100.0 * rng.integers(0, 3, n_i)[:, None]
    n_min = {k: draw(st.integers(0, n_r // 2)) for k in ("t0", "t1", "t2")}
    core = draw(st.sampled_from([(1, 0), (2, 0), (4, 1), (16, 3)]))
    return n_r, abilities, tasks, required, w.astype(float), n_min, core


@settings(max_examples=60, deadline=None)
@given(competing_problems())
def test_lp_stage_rounds_and_fixing_agree_with_the_plain_milp(problem: tuple) -> None:
    n_r, abilities, tasks, required, w, n_min, core = problem
    insts = [TaskInstance(f"i{k}", tasks[k], abilities[k], int(tasks[k][1]) + 1, required[k],
                          (0.0, 0.0)) for k in range(len(tasks))]
    ids = [f"r{j}" for j in range(n_r)]
    with mock.patch.object(lp_stage, "CORE_PER_INSTANCE", core[0]), \
            mock.patch.object(lp_stage, "CORE_PER_ROBOT", core[1]):
        res = assign(insts, ids, w, n_min)
    with mock.patch.object(milp_mod, "LP_FIRST", False), \
            mock.patch.object(program, "EXACT_PRUNING", False):
        plain = assign(insts, ids, w, n_min)
    assert res.status == plain.status == "optimal" and res.relaxed == plain.relaxed
    assert math.isclose(res.objective, plain.objective, rel_tol=1e-9, abs_tol=1e-6)
    check_feasible(res, insts, ids, n_min)


def test_core_that_cannot_meet_n_min_is_seeded_with_the_greedy() -> None:
    # Both required instances prefer r0: a core of each instance's best robot is infeasible.
    insts = [inst("s0", "search", S), inst("s1", "search", S)]
    insts += [inst(f"o{k}", "search", S, required=False) for k in range(3)]
    w = np.array([[10.0, 1, 0.5], [9, 2, 0.5], [5, 4, 3], [5, 4, 3], [5, 4, 3]])
    with mock.patch.object(lp_stage, "CORE_PER_INSTANCE", 1), \
            mock.patch.object(lp_stage, "CORE_PER_ROBOT", 0), \
            mock.patch.object(milp_mod, "EACH_BEST", False), \
            mock.patch.object(lp_stage, "_greedy", side_effect=program._greedy) as seed, \
            mock.patch.object(milp_mod, "_greedy", side_effect=program._greedy) as fallback:
        # (shortcut 7 would decide it without the LP stage)
        res = assign(insts, ["r0", "r1", "r2"], w, {"search": 2})
    assert (seed.call_count, fallback.call_count) == (1, 0) and res.status == "optimal"
    assert res.robot_of == {"s0": "r0", "s1": "r1", "o0": "r2"} and res.objective == 15.0


@settings(max_examples=80, deadline=None)
@given(crowded_problems())
def test_the_pairs_the_trace_keeps_hold_an_optimum(problem: tuple) -> None:
    """Trace format 4 stores the weights of `Assignment.considered` only: forbidding every
    other pair (a weight far below any PI) leaves the optimum as it is, and the chosen
    pairs are among the considered ones."""
    n_r, abilities, tasks, required, w, n_min, prio = problem
    insts, ids = build(n_r, abilities, tasks, required, prio)
    res = assign(insts, ids, w, n_min, priorities=prio)
    assert res.considered is not None and res.considered.shape == w.shape
    index = {iid: k for k, iid in enumerate(i.id for i in insts)}
    for iid, rid in res.robot_of.items():
        assert res.considered[index[iid], ids.index(rid)]
    best, _ = literal_program(abilities, tasks, required, w, n_min, prio)
    only = np.where(res.considered, w, -1e4)
    best_only, _ = literal_program(abilities, tasks, required, only, n_min, prio)
    assert math.isclose(best_only, best, rel_tol=1e-9, abs_tol=1e-6)
    assert math.isclose(res.objective, best, rel_tol=1e-9, abs_tol=1e-6)


def _plain_greedy(prob, split):  # type: ignore[no-untyped-def]
    """`program._greedy` as it was written first: a Python step per ordered pair."""
    n_i, n_r = prob.w.shape
    sense_free = np.ones(n_r, dtype=bool)
    act_free = np.ones(n_r, dtype=bool)
    robot_of: dict[int, int] = {}

    def take(i: int, j: int) -> bool:
        if i in robot_of or (prob.senses[i] and not sense_free[j]) \
                or (prob.acts[i] and not act_free[j]):
            return False
        robot_of[i] = j
        sense_free[j] &= not prob.senses[i]
        act_free[j] &= not prob.acts[i]
        return True

    left = {k: list(v) for k, v in split.items()}
    for col, mask in ((2, prob.both), (0, prob.senses & ~prob.acts),
                      (1, prob.acts & ~prob.senses)):
        rows = [i for i in range(n_i) if mask[i] and prob.required[i]
                and left.get(prob.task_of[i], (0, 0, 0))[col] > 0]
        if not rows:
            continue
        ii = np.repeat(np.array(rows), n_r)
        jj = np.tile(np.arange(n_r), len(rows))
        order = np.lexsort((-prob.w[ii, jj], prob.priority[ii]))
        order = order[np.isfinite(prob.w[ii, jj])[order]]
        for i, j in zip(ii[order].tolist(), jj[order].tolist(), strict=True):
            k = prob.task_of[i]
            if left[k][col] > 0 and take(i, j):
                left[k][col] -= 1
    ii, jj = np.nonzero(prob.w > 0)
    order = np.argsort(-prob.w[ii, jj], kind="stable")
    for i, j in zip(ii[order].tolist(), jj[order].tolist(), strict=True):
        if take(i, j) and not (sense_free.any() or act_free.any()):
            break
    return robot_of


@settings(max_examples=150, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from([3, 7, 4096]))
def test_the_greedy_filtered_in_chunks_is_the_plain_greedy(seed: int, chunk: int) -> None:
    """The fallback's greedy skips, a chunk at a time, the pairs it could no longer take:
    the same assignment as a step per pair, whatever the chunk."""
    rng = np.random.default_rng(seed)
    n_r, n_i = int(rng.integers(1, 25)), int(rng.integers(1, 30))
    kinds = {"search": (Ability.SENSE, 1), "displace": (Ability.BOTH, 2),
             "handle": (Ability.ACT, 3)}
    names = list(kinds)
    insts = []
    for k in range(n_i):
        task = names[int(rng.integers(3))]
        insts.append(TaskInstance(id=f"i{k}", task=task, ability=kinds[task][0],
                                  priority=kinds[task][1], required=bool(rng.random() < 0.6),
                                  target=(0.0, 0.0), config_task=1.0))
    w = rng.uniform(-50.0, 300.0, (n_i, n_r))
    w[rng.random((n_i, n_r)) < 0.2] = -np.inf
    prob = program._problem(insts, [f"r{j}" for j in range(n_r)], w,
                                   {t: p for t, (_, p) in kinds.items()})
    split = {t: tuple(int(x) for x in rng.integers(0, 3, 3)) for t in names}
    with mock.patch.object(program, "_GREEDY_CHUNK", chunk):
        assert program._greedy(prob, split) == _plain_greedy(prob, split)
