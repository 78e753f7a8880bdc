"""Step 4 of the cycle: assign instances to free robots by priority (Sec. III-C, eq. (1)).

The 0-1 program. For every instance i and free robot j one binary variable X_ij: it is
S_ij for a `sense` instance, A_ij for an `act` instance, and for a `sense+act` instance
the single variable stands for both (S_ij = A_ij, "constraints are added to assign those
instances to the same robot"), entering both of robot j's capacity rows and counted
once in PI. Constraints (docs/paper-reading.md, Sec. 3, "The constraints"):

- each robot has at most one sensing instance:   sum_{i senses} X_ij <= 1
- each robot has at most one acting instance:    sum_{i acts}   X_ij <= 1
- each instance goes to at most one robot:       sum_j X_ij <= 1
- for every task k not relaxed:                  sum_{i in k, required} sum_j X_ij >= N_min,k

and PI = sum_ij w_ij X_ij (eq. (1)) is maximised. "We propose an algorithm that relaxes the
constraints from the lower priority level until it becomes solvable": P = 1 is the
highest level, so the N_min rows of the whole level with the largest P are dropped
first, then the next, until feasible; with all dropped the program is always feasible.

Three exact shortcuts keep this within a planning cycle (the result is still optimal for
the final program):

1. Feasibility is decided by counting, not by calling the solver. Every pair (i, j) is
   allowed, so the N_min rows can be met iff each task has enough required instances and
   the cheapest choice of them fits the robots: with n_b sense+act, n_s sense and n_a act
   instances chosen, they fit iff n_b + max(n_s, n_a) <= n_robots (a sense+act instance
   takes a whole robot, a sense and an act instance can share one). Replacing a chosen
   sense+act instance by a sense or act one of the same task never costs more, and the
   sense/act split is balanced, so the minimum is computed in closed form
   (`_required_robots`). The solver runs once, on the first level set that counts feasible
   (should it still report infeasible, relaxation continues with it).
2. A pair whose instance is not counted by any kept N_min row and whose weight is <= 0
   gets no variable: setting it to 1 can only lower PI and frees no constraint.
   Required instances keep all their pairs, however negative (they may be needed).
3. HiGHS's presolve costs far more than the solve on these models (about 8 times the
   solve at 64 robots, 17 times at 128); it is off by default, as is its feasibility-jump
   heuristic (`HIGHS_OPTIONS`). `mip_rel_gap` is 0 so that "optimal" means optimal (up to
   HiGHS's absolute gap, 1e-6, far below any difference of weights that matters).

A solver error, a time-out (`time_limit`, params `solver_time_limit`) or any non-optimal
status never raises: the documented greedy (`_greedy`) is used instead, with the
reason in `status` as "fallback: <reason>" (or the solver's incumbent, when it has one
and it is better).
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.optimize import Bounds, LinearConstraint, OptimizeResult, milp

from cotransport.planner.instances import Ability, TaskInstance

_UNPLACED = math.inf  # priority of a constrained task with no instances: the lowest level

# Passed to HiGHS as they are (scipy forwards options it does not know, with a warning).
# The feasibility-jump heuristic runs before the root LP, which on these models is
# integral or nearly so: it cost 3-4 ms of a 4-robot solve's 6 and about a quarter of a
# 128-robot solve, and found nothing the LP does not. Optimality is unaffected.
HIGHS_OPTIONS: dict[str, object] = {"mip_heuristic_run_feasibility_jump": False}


@dataclass(frozen=True)
class Assignment:
    """The result of Step 4.

    `sense` and `act` map a robot id to the instance on its sensing / acting ability (a
    sense+act instance appears in both); `robot_of` maps an assigned instance to its
    robot. `objective` is PI of eq. (1) for this assignment. `relaxed` names the tasks
    whose N_min constraint was dropped, lowest priority level first. `status` is
    "optimal", "empty" (no instance or no robot) or "fallback: <reason>".
    """

    sense: dict[str, str]
    act: dict[str, str]
    robot_of: dict[str, str]
    objective: float
    relaxed: tuple[str, ...]
    status: str
    time_s: float


@dataclass(frozen=True)
class _Problem:
    """Arrays describing one assignment problem."""

    ids: list[str]
    robot_ids: list[str]
    w: np.ndarray  # (n_i, n_r)
    senses: np.ndarray  # (n_i,) bool
    acts: np.ndarray  # (n_i,) bool
    both: np.ndarray  # (n_i,) bool
    required: np.ndarray  # (n_i,) bool
    task_of: list[str]
    priority: np.ndarray  # (n_i,) float


def task_priorities(
    instances: Iterable[TaskInstance],
    n_min: Mapping[str, int],
    priorities: Mapping[str, int] | None = None,
) -> dict[str, float]:
    """Priority level P of every task, read from its instances' `priority`.

    A task named in `n_min` with no instance takes its level from `priorities` if given,
    else it is placed below every level (relaxed first): its N_min cannot be met, and a
    task we cannot place must not displace the tasks we can.
    """
    prio: dict[str, float] = {}
    for inst in instances:
        p = prio.setdefault(inst.task, float(inst.priority))
        if p != inst.priority:
            raise ValueError(f"instances of task {inst.task!r} disagree on priority "
                             f"({p:g} and {inst.priority})")
    for task in n_min:
        if task not in prio:
            prio[task] = float(priorities[task]) if priorities and task in priorities \
                else _UNPLACED
    return prio


def _required_split(
    need: Mapping[str, int], avail: Mapping[str, tuple[int, int, int]]
) -> dict[str, tuple[int, int, int]] | None:
    """The cheapest choice of required instances meeting every N_min in `need`.

    `avail[k]` = (sense, act, sense+act) counts of task k's required instances. Returns
    per task how many of each to take, minimising n_b + max(n_s, n_a), or None when some
    task has fewer required instances than its N_min.
    """
    lo_s = hi_s = total = 0
    parts: dict[str, tuple[int, int, int, int]] = {}
    for k, n in need.items():
        s_k, a_k, b_k = avail.get(k, (0, 0, 0))
        if s_k + a_k + b_k < n:
            return None
        b = max(0, n - s_k - a_k)  # sense+act only for what sense/act cannot cover
        t = n - b
        lo, hi = max(0, t - a_k), min(s_k, t)
        parts[k] = (b, t, lo, hi)
        lo_s, hi_s, total = lo_s + lo, hi_s + hi, total + t
    s_target = min(max(total // 2, lo_s), hi_s)  # balance sensing against acting
    extra = s_target - lo_s
    out: dict[str, tuple[int, int, int]] = {}
    for k, (b, t, lo, hi) in parts.items():
        s = lo + min(extra, hi - lo)
        extra -= s - lo
        out[k] = (s, t - s, b)
    return out


def _required_robots(split: Mapping[str, tuple[int, int, int]]) -> int:
    n_s = sum(v[0] for v in split.values())
    n_a = sum(v[1] for v in split.values())
    n_b = sum(v[2] for v in split.values())
    return n_b + max(n_s, n_a)


def _pi(prob: _Problem, robot_of: Mapping[int, int]) -> float:
    return float(sum(prob.w[i, j] for i, j in robot_of.items()))


def _result(prob: _Problem, robot_of: Mapping[int, int], relaxed: tuple[str, ...],
            status: str, t0: float) -> Assignment:
    sense: dict[str, str] = {}
    act: dict[str, str] = {}
    out: dict[str, str] = {}
    for i, j in sorted(robot_of.items()):
        rid, iid = prob.robot_ids[j], prob.ids[i]
        out[iid] = rid
        if prob.senses[i]:
            sense[rid] = iid
        if prob.acts[i]:
            act[rid] = iid
    return Assignment(sense, act, out, _pi(prob, robot_of), relaxed, status,
                      time.perf_counter() - t0)


def _greedy(
    prob: _Problem, split: Mapping[str, tuple[int, int, int]]
) -> dict[int, int]:
    """The fallback: a feasible assignment for the program whose kept N_min rows are `split`.

    Phase 1 meets the kept N_min rows: for each task the (sense, act, sense+act) counts of
    `split`; sense+act instances are placed first, each on a robot with both abilities
    free, then sense and act instances on free slots (this order always fits, see
    `_required_split`). Within a phase, pairs go by priority level (P = 1 first), then
    by weight, best first. Phase 2 adds every remaining pair of positive weight, best
    first, where the instance is unassigned and the robot's abilities are free.
    """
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
        for i, j in zip(ii[order].tolist(), jj[order].tolist(), strict=True):
            k = prob.task_of[i]
            if left[k][col] > 0 and take(i, j):
                left[k][col] -= 1
    ii, jj = np.nonzero(prob.w > 0)
    order = np.argsort(-prob.w[ii, jj], kind="stable")
    for i, j in zip(ii[order].tolist(), jj[order].tolist(), strict=True):
        if take(i, j) and not (sense_free.any() or act_free.any()):
            break  # every ability of every robot is taken
    return robot_of


def _build(prob: _Problem, need: Mapping[str, int]
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray, sp.csr_array, np.ndarray, np.ndarray]:
    """The MILP in matrix form: variables (ii, jj), cost, A, row bounds.

    Rows: sensing capacity of each robot, acting capacity of each robot, each instance
    once, then one N_min row per kept task. Built with index arithmetic (COO -> CSR).
    """
    n_i, n_r = prob.w.shape
    tasks = list(need)
    row_of_task = {k: r for r, k in enumerate(tasks)}
    task_row = np.array([row_of_task.get(k, -1) for k in prob.task_of], dtype=np.int64)
    counted = prob.required & (task_row >= 0)
    keep = counted[:, None] | (prob.w > 0)  # shortcut 2 of the module docstring
    ii, jj = np.nonzero(keep)
    n_v = len(ii)
    v = np.arange(n_v)
    s_m, a_m, c_m = prob.senses[ii], prob.acts[ii], counted[ii]
    rows = np.concatenate([jj[s_m], n_r + jj[a_m], 2 * n_r + ii,
                           2 * n_r + n_i + task_row[ii[c_m]]])
    cols = np.concatenate([v[s_m], v[a_m], v, v[c_m]])
    n_rows = 2 * n_r + n_i + len(tasks)
    a_mat = sp.csr_array((np.ones(len(rows)), (rows, cols)), shape=(n_rows, n_v))
    lb = np.full(n_rows, -np.inf)
    ub = np.ones(n_rows)
    lb[2 * n_r + n_i:] = [need[k] for k in tasks]
    ub[2 * n_r + n_i:] = np.inf
    return ii, jj, -prob.w[ii, jj], a_mat, lb, ub


def assign(
    instances: Sequence[TaskInstance],
    robot_ids: Sequence[str],
    weights: np.ndarray,
    n_min: Mapping[str, int],
    *,
    time_limit: float = 1.0,
    presolve: bool = False,
    priorities: Mapping[str, int] | None = None,
) -> Assignment:
    """Solve the priority-relaxed 0-1 program of Sec. III-C (eq. (1)).

    `weights[i, j]` is w_ij of instance i for robot `robot_ids[j]` (`weights.weight_matrix`).
    `n_min[k]` is task k's N_min (Table I(b)); only its `required` instances count. The
    priority of a task is its instances' `priority` (see `task_priorities` for a task
    without instances). `presolve` switches HiGHS's presolve on (slower here, see the
    module docstring). Never raises on solver trouble: see the module docstring.
    """
    t0 = time.perf_counter()
    n_i, n_r = len(instances), len(robot_ids)
    w = np.asarray(weights, dtype=float).reshape(n_i, n_r)
    if len({inst.id for inst in instances}) != n_i or len(set(robot_ids)) != n_r:
        raise ValueError("instance ids and robot ids must be unique")
    if any(n < 0 for n in n_min.values()):
        raise ValueError(f"negative N_min in {dict(n_min)}")
    prio = task_priorities(instances, n_min, priorities)
    prob = _Problem(
        ids=[inst.id for inst in instances],
        robot_ids=list(robot_ids),
        w=w,
        senses=np.array([inst.ability.senses for inst in instances], dtype=bool),
        acts=np.array([inst.ability.acts for inst in instances], dtype=bool),
        both=np.array([inst.ability is Ability.BOTH for inst in instances], dtype=bool),
        required=np.array([inst.required for inst in instances], dtype=bool),
        task_of=[inst.task for inst in instances],
        priority=np.array([prio[inst.task] for inst in instances], dtype=float),
    )
    avail: dict[str, list[int]] = {}
    for inst in instances:
        if inst.required:
            counts = avail.setdefault(inst.task, [0, 0, 0])
            counts[2 if inst.ability is Ability.BOTH else 0 if inst.ability.senses else 1] += 1
    avail_t = {k: (c[0], c[1], c[2]) for k, c in avail.items()}

    constrained = {k: int(n) for k, n in n_min.items() if n > 0}
    levels = sorted({prio[k] for k in constrained})  # P = 1 (highest) first
    relaxed: list[str] = []
    kept = len(levels)
    need = dict(constrained)
    split: dict[str, tuple[int, int, int]] | None = None

    def drop_level() -> None:
        nonlocal kept, need
        kept -= 1
        dropped = sorted(k for k in constrained if prio[k] == levels[kept])
        relaxed.extend(dropped)
        need = {k: n for k, n in need.items() if k not in dropped}

    while True:  # shortcut 1: relax by counting until the kept rows can be met
        split = _required_split(need, avail_t)
        if split is not None and _required_robots(split) <= n_r:
            break
        drop_level()

    if n_i == 0 or n_r == 0:
        return _result(prob, {}, tuple(relaxed), "empty", t0)

    while True:
        ii, jj, cost, a_mat, lb, ub = _build(prob, need)
        if len(ii) == 0:  # nothing is worth assigning and nothing is needed
            return _result(prob, {}, tuple(relaxed), "optimal", t0)
        try:
            res = _solve_milp(cost, a_mat, lb, ub, presolve, t0 + time_limit)
        except Exception as exc:  # the solver must never stop the cycle
            reason = f"solver error: {type(exc).__name__}: {exc}"
            return _result(prob, _greedy(prob, split), tuple(relaxed),
                           f"fallback: {reason}", t0)
        if res.status == 0 and res.x is not None:
            on = np.flatnonzero(res.x > 0.5)
            robot_of = {int(ii[p]): int(jj[p]) for p in on}
            return _result(prob, robot_of, tuple(relaxed), "optimal", t0)
        if res.status == 2 and kept > 0:  # counting said feasible; trust the solver
            drop_level()
            split = _required_split(need, avail_t)
            assert split is not None  # dropping rows keeps the split feasible
            continue
        reason = {1: "time limit reached", 2: "solver reports infeasible",
                  3: "solver reports unbounded"}.get(res.status, f"solver status {res.status}")
        robot_of = _greedy(prob, split)
        status = f"fallback: {reason}; greedy"
        if res.x is not None:  # a time-out may leave a feasible incumbent
            inc = {int(ii[p]): int(jj[p]) for p in np.flatnonzero(res.x > 0.5)}
            if _feasible(prob, inc, need) and _pi(prob, inc) > _pi(prob, robot_of):
                robot_of, status = inc, f"fallback: {reason}; solver incumbent"
        return _result(prob, robot_of, tuple(relaxed), status, t0)


def _feasible(prob: _Problem, robot_of: Mapping[int, int], need: Mapping[str, int]) -> bool:
    """Whether an assignment meets every capacity row and the kept N_min rows."""
    n_r = prob.w.shape[1]
    s = np.zeros(n_r, dtype=int)
    a = np.zeros(n_r, dtype=int)
    got: dict[str, int] = {}
    for i, j in robot_of.items():
        s[j] += prob.senses[i]
        a[j] += prob.acts[i]
        if prob.required[i]:
            got[prob.task_of[i]] = got.get(prob.task_of[i], 0) + 1
    return bool((s <= 1).all() and (a <= 1).all()) and all(
        got.get(k, 0) >= n for k, n in need.items())


def _solve_milp(cost: np.ndarray, a_mat: sp.csr_array, lb: np.ndarray, ub: np.ndarray,
                presolve: bool, deadline: float) -> OptimizeResult:
    """One HiGHS branch-and-bound call on the program (status as `scipy.optimize.milp`)."""
    budget = max(1e-3, deadline - time.perf_counter())
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "Unrecognized options")  # HIGHS_OPTIONS, verbatim
        return milp(cost, integrality=np.ones(len(cost)), bounds=Bounds(0.0, 1.0),
                    constraints=LinearConstraint(a_mat, lb, ub),
                    options={"presolve": presolve, "time_limit": budget, "mip_rel_gap": 0.0,
                             **HIGHS_OPTIONS})
