"""The paper's stories, reproduced: Sec. V-B (Simulations 1-3) and Sec. VI-B (the experiment).

Each scenario of scenarios/ runs once per module (in-process, a few seconds each) and its
story is checked from the trace only, by the functions of tests/helpers/stories.py; the paper's
figures and our tolerances are `stories.PAPER`. A failing test prints every part of the
story that did not happen.

The seed test (`-m slow`) reruns the four scenarios with seeds 1-5. Seeds drive only the
noise streams (sensing and odometry); Simulations 1-3 have no noise (sensor.position_noise
and odometry.drift are 0 in configs/paper.yaml), so their five runs are the same run, and
the test says exactly that: the stories do not hang on a seed. The experiment has noise,
and there the seed changes the run.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from cotransport import RunResult, Simulation, load_scenario
from cotransport.record import CycleRecord, InstanceEntry, ObjectEntry
from tests.helpers import stories

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
SEEDS = (1, 2, 3, 4, 5)

_cache: dict[tuple[str, int], RunResult] = {}


def run(name: str, seed: int | None = None) -> RunResult:
    """One run of scenarios/<name>.yaml (with its own seed when `seed` is None), cached."""
    scenario = load_scenario(SCENARIOS / f"{name}.yaml", seed=seed)
    key = (name, scenario.seed)
    if key not in _cache:
        _cache[key] = Simulation(scenario, keep_records=True).run()
    return _cache[key]


@pytest.fixture(scope="module")
def runs() -> Callable[[str], RunResult]:
    """Each scenario once per module, with the seed in its file."""
    yield lambda name: run(name)
    _cache.clear()


def _explain(name: str, failures: list[str]) -> str:
    return f"{name}: the paper's story did not happen:\n  - " + "\n  - ".join(failures)


def test_sim1_four_robots_two_leave_to_displace(runs: Callable[[str], RunResult]) -> None:
    failures = stories.check_sim1(runs("sim1").trace)
    assert not failures, _explain("sim1", failures)


def test_sim2_two_robots_both_leave_and_one_waits(runs: Callable[[str], RunResult]) -> None:
    sim1 = runs("sim1").trace.end
    failures = stories.check_sim2(runs("sim2").trace, sim1_time_s=sim1["time_s"])
    assert not failures, _explain("sim2", failures)


def test_sim3_path_bends_around_the_unremovable_object(
        runs: Callable[[str], RunResult]) -> None:
    failures = stories.check_sim3(runs("sim3").trace)
    assert not failures, _explain("sim3", failures)


def test_experiment_one_displaces_one_searches(runs: Callable[[str], RunResult]) -> None:
    failures = stories.check_experiment(runs("experiment").trace)
    assert not failures, _explain("experiment", failures)


def test_experiment_landmark_correction(runs: Callable[[str], RunResult]) -> None:
    failures = stories.check_landmark(runs("experiment").trace)
    assert not failures, _explain("experiment (landmark)", failures)


def test_planning_step_fits_in_the_cycle(runs: Callable[[str], RunResult]) -> None:
    """Sec. V-B, VI-B: one planning step (0.11 s with four robots, 0.07 s with two, 0.03 s
    in the experiment, on a SPARCstation20) is real time: well inside the 3 s cycle.
    benchmarks/reproduction.py reports the numbers."""
    for name in ("sim1", "sim2", "sim3", "experiment"):
        timing = runs(name).summary["planning_time_s"]
        cycle = runs(name).trace.cycle_s
        assert timing["max"] < cycle, f"{name}: a planning step took {timing['max']} s"


@pytest.mark.slow
@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("name", ["sim1", "sim2", "sim3", "experiment"])
def test_stories_hold_for_other_seeds(name: str, seed: int) -> None:
    # Simulations 1-3 are noise-free: the seed changes nothing and these runs repeat the
    # seed-1 run exactly (nothing else is varied, on purpose). The experiment's noise does
    # depend on the seed.
    trace = run(name, seed).trace
    if name == "sim1":
        failures = stories.check_sim1(trace)
    elif name == "sim2":
        failures = stories.check_sim2(trace, sim1_time_s=run("sim1", seed).trace.end["time_s"])
    elif name == "sim3":
        failures = stories.check_sim3(trace)
    else:
        failures = stories.check_experiment(trace)
    assert not failures, _explain(f"{name}, seed {seed}", failures)


def test_searched_first_fails_when_a_displacer_leaves_a_part_it_could_take() -> None:
    """The check of "they are first assigned the task instances to search around" can fail:
    a robot sent to displace while a required search part it could take (its weight is in
    the trace) is left unassigned."""
    def rec(search_assigned: str | None, weights: dict) -> CycleRecord:
        def inst(iid: str, task: str, assigned: str | None) -> InstanceEntry:
            return InstanceEntry(iid, task, "sense", 1, True, [0.0, 0.0], assigned)
        return CycleRecord(cycle=13, t=39.0, objects=[ObjectEntry("o1", [0.0, 0.0, 0.0],
                                                                  "stop_unsearched")],
                           weights=weights, instances=[inst("s1-0", "search", search_assigned),
                                                       inst("d-ob1", "displace", "r3")])
    assert stories._searched_first([rec("r1", {"s1-0": {"r1": 5.0, "r3": 4.0}})]) == []
    # r3 cannot aim at the part (no weight): displacing it is no breach of priority.
    assert stories._searched_first([rec(None, {"s1-0": {"r1": 5.0}})]) == []
    failed = stories._searched_first([rec(None, {"s1-0": {"r1": 5.0, "r3": 4.0}})])
    assert failed and "r3 was sent to displace (d-ob1) while required search s1-0" in failed[0]
    assert stories._searched_first([]) != []  # no competition at all: not shown
