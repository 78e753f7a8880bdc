"""Step 4's 0-1 program as arrays: its variables, its rows and a feasible fallback.

The program of Sec. III-C, eq. (1): one binary X_ij per instance i and free robot j (S_ij
for a sensing instance, A_ij for an acting one, one variable for both of a sense+act
instance), at most one sensing and one acting instance a robot, each instance at most
once, at least N_min of a kept task's required instances, and PI = sum w_ij X_ij
maximised. This module holds what every way of solving it shares: the arrays
(`_Problem`), one relaxation level's rows and candidate pairs (`_Program`: no variable
for a pair an optimum can do without, shortcuts 2 and 4), the counting that
decides feasibility (shortcut 1), the work budget (`_Budget`) and the documented greedy
the solver falls back on. `planner/assignment.py` says where the other shortcuts live;
docs/decisions.md derives them.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import cast

import numpy as np
import scipy.sparse as sp
from scipy.optimize import OptimizeResult

from cotransport.planner.instances import Ability, TaskInstance

EXACT_PRUNING = True  # shortcut 4; off reproduces the earlier program (benchmarks)


@dataclass
class _Budget:
    """What one cycle's program may still spend: simplex iterations, and the wall clock's
    deadline (the safety net)."""

    iterations: int
    deadline: float

    def spent(self) -> bool:
        return self.iterations <= 0 or time.perf_counter() >= self.deadline

    def seconds(self) -> float:
        """The wall clock left, for HiGHS's own time limit."""
        return max(1e-3, self.deadline - time.perf_counter())

    def charge(self, res: OptimizeResult) -> None:
        self.iterations -= int(getattr(res, "nit", 0) or 0)

    def why(self, res: OptimizeResult | None = None) -> str:
        """Why the solver stopped short: the wall clock (the deadline passed, or HiGHS
        says so), else the work bound."""
        timed_out = "time limit" in str(getattr(res, "message", "")).lower()
        return "time limit reached" if timed_out or time.perf_counter() >= self.deadline \
            else "work limit reached"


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
    kind: np.ndarray  # (n_i,) int: 0 sense only, 1 act only, 2 sense+act


def _problem(instances: Sequence[TaskInstance], robot_ids: Sequence[str], w: np.ndarray,
             prio: Mapping[str, float]) -> _Problem:
    """The program's arrays for `instances` x `robot_ids` (`prio`: `task_priorities`)."""
    return _Problem(
        ids=[inst.id for inst in instances],
        robot_ids=list(robot_ids),
        w=w,
        senses=np.array([inst.ability.senses for inst in instances], dtype=bool),
        acts=np.array([inst.ability.acts for inst in instances], dtype=bool),
        both=np.array([inst.ability is Ability.BOTH for inst in instances], dtype=bool),
        required=np.array([inst.required for inst in instances], dtype=bool),
        task_of=[inst.task for inst in instances],
        priority=np.array([prio[inst.task] for inst in instances], dtype=float),
        kind=np.array([2 if inst.ability is Ability.BOTH else 0 if inst.ability.senses else 1
                       for inst in instances], dtype=np.int64),
    )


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


@dataclass(frozen=True)
class _Program:
    """The 0-1 program at one relaxation level: the kept N_min rows and the candidate pairs."""

    need: dict[str, int]
    row: np.ndarray  # (n_i,) the kept N_min row counting instance i, -1 if none
    n_min: np.ndarray  # (n_rows,) the right-hand sides of those rows
    cand: np.ndarray  # (n_i, n_r) bool: the pairs that get a variable


def _program(prob: _Problem, need: Mapping[str, int]) -> _Program:
    tasks = list(need)
    row_of = {k: r for r, k in enumerate(tasks)}
    row = np.array([row_of.get(k, -1) if req else -1
                    for k, req in zip(prob.task_of, prob.required, strict=True)], dtype=np.int64)
    n_min = np.array([need[k] for k in tasks], dtype=float)
    cand = (row >= 0)[:, None] | (prob.w > 0)  # shortcut 2 (docs/decisions.md)
    cand &= np.isfinite(prob.w)  # w_ij = -inf: robot j cannot take instance i
    if EXACT_PRUNING:
        cand &= _exchange_keep(prob, row, n_min)
    return _Program(dict(need), row, n_min, cand)


def _ranks(w: np.ndarray, axis: int) -> np.ndarray:
    """Rank of every entry along `axis`, best (largest) first, ties by index (0 = best)."""
    order = np.argsort(-w, axis=axis, kind="stable")
    rank = np.empty_like(order)
    shape = [1, 1]
    shape[axis] = w.shape[axis]
    np.put_along_axis(rank, order, np.arange(w.shape[axis]).reshape(shape), axis=axis)
    return rank


def _exchange_keep(prob: _Problem, row: np.ndarray, n_min: np.ndarray) -> np.ndarray:
    """The pairs that survive shortcut 4 (docs/decisions.md: an exact exchange argument)."""
    n_i, n_r = prob.w.shape
    kind = prob.kind
    counted = row >= 0
    cnt = np.zeros((len(n_min), 3), dtype=np.int64)
    np.add.at(cnt, (row[counted], kind[counted]), 1)
    s, a, b = cnt.T
    b_min = int(np.maximum(0, n_min - s - a).sum())  # fewest sense+act instances any solution holds
    s_min = int(np.maximum(0, n_min - a - b).sum())
    a_min = int(np.maximum(0, n_min - s - b).sum())
    tight = n_min >= cnt.sum(axis=1)  # N_min = all its required instances: each one is held
    forced = counted & np.append(tight, False)[row]  # row -1 picks the appended False
    held = (n_r - b_min, n_r - b_min, n_r - max(s_min, a_min))  # most instances of a kind held
    keep = np.ones((n_i, n_r), dtype=bool)
    for x in range(3):
        of_x = kind == x
        m = held[x] - int(np.count_nonzero(forced & of_x))  # most non-forced ones held
        # (list, judged): an uncounted instance may be swapped for any non-forced one of its
        # kind, a counted one only for one of its own row and kind
        groups = [(of_x & ~forced, of_x & ~counted)]
        groups += [(of_x & (row == r),) * 2 for r in np.flatnonzero(~tight)]
        for members, judged in groups:
            idx = np.flatnonzero(members)
            if len(idx) <= m or not judged.any():
                continue
            if m <= 0:
                keep[judged] = False
                continue
            rank = _ranks(prob.w[idx], axis=0)
            sel = judged[idx]
            keep[idx[sel]] &= rank[sel] < m
    # Instance side: a robot ranked below as many robots as there are instances that could
    # occupy the slot(s) it needs always leaves one of them free.
    n_kind = np.bincount(kind, minlength=3)
    slots = (n_kind[0] + n_kind[2], n_kind[1] + n_kind[2], n_i)
    for x in range(3):
        if slots[x] < n_r and (kind == x).any():
            idx = np.flatnonzero(kind == x)
            keep[idx] &= _ranks(prob.w[idx], axis=1) < slots[x]
    return keep


def _matrix(prob: _Problem, prog: _Program, ii: np.ndarray, jj: np.ndarray,
            nmin_sign: float) -> sp.csr_array:
    """Rows: sensing capacity of each robot, acting capacity of each robot, each instance
    once, then one N_min row per kept task (entries `nmin_sign`). COO -> CSR."""
    n_i, n_r = prob.w.shape
    v = np.arange(len(ii))
    s_m, a_m = prob.senses[ii], prob.acts[ii]
    r_i = prog.row[ii]
    c_m = r_i >= 0
    rows = np.concatenate([jj[s_m], n_r + jj[a_m], 2 * n_r + ii, 2 * n_r + n_i + r_i[c_m]])
    cols = np.concatenate([v[s_m], v[a_m], v, v[c_m]])
    vals = np.ones(len(rows))
    vals[len(rows) - int(np.count_nonzero(c_m)):] = nmin_sign
    return sp.csr_array((vals, (rows, cols)), shape=(2 * n_r + n_i + len(prog.n_min), len(ii)))


def _greedy(
    prob: _Problem, split: Mapping[str, tuple[int, int, int]],
    start: Mapping[int, int] | None = None,
) -> dict[int, int]:
    """The fallback: a feasible assignment for the program whose kept N_min rows are `split`.

    Phase 1 meets the kept N_min rows: for each task the (sense, act, sense+act) counts of
    `split`; sense+act instances are placed first, each on a robot with both abilities
    free, then sense and act instances on free slots (this order always fits, see
    `_required_split`). Within a phase, pairs go by priority level (P = 1 first), then
    by weight, best first. Phase 2 adds every remaining pair of positive weight, best
    first, where the instance is unassigned and the robot's abilities are free.

    `start` (capacity-feasible pairs, instance -> robot) is taken first and counts
    towards the rows: the completion of an LP solution's rounding (`_lp_search`). It may
    then miss a row (its instances of another kind than `split` says): callers check.
    """
    n_i, n_r = prob.w.shape
    sense_free = np.ones(n_r, dtype=bool)
    act_free = np.ones(n_r, dtype=bool)
    robot_of: dict[int, int] = {}
    for i, j in (start or {}).items():
        robot_of[i] = j
        sense_free[j] &= not prob.senses[i]
        act_free[j] &= not prob.acts[i]

    def take(i: int, j: int) -> bool:
        if i in robot_of or (prob.senses[i] and not sense_free[j]) \
                or (prob.acts[i] and not act_free[j]):
            return False
        robot_of[i] = j
        sense_free[j] &= not prob.senses[i]
        act_free[j] &= not prob.acts[i]
        return True

    def takeable(ii: np.ndarray, jj: np.ndarray) -> np.ndarray:
        # Which pairs `take` could still accept: what is taken stays taken, so a pair
        # this rules out now would be refused later too (the same greedy, without a
        # Python step per pair of a thousand robots' million).
        done = np.zeros(n_i, dtype=bool)
        done[list(robot_of)] = True
        return cast(np.ndarray, ~done[ii] & (~prob.senses[ii] | sense_free[jj])
                    & (~prob.acts[ii] | act_free[jj]))

    left = {k: list(v) for k, v in split.items()}
    for i in robot_of:
        col = 2 if prob.both[i] else 0 if prob.senses[i] else 1
        if prob.required[i] and prob.task_of[i] in left:
            left[prob.task_of[i]][col] = max(0, left[prob.task_of[i]][col] - 1)
    for col, mask in ((2, prob.both), (0, prob.senses & ~prob.acts),
                      (1, prob.acts & ~prob.senses)):
        rows = [i for i in range(n_i) if mask[i] and prob.required[i]
                and left.get(prob.task_of[i], (0, 0, 0))[col] > 0]
        if not rows:
            continue
        ii = np.repeat(np.array(rows), n_r)
        jj = np.tile(np.arange(n_r), len(rows))
        order = np.lexsort((-prob.w[ii, jj], prob.priority[ii]))
        order = order[np.isfinite(prob.w[ii, jj])[order]]  # impossible pairs never
        ii, jj = ii[order], jj[order]
        tasks = sorted({prob.task_of[i] for i in rows})
        task_at = np.full(n_i, -1, dtype=np.int64)
        task_at[rows] = [tasks.index(prob.task_of[i]) for i in rows]
        for a in range(0, len(ii), _GREEDY_CHUNK):
            if not any(left[k][col] > 0 for k in tasks):
                break  # every kept row of this kind is met: no later pair is taken
            ci, cj = ii[a:a + _GREEDY_CHUNK], jj[a:a + _GREEDY_CHUNK]
            open_rows = np.array([left[k][col] > 0 for k in tasks])
            keep = takeable(ci, cj) & open_rows[task_at[ci]]
            for i, j in zip(ci[keep].tolist(), cj[keep].tolist(), strict=True):
                k = prob.task_of[i]
                if left[k][col] > 0 and take(i, j):
                    left[k][col] -= 1
    ii, jj = np.nonzero(prob.w > 0)
    order = np.argsort(-prob.w[ii, jj], kind="stable")
    ii, jj = ii[order], jj[order]
    for a in range(0, len(ii), _GREEDY_CHUNK):
        ci, cj = ii[a:a + _GREEDY_CHUNK], jj[a:a + _GREEDY_CHUNK]
        keep = takeable(ci, cj)
        for i, j in zip(ci[keep].tolist(), cj[keep].tolist(), strict=True):
            if take(i, j) and not (sense_free.any() or act_free.any()):
                return robot_of  # every ability of every robot is taken
    return robot_of

#: `_greedy` filters its ordered pairs this many at a time.
_GREEDY_CHUNK = 4096
