"""Step 4 of the cycle: assign instances to free robots by priority (Sec. III-C, eq. (1)).

"We propose an algorithm that relaxes the constraints from the lower priority level until
it becomes solvable and optimizes the performance index PI (1)." `assign` builds the 0-1
program (for every instance i and free robot j one binary X_ij, S_ij or A_ij of the
paper, one variable for both of a sense+act instance; docs/paper-reading.md, Sec. 3):

- each robot has at most one sensing instance:   sum_{i senses} X_ij <= 1
- each robot has at most one acting instance:    sum_{i acts}   X_ij <= 1
- each instance goes to at most one robot:       sum_j X_ij <= 1
- for every task k not relaxed:                  sum_{i in k, required} sum_j X_ij >= N_min,k

and maximises PI = sum_ij w_ij X_ij. P = 1 is the highest level, so the N_min rows of the
level with the largest P are dropped first, then the next, until feasible; with all
dropped the program is always feasible. The result is an `Assignment`, the type every
assigner returns (`planner/assigners/`).

Exact shortcuts keep this within a planning cycle, the result still optimal for the final
program (numbered as in docs/decisions.md, which derives them): feasibility by counting
and by matchings (1, 1b: here and `planner/program.py`, `planner/shortcuts.py`); no
variable for a pair in no optimal solution (2, 4: `planner/program.py`); the LP stage
with reduced-cost fixing (5: `planner/lp_stage.py`); the independent parts solved
separately (6) and each robot's best option or two matchings (7: `planner/milp.py`,
`planner/shortcuts.py`), before HiGHS's branch-and-bound (`planner/milp.py`).

The solver's work is bounded, not its time (`LP_ITERATIONS` and `planner/milp.py`), so
that one program gets one answer on any machine under any load; the wall clock
(`time_limit`, params `solver_time_limit`) is a safety net only. Solver trouble never
raises: the documented greedy (or a better solver incumbent) is used instead, with the
reason in `status` as "fallback: <reason>".
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from cotransport.planner.instances import Ability, TaskInstance
from cotransport.planner.milp import _fallback, _solve_program
from cotransport.planner.program import (
    _Budget,
    _pi,
    _Problem,
    _problem,
    _required_robots,
    _required_split,
)
from cotransport.planner.shortcuts import _rows_matchable

_UNPLACED = math.inf  # priority of a constrained task with no instances: the lowest level

#: The solver's work on one cycle's program: the LP stage's dual simplex iterations,
#: summed over its rounds (and the parts and levels of the program), and the
#: branch-and-bound's nodes (`milp.MILP_NODES`). A bound on work, not time, so that a
#: program gets the same answer on any machine under any load (one seed, one trace):
#: `time_limit` (params `solver_time_limit`) is a safety net only. Measured on the
#: warehouse family (docs/performance.md): a 512-robot program's LP stage takes 12-17
#: thousand iterations (0.3-0.4 s), a thousand robots' first LP alone 9.5-12 thousand
#: (0.45-0.6 s): 20 thousand keep the former at its optimum and the latter near its
#: former second.
LP_ITERATIONS = 20_000


@dataclass(frozen=True)
class Assignment:
    """The result of Step 4.

    `sense` and `act` map a robot id to the instance on its sensing / acting ability (a
    sense+act instance appears in both); `robot_of` maps an assigned instance to its
    robot. `objective` is PI of eq. (1) for this assignment. `relaxed` names the tasks
    whose N_min constraint was dropped, lowest priority level first. `status` is
    "optimal", "empty" (no instance or no robot) or "fallback: <reason>".

    `considered` (n_instances x n_robots, bool) marks the pairs the method looked at: for
    the 0-1 program, those that kept a variable (shortcuts 2 and 4: any other pair is in no
    optimal solution, or can only lower PI) and, when the LP stage (shortcut 5) decided
    it, that its reduced-cost fixing left open (a solution with any other pair is no
    better than the one returned); the chosen pairs always. None: every pair with a
    finite weight. The trace stores the weights of these pairs only (docs/trace.md).
    """

    sense: dict[str, str]
    act: dict[str, str]
    robot_of: dict[str, str]
    objective: float
    relaxed: tuple[str, ...]
    status: str
    time_s: float
    considered: np.ndarray | None = field(default=None, compare=False, repr=False)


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


def assign(
    instances: Sequence[TaskInstance],
    robot_ids: Sequence[str],
    weights: np.ndarray,
    n_min: Mapping[str, int],
    *,
    time_limit: float = 10.0,
    presolve: bool = False,
    priorities: Mapping[str, int] | None = None,
) -> Assignment:
    """Solve the priority-relaxed 0-1 program of Sec. III-C (eq. (1)).

    `weights[i, j]` is w_ij of instance i for robot `robot_ids[j]` (`weights.weight_matrix`).
    `n_min[k]` is task k's N_min (Table I(b)); only its `required` instances count. The
    priority of a task is its instances' `priority` (see `task_priorities` for a task
    without instances). `presolve` switches HiGHS's presolve on (off by default: on these
    models it cost 8 times the solve at 64 robots, 17 times at 128). Never raises on
    solver trouble: see the module docstring.
    """
    t0 = time.perf_counter()
    n_i, n_r = len(instances), len(robot_ids)
    w = np.asarray(weights, dtype=float).reshape(n_i, n_r)
    if len({inst.id for inst in instances}) != n_i or len(set(robot_ids)) != n_r:
        raise ValueError("instance ids and robot ids must be unique")
    if any(n < 0 for n in n_min.values()):
        raise ValueError(f"negative N_min in {dict(n_min)}")
    if np.isnan(w).any() or np.isposinf(w).any():
        raise ValueError("weights must be finite or -inf (an impossible pair)")
    prio = task_priorities(instances, n_min, priorities)
    prob = _problem(instances, robot_ids, w, prio)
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
    assert split is not None

    if n_i == 0 or n_r == 0:
        return _result(prob, {}, tuple(relaxed), "empty", t0)

    budget = _Budget(LP_ITERATIONS, t0 + time_limit)
    while True:
        if need and not _rows_matchable(prob, need):  # shortcut 1b: infeasible
            drop_level()
            split = _required_split(need, avail_t)
            assert split is not None  # dropping rows keeps the split feasible
            continue
        out = _solve_program(prob, need, split, presolve, budget)
        if out.status == "infeasible" and kept > 0:  # counting said feasible; trust the solver
            drop_level()
            split = _required_split(need, avail_t)
            assert split is not None  # dropping rows keeps the split feasible
            continue
        if out.status == "infeasible":
            robot_of, how = _fallback(prob, split, None)
            return _result(prob, robot_of, tuple(relaxed),
                           f"fallback: solver reports infeasible; {how}", t0)
        assert out.robot_of is not None
        return _result(prob, out.robot_of, tuple(relaxed), out.status, t0, out.considered)


def _result(prob: _Problem, robot_of: Mapping[int, int], relaxed: tuple[str, ...],
            status: str, t0: float, cand: np.ndarray | None = None) -> Assignment:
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
    considered = None
    if cand is not None:  # the program's pairs, and the chosen ones (a fallback's too)
        considered = cand.copy()
        for i, j in robot_of.items():
            considered[i, j] = True
    return Assignment(sense, act, out, _pi(prob, robot_of), relaxed, status,
                      time.perf_counter() - t0, considered)
