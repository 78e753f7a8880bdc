"""One relaxation level of Step 4's 0-1 program solved: the shortcuts, then branch-and-bound.

"Here, we use the branch-and-bound method to solve the equation" (Sec. III-C, eq. (1)):
`_solve_program` takes one level's program (the kept N_min rows) through the exact
shortcuts in order (its independent parts separately, shortcut 6; each robot its best
and the two matchings, 7 and 7b, `planner/shortcuts.py`; the LP stage, 5,
`planner/lp_stage.py`) and gives what they leave to HiGHS's branch-and-bound through
`scipy.optimize.milp`, over the pairs still open only. The solver's work is bounded
(`MILP_NODES`, `MILP_PAIRS_MAX`, the LP stage's iterations), the wall clock is a safety
net; whatever stops it short, the program gets the documented greedy or a better
incumbent, with the reason in its status, and never an exception.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, replace

import numpy as np
import scipy.sparse as sp
from scipy.optimize import Bounds, LinearConstraint, OptimizeResult, milp
from scipy.sparse.csgraph import connected_components

from cotransport.planner.lp_stage import _lp_search, _Search
from cotransport.planner.program import (
    _Budget,
    _feasible,
    _greedy,
    _matrix,
    _pi,
    _Problem,
    _Program,
    _program,
    _required_robots,
    _required_split,
)
from cotransport.planner.shortcuts import (
    _each_best,
    _forced,
    _parts,
    _subproblem,
    _two_matchings,
)

# Passed to HiGHS as they are (scipy forwards options it does not know, with a warning).
# The feasibility-jump heuristic runs before the root LP, which on these models is
# integral or nearly so: it cost 3-4 ms of a 4-robot solve's 6 and about a quarter of a
# 128-robot solve, and found nothing the LP does not. Optimality is unaffected.
HIGHS_OPTIONS: dict[str, object] = {"mip_heuristic_run_feasibility_jump": False}

LP_FIRST = True  # shortcut 5; off sends the program straight to branch-and-bound
SPLIT = True  # shortcut 6; off solves every program whole (benchmarks, tests)
EACH_BEST = True  # shortcut 7; off sends every program to the LP stage (tests compare)

#: The branch-and-bound's nodes on one program: with `assignment.LP_ITERATIONS`, the bound
#: on the solver's work (not its time) that gives one answer on any machine.
MILP_NODES = 1_000

#: A program left with more open pairs than this is not given to the branch-and-bound:
#: at a thousand robots (250-570 thousand) its setup alone took 0.5-1.4 s and it never
#: ended; up to 512 robots the LP stage decides every program (the largest core, 45
#: thousand pairs, is the LP's, not the MILP's).
MILP_PAIRS_MAX = 20_000


@dataclass(frozen=True)
class _Outcome:
    """One program solved: "optimal", "infeasible" (no solution: `robot_of` None) or
    "fallback: <reason>" (a feasible assignment, not proven optimal)."""

    robot_of: dict[int, int] | None
    status: str
    #: The program's candidate pairs (the trace stores their weights): see `Assignment`.
    considered: np.ndarray | None = None


def _solve_program(prob: _Problem, need: Mapping[str, int],
                   split: Mapping[str, tuple[int, int, int]], presolve: bool, budget: _Budget,
                   coupled: frozenset[str] = frozenset(), whole: bool = False) -> _Outcome:
    """The 0-1 program with the N_min rows `need`: its independent parts separately
    (shortcut 6, `_solve_parts`; the rows `coupled` are kept whole from the start), else
    shortcuts 2-5 and the branch-and-bound."""
    prog = _program(prob, need)
    if not prog.cand.any():  # nothing is worth assigning; needed only with impossible pairs
        return _Outcome({} if not need else None, "optimal" if not need else "infeasible",
                        considered=prog.cand)
    if SPLIT and not whole:
        parts = _parts(prob, prog)
        if parts is None:
            return _Outcome(None, "infeasible", considered=prog.cand)
        if len(parts) > 1:
            out = _solve_parts(prob, prog, parts, split, presolve, budget, coupled)
            return replace(out, considered=prog.cand)
    if EACH_BEST:
        best = _each_best(prob, prog)
        if best is None:
            best = _two_matchings(prob, prog)
        if best is not None:
            return _Outcome(best, "optimal", considered=prog.cand)
    search = _Search(None, -math.inf, prog.cand, False)
    if LP_FIRST and not budget.spent():
        search = _lp_search(prob, prog, split, presolve, budget)
        if search.proven:
            # The pairs its reduced-cost fixing left open: a solution with any other is
            # no better than the one found (the trace keeps these weights only; at a
            # thousand robots a tenth of the program's pairs).
            return _Outcome(search.best or {}, "optimal", considered=search.open_pairs)
    inc = search.best  # a feasible solution; the MILP need only look at the open pairs
    if inc is not None and not search.open_pairs.any():
        return _Outcome(inc, "optimal", considered=search.open_pairs)
    if budget.spent() or np.count_nonzero(search.open_pairs) > MILP_PAIRS_MAX:
        # No branch-and-bound: nothing left to spend, or a program it would not finish
        # (its setup alone took 0.5-1.4 s of a thousand robots' cycle, for nothing).
        reason = budget.why() if budget.spent() else "too large for branch-and-bound"
        return _unproven(prob, prog, split, inc, None, reason)
    ii, jj, cost, a_mat, lb, ub = _build(prob, prog, search.open_pairs)
    try:
        res = _solve_milp(cost, a_mat, lb, ub, presolve, budget)
    except Exception as exc:  # the solver must never stop the cycle
        reason = f"solver error: {type(exc).__name__}: {exc}"
        robot_of, how = _fallback(prob, split, inc, None)
        status = f"fallback: {reason}" + ("; solver incumbent" if how != "greedy" else "")
        return _Outcome(robot_of, status, considered=prog.cand)
    if res.status == 0 and res.x is not None:
        on = np.flatnonzero(res.x > 0.5)
        robot_of = {int(ii[p]): int(jj[p]) for p in on}
        if inc is not None and _pi(prob, inc) >= _pi(prob, robot_of):
            robot_of = inc
        return _Outcome(robot_of, "optimal", considered=search.open_pairs)
    if res.status == 2 and inc is not None:  # no open solution: none beats the incumbent
        return _Outcome(inc, "optimal", considered=search.open_pairs)
    if res.status == 2:
        return _Outcome(None, "infeasible", considered=prog.cand)
    reason = {1: budget.why(res), 3: "solver reports unbounded"}.get(
        res.status, f"solver status {res.status}")
    sol = None
    if res.x is not None:  # a time-out may leave a feasible incumbent
        sol = {int(ii[p]): int(jj[p]) for p in np.flatnonzero(res.x > 0.5)}
        if not _feasible(prob, sol, need):
            sol = None
    return _unproven(prob, prog, split, inc, sol, reason)


def _unproven(prob: _Problem, prog: _Program, split: Mapping[str, tuple[int, int, int]],
              inc: dict[int, int] | None, sol: dict[int, int] | None,
              reason: str) -> _Outcome:
    """The program neither the LP stage nor the branch-and-bound decided: shortcut 7c's
    matchings when they apply, else the better of the greedy and the incumbents."""
    if EACH_BEST:
        best = _two_matchings(prob, prog, unique=False)  # shortcut 7c
        if best is not None:
            return _Outcome(best, "optimal", considered=prog.cand)
    robot_of, how = _fallback(prob, split, inc, sol)
    return _Outcome(robot_of, f"fallback: {reason}; {how}", considered=prog.cand)


def _fallback(prob: _Problem, split: Mapping[str, tuple[int, int, int]],
              *incumbents: dict[int, int] | None) -> tuple[dict[int, int], str]:
    """The greedy, or a feasible solver solution when it is better."""
    robot_of, how = _greedy(prob, split), "greedy"
    for inc in incumbents:
        if inc is not None and _pi(prob, inc) > _pi(prob, robot_of):
            robot_of, how = inc, "solver incumbent"
    return robot_of, how


def _solve_parts(prob: _Problem, prog: _Program, parts: list[np.ndarray],
                 split: Mapping[str, tuple[int, int, int]], presolve: bool, budget: _Budget,
                 coupled_rows: frozenset[str]) -> _Outcome:
    """Shortcut 6 (docs/decisions.md): solve the independent parts separately, with
    the non-tight N_min rows that span parts dropped until the union violates one, when
    the parts it spans are merged and solved with it."""
    tasks = list(prog.need)
    forced = _forced(prob, prog)
    tight = {k for r, k in enumerate(tasks) if forced[prog.row == r].any()}
    part_of = np.full(len(prob.ids), -1, dtype=np.int64)
    for g, idx in enumerate(parts):
        part_of[idx] = g
    # the parts each row's counted (and paired) instances lie in
    spans = {k: sorted(set(part_of[(prog.row == r) & (part_of >= 0)].tolist()))
             for r, k in enumerate(tasks)}
    if any(not spans[k] for k in tasks):  # no counted instance can be held
        return _Outcome(None, "infeasible")
    coupled = set(coupled_rows) & set(tasks)
    solved: dict[tuple[int, ...], _Outcome] = {}
    while True:
        # groups: the parts, merged along the rows kept whole across parts
        links = [(spans[k][0], g) for k in sorted(coupled) for g in spans[k][1:]]
        a, b = (np.array(x, dtype=np.int64) for x in zip(*links, strict=True)) if links \
            else (np.zeros(0, dtype=np.int64),) * 2
        _, group = connected_components(
            sp.coo_array((np.ones(len(a)), (a, b)), shape=(len(parts), len(parts))),
            directed=False)
        members: dict[int, list[int]] = {}
        for g in range(len(parts)):
            members.setdefault(int(group[g]), []).append(g)
        if len(members) == 1:  # the rows kept whole join every part: nothing to split
            return _solve_program(prob, prog.need, split, presolve, budget, frozenset(),
                                  whole=True)
        robot_of: dict[int, int] = {}
        fallback = ""
        for gs in members.values():
            key = tuple(gs)
            if key not in solved:
                solved[key] = _solve_group(prob, prog, parts, gs, spans, coupled, tight,
                                           presolve, budget)
            out = solved[key]
            if out.robot_of is None:  # a relaxation of the program is infeasible: so is it
                return _Outcome(None, "infeasible")
            robot_of.update(out.robot_of)
            if out.status != "optimal" and not fallback:
                fallback = out.status
        if fallback:
            if not _feasible(prob, robot_of, prog.need):
                robot_of, how = _fallback(prob, split, None)
                fallback += f"; {how}"
            return _Outcome(robot_of, fallback)
        held: dict[str, int] = {}
        for i in robot_of:
            if prob.required[i]:
                held[prob.task_of[i]] = held.get(prob.task_of[i], 0) + 1
        violated = {k for k, n in prog.need.items() if held.get(k, 0) < n}
        if not violated:
            return _Outcome(robot_of, "optimal")
        assert not violated & coupled  # a kept row is met by its group's solution
        coupled |= violated


def _solve_group(prob: _Problem, prog: _Program, parts: list[np.ndarray], gs: list[int],
                 spans: Mapping[str, list[int]], coupled: set[str], tight: set[str],
                 presolve: bool, budget: _Budget) -> _Outcome:
    """The program of the parts `gs` (shortcut 6): a tight row asks for all its instances
    in them; a row whose instances are all in them, or kept whole, for its N_min; a row
    spanning other parts is dropped. The outcome's indices are those of `prob`."""
    rows = np.sort(np.concatenate([parts[g] for g in gs]))
    cols = np.flatnonzero(prog.cand[rows].any(axis=0))
    sub = _subproblem(prob, prog, rows, cols)
    inside = set(gs)
    need: dict[str, int] = {}
    avail: dict[str, list[int]] = {}
    for i in range(len(rows)):
        if sub.required[i] and sub.task_of[i] in prog.need:
            avail.setdefault(sub.task_of[i], [0, 0, 0])[int(sub.kind[i])] += 1
    for k, n in prog.need.items():
        if k in tight:
            if k in avail:
                need[k] = sum(avail[k])
        elif (k in coupled or set(spans[k]) <= inside) and set(spans[k]) & inside:
            need[k] = n
    avail_t = {k: (c[0], c[1], c[2]) for k, c in avail.items()}
    sub_split = _required_split(need, avail_t)
    if sub_split is None or _required_robots(sub_split) > len(cols):
        return _Outcome(None, "infeasible")  # by counting
    # rows kept whole here stay so in the parts' own split (they span its parts)
    out = _solve_program(sub, need, sub_split, presolve, budget, frozenset(coupled))
    if out.robot_of is None:
        return out
    return _Outcome({int(rows[i]): int(cols[j]) for i, j in out.robot_of.items()}, out.status)


def _build(prob: _Problem, prog: _Program, mask: np.ndarray
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray, sp.csr_array, np.ndarray, np.ndarray]:
    """The MILP over the pairs in `mask`: variables (ii, jj), cost, A, row bounds."""
    n_i, n_r = prob.w.shape
    ii, jj = np.nonzero(mask)
    a_mat = _matrix(prob, prog, ii, jj, 1.0)
    n_rows = a_mat.shape[0]
    lb = np.full(n_rows, -np.inf)
    ub = np.ones(n_rows)
    lb[2 * n_r + n_i:] = prog.n_min
    ub[2 * n_r + n_i:] = np.inf
    return ii, jj, -prob.w[ii, jj], a_mat, lb, ub


def _solve_milp(cost: np.ndarray, a_mat: sp.csr_array, lb: np.ndarray, ub: np.ndarray,
                presolve: bool, budget: _Budget) -> OptimizeResult:
    """One HiGHS branch-and-bound call on the program (status as `scipy.optimize.milp`),
    bounded by `MILP_NODES` nodes (and the wall clock's safety net)."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "Unrecognized options")  # HIGHS_OPTIONS, verbatim
        # (The stubs' options are scipy's own; HIGHS_OPTIONS are HiGHS's, passed on.)
        return milp(cost, integrality=np.ones(len(cost), dtype=np.uint8),
                    bounds=Bounds(0.0, 1.0), constraints=LinearConstraint(a_mat, lb, ub),
                    options={"presolve": presolve,  # type: ignore[arg-type]
                             "time_limit": budget.seconds(),
                             "node_limit": MILP_NODES, "mip_rel_gap": 0.0,
                             **HIGHS_OPTIONS})
