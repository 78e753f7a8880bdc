"""The architecture's promises: a physics-free planning core, determinism, the loop."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from cotransport import Simulation, load_scenario

SMALL = Path(__file__).parent / "data" / "small.yaml"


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


def test_same_seed_same_trace(tmp_path: Path) -> None:
    def trace(name: str) -> list[dict]:
        sim = Simulation(load_scenario(SMALL), trace_path=tmp_path / name)
        for _ in range(12):
            if sim.done:
                break
            sim.step()
        sim.finish()
        lines = (tmp_path / name).read_text().splitlines()
        out = [json.loads(x) for x in lines]
        for rec in out:
            rec.pop("planning_time_s", None)  # wall time, the only thing allowed to differ
            if "solver" in rec:
                rec["solver"].pop("time_s", None)
            if "header" in rec:
                rec["header"].pop("started", None)
        return out

    a, b = trace("a.jsonl"), trace("b.jsonl")
    assert len(a) > 5
    assert a == b


def test_step_returns_the_record_and_run_ends(tmp_path: Path) -> None:
    sim = Simulation(load_scenario(SMALL))
    rec = sim.step()
    assert rec["cycle"] == 0 and rec["t"] == 0.0
    assert {"object", "robots", "instances", "weights", "n_min", "relaxed", "objective",
            "solver", "planning_time_s", "known_obstacles", "events"} <= rec.keys()
    assert rec["object"]["status"] in {"move", "stop_unsearched", "stop_waiting",
                                       "stop_displacing", "reached"}
    for inst in rec["instances"]:
        assert set(rec["weights"][inst["id"]]) == {r["id"] for r in rec["robots"] if r["free"]}
    result = sim.run()
    assert result.status in {"reached", "timeout", "deadlock"}
    assert result.trace.records[-1]["cycle"] == len(result.trace.records) - 1
    assert result.summary["cycles"] == len(result.trace.records)


def test_a_robot_that_does_not_report_is_not_assigned() -> None:
    """Sec. II-A: a robot whose communication fails is regarded as not existing."""
    sim = Simulation(load_scenario(SMALL))
    sim.step()
    reports = {rid: d.report() for rid, d in sim.fleet.drivers.items()}
    del reports["r2"]
    plan = sim.planner.cycle(reports, sim.t)
    assert "r2" not in plan.commands
    assert all(set(w) == {"r1"} for w in plan.record["weights"].values())
    assert not any(i["assigned"] == "r2" for i in plan.record["instances"])
