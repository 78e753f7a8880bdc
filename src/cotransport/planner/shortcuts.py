"""Exact shortcuts of Step 4's 0-1 program that need no LP solver (Sec. III-C, eq. (1)).

Each gives the program's optimum (or proves a level infeasible) by matchings and graph
components, so that most cycles never call HiGHS:

- 1b, `_rows_matchable`: a kept N_min row no set of distinct robots can hold (a maximum
  bipartite matching over the possible pairs) makes the level infeasible at once;
- 6, `_parts`: the independent parts of the program, the connected components of the
  bipartite graph of candidate pairs (`planner/milp.py` solves them separately);
- 7, `_each_best`: every robot's best option, when they collide nowhere, meet the kept
  rows and beat every other choice by a margin, is the only near-optimal solution;
- 7b, `_two_matchings`: without sense+act instances, a sensing and an acting
  maximum-weight matching, with a uniqueness test; 7c the same without the test, on the
  sparse graph, when the solver ran out of work.

The derivations (why each is exact, the margins) are in docs/decisions.md.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import cast

import numpy as np
import scipy.sparse as sp
from scipy.optimize import linear_sum_assignment
from scipy.sparse.csgraph import (
    connected_components,
    maximum_bipartite_matching,
    min_weight_full_bipartite_matching,
)

from cotransport.planner.program import _Problem, _Program

#: Shortcut 7b's uniqueness test solves one assignment problem per edge of a matching:
#: when a matching could have more edges than this (as many as its instances, or its
#: robots with a pair), the program goes on to the LP stage instead (a bound on work,
#: not time; 7c after it). The paper's scenarios and the generated worlds (at most 16
#: robots) stay within it. At 256 robots the test alone took 9-10 s of a 1 s limit, and the
#: branch-and-bound was left no time (see docs/performance.md).
MATCHING_EDGES_MAX = 16
_SMALL_GRAPH = 2000  # `_parts`: up to this many candidate pairs, components by union-find
_MARGIN = 1e-3  # shortcut 7: a robot's best option beats its second by more than this


def _rows_matchable(prob: _Problem, need: Mapping[str, int]) -> bool:
    """Shortcut 1b (docs/decisions.md): False when the kept N_min rows `need` cannot
    all hold, by matchings over the possible pairs (a necessary condition only)."""
    possible = np.isfinite(prob.w)
    task_of = np.asarray(prob.task_of, dtype=object)
    for side in (prob.senses, prob.acts):
        together: list[np.ndarray] = []
        total = 0
        for k, n in need.items():
            rows = np.flatnonzero((task_of == k) & prob.required)
            if n <= 0 or rows.size == 0 or not side[rows].all():
                continue  # not all on this ability: left out (the condition stays necessary)
            if _matching(possible[rows]) < n:
                return False
            together.append(rows)
            total += n
        if len(together) > 1 and _matching(possible[np.concatenate(together)]) < total:
            return False
    return True


def _matching(pairs: np.ndarray) -> int:
    """The size of a maximum matching of the bipartite graph `pairs` (rows x robots)."""
    if not pairs.any():
        return 0
    got = maximum_bipartite_matching(sp.csr_matrix(pairs.astype(np.int8)), perm_type="column")
    return int((got >= 0).sum())


def _each_best(prob: _Problem, prog: _Program) -> dict[int, int] | None:
    """Shortcut 7 (docs/decisions.md): every robot's best option, when they take
    distinct instances, meet the kept N_min rows and each beats the robot's second best
    by more than `_MARGIN` (then it is the program's only near-optimal solution); else
    None. The solution is instance -> robot in instance order, as `_lp_search`'s."""
    n_r = prob.w.shape[1]
    w = np.where(prog.cand, prob.w, -np.inf)
    cols = np.arange(n_r)

    def top2(x: int, nothing: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per robot: the best and second value of kind x (with "nothing" = 0 when
        `nothing`; -inf when there is none) and the best's instance (-1: nothing)."""
        idx = np.flatnonzero(prob.kind == x)
        vals = w[idx]
        if nothing:
            vals = np.vstack([vals, np.zeros((1, n_r))])
            idx = np.append(idx, -1)
        if len(idx) == 0:
            return np.full(n_r, -np.inf), np.full(n_r, -np.inf), np.full(n_r, -1)
        if len(idx) == 1:
            return vals[0], np.full(n_r, -np.inf), np.full(n_r, int(idx[0]))
        order = np.argsort(-vals, axis=0, kind="stable")
        return vals[order[0], cols], vals[order[1], cols], idx[order[0]]

    s1, s2, si = top2(0, True)
    a1, a2, ai = top2(1, True)
    b1, b2, bi = top2(2, False)
    sa = s1 + a1  # finite: "nothing" is always an option
    second_sa = np.maximum(s1 + a2, s2 + a1)  # the next best pair of one or two instances
    take_b = b1 > sa
    best = np.where(take_b, b1, sa)
    second = np.where(take_b, np.maximum(sa, b2), np.maximum(second_sa, b1))
    if not (best - second > _delta(prog)).all():
        return None
    robot_of: dict[int, int] = {}
    for j in range(n_r):
        for i in ((int(bi[j]),) if take_b[j] else (int(si[j]), int(ai[j]))):
            if i < 0:
                continue
            if i in robot_of:
                return None  # two robots' bests collide
            robot_of[i] = j
    return dict(sorted(robot_of.items())) if _meets_n_min(prog, robot_of) else None


def _delta(prog: _Program) -> float:
    """Shortcut 7's margin: `_MARGIN`, plus HiGHS's dual feasibility tolerance (1e-7) a
    candidate pair."""
    return _MARGIN + 1e-7 * np.count_nonzero(prog.cand)


def _meets_n_min(prog: _Program, robot_of: dict[int, int]) -> bool:
    """Whether the instances of `robot_of` meet every kept N_min row (row -1: none)."""
    held = np.zeros(len(prog.n_min) + 1, dtype=np.int64)
    for i in robot_of:
        held[prog.row[i]] += 1  # row -1 counts into the extra last slot
    return not (held[:-1] < prog.n_min).any()


def _best_matching(w: np.ndarray) -> tuple[float, list[tuple[int, int]]]:
    """A maximum-weight matching of rows to columns (w = -inf: no edge; any row or
    column may stay unmatched): its weight and its edges. Each row and column gets a
    dummy partner at cost 0, so that the square assignment problem is always feasible."""
    n, m = w.shape
    cost = np.full((n + m, m + n), np.inf)
    cost[:n, :m] = -w
    cost[np.arange(n), m + np.arange(n)] = 0.0  # row i unmatched
    cost[n + np.arange(m), np.arange(m)] = 0.0  # column j unmatched
    cost[n:, m:] = 0.0
    rows, cols = linear_sum_assignment(cost)
    edges = [(int(i), int(j)) for i, j in zip(rows, cols, strict=True) if i < n and j < m]
    return float(sum(w[i, j] for i, j in edges)), edges


def _sparse_matching(prob: _Problem, prog: _Program, idx: np.ndarray
                     ) -> list[tuple[int, int]]:
    """Shortcut 7c: a maximum-weight matching of the instances `idx` to robots over their
    candidate pairs (any may stay unmatched), as (row in `idx`, robot) edges. scipy's
    sparse LAPJVsp on instances x (robots + one private dummy robot an instance, cost C):
    every instance is matched, to a robot at cost C - w_ij or to its dummy at C, so the
    total is n C - PI of the real edges, and C > max w keeps a pair of weight <= 0 no
    better than staying unmatched. Over the candidate pairs only: at a thousand robots
    the dense `_best_matching` square would be 4,600 x 4,600."""
    n, m = len(idx), prob.w.shape[1]
    ii, jj = np.nonzero(prog.cand[idx])
    wv = prob.w[idx][ii, jj]
    c = float(wv.max(initial=0.0)) + 1.0
    graph = sp.csr_array((np.concatenate([c - wv, np.full(n, c)]),
                          (np.concatenate([ii, np.arange(n)]),
                           np.concatenate([jj, m + np.arange(n)]))), shape=(n, m + n))
    rows, cols = min_weight_full_bipartite_matching(graph)
    return [(int(i), int(j)) for i, j in zip(rows, cols, strict=True) if j < m]


def _two_matchings(prob: _Problem, prog: _Program, unique: bool = True
                   ) -> dict[int, int] | None:
    """Shortcut 7b (docs/decisions.md): the sensing and the acting matchings, when
    no sense+act instance has a candidate pair, their union meets the kept N_min rows and
    each matching beats every other by more than delta (7c, `unique` False: without that
    test for a matching too large for it); else None. Instance -> robot in
    instance order, as `_lp_search`'s."""
    paired = prog.cand.any(axis=1)
    if (paired & (prob.kind == 2)).any():
        return None
    delta = _delta(prog)
    robot_of: dict[int, int] = {}
    for x in (0, 1):
        idx = np.flatnonzero(paired & (prob.kind == x))
        if len(idx) == 0:
            continue
        # A matching has at most as many edges as instances, and as robots with a pair.
        if min(len(idx), int(prog.cand[idx].any(axis=0).sum())) > MATCHING_EDGES_MAX:
            if unique:
                return None
            # 7c: too large for the uniqueness test; the union is still an optimum.
            robot_of.update({int(idx[i]): j for i, j in _sparse_matching(prob, prog, idx)})
            continue
        w = np.where(prog.cand[idx], prob.w[idx], -np.inf)
        best, edges = _best_matching(w)
        second = -np.inf
        for e in edges:  # a matching without edge e
            w_e = w.copy()
            w_e[e] = -np.inf
            second = max(second, _best_matching(w_e)[0])
        free_rows = np.setdiff1d(np.arange(len(idx)), [i for i, _ in edges])
        free_cols = np.setdiff1d(np.arange(w.shape[1]), [j for _, j in edges])
        if len(free_rows) and len(free_cols):  # M and more edges, each of weight <= 0
            second = max(second, best + float(w[np.ix_(free_rows, free_cols)].max()))
        if not best - second > delta:
            return None
        robot_of.update({int(idx[i]): j for i, j in edges})
    return dict(sorted(robot_of.items())) if _meets_n_min(prog, robot_of) else None


def _parts(prob: _Problem, prog: _Program) -> list[np.ndarray] | None:
    """The connected components of the bipartite graph of candidate pairs (shortcut 6), as
    arrays of instance indices, ordered by their first; instances and robots without a
    candidate pair are in none. None when a forced instance has no candidate pair (the
    program is infeasible)."""
    n_i, n_r = prob.w.shape
    ii, jj = np.nonzero(prog.cand)
    label: list[int] | np.ndarray
    if len(ii) <= _SMALL_GRAPH:  # scipy's sparse graph costs ~1 ms to build: union-find
        label = _components(n_i + n_r, ii.tolist(), (n_i + jj).tolist())
    else:
        graph = sp.coo_array((np.ones(len(ii)), (ii, n_i + jj)), shape=(n_i + n_r, n_i + n_r))
        _, label = connected_components(graph, directed=False)
    paired = prog.cand.any(axis=1)
    if (_forced(prob, prog) & ~paired).any():
        return None
    first: dict[int, list[int]] = {}
    for i in np.flatnonzero(paired).tolist():
        first.setdefault(int(label[i]), []).append(i)
    return [np.array(v, dtype=np.int64) for v in first.values()]


def _components(n: int, a: list[int], b: list[int]) -> list[int]:
    """A label per node of the undirected graph with edges a[k]-b[k], equal within a
    connected component (union-find; only which nodes share a label matters to `_parts`)."""
    root = list(range(n))

    def find(x: int) -> int:
        while root[x] != x:
            root[x] = root[root[x]]
            x = root[x]
        return x

    for x, y in zip(a, b, strict=True):
        rx, ry = find(x), find(y)
        if rx != ry:
            root[ry] = rx
    return [find(x) for x in range(n)]


def _forced(prob: _Problem, prog: _Program) -> np.ndarray:
    """(n_i,) bool: counted by a tight kept row (N_min = all its required instances), so
    held by every feasible solution."""
    counted = prog.row >= 0
    cnt = np.bincount(prog.row[counted], minlength=len(prog.n_min))
    tight = prog.n_min >= cnt
    return cast(np.ndarray, counted & np.append(tight, False)[prog.row])


def _subproblem(prob: _Problem, prog: _Program, rows: np.ndarray, cols: np.ndarray
                ) -> _Problem:
    """The program restricted to instances `rows` and robots `cols`; pairs that are not
    candidates of `prog` become impossible (-inf)."""
    sub = np.ix_(rows, cols)
    return _Problem(
        ids=[prob.ids[i] for i in rows], robot_ids=[prob.robot_ids[j] for j in cols],
        w=np.where(prog.cand[sub], prob.w[sub], -np.inf), senses=prob.senses[rows],
        acts=prob.acts[rows], both=prob.both[rows], required=prob.required[rows],
        task_of=[prob.task_of[i] for i in rows], priority=prob.priority[rows],
        kind=prob.kind[rows])
