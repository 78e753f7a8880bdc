"""The architecture's promises: a physics-free planning core, determinism, the loop."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from cotransport import Simulation, load_scenario
from cotransport.trace import without_wall_clock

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
        assert set(rec["wall"]) == {"planning_time_s", "solver_time_s"}
        assert "time_s" not in rec["solver"] and "planning_time_s" not in rec
    kept = [without_wall_clock(x) for x in lines]
    text = "\n".join(json.dumps(x, separators=(",", ":"), allow_nan=False) for x in kept)
    return text.encode(), kept


def test_same_seed_same_trace_byte_for_byte(tmp_path: Path) -> None:
    """Issue 7, item 6: with noise on (so the seed matters), two runs with one seed agree
    byte for byte once the wall-clock fields are removed; another seed does not."""
    a, parsed = _stripped_trace(tmp_path / "a.jsonl", 5)
    b, _ = _stripped_trace(tmp_path / "b.jsonl", 5)
    assert len(parsed) > 5
    assert all("wall" not in x and "wall" not in x.get("header", {}) for x in parsed)
    assert a == b
    c, _ = _stripped_trace(tmp_path / "c.jsonl", 6)
    assert c != a


def test_step_returns_the_record_and_run_ends(tmp_path: Path) -> None:
    sim = Simulation(load_scenario(SMALL))
    rec = sim.step()
    assert rec["cycle"] == 0 and rec["t"] == 0.0
    assert {"object", "robots", "instances", "weights", "n_min", "relaxed", "objective",
            "solver", "wall", "known_obstacles", "events"} <= rec.keys()
    assert set(rec["wall"]) == {"planning_time_s", "solver_time_s"}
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
