"""Planning time of two versions of the code, interleaved on the same machine.

    python benchmarks/bench_ab.py [--base REF] [--reps N] [scenario:cycles ...]

Runs each scenario (default: sim1, sim2, sim3 to their end and 40 cycles of warehouse-32)
with the code of git ref `--base` (its `src/`, in a temporary worktree) and with the
working tree, alternating which goes first, `--reps` times each, every run in its own
interpreter. Prints per scenario and version the planning step's (Steps 1-6) median CPU
and wall time per cycle and its total CPU time, each the median over the repetitions.
Interleaving makes the two versions share whatever else the machine is doing, so the
difference is what the code changed, not the load; figures are printed, never asserted.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from machine import machine

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = ["sim1:400", "sim2:400", "sim3:400", "warehouse-32:40"]

#: One run, in a fresh interpreter whose PYTHONPATH picks the version.
_ONE = """
import json, statistics, sys, time
from cotransport import Simulation, load_scenario
sim = Simulation(load_scenario(sys.argv[1]))
plan = sim.planner.cycle
walls, cpus = [], []
def timed(*a, **k):
    t0, c0 = time.perf_counter(), time.process_time()
    out = plan(*a, **k)
    walls.append(time.perf_counter() - t0)
    cpus.append(time.process_time() - c0)
    return out
sim.planner.cycle = timed
n = 0
while not sim.done and n < int(sys.argv[2]):
    sim.step()
    n += 1
print(json.dumps({"cycles": n, "status": sim.status, "cpu_med": statistics.median(cpus),
                  "wall_med": statistics.median(walls), "cpu_sum": sum(cpus)}))
"""


def _run(src: Path, scenario: str, cycles: int) -> dict[str, float]:
    env = dict(os.environ, PYTHONPATH=str(src))
    out = subprocess.run([sys.executable, "-c", _ONE, scenario, str(cycles)], env=env,
                         capture_output=True, text=True, cwd=ROOT, check=False)
    if out.returncode:
        raise SystemExit(f"bench_ab: {scenario} with {src} failed: {out.stderr[-800:]}")
    result: dict[str, float] = json.loads(out.stdout.strip().splitlines()[-1])
    return result


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("cases", nargs="*", default=DEFAULT, help="scenario:cycles")
    ap.add_argument("--base", default="a8ac692", help="git ref to compare against")
    ap.add_argument("--reps", type=int, default=3)
    args = ap.parse_args(argv)
    print(f"machine: {machine()}")
    with tempfile.TemporaryDirectory(prefix="bench-ab-") as tmp:
        wt = Path(tmp) / "base"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(wt),
                        args.base], check=True, capture_output=True)
        try:
            versions = {args.base: wt / "src", "working tree": ROOT / "src"}
            rows: dict[tuple[str, str], list[dict[str, float]]] = {}
            for case in args.cases:
                scenario, _, cap = case.partition(":")
                for rep in range(args.reps):
                    order = list(versions.items())
                    for name, src in order if rep % 2 == 0 else order[::-1]:
                        rows.setdefault((scenario, name), []).append(
                            _run(src, scenario, int(cap or 10_000)))
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(wt)],
                           check=False, capture_output=True)
    print(f"{'scenario':14s} {'version':14s} {'cycles':>6s} {'plan CPU median':>16s} "
          f"{'plan wall median':>17s} {'plan CPU total':>15s}")
    for (scenario, name), runs in rows.items():
        def med(key: str, runs: list[dict[str, float]] = runs) -> float:
            return statistics.median(r[key] for r in runs)
        print(f"{scenario:14s} {name:14s} {int(runs[0]['cycles']):6d} "
              f"{med('cpu_med') * 1e3:13.1f} ms {med('wall_med') * 1e3:14.1f} ms "
              f"{med('cpu_sum'):13.2f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
