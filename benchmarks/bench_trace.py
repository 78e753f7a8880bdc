"""Trace size and memory: bytes per cycle and peak memory, before and after streaming.

    python benchmarks/bench_trace.py [--cycles 8] [--robots 64] [--seed 3]

Runs sim1 to its end and a generated world of `--robots` robots (`cotransport generate`'s
generator: boxes and walls in proportion, no noise) for `--cycles` cycles, each in three
ways, each in a fresh process (so that its peak memory is its own):

- **before**: the trace before records were streamed: every record kept in memory, the weights of
  every instance-robot pair in the trace (`Assignment.considered` ignored), plain JSONL;
- **streamed**: records streamed to the trace and let go, weights sparse (only the pairs
  the assignment considered, trace format 4), plain `trace.jsonl`;
- **streamed+gz**: the same, written as `trace.jsonl.gz`.

Printed per run: cycles, trace bytes per cycle (the file's size over its cycles) and of
them the weights' share (as JSON, uncompressed), peak memory (`ru_maxrss`, the whole
process: Python, numpy, shapely, pymunk; the planning's transients dominate it), and the
records the simulation still holds at the end of the run, measured with tracemalloc as
the Python objects of a JSON round trip of them (what they cost in memory, a few times
their JSON size): all of them before, the last one after (`sim.last_record`).
Figures are printed, never asserted; record them with the machine in docs/performance.md
and docs/trace.md.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path
from typing import Any
from unittest import mock

from machine import machine

ROOT = Path(__file__).resolve().parents[1]
MODES = ("before", "streamed", "streamed+gz")


def _held_mb(records: list[Any]) -> float:
    """The Python memory of `records` (`CycleRecord`s): traced while a JSON round trip
    rebuilds them as dicts."""
    text = json.dumps([r.to_dict() for r in records])
    tracemalloc.start()
    copy = json.loads(text)
    size = tracemalloc.get_traced_memory()[0]
    tracemalloc.stop()
    del copy
    return size / 2**20


def _scenario(world: str, robots: int, seed: int) -> Any:
    from cotransport import load_scenario
    from cotransport.worldgen.world import generate_world

    if world == "sim1":
        return load_scenario(ROOT / "scenarios" / "sim1.yaml")
    side = 10.0 * (robots / 4) ** 0.5  # sim1-like density: area in proportion to the team
    return generate_world(
        seed,
        robots=robots,
        boxes=max(2, robots // 2),
        walls=max(1, robots // 10),
        size=min(100.0, side),
        noise=False,
    ).scenario()


def one(world: str, mode: str, robots: int, seed: int, cycles: int, folder: Path) -> dict:
    """Run one (world, mode) in this process and return its figures."""
    from cotransport import Simulation
    from cotransport.planner import recording

    scenario = _scenario(world, robots, seed)
    name = "trace.jsonl.gz" if mode == "streamed+gz" else "trace.jsonl"
    path = folder / name
    dense = mock.patch.object(
        recording,
        "sparse_weights",
        lambda insts, ids, w, considered, f=recording.sparse_weights: f(insts, ids, w, None),
    )
    weight_bytes = 0

    def on_cycle(record: Any) -> None:
        nonlocal weight_bytes
        weight_bytes += len(json.dumps(record.weights, separators=(",", ":")))

    with dense if mode == "before" else contextlib.nullcontext():
        sim = Simulation(scenario, trace_path=path, keep_records=mode == "before")
        t0 = time.perf_counter()
        n = 0
        while not sim.done and (world == "sim1" or n < cycles):
            on_cycle(sim.step())
            n += 1
        result = sim.finish()
        wall = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    held = _held_mb(sim.records if mode == "before" else [sim.last_record])
    size = path.stat().st_size
    cyc = result.summary["cycles"]
    return {
        "world": world if world == "sim1" else f"{robots} robots",
        "mode": mode,
        "robots": len(scenario.robots),
        "cycles": cyc,
        "bytes_per_cycle": size / cyc,
        "weights_per_cycle": weight_bytes / cyc,
        "peak_mb": peak,
        "held_mb": held,
        "wall_s": wall,
    }


def main(argv: list[str]) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cycles", type=int, default=8, help="cycles of the large world")
    ap.add_argument("--robots", type=int, default=64, help="robots of the large world")
    ap.add_argument("--seed", type=int, default=3, help="generator seed of the large world")
    ap.add_argument("--one", nargs=2, metavar=("WORLD", "MODE"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.one:  # a child: one run, its figures as JSON on stdout
        with tempfile.TemporaryDirectory() as tmp:
            print(json.dumps(one(*args.one, args.robots, args.seed, args.cycles, Path(tmp))))
        return
    print(f"machine: {machine()}; load {os.getloadavg()[0]:.2f}")
    head = (
        f"{'world':<10} {'robots':>6} {'mode':<12} {'cycles':>6} {'trace B/cycle':>13} "
        f"{'weights B/cycle':>15} {'peak MB':>8} {'records held MB':>15} {'wall s':>7}"
    )
    print(head)
    print("-" * len(head))
    for world in ("sim1", "large"):
        for mode in MODES:
            out = subprocess.run(
                [
                    sys.executable,
                    __file__,
                    "--one",
                    world,
                    mode,
                    "--cycles",
                    str(args.cycles),
                    "--robots",
                    str(args.robots),
                    "--seed",
                    str(args.seed),
                ],
                capture_output=True,
                text=True,
                check=True,
            )
            r = json.loads(out.stdout.splitlines()[-1])
            print(
                f"{r['world']:<10} {r['robots']:>6} {r['mode']:<12} {r['cycles']:>6} "
                f"{r['bytes_per_cycle']:>13,.0f} {r['weights_per_cycle']:>15,.0f} "
                f"{r['peak_mb']:>8.1f} {r['held_mb']:>15.2f} {r['wall_s']:>7.1f}",
                flush=True,
            )


if __name__ == "__main__":
    main(sys.argv[1:])
