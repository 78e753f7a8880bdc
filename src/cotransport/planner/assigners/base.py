"""What every assigner is: Step 4 of the cycle (Sec. II-A) as a plugin.

"Step 4) Task assignment based on dynamic priority." The paper solves it as a 0-1
program with priority relaxation (Sec. III-C, `assignment.assign`); other methods from
the task-allocation literature take the same inputs and give the same kind of output, so
that they can be compared on the same runs. An assigner is a class that subclasses
`Assigner` and registers itself with `@register_assigner` (or is named by the entry point
group `cotransport.assigners`); the cycle knows assigners only through this interface:

- in: the cycle's task instances (their ability, priority level P and `required` flag),
  the free robots' ids, the weight matrix w_ij (eq. (1), `weights.weight_matrix`), each
  task's N_min, and the solver time limit;
- out: an `assignment.Assignment` (each robot at most one sensing and one acting
  instance, a sense+act instance on one robot for both, each instance at most once), the
  tasks whose N_min the assignment does not meet in `relaxed`, and a `status`; optionally
  `considered`, the pairs it looked at (the trace stores only their weights; None: all).

Every assigner is deterministic given its `rng` (the run's `assigner` stream), so that the
same seed gives the same trace.
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from cotransport.planner.assignment import Assignment, task_priorities
from cotransport.planner.instances import Ability, TaskInstance
from cotransport.planner.registry import Registry


class Assigner(ABC):
    """Base class of an assigner plugin. Subclasses set `name` (and `defaults`, their own
    parameters with their default values) and implement `assign`."""

    name: ClassVar[str]
    #: The assigner's own parameters and their defaults; a scenario's `assigner:` mapping
    #: may override them (type-checked against these).
    defaults: ClassVar[dict[str, Any]] = {}
    #: One line for `docs/assigners.md` and error messages.
    summary: ClassVar[str] = ""
    #: Whether the assigner draws on its random stream (a seed then changes a run).
    stochastic: ClassVar[bool] = False

    def __init__(self, params: Mapping[str, Any] | None = None,
                 rng: np.random.Generator | None = None) -> None:
        self.params: dict[str, Any] = {**self.defaults, **(params or {})}
        self.rng = rng if rng is not None else np.random.default_rng(0)

    @abstractmethod
    def assign(self, instances: Sequence[TaskInstance], robot_ids: Sequence[str],
               weights: np.ndarray, n_min: Mapping[str, int], *, time_limit: float = 1.0,
               priorities: Mapping[str, int] | None = None) -> Assignment:
        """Step 4 for one cycle; see the module docstring for the contract."""


#: The built-in assigners, one module each under cotransport.planner.assigners.
BUILTIN = ("paper", "greedy", "hungarian", "auction", "random")
DEFAULT = "paper"

ASSIGNERS: Registry[Assigner] = Registry(
    "assigner", "cotransport.planner.assigners", "cotransport.assigners", article="an")


def register_assigner(cls: type[Assigner]) -> type[Assigner]:
    """Class decorator: make an assigner available by its `name`. Duplicates are refused."""
    return ASSIGNERS.register(cls)


def registered_assigners() -> dict[str, type[Assigner]]:
    """Built-in assigners plus plugins (entry point group `cotransport.assigners`)."""
    return ASSIGNERS.load()


def check_assigner_params(name: str, params: Mapping[str, Any]) -> str | None:
    """None when `params` suit assigner `name`, else a one-line reason (unknown name, unknown
    key, wrong type). Used by the scenario schema so that a bad value is one line."""
    known = registered_assigners()
    if name not in known:
        return ASSIGNERS.unknown(name, known)
    defaults = known[name].defaults
    for key, value in params.items():
        if key not in defaults:
            options = ", ".join(sorted(defaults)) or "none"
            return f"assigner {name!r} has no parameter {key!r} (its parameters: {options})"
        want = defaults[key]
        ok = (isinstance(value, bool) if isinstance(want, bool)
              else isinstance(value, int | float) and not isinstance(value, bool)
              if isinstance(want, int | float) else isinstance(value, type(want)))
        if not ok:
            return (f"assigner {name!r} parameter {key!r} must be "
                    f"{type(want).__name__}, got {value!r}")
    return None


def make_assigner(name: str = DEFAULT, params: Mapping[str, Any] | None = None,
                  rng: np.random.Generator | None = None) -> Assigner:
    """The registered assigner `name` with `params`; ValueError on a bad name or parameter."""
    problem = check_assigner_params(name, params or {})
    if problem:
        raise ValueError(problem)
    return registered_assigners()[name](params, rng)


# --- helpers shared by the built-in heuristics -------------------------------------------


@dataclass
class Slots:
    """One cycle's problem as arrays, and the robots' sensing / acting slots as they fill.

    `level[i]` is the priority level P of instance i's task (1 highest); `kind[i]` is 0 for
    sense, 1 for act, 2 for sense+act.
    """

    instances: Sequence[TaskInstance]
    robot_ids: Sequence[str]
    w: np.ndarray
    n_min: Mapping[str, int]
    prio: dict[str, float]
    t0: float

    def __post_init__(self) -> None:
        n_i, n_r = len(self.instances), len(self.robot_ids)
        self.w = np.asarray(self.w, dtype=float).reshape(n_i, n_r)
        if len({i.id for i in self.instances}) != n_i or len(set(self.robot_ids)) != n_r:
            raise ValueError("instance ids and robot ids must be unique")
        if any(n < 0 for n in self.n_min.values()):
            raise ValueError(f"negative N_min in {dict(self.n_min)}")
        self.senses = np.array([i.ability.senses for i in self.instances], dtype=bool)
        self.acts = np.array([i.ability.acts for i in self.instances], dtype=bool)
        self.kind = np.array([2 if i.ability is Ability.BOTH else 0 if i.ability.senses
                              else 1 for i in self.instances], dtype=np.int64)
        self.required = np.array([i.required for i in self.instances], dtype=bool)
        self.level = np.array([self.prio[i.task] for i in self.instances], dtype=float)
        self.sense_free = np.ones(n_r, dtype=bool)
        self.act_free = np.ones(n_r, dtype=bool)
        self.robot_of: dict[int, int] = {}

    @classmethod
    def of(cls, instances: Sequence[TaskInstance], robot_ids: Sequence[str],
           weights: np.ndarray, n_min: Mapping[str, int],
           priorities: Mapping[str, int] | None = None) -> Slots:
        return cls(instances, robot_ids, weights, n_min,
                   task_priorities(instances, n_min, priorities), time.perf_counter())

    def fits(self, i: int, j: int) -> bool:
        """Instance i is unassigned, robot j has the slot(s) it takes free, and the pair is
        possible (w_ij = -inf: robot j cannot take instance i, e.g. a search part it
        cannot aim at)."""
        return (i not in self.robot_of and (not self.senses[i] or bool(self.sense_free[j]))
                and (not self.acts[i] or bool(self.act_free[j]))
                and bool(np.isfinite(self.w[i, j])))

    def take(self, i: int, j: int) -> bool:
        if not self.fits(i, j):
            return False
        self.robot_of[i] = j
        self.sense_free[j] &= not self.senses[i]
        self.act_free[j] &= not self.acts[i]
        return True

    def slots_free(self, i: int) -> np.ndarray:
        """(n_r,) bool: robot j has the slot(s) instance i would take free."""
        ok = np.ones(len(self.robot_ids), dtype=bool)
        if self.senses[i]:
            ok &= self.sense_free
        if self.acts[i]:
            ok &= self.act_free
        return ok

    def free_for(self, i: int) -> np.ndarray:
        """Indices of the robots whose slot(s) instance i would take are free and that can
        take it (a finite w_ij)."""
        return np.flatnonzero(self.slots_free(i) & np.isfinite(self.w[i]))

    def held(self, task: str) -> int:
        """Required instances of `task` assigned so far (what its N_min row counts)."""
        return sum(1 for i in self.robot_of
                   if self.required[i] and self.instances[i].task == task)

    def unmet(self) -> list[str]:
        """Tasks whose N_min is not met, lowest priority level first (as the paper relaxes)."""
        short = [k for k, n in self.n_min.items() if n > 0 and self.held(k) < n]
        return sorted(short, key=lambda k: (-self.prio[k], k))

    def result(self, status: str = "heuristic") -> Assignment:
        """The `Assignment`: `relaxed` = the tasks whose N_min is unmet."""
        if not self.instances or not self.robot_ids:
            status = "empty"
        sense: dict[str, str] = {}
        act: dict[str, str] = {}
        out: dict[str, str] = {}
        for i, j in sorted(self.robot_of.items()):
            rid, iid = self.robot_ids[j], self.instances[i].id
            out[iid] = rid
            if self.senses[i]:
                sense[rid] = iid
            if self.acts[i]:
                act[rid] = iid
        objective = float(sum(self.w[i, j] for i, j in self.robot_of.items()))
        return Assignment(sense, act, out, objective, tuple(self.unmet()), status,
                          time.perf_counter() - self.t0)
