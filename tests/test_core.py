"""The architecture's promises: a physics-free planning core, determinism, the loop."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from cotransport import Simulation, load_scenario
from cotransport.trace import without_wall_clock

SMALL = Path(__file__).parent / "data" / "small.yaml"


#: A cycle record's wall-clock fields: the planning time, the solver's, and the planning
#: time's parts (docs/trace.md).
WALL_KEYS = {"planning_time_s", "solver_time_s", "integration_s", "templates_s", "weights_s",
             "assignment_s", "motion_s"}

def test_planning_core_imports_neither_physics_nor_plotting() -> None:
    code = (
        "import sys\n"
        "import cotransport.planner.core, cotransport.planner.tasks.base\n"
        "cotransport.planner.tasks.base.registered_tasks()\n"
        "bad = sorted({m.split('.')[0] for m in sys.modules} & {'pymunk', 'matplotlib'})\n"
        "print(','.join(bad))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == ""


NOISY = {"sensor.position_noise": 0.05, "odometry.drift": 0.02}


def _stripped_trace(path: Path, seed: int) -> tuple[bytes, list[dict]]:
    """Run 12 cycles of the noisy small scenario; return its trace without the wall-clock
    fields, re-serialised (bytes) and parsed."""
    sim = Simulation(load_scenario(SMALL, seed=seed, overrides=NOISY), trace_path=path)
    for _ in range(12):
        if sim.done:
            break
        sim.step()
    sim.finish()
    lines = [json.loads(x) for x in path.read_text().splitlines()]
    # The wall-clock fields are there, and only under "wall".
    assert set(lines[0]["header"]["wall"]) == {"started"}
    for rec in lines[1:-1]:
        assert set(rec["wall"]) == WALL_KEYS
        assert "time_s" not in rec["solver"] and "planning_time_s" not in rec
    kept = [without_wall_clock(x) for x in lines]
    text = "\n".join(json.dumps(x, separators=(",", ":"), allow_nan=False) for x in kept)
    return text.encode(), kept


def test_same_seed_same_trace_byte_for_byte(tmp_path: Path) -> None:
    """With noise on (so the seed matters), two runs with one seed agree
    byte for byte once the wall-clock fields are removed; another seed does not."""
    a, parsed = _stripped_trace(tmp_path / "a.jsonl", 5)
    b, _ = _stripped_trace(tmp_path / "b.jsonl", 5)
    assert len(parsed) > 5
    assert all("wall" not in x and "wall" not in x.get("header", {}) for x in parsed)
    assert a == b
    c, _ = _stripped_trace(tmp_path / "c.jsonl", 6)
    assert c != a


def test_step_returns_the_record_and_run_ends(tmp_path: Path) -> None:
    sim = Simulation(load_scenario(SMALL), keep_records=True)
    record = sim.step()
    assert record.cycle == 0 and record.t == 0.0
    rec = record.to_dict()  # the trace line
    assert {"objects", "robots", "instances", "weights", "n_min", "relaxed", "objective",
            "solver", "wall", "known_obstacles", "events", "faults", "truth"} <= rec.keys()
    assert set(rec["wall"]) == WALL_KEYS
    assert record.wall is not None
    parts = sum(rec["wall"][k] for k in WALL_KEYS - {"planning_time_s", "solver_time_s"})
    assert parts == pytest.approx(record.wall.planning_time_s, abs=1e-4)
    assert record.objects[0].status in {"move", "stop_unsearched", "stop_waiting",
                                        "stop_displacing", "reached"}
    free = {r.id for r in record.robots if r.free}
    weights = record.weights or {}
    assert set(weights) <= {i.id for i in record.instances}
    assert all(set(row) <= free for row in weights.values())  # sparse (format 4)
    for inst in record.instances:  # the chosen pairs are always there
        if inst.assigned in free:
            assert inst.assigned in weights[inst.id]
    result = sim.run()
    assert result.status == "reached"  # small.yaml: a 2 m trip, nothing on the path
    assert result.trace.records[-1].cycle == len(result.trace.records) - 1
    assert result.summary["cycles"] == len(result.trace.records)


def test_a_robot_that_does_not_report_is_not_assigned() -> None:
    """Sec. II-A: a robot whose communication fails is regarded as not existing."""
    sim = Simulation(load_scenario(SMALL))
    sim.step()
    reports = {rid: d.report() for rid, d in sim.fleet.drivers.items()}
    del reports["r2"]
    plan = sim.planner.cycle(reports, sim.t)
    assert "r2" not in plan.commands
    assert all(set(w) == {"r1"} for w in (plan.record.weights or {}).values())
    assert not any(i.assigned == "r2" for i in plan.record.instances)


def test_records_are_streamed_to_the_trace_and_kept_only_when_asked(tmp_path: Path) -> None:
    """A run holds no records unless asked; what it streams to the trace (plain
    or compressed) is what a run keeping its records holds, and the summary the same."""
    scenario = load_scenario(SMALL, seed=5, overrides=NOISY)
    kept = Simulation(scenario, keep_records=True).run()
    plain = Simulation(scenario, trace_path=tmp_path / "trace.jsonl")
    plain.step()
    with pytest.raises(RuntimeError, match="keep_records=True"):
        _ = plain.records  # a streaming run has no records to give
    assert plain.last_record is not None and plain.last_record.cycle == 0
    plain_result = plain.run()
    assert plain._kept is None and plain._pending is None  # nothing held after the run
    packed = Simulation(scenario, trace_path=tmp_path / "trace.jsonl.gz").run()

    def strip(trace: Any) -> list[dict]:
        return [without_wall_clock(r) for r in trace.records]

    want = strip(kept.trace)
    assert len(want) > 5 and kept.trace.path is None
    for result in (plain_result, packed):
        assert result.trace.path is not None  # read back from the file, on first use
        assert strip(result.trace) == want and result.trace.end == kept.trace.end
        assert result.trace.warnings == []
        for key in ("status", "time_s", "cycles", "object_path_m"):
            assert result.summary[key] == kept.summary[key]
        metrics = {k: v for k, v in result.summary["metrics"].items() if "time" not in k}
        assert metrics == {k: v for k, v in kept.summary["metrics"].items() if "time" not in k}
    assert (tmp_path / "trace.jsonl.gz").stat().st_size < \
        (tmp_path / "trace.jsonl").stat().st_size / 4
    nothing = Simulation(scenario)
    nothing.step()
    result = nothing.finish()
    with pytest.raises(RuntimeError, match="keep_records=True or trace_path"):
        _ = result.trace  # a run that kept nothing and wrote nothing has no trace


def test_sparse_weights_keep_the_considered_finite_pairs_in_order() -> None:
    from cotransport.planner.instances import Ability, TaskInstance
    from cotransport.planner.recording import sparse_weights

    insts = [TaskInstance(f"i{k}", "search", Ability.SENSE, 1, False, (0.0, 0.0))
             for k in range(3)]
    w = np.array([[1.23456, -2.0, 3.0], [np.inf, np.nan, -np.inf], [4.0, 5.0, 6.0]])
    assert sparse_weights(insts, ["a", "b", "c"], w, None) == {
        "i0": {"a": 1.235, "b": -2.0, "c": 3.0}, "i2": {"a": 4.0, "b": 5.0, "c": 6.0}}
    mask = np.array([[False, True, True], [True, True, True], [False, False, False]])
    out = sparse_weights(insts, ["a", "b", "c"], w, mask)
    assert out == {"i0": {"b": -2.0, "c": 3.0}}
    assert list(out["i0"]) == ["b", "c"]
    assert sparse_weights([], [], np.zeros((0, 0)), None) == {}
