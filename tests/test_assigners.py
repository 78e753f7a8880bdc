"""Assigners are plugins: every built-in one gives a feasible assignment, the
registry and the scenario's `assigner:` key select them, and `paper` is `assign` itself."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cotransport import Simulation, load_scenario
from cotransport.errors import ScenarioError
from cotransport.planner.assigners import (
    BUILTIN,
    Assigner,
    make_assigner,
    register_assigner,
    registered_assigners,
)
from cotransport.planner.assignment import Assignment, assign
from cotransport.planner.instances import Ability, TaskInstance
from cotransport.randomness import random_sources
from tests.test_assignment import build, check_feasible, inst, pi, small_problems

SMALL = Path(__file__).parent / "data" / "small.yaml"
S, A, B = Ability.SENSE, Ability.ACT, Ability.BOTH


def check_contract(res: Assignment, insts: Sequence[TaskInstance], ids: Sequence[str],
                   w: np.ndarray, n_min: Mapping[str, int]) -> None:
    """Capacity, each instance once, relaxed naming exactly the tasks short of N_min, PI."""
    check_feasible(res, insts, ids, n_min)
    by_id = {i.id: i for i in insts}
    short = {k for k, n in n_min.items() if n > 0 and sum(
        1 for iid in res.robot_of if by_id[iid].task == k and by_id[iid].required) < n}
    if res.status != "optimal" and not res.status.startswith("fallback"):
        assert set(res.relaxed) == short
    assert math.isclose(res.objective, pi(res, insts, ids, w), rel_tol=1e-9, abs_tol=1e-9)


@pytest.mark.parametrize("name", BUILTIN)
@settings(max_examples=120, deadline=None)
@given(problem=small_problems(), seed=st.integers(0, 2**16))
def test_every_assigner_is_feasible_on_random_problems(name: str, problem: tuple,
                                                       seed: int) -> None:
    n_r, abilities, tasks, required, w, n_min, prio = problem
    insts, ids = build(n_r, abilities, tasks, required, prio)
    a = make_assigner(name, rng=np.random.default_rng(seed))
    res = a.assign(insts, ids, w, n_min, priorities=prio)
    check_contract(res, insts, ids, w, n_min)
    best = assign(insts, ids, w, n_min, priorities=prio)
    # The exact program keeps the longest run of levels, from P = 1 down, whose N_min rows
    # can all be met: no assigner meets more levels in a row...
    levels = sorted({prio[k] for k, n in n_min.items() if n > 0})

    def met(relaxed: Sequence[str]) -> int:
        short = {prio[k] for k in relaxed}
        return next((m for m, p in enumerate(levels) if p in short), len(levels))

    assert met(res.relaxed) <= met(best.relaxed)
    # ...and one meeting every row the program kept is feasible for it: no better PI.
    if set(res.relaxed) <= set(best.relaxed):
        assert res.objective <= best.objective + 1e-6


@pytest.mark.parametrize("name", BUILTIN)
@settings(max_examples=60, deadline=None)
@given(problem=small_problems(), seed=st.integers(0, 2**16), cut=st.integers(0, 2**16))
def test_no_assigner_takes_an_impossible_pair(name: str, problem: tuple, seed: int,
                                              cut: int) -> None:
    """w_ij = -inf (a search part robot j cannot aim at) is never assigned, and the
    objective stays finite (the trace is JSON)."""
    n_r, abilities, tasks, required, w, n_min, prio = problem
    insts, ids = build(n_r, abilities, tasks, required, prio)
    w = np.array(w, dtype=float).reshape(len(insts), n_r)
    w[np.random.default_rng(cut).random(w.shape) < 0.3] = -np.inf
    res = make_assigner(name, rng=np.random.default_rng(seed)).assign(
        insts, ids, w, n_min, priorities=prio)
    row = {i.id: k for k, i in enumerate(insts)}
    for iid, rid in res.robot_of.items():
        assert np.isfinite(w[row[iid], ids.index(rid)]), (iid, rid)
    assert math.isfinite(res.objective)


def test_paper_is_the_exact_program() -> None:
    insts = [inst("s1", "search", S), inst("s2", "search", S, False),
             inst("d1", "displace", B), inst("h1", "handle", A), inst("h2", "handle", A)]
    w = np.arange(15, dtype=float).reshape(5, 3) - 4.0
    n_min = {"search": 1, "displace": 1, "handle": 2}
    ids = ["r1", "r2", "r3"]
    got = make_assigner("paper").assign(insts, ids, w, n_min)
    want = assign(insts, ids, w, n_min)
    assert (got.robot_of, got.relaxed, got.status) == (want.robot_of, want.relaxed, want.status)


def test_hungarian_levels_serve_required_instances_before_optional_ones() -> None:
    # Search's optional look-ahead instance outweighs displacing on r1, but displace's
    # required instance (level 2) is matched in stage 1, before any optional one.
    insts = [inst("s-opt", "search", S, False), inst("d", "displace", B, True),
             inst("h", "handle", A, True)]
    w = np.array([[50.0, 1.0], [5.0, 4.0], [3.0, 3.0]])
    res = make_assigner("hungarian").assign(insts, ["r1", "r2"], w,
                                            {"displace": 1, "handle": 1})
    assert res.relaxed == ()
    assert res.robot_of["d"] == "r1" and res.robot_of["h"] == "r2"
    assert res.robot_of["s-opt"] == "r2"  # r2's sensing slot is still free


def test_greedy_takes_a_high_level_first_even_when_a_lower_n_min_suffers() -> None:
    # One robot: search (P=1) takes its sensing slot, so displacing (sense+act) cannot be
    # placed; the exact program relaxes the lower level too, greedy says so as well.
    insts = [inst("s", "search", S, True), inst("d", "displace", B, True)]
    w = np.array([[1.0], [9.0]])
    res = make_assigner("greedy").assign(insts, ["r"], w, {"search": 1, "displace": 1})
    assert res.robot_of == {"s": "r"} and res.relaxed == ("displace",)


def test_auction_serves_n_min_then_opens_the_market() -> None:
    # Phase 1: handle's N_min (1) takes the best bid, r1 at 6; phase 2: the second handle
    # instance (beyond N_min) goes to r2 only when its bid is positive.
    insts = [inst("h1", "handle", A), inst("h2", "handle", A)]
    w = np.array([[6.0, 2.0], [5.0, -1.0]])
    res = make_assigner("auction").assign(insts, ["r1", "r2"], w, {"handle": 1})
    assert res.robot_of == {"h1": "r1"}  # h2's only open bidder bids -1: no bid
    w2 = np.array([[6.0, 2.0], [5.0, 1.0]])
    res2 = make_assigner("auction").assign(insts, ["r1", "r2"], w2, {"handle": 1})
    assert res2.robot_of == {"h1": "r1", "h2": "r2"}


def test_random_depends_on_its_stream_and_only_on_it() -> None:
    insts = [inst(f"s{k}", "search", S, False) for k in range(6)]
    w = np.ones((6, 6))
    ids = [f"r{j}" for j in range(6)]
    draws = {tuple(sorted(make_assigner("random", rng=np.random.default_rng(s))
                          .assign(insts, ids, w, {}).robot_of.items())) for s in range(8)}
    again = make_assigner("random", rng=np.random.default_rng(3)).assign(insts, ids, w, {})
    same = make_assigner("random", rng=np.random.default_rng(3)).assign(insts, ids, w, {})
    assert len(draws) > 1 and again.robot_of == same.robot_of


def test_unknown_names_and_parameters_are_one_line_errors(tmp_path: Path) -> None:
    for text, key, msg in [
        ("assigner: greedyy\n", "assigner", "did you mean greedy?"),
        ("assigner: {name: greedyy}\n", "assigner.name", "did you mean greedy?"),
        ("assigner: {name: random, p_optinal: 0.5}\n", "assigner.p_optinal",
         "no parameter 'p_optinal'"),
        ("assigner: {name: random, p_optional: yes}\n", "assigner.p_optional", "must be float"),
        ("assigner: {p_optional: 0.5}\n", "assigner.name", "required"),
        ("assigner: [paper]\n", "assigner", "must be a name"),
    ]:
        path = tmp_path / "bad.yaml"
        path.write_text(SMALL.read_text() + text)
        with pytest.raises(ScenarioError) as err:
            load_scenario(path)
        assert err.value.key == key and msg in err.value.message, (text, str(err.value))
    with pytest.raises(ScenarioError) as err:
        load_scenario(SMALL, assigner="hungarain")
    assert str(err.value).startswith("command line: --assigner: unknown assigner")


@register_assigner
class Lazy(Assigner):
    """A plugin: nobody is assigned anything (every N_min relaxed)."""

    name = "lazy"
    defaults: ClassVar[dict[str, Any]] = {"note": "x"}

    def assign(self, instances: Sequence[TaskInstance], robot_ids: Sequence[str],
               weights: np.ndarray, n_min: Mapping[str, int], *, time_limit: float = 1.0,
               priorities: Mapping[str, int] | None = None) -> Assignment:
        relaxed = tuple(k for k, n in n_min.items() if n > 0)
        return Assignment({}, {}, {}, 0.0, relaxed, "lazy", 0.0)


def test_a_plugin_assigner_runs_in_the_unchanged_cycle_and_the_trace_names_it(
        tmp_path: Path) -> None:
    assert "lazy" in registered_assigners()
    path = tmp_path / "lazy.yaml"
    path.write_text(SMALL.read_text() + "assigner: {name: lazy, note: y}\n")
    sc = load_scenario(path)
    assert (sc.assigner, dict(sc.assigner_params)) == ("lazy", {"note": "y"})
    sim = Simulation(sc)
    records = [sim.step() for _ in range(3)]
    assert all(r.solver is not None and r.solver.status == "lazy" and not any(
        i.assigned for i in r.instances) for r in records)
    assert sim.header["assigner"] == {"name": "lazy", "params": {"note": "y"}}
    assert sim.header["scenario"]["assigner"] == {"name": "lazy", "note": "y"}
    assert sim.summary()["assigner"] == "lazy"


def test_the_assigner_changes_the_run_and_the_seed_changes_only_random_ones() -> None:
    def first_cycles(name: str, seed: int) -> list[Any]:
        sim = Simulation(load_scenario(SMALL, assigner=name, seed=seed))
        return [sorted((i.id, i.assigned) for i in sim.step().instances)
                for _ in range(6)]

    assert first_cycles("paper", 1) == first_cycles("paper", 2)
    assert first_cycles("random", 1) != first_cycles("random", 2)
    assert random_sources(load_scenario(SMALL)) == []
    assert random_sources(load_scenario(SMALL, assigner="random")) == ["assigner random"]
    assert random_sources(load_scenario(SMALL, overrides={"odometry.drift": 0.02})) \
        == ["odometry.drift"]


def test_the_planning_core_and_its_assigners_import_no_engine() -> None:
    import subprocess
    import sys

    code = ("import sys; from cotransport.planner.core import Planner; "
            "from cotransport.planner.assigners import registered_assigners; "
            "registered_assigners(); "
            "print(sorted({m.split('.')[0] for m in sys.modules} & "
            "{'dask', 'distributed', 'pandas', 'pyarrow', 'pymunk', 'matplotlib'}))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]"
