"""`auction`: a sequential single-item auction (SSI) that the robots could run themselves.

Market-based allocation (Gerkey and Mataric, "Sold!: Auction methods for multirobot
coordination", IEEE T-RA 18(5), 2002; Koenig, Tovey, Lagoudakis et al., "The power of
sequential single-item auctions for agent coordination", AAAI 2006). The planning robot
acts as auctioneer; every other robot needs only its own information to bid.

Each round the auctioneer announces the open instances; every robot with a free slot bids
on the one open instance it values most among those it can take (its slot(s) for it
free), and the highest bid overall wins the instance (ties: the lower instance, then robot,
index). Rounds go on until no robot bids.

**Bidding rule.** Robot j's bid on instance i is its weight w_ij of eq. (1): the task's
C_num (from N_min and the number of free robots, which the auctioneer announces),
C_config-task (sent with the instance) and the robot's own distance d_ij and occlusion
alpha_ij, from its own pose and map. While a task is short of N_min its required
instances take any bid (they are needed); otherwise a robot bids only where w_ij > 0.

**What is open.** Phase 1 serves N_min: only the required instances of the tasks still
short of N_min at the highest such priority level are open; a task none of whose
instances can still be placed is given up (relaxed). Phase 2 opens every unassigned
instance at once, across levels: the market, not the level, decides the rest.

Cost: at most min(n_i, 2 n_r) rounds, each pricing the open instances for every robot,
O(n_i n_r) per round; in messages, one announcement and one bid per robot per round.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import cast

import numpy as np

from cotransport.planner.assigners.base import Assigner, Slots, register_assigner
from cotransport.planner.assignment import Assignment
from cotransport.planner.instances import TaskInstance


def _fits_matrix(s: Slots, rows: np.ndarray) -> np.ndarray:
    """(len(rows), n_r) bool: robot j's slot(s) for instance rows[k] are free."""
    ok = np.ones((len(rows), len(s.robot_ids)), dtype=bool)
    ok[s.senses[rows]] &= s.sense_free
    ok[s.acts[rows]] &= s.act_free
    return cast(np.ndarray, ok & np.isfinite(s.w[rows]))  # w = -inf: that robot cannot take it


def _round(s: Slots, rows: np.ndarray, needed: bool) -> bool:
    """One auction over open instances `rows`; False when no robot bids. `needed`: the
    instances count toward an unmet N_min, so any bid is accepted."""
    if not len(rows):
        return False
    bids = np.where(_fits_matrix(s, rows), s.w[rows], -np.inf)
    if not needed:
        bids[bids <= 0] = -np.inf  # no bid at a loss on what nobody needs
    best_k = np.argmax(bids, axis=0)  # each robot's favourite open instance
    best = bids[best_k, np.arange(bids.shape[1])]
    if not np.isfinite(best).any():
        return False
    j = int(np.argmax(best))  # the highest bid (first index on ties)
    k = int(best_k[j])
    return s.take(int(rows[k]), j)


@register_assigner
class AuctionAssigner(Assigner):
    name = "auction"
    summary = "sequential single-item auction: N_min rounds by level, then an open market"

    def assign(self, instances: Sequence[TaskInstance], robot_ids: Sequence[str],
               weights: np.ndarray, n_min: Mapping[str, int], *, time_limit: float = 1.0,
               priorities: Mapping[str, int] | None = None) -> Assignment:
        s = Slots.of(instances, robot_ids, weights, n_min, priorities)
        if not s.w.size:
            return s.result("auction")
        task_of = np.array([i.task for i in instances])
        given_up: set[str] = set()
        while True:  # phase 1: N_min, highest level first
            short = [k for k, n in n_min.items() if n > 0 and k not in given_up
                     and k in s.prio and s.held(k) < n]
            if not short:
                break
            top = min(s.prio[k] for k in short)
            tasks = [k for k in short if s.prio[k] == top]
            open_ = np.flatnonzero(s.required & np.isin(task_of, tasks)
                                   & ~np.isin(np.arange(len(instances)), list(s.robot_of)))
            if not _round(s, open_, True):
                given_up.update(tasks)
        while True:  # phase 2: everything still open
            open_ = np.array([i for i in range(len(instances)) if i not in s.robot_of],
                             dtype=np.int64)
            if not _round(s, open_, False):
                break
        return s.result("auction")
