"""Step 4's LP stage: the 0-1 program's LP relaxation with reduced-cost fixing (Sec. III-C).

Shortcut 5. The LP relaxation over a small core of pairs, solved by HiGHS's dual simplex
(`scipy.optimize.linprog`), is grown by column generation until its row duals, priced
over every candidate pair, prove a 0-1 solution in hand optimal; each round fixes the
pairs no better solution can use. What it cannot prove it leaves, with its best solution
and the pairs still open, to the branch-and-bound (`planner/milp.py`). The bound and the
fixing rule are derived in docs/decisions.md.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import cast

import numpy as np
import scipy.sparse as sp
from scipy.optimize import OptimizeResult, linprog

from cotransport.planner.program import (
    _Budget,
    _feasible,
    _greedy,
    _matrix,
    _pi,
    _Problem,
    _Program,
)

# Shortcut 5's first core: each instance's best robots and each robot's best instances of
# each kind (measured at 64-128 robots: 8-32 and 1-6 were all within 30 % of this).
CORE_PER_INSTANCE = 16
CORE_PER_ROBOT = 3
MAX_LP_ROUNDS = 10
_TOL = 1e-6  # absolute optimality tolerance, as HiGHS's mip_abs_gap
_INTEGRAL = 1e-9  # an LP solution this close to 0/1 is a 0-1 solution


@dataclass
class _Search:
    """What the LP stage (shortcut 5) established."""

    best: dict[int, int] | None  # the best feasible 0-1 solution met (instance -> robot)
    best_pi: float
    open_pairs: np.ndarray  # pairs not excluded: a solution better than `best` uses only these
    proven: bool  # `best` is optimal


def _lp_search(prob: _Problem, prog: _Program, split: Mapping[str, tuple[int, int, int]],
               presolve: bool, budget: _Budget) -> _Search:
    """Shortcut 5 (docs/decisions.md): LP relaxations over a growing core of pairs."""
    cand = prog.cand
    score = np.where(cand, prob.w, -np.inf)
    core = _top(score, CORE_PER_INSTANCE, axis=1)
    for x in range(3):
        of_x = prob.kind == x
        core[of_x] |= _top(score[of_x], CORE_PER_ROBOT, axis=0)
    out = _Search(None, -math.inf, cand.copy(), False)
    seeded = False
    lam: np.ndarray | None = None
    for _ in range(MAX_LP_ROUNDS):
        if budget.spent():
            break
        ii, jj = np.nonzero(core)
        try:
            res, lam = _solve_lp(prob, prog, ii, jj, lam, presolve, budget)
        except Exception:  # the LP stage only saves time: leave the program to the MILP
            break
        if res.status == 2 and not seeded:  # the core cannot meet the N_min rows
            for i, j in _greedy(prob, split).items():  # a feasible seed, always
                core[i, j] = True
            seeded = True
            continue
        if res.status != 0 or res.x is None or lam is None:
            break
        x = res.x
        on = x > 0.5
        sol = {int(i): int(j) for i, j in zip(ii[on], jj[on], strict=True)}
        if np.abs(x - np.round(x)).max(initial=0.0) > _INTEGRAL:
            # A fractional LP (a thousand robots): its rounding, completed by the greedy,
            # is a 0-1 solution in hand, so that fixing can start (x > 1/2 holds each
            # capacity and instance row, which sum to at most 1).
            sol = _greedy(prob, split, sol)
        if _feasible(prob, sol, prog.need) and _pi(prob, sol) > out.best_pi:
            out.best, out.best_pi = sol, _pi(prob, sol)
        rc, rmax, bound = _price(prob, prog, lam)
        if out.best is not None:
            gap = bound - out.best_pi
            if gap <= _TOL:
                out.proven = True
                return out
            # reduced-cost fixing: a solution holding (i, j) has PI <= bound - slack_ij
            out.open_pairs &= (rmax[:, None] - rc) <= gap + _TOL
            outside = out.open_pairs & ~core
            if not outside.any() and out.best_pi >= -res.fun - _TOL:
                out.proven = True  # the core LP bounds every open pair
                return out
            if np.count_nonzero(out.open_pairs) <= np.count_nonzero(core):
                if not outside.any() and not (core & ~out.open_pairs).any():
                    break  # the LP over the open pairs is fractional: branch-and-bound
                core = out.open_pairs.copy()  # fewer pairs than a grown core: LP over them
                continue
        grow = out.open_pairs & ~core & (rc > _TOL * 1e-3)  # pairs that would improve the LP
        if not grow.any():
            break  # the core LP is the LP of the program, and fractional: branch-and-bound
        core |= grow
    return out


def _price(prob: _Problem, prog: _Program, lam: np.ndarray
           ) -> tuple[np.ndarray, np.ndarray, float]:
    """Reduced costs of every candidate pair under the row duals `lam` (>= 0, rows as in
    `_matrix`), their row maxima (>= 0) and the bound on PI that `lam` proves (shortcut 5)."""
    n_i, n_r = prob.w.shape
    u, v = lam[:n_r], lam[n_r:2 * n_r]
    p, q = lam[2 * n_r:2 * n_r + n_i], lam[2 * n_r + n_i:]
    q_i = np.append(q, 0.0)[prog.row]  # row -1 picks the appended 0
    rc = prob.w - (p - q_i)[:, None]
    rc -= prob.senses[:, None] * u[None, :]
    rc -= prob.acts[:, None] * v[None, :]
    rc[~prog.cand] = -np.inf
    rmax = np.maximum(rc.max(axis=1), 0.0)
    bound = float(u.sum() + v.sum() + p.sum() - q @ prog.n_min + rmax.sum())
    return rc, rmax, bound


def _top(score: np.ndarray, k: int, axis: int) -> np.ndarray:
    """The (up to) k largest finite entries along `axis` (ties arbitrary)."""
    n = score.shape[axis]
    if k <= 0:
        return np.zeros(score.shape, dtype=bool)
    if k >= n:
        return cast(np.ndarray, np.isfinite(score))
    top = np.zeros(score.shape, dtype=bool)
    idx = np.argpartition(-score, k - 1, axis=axis).take(np.arange(k), axis=axis)
    np.put_along_axis(top, idx, True, axis=axis)
    return cast(np.ndarray, top & np.isfinite(score))


def _solve_lp(prob: _Problem, prog: _Program, ii: np.ndarray, jj: np.ndarray,
              shift: np.ndarray | None, presolve: bool, budget: _Budget
              ) -> tuple[OptimizeResult, np.ndarray | None]:
    """The LP relaxation over the pairs (ii, jj) by HiGHS's dual simplex; returns the result
    (`x` over the pairs, `fun` = -PI) and the row duals (>= 0, rows as in `_matrix`, the
    N_min rows negated into <= rows), None when HiGHS gives none.

    With `shift` (duals of an earlier round) the rows get explicit slacks and the costs are
    shifted by `shift`: the same LP (the objective moves by the constant shift . b), but
    HiGHS's dual simplex, which starts from y = 0, starts at y = `shift`: pairs that priced
    out stay at 0 instead of all starting at their upper bound. A warm start through the
    objective; it took 30-70 % fewer iterations in the later rounds.
    """
    n_i, n_r = prob.w.shape
    a_ub = _matrix(prob, prog, ii, jj, -1.0)
    b_ub = np.concatenate([np.ones(2 * n_r + n_i), -prog.n_min])
    cost = -prob.w[ii, jj]
    options = {"presolve": presolve, "time_limit": budget.seconds(),
               "maxiter": max(1, budget.iterations)}
    # (scipy's stubs take a dense A only, where HiGHS takes it sparse, and the options
    # only as their private TypedDict.)
    if shift is None:
        res = linprog(cost, A_ub=a_ub, b_ub=b_ub,  # type: ignore[call-overload]
                      bounds=(0.0, 1.0), method="highs-ds", options=options)
        budget.charge(res)
        duals = res.ineqlin.marginals if res.status == 0 else None
        return res, None if duals is None else np.maximum(-duals, 0.0)
    n_rows = len(b_ub)
    a_eq = sp.hstack([a_ub, sp.eye_array(n_rows, format="csr")], format="csr")
    bounds = np.zeros((len(ii) + n_rows, 2))
    bounds[:len(ii), 1] = 1.0
    bounds[len(ii):, 1] = np.inf
    res = linprog(np.concatenate([cost + a_ub.T @ shift, shift]),  # type: ignore[call-overload]
                  A_eq=a_eq, b_eq=b_ub, bounds=bounds, method="highs-ds", options=options)
    budget.charge(res)
    if res.status != 0 or res.x is None or res.eqlin.marginals is None:
        return res, None
    # back to the original LP: x without the slacks, fun without the constant, duals unshifted
    res.x = res.x[:len(ii)]
    res.fun = float(res.fun - shift @ b_ub)
    return res, np.maximum(shift - res.eqlin.marginals, 0.0)
