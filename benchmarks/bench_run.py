"""Whole-run speed: real-time factor and planning time per scenario, headless.

    python benchmarks/bench_run.py [scenario.yaml ...]

Prints, for each scenario (default: the committed scenarios of at most `DEFAULT_ROBOTS`
robots, each run to its end; the warehouses are `bench_scale.py`'s: warehouse-1000 to its
end would take hours), the simulated time, the wall time
of the run, the real-time factor (simulated seconds per wall second), the planning step's
(Steps 1-6) median and maximum, and where the wall time goes (planning vs physics and
sensing). Figures are printed, never asserted; record them with the machine in
docs/performance.md.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

from cotransport import Simulation, load_scenario
from cotransport.record import CycleRecord
from machine import machine

ROOT = Path(__file__).resolve().parents[1]
#: The default run leaves out committed scenarios with more robots than this.
DEFAULT_ROBOTS = 16


def bench(path: Path) -> dict[str, float | str]:
    sim = Simulation(load_scenario(path))
    advance = sim.fleet.advance
    fleet_time = 0.0

    def timed_advance(duration: float) -> None:
        nonlocal fleet_time
        t0 = time.perf_counter()
        advance(duration)
        fleet_time += time.perf_counter() - t0

    sim.fleet.advance = timed_advance  # type: ignore[method-assign]
    plan: list[float] = []
    solve: list[float] = []

    def on_cycle(record: CycleRecord) -> None:  # the run keeps no records itself
        assert record.wall is not None and record.wall.solver_time_s is not None
        plan.append(record.wall.planning_time_s)
        solve.append(record.wall.solver_time_s)

    t0 = time.perf_counter()
    result = sim.run(on_cycle=on_cycle)
    wall = time.perf_counter() - t0
    return {
        "scenario": path.stem,
        "status": result.status,
        "sim_s": result.summary["time_s"],
        "wall_s": wall,
        "rtf": result.summary["time_s"] / wall if wall else float("inf"),
        "plan_med_ms": 1e3 * statistics.median(plan),
        "plan_max_ms": 1e3 * max(plan),
        "solve_med_ms": 1e3 * statistics.median(solve),
        "fleet_share": fleet_time / wall,
        "robots": len(sim.scenario.robots),
    }


def main(argv: list[str]) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenarios", nargs="*", type=Path,
                    help=f"scenario files (default: scenarios/*.yaml of at most "
                         f"{DEFAULT_ROBOTS} robots)")
    args = ap.parse_args(argv)
    paths = args.scenarios or [p for p in sorted((ROOT / "scenarios").glob("*.yaml"))
                               if len(load_scenario(p).robots) <= DEFAULT_ROBOTS]
    print(f"machine: {machine()}")
    head = (f"{'scenario':<11} {'robots':>6} {'status':>9} {'sim s':>7} {'wall s':>7} "
            f"{'RTF':>6} {'plan med ms':>11} {'plan max ms':>11} {'solve med ms':>12} "
            f"{'physics+sensing':>15}")
    print(head)
    print("-" * len(head))
    for p in paths:
        r = bench(p)
        print(f"{r['scenario']:<11} {r['robots']:>6} {r['status']:>9} {r['sim_s']:>7.0f} "
              f"{r['wall_s']:>7.2f} {r['rtf']:>6.0f} {r['plan_med_ms']:>11.1f} "
              f"{r['plan_max_ms']:>11.1f} {r['solve_med_ms']:>12.2f} "
              f"{100 * r['fleet_share']:>14.0f}%")


if __name__ == "__main__":
    main(sys.argv[1:])
