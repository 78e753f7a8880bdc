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

Seven exact shortcuts keep this within a planning cycle (the result is still optimal for
the final program). With 128 robots and 368 instances HiGHS's branch-and-bound on the
program took 0.5-0.6 s, nearly all of it its first LP; with 4 and 5 the solve takes about
0.1 s (`benchmarks/bench_assignment.py`).

1. Feasibility is decided by counting, not by calling the solver. Every pair (i, j) is
   allowed, so the N_min rows can be met iff each task has enough required instances and
   the cheapest choice of them fits the robots: with n_b sense+act, n_s sense and n_a act
   instances chosen, they fit iff n_b + max(n_s, n_a) <= n_robots (a sense+act instance
   takes a whole robot, a sense and an act instance can share one). Replacing a chosen
   sense+act instance by a sense or act one of the same task never costs more, and the
   sense/act split is balanced, so the minimum is computed in closed form
   (`_required_robots`). The solver runs once, on the first level set that counts feasible
   (should it still report infeasible, relaxation continues with it).
   1b. With impossible pairs (w_ij = -inf: a search part only some robots can aim at)
   counting is not enough, and a large program the solver cannot prove infeasible in its
   time limit ended on the greedy, which missed the rows (a thousand robots: 303 search
   parts required, at most 222 of them can be held at once). So before the solver, a
   necessary condition (`_rows_matchable`): for each kept row whose instances all use the
   sensor (or all the actuator), at least N_min of them can be held by distinct robots
   (a maximum bipartite matching over the possible pairs); and the rows on one ability
   together, at most one instance a robot. When it fails the level is infeasible, and is
   dropped as the solver's verdict would drop it: the same relaxation, found at once.
2. A pair whose instance is not counted by any kept N_min row and whose weight is <= 0
   gets no variable: setting it to 1 can only lower PI and frees no constraint.
   Required instances keep all their pairs, however negative (they may be needed).
3. HiGHS's presolve costs far more than the solve on these models (about 8 times the
   solve at 64 robots, 17 times at 128); it is off by default, as is its feasibility-jump
   heuristic (`HIGHS_OPTIONS`). `mip_rel_gap` is 0 so that "optimal" means optimal (up to
   HiGHS's absolute gap, 1e-6, far below any difference of weights that matters).
4. Exchange pruning (`_exchange_keep`). Order the pairs by weight, ties by index: one
   strict order, so "better" means the same for a robot's instances and an instance's
   robots. An instance is forced when its kept row is tight (N_min = all the task's
   required instances: every feasible solution holds each). Counting as in 1 bounds what
   any feasible solution holds of each kind: sense-only and act-only instances at most
   n_r - B_min each (B_min sense+act instances are forced by the rows, each takes a whole
   robot), sense+act ones at most n_r - max(S_min, A_min); less the forced ones, at most
   m_X non-forced instances of kind X.
   a. Robot side. Let robot j hold a non-forced instance i of kind X that ranks, for j,
      below m_X better ones: among the non-forced instances of kind X if i is uncounted,
      among those of its own row and kind if it is counted. Other robots hold at most
      m_X - 1 of them, so one is free, and j can take it instead of i: the capacity and
      instance rows still hold, and so do the N_min rows (an uncounted instance counts
      nowhere; a counted one is replaced within its row); PI does not drop.
   b. Instance side. Instance i of kind X needs a robot with its slot(s) for X free. If
      robot j ranks, for i, below k_X better robots, k_X being the number of instances
      that can take such a slot (sense-only + sense+act for a sensing slot, act-only +
      sense+act for an acting one, all instances for sense+act), the others block at
      most k_X - 1 of them: i can move to a free one; PI does not drop.
   Each exchange strictly raises PI with ties broken by the order (w - eps * position),
   so from any optimal solution they end at an optimal solution on kept pairs only (an
   exchange away from a positive uncounted pair lands on one, so 2 and 4 combine). The
   pairs ranked too low are dropped: a third of them at 128 robots (most look-ahead
   search pairs, each robot's handling pairs below its 96th).
5. LP stage with reduced-cost fixing (`_lp_search`). Any row duals y >= 0 (u_j, v_j of
   robot j's capacity rows, p_i of instance i's, q_k of the N_min rows) bound every
   feasible X, since its rows hold and each instance is held at most once:
       PI(X) <= U := sum u + sum v + sum p - sum_k N_min,k q_k + sum_i max(0, max_j rc_ij),
       rc_ij = w_ij - u_j [i senses] - v_j [i acts] - p_i + q_k [i counted by row k].
   So the LP relaxation over a small core of pairs is enough when its duals, priced over
   every candidate pair in numpy, give U within 1e-6 of a 0-1 solution in hand (the LP
   solution itself when it is 0/1 within 1e-9, as it nearly always is here). Otherwise
   the pairs of positive reduced cost join the core and the LP is solved again (column
   generation), warm-started through the costs (`_solve_lp`). Each round also fixes
   pairs: a solution holding (i, j) has PI <= U - (max_j' rc_ij' - rc_ij), so once that
   is below the best 0-1 solution found, (i, j) is in no better one. When fewer pairs are
   left open than the core has, the LP is solved over them: if integral it is optimal;
   if fractional, branch-and-bound runs over the open pairs only, and the better of its
   optimum and the incumbent is the optimum. The first core is each instance's 16 best
   robots and each robot's 3 best instances of each kind, plus the greedy's pairs
   (`_greedy` always meets the kept rows) should it not meet the N_min rows. At 128
   robots: 3 LPs over 2-8 thousand of the 28 thousand pairs left by 4, about 1,500, 900
   and 500 dual simplex iterations.

6. Independent parts (`_solve_parts`, issue 10). A pair may be impossible (w_ij = -inf:
   robot j cannot take instance i; no variable, not even for a required instance). Call
   the pairs left by 2 and 4 the candidates, and a part a connected component of the
   bipartite graph of candidates (instances and robots; `_parts`). Capacity and instance
   rows only involve the pairs of one robot or one instance, so they fall apart with the
   parts; an N_min row may not. Three kinds of kept row:
   a. tight (N_min = all of the task's required instances): it holds iff every one of them
      is held, i.e. iff, in each part, all of that part's are held: the same row with the
      part's count, one per part. (A forced instance with no candidate pair: infeasible.)
   b. inside one part (all its counted instances with a candidate pair are there): kept
      in that part as it is.
   c. spanning parts, not tight: dropped at first. The program without them, R, is the
      product of the parts' programs, each solved alone (recursively: its own 1-6, with
      its own smaller counts, so 4 prunes harder inside a part and the part may split
      again). R is a relaxation of the program P, so PI(R*) >= PI(P*); if the union of the
      parts' optima meets every dropped row it is feasible for P, hence optimal for P.
      Otherwise each violated row is kept whole: the parts it spans are merged into one
      group (rows of kind b for it) and solved again with it; untouched groups keep their
      solutions. Each round keeps at least one more row, so this ends, at worst with P
      whole (then solved by 1-5, unsplit). A row kept whole stays so in the group's own
      split (`coupled`), so the group does not undo the merge.
   Feasibility: every part's program is implied by P restricted to that part's pairs (the
   part holds all the pairs of its rows), so an infeasible part makes P infeasible at this
   level: the level is dropped exactly as the whole program's solver would drop it. (With
   impossible pairs the counting of 1 is necessary only; the solver has the last word, as
   before.) A program of one part is solved exactly as before (1-5, unsplit); with
   every pair possible a required instance keeps its pairs but for 4's, so the graph is
   nearly always connected (the four shipped scenarios give main's traces). The split
   pays where possible pairs are sparse: zones or rooms no robot leaves (w = -inf across
   them). A reach alone (w = -inf beyond it) does not: robots spread over a floor form
   one giant part down to reaches at which required instances go unserved. On the paper's
   weights at warehouse scale (1,000 robots, 250 objects, `benchmarks/bench_assignment.py
   --mode split`) every robot is a candidate for some required instance of every object,
   the graph is connected and the program has one part; each instance's 2-4 best robots
   alone already form one giant component (percolation), so no split of the pairs that
   matter exists either: the LP stage of 5 over the whole stays the cost there.

7. Each robot its best (`_each_best`), tried before the LP stage of every program (a
   part's too). Robot j's options over its candidate pairs: nothing, one sensing-only
   instance, one acting-only, one of each, or one sense+act instance; its value v is the
   sum of their weights (impossible pairs are no option). A feasible X gives each robot
   one option (its capacity rows), so PI(X) <= sum_j max v_j. When the robots' best
   options take distinct instances and meet every kept N_min row, that choice X* is
   feasible and reaches the bound: it is optimal. When moreover each robot's best option
   beats its second best by more than delta = `_MARGIN` (1e-3) + 1e-7 a candidate pair,
   any other feasible solution changes some robot's option, so its PI is more than delta
   below: X* is the only solution within delta of the optimum, and the LP stage and the
   branch-and-bound, which return a solution within 1e-6 (`_TOL`, HiGHS's gap) plus
   HiGHS's dual feasibility tolerance (1e-7 a pair) of it, both return X*. So the
   shortcut gives the very assignment (as `_lp_search`'s, a dict in instance order)
   without calling HiGHS; otherwise (two robots' bests collide, an N_min row needs a
   robot's second best, a near tie) 7b is tried, then 5 as before. In the paper's
   scenarios (sim1-3, the experiment) 7 alone decides about 60 % of the programs (the
   takers' impossible pairs and the search's N_min capped at what can be done at once
   leave each robot few options), with 7b about 97 % (9 LP stages in 562 recorded
   programs of sim1-3, the experiment and three generated worlds; sim1: 3 in 75). An LP
   call cost ~4 ms of overhead (scipy's linprog and its option checks) for a 0.3 ms
   solve; 7 and 7b cost 0.1-0.5 ms.
   b. When the bests collide (`_two_matchings`) and no sense+act instance has a candidate
   pair, the program without its N_min rows is two independent assignment problems,
   sensing-only instances to sensing slots and acting-only ones to acting slots (a
   robot's two slots share no row), each a maximum-weight matching M (scipy's
   `linear_sum_assignment`, every instance and robot free to stay unmatched). Their union
   X* is optimal for the relaxation, so for the program when it meets the kept N_min rows.
   Uniqueness, for each matching: another matching M' either misses an edge e of M, so
   PI(M') <= the best matching without e, or holds all of M and more edges, each between
   an instance and a robot M leaves free, and of weight <= 0 (else M was not optimal), so
   PI(M') <= PI(M) + the largest such weight. When both bounds are more than delta below
   PI(M), for both matchings, X* is again the only solution within delta of the optimum,
   and the LP stage's assignment.
   c. The uniqueness test solves one assignment problem per edge, so for a matching that
   could have more than `MATCHING_EDGES_MAX` edges 7b gives way to the LP stage. Should
   the LP stage and the branch-and-bound then run out of time, the matchings are found
   on the sparse graph of candidate pairs (`_sparse_matching`) without the test: X* is
   still optimal when it meets the kept rows (among tied optima, any one). At a thousand
   robots with every row relaxed (a warehouse's first cycle: 567 thousand pairs) the
   solver ran out of its 1 s and the greedy fell 1.3 % short of the optimum; the two
   matchings take 0.5 s (issue 10, session 12). Not before the LP stage: its
   reduced-cost fixing is what keeps the trace's weights small (docs/trace.md), and
   the matchings prove nothing of the other pairs (at 128 robots 7c first would have
   written 2.6 times the weights).

Tried and dropped (measured at 128 robots): the LP over all pairs, then the integrality
check (0.30-0.35 s, integral, only half the time of branch-and-bound); interior point
(`highs-ipm`, 3 times slower than dual simplex, also on the small LPs); primal simplex
(3-4 times slower); HiGHS's dual edge weights (devex as fast as the default, Dantzig
slower), crash, scaling, pricing and dualisation options (no gain). At 1,000 robots on
the warehouse problems (issue 10): a core of 2-8 robots an instance or 0-1 instances a
robot (5.8-50 s against 7-11 s), growing the core by only each instance's and robot's
2-6 best positive reduced costs (10-15 s), interior point (66 s), and scipy's
`linear_sum_assignment` for the act-only part alone (5 s: no use as a dual start).

The solver's work is bounded, not its time (issue 10): `LP_ITERATIONS` dual simplex
iterations over the LP stage, `MILP_NODES` branch-and-bound nodes, and no branch-and-bound
over more than `MILP_PAIRS_MAX` open pairs, so that one program gets one answer on any
machine under any load; the wall clock (`time_limit`, params `solver_time_limit`, 10 s)
is a safety net only. A solver error, the work bound or the safety net reached ("work
limit reached", "time limit reached"), or any non-optimal status never raises: the
documented greedy (`_greedy`) is used instead, with the reason in `status` as
"fallback: <reason>" (or a solver's incumbent, from the LP stage or the branch-and-bound,
when there is one and it is better; shortcut 7c's matchings first, when they apply).
Trouble in the LP stage itself only hands the program to the branch-and-bound.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace

import numpy as np
import scipy.sparse as sp
from scipy.optimize import (
    Bounds,
    LinearConstraint,
    OptimizeResult,
    linear_sum_assignment,
    linprog,
    milp,
)
from scipy.sparse.csgraph import (
    connected_components,
    maximum_bipartite_matching,
    min_weight_full_bipartite_matching,
)

from cotransport.planner.instances import Ability, TaskInstance

_UNPLACED = math.inf  # priority of a constrained task with no instances: the lowest level

# Passed to HiGHS as they are (scipy forwards options it does not know, with a warning).
# The feasibility-jump heuristic runs before the root LP, which on these models is
# integral or nearly so: it cost 3-4 ms of a 4-robot solve's 6 and about a quarter of a
# 128-robot solve, and found nothing the LP does not. Optimality is unaffected.
HIGHS_OPTIONS: dict[str, object] = {"mip_heuristic_run_feasibility_jump": False}
EXACT_PRUNING = True  # shortcut 4; off reproduces the earlier program (benchmarks)
LP_FIRST = True  # shortcut 5; off sends the program straight to branch-and-bound
SPLIT = True  # shortcut 6; off solves every program whole (benchmarks, tests)
EACH_BEST = True  # shortcut 7; off sends every program to the LP stage (tests compare)
#: Shortcut 7b's uniqueness test solves one assignment problem per edge of a matching:
#: when a matching could have more edges than this (as many as its instances, or its
#: robots with a pair), the program goes on to the LP stage instead (a bound on work,
#: not time; 7c after it). The paper's scenarios and the generated worlds (at most 16
#: robots) stay within it. At 256 robots the test alone took 9-10 s of a 1 s limit, and the
#: branch-and-bound was left no time (see docs/performance.md).
MATCHING_EDGES_MAX = 16

# Shortcut 5's first core: each instance's best robots and each robot's best instances of
# each kind (measured at 64-128 robots: 8-32 and 1-6 were all within 30 % of this).
CORE_PER_INSTANCE = 16
CORE_PER_ROBOT = 3
MAX_LP_ROUNDS = 10
_TOL = 1e-6  # absolute optimality tolerance, as HiGHS's mip_abs_gap
_INTEGRAL = 1e-9  # an LP solution this close to 0/1 is a 0-1 solution
_SMALL_GRAPH = 2000  # `_parts`: up to this many candidate pairs, components by union-find
_MARGIN = 1e-3  # shortcut 7: a robot's best option beats its second by more than this

#: The solver's work on one cycle's program (issue 10): the LP stage's dual simplex
#: iterations, summed over its rounds (and the parts and levels of the program), and the
#: branch-and-bound's nodes. A bound on work, not time, so that a program gets the same
#: answer on any machine under any load (one seed, one trace): `time_limit` (params
#: `solver_time_limit`) is a safety net only. Measured on the warehouse family
#: (docs/performance.md): a 512-robot program's LP stage takes 12-17 thousand iterations
#: (0.3-0.4 s), a thousand robots' first LP alone 9.5-12 thousand (0.45-0.6 s): 20
#: thousand keep the former at its optimum and the latter near its former second.
LP_ITERATIONS = 20_000
MILP_NODES = 1_000
#: A program left with more open pairs than this is not given to the branch-and-bound:
#: at a thousand robots (250-570 thousand) its setup alone took 0.5-1.4 s and it never
#: ended; up to 512 robots the LP stage decides every program (the largest core, 45
#: thousand pairs, is the LP's, not the MILP's).
MILP_PAIRS_MAX = 20_000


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
        # Python step per pair of a thousand robots' million; issue 10).
        done = np.zeros(n_i, dtype=bool)
        done[list(robot_of)] = True
        return ~done[ii] & (~prob.senses[ii] | sense_free[jj]) & (~prob.acts[ii] | act_free[jj])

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
    cand = (row >= 0)[:, None] | (prob.w > 0)  # shortcut 2 of the module docstring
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
    """The pairs that survive shortcut 4 of the module docstring (an exact exchange argument)."""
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
        return np.isfinite(score)
    top = np.zeros(score.shape, dtype=bool)
    idx = np.argpartition(-score, k - 1, axis=axis).take(np.arange(k), axis=axis)
    np.put_along_axis(top, idx, True, axis=axis)
    return top & np.isfinite(score)


@dataclass
class _Search:
    """What the LP stage (shortcut 5) established."""

    best: dict[int, int] | None  # the best feasible 0-1 solution met (instance -> robot)
    best_pi: float
    open_pairs: np.ndarray  # pairs not excluded: a solution better than `best` uses only these
    proven: bool  # `best` is optimal


def _lp_search(prob: _Problem, prog: _Program, split: Mapping[str, tuple[int, int, int]],
               presolve: bool, budget: _Budget) -> _Search:
    """Shortcut 5 of the module docstring: LP relaxations over a growing core of pairs."""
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
            # thousand robots a tenth of the program's pairs, issue 10).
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


def _each_best(prob: _Problem, prog: _Program) -> dict[int, int] | None:
    """Shortcut 7 of the module docstring: every robot's best option, when they take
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
    """Shortcut 7b of the module docstring: the sensing and the acting matchings, when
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
    return counted & np.append(tight, False)[prog.row]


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


def _solve_parts(prob: _Problem, prog: _Program, parts: list[np.ndarray],
                 split: Mapping[str, tuple[int, int, int]], presolve: bool, budget: _Budget,
                 coupled_rows: frozenset[str]) -> _Outcome:
    """Shortcut 6 of the module docstring: solve the independent parts separately, with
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


def _rows_matchable(prob: _Problem, need: Mapping[str, int]) -> bool:
    """Shortcut 1b of the module docstring: False when the kept N_min rows `need` cannot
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


def _fallback(prob: _Problem, split: Mapping[str, tuple[int, int, int]],
              *incumbents: dict[int, int] | None) -> tuple[dict[int, int], str]:
    """The greedy, or a feasible solver solution when it is better."""
    robot_of, how = _greedy(prob, split), "greedy"
    for inc in incumbents:
        if inc is not None and _pi(prob, inc) > _pi(prob, robot_of):
            robot_of, how = inc, "solver incumbent"
    return robot_of, how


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
    if shift is None:
        res = linprog(cost, A_ub=a_ub, b_ub=b_ub, bounds=(0.0, 1.0), method="highs-ds",
                      options=options)
        budget.charge(res)
        duals = res.ineqlin.marginals if res.status == 0 else None
        return res, None if duals is None else np.maximum(-duals, 0.0)
    n_rows = len(b_ub)
    a_eq = sp.hstack([a_ub, sp.eye_array(n_rows, format="csr")], format="csr")
    bounds = np.zeros((len(ii) + n_rows, 2))
    bounds[:len(ii), 1] = 1.0
    bounds[len(ii):, 1] = np.inf
    res = linprog(np.concatenate([cost + a_ub.T @ shift, shift]), A_eq=a_eq, b_eq=b_ub,
                  bounds=bounds, method="highs-ds", options=options)
    budget.charge(res)
    if res.status != 0 or res.x is None or res.eqlin.marginals is None:
        return res, None
    # back to the original LP: x without the slacks, fun without the constant, duals unshifted
    res.x = res.x[:len(ii)]
    res.fun = float(res.fun - shift @ b_ub)
    return res, np.maximum(shift - res.eqlin.marginals, 0.0)


def _solve_milp(cost: np.ndarray, a_mat: sp.csr_array, lb: np.ndarray, ub: np.ndarray,
                presolve: bool, budget: _Budget) -> OptimizeResult:
    """One HiGHS branch-and-bound call on the program (status as `scipy.optimize.milp`),
    bounded by `MILP_NODES` nodes (and the wall clock's safety net)."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "Unrecognized options")  # HIGHS_OPTIONS, verbatim
        return milp(cost, integrality=np.ones(len(cost)), bounds=Bounds(0.0, 1.0),
                    constraints=LinearConstraint(a_mat, lb, ub),
                    options={"presolve": presolve, "time_limit": budget.seconds(),
                             "node_limit": MILP_NODES, "mip_rel_gap": 0.0,
                             **HIGHS_OPTIONS})
