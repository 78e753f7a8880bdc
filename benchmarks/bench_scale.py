"""Warehouse scale: how every part of a cycle grows with the team.

    python benchmarks/bench_scale.py [--sizes 16,32,64,128,256,512,1000] [--cycles 5]
                                     [--seed 1] [--objects K] [--compress]
                                     [--trace-detail light]

For each size N it draws the warehouse world of N robots and N/4 objects
(`cotransport generate --family warehouse --robots N --objects N/4 --seed S`; seed 1 at 32
and 1,000 robots is scenarios/warehouse-32.yaml and warehouse-1000.yaml) and runs it for
`--cycles` cycles (not to the goal) in a subprocess of its own, so that each size's peak
memory is its own. `--objects K` gives every size K objects instead of N/4: at a fixed team,
how planning grows with the objects. `--trace-detail light` writes a light trace
(docs/trace.md, "Light traces"): the trace column is then its bytes. Per size it prints:

- planning time per cycle (Steps 1-6, the trace's `wall.planning_time_s`): median, 95th
  percentile, max, and (a line after the table) the median of each fifth of the cycles,
  to show what a run's later cycles cost; and the median of its parts
  (`wall.integration_s`, `templates_s`, `weights_s`, `assignment_s`, `motion_s`;
  docs/trace.md);
- physics and sensing per cycle (Step 7: `fleet.advance`, with the drivers' shots timed
  apart), median;
- real-time factor: simulated seconds per wall second of the cycles;
- peak memory (resource.getrusage, the run's process) and trace bytes per cycle (the
  trace file, less its header line, over the cycles; the header's bytes apart);

then, over the sizes run, the growth exponent of each figure: the slope of a least-squares
line through (log N, log figure). Figures are printed, never asserted; record them with
the machine and its load (`uptime`) in docs/performance.md.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from cotransport.trace_light import TRACE_DETAILS
from machine import machine

SIZES = (16, 32, 64, 128, 256, 512, 1000)
PARTS = ("integration_s", "templates_s", "weights_s", "assignment_s", "motion_s")


def p95(xs: list[float]) -> float:
    return float(np.percentile(xs, 95)) if xs else math.nan


def objects_for(n: int, objects: int | None) -> int:
    """The objects of the size of n robots: `--objects`, else a quarter of the team."""
    return objects if objects is not None else max(1, n // 4)


def one(n: int, cycles: int, seed: int, compress: bool,
        objects: int | None = None, detail: str = "full") -> dict[str, Any]:
    """Run one size in this process; its figures as a mapping."""
    from cotransport import Simulation
    from cotransport.worldgen import generate_world

    t0 = time.perf_counter()
    world = generate_world(seed, family="warehouse", robots=n,
                           objects=objects_for(n, objects))
    scenario = world.scenario()
    gen_s = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / ("trace.jsonl.gz" if compress else "trace.jsonl")
        t0 = time.perf_counter()
        sim = Simulation(scenario, trace_path=path, trace_detail=detail)
        setup_s = time.perf_counter() - t0
        sensing = [0.0]
        for driver in sim.fleet.drivers.values():
            shoot = driver.shoot

            def timed(shoot: Any = shoot) -> Any:
                s0 = time.perf_counter()
                try:
                    return shoot()
                finally:
                    sensing[0] += time.perf_counter() - s0

            driver.shoot = timed  # type: ignore[method-assign]
        advance = sim.fleet.advance
        fleet: list[tuple[float, float]] = []  # (physics and sensing, sensing) a cycle

        def timed_advance(duration: float, **kw: Any) -> None:
            sensing[0] = 0.0
            a0 = time.perf_counter()
            advance(duration, **kw)
            fleet.append((time.perf_counter() - a0, sensing[0]))

        sim.fleet.advance = timed_advance  # type: ignore[method-assign]
        plan: list[float] = []
        parts: dict[str, list[float]] = {k: [] for k in PARTS}
        t0 = time.perf_counter()
        for _ in range(cycles):
            if sim.done:
                break
            wall = sim.step().wall
            assert wall is not None
            plan.append(wall.planning_time_s)
            for k in PARTS:
                if getattr(wall, k) is not None:
                    parts[k].append(getattr(wall, k))
        run_s = time.perf_counter() - t0
        sim_s = sim.t
        if not sim.done:  # close the trace (its end line); the run is not to the goal
            sim.finish("stopped", f"benchmark: {cycles} cycles")
        else:
            sim.finish()
        opener = __import__("gzip").open if compress else open
        with opener(path, "rb") as f:
            header = len(f.readline())
        size = path.stat().st_size
        raw = sum(len(line) for line in opener(path, "rb")) if compress else size
    done = len(plan)
    return {
        "robots": n, "objects": len(scenario.objects), "cycles": done,
        "floor": f"{scenario.world_size[0]:g} x {scenario.world_size[1]:g}",
        "walls": sum(o.type == "wall" for o in scenario.obstacles),
        "gen_s": gen_s, "setup_s": setup_s,
        "plan_med": statistics.median(plan), "plan_p95": p95(plan), "plan_max": max(plan),
        "plan_by_fifth": by_fifth(plan),
        **{k: statistics.median(v) if v else math.nan for k, v in parts.items()},
        "fleet_med": statistics.median(f for f, _ in fleet) if fleet else math.nan,
        "sensing_med": statistics.median(s for _, s in fleet) if fleet else math.nan,
        "rtf": sim_s / run_s if run_s else math.inf,
        "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "trace_kb_cycle": (size - (header if not compress else 0)) / 1024 / max(1, done),
        "trace_raw_kb_cycle": (raw - header) / 1024 / max(1, done),
        "header_kb": header / 1024,
    }


COLUMNS = (  # key, heading, scale, format
    ("plan_med", "plan med s", 1, ".3f"), ("plan_p95", "p95 s", 1, ".3f"),
    ("plan_max", "max s", 1, ".3f"), ("integration_s", "integr.", 1, ".3f"),
    ("templates_s", "templ.", 1, ".3f"), ("weights_s", "weights", 1, ".3f"),
    ("assignment_s", "assign.", 1, ".3f"), ("motion_s", "motion", 1, ".3f"),
    ("fleet_med", "phys+sens", 1, ".3f"), ("sensing_med", "sensing", 1, ".3f"),
    ("rtf", "RTF", 1, ".2f"), ("peak_mb", "peak MB", 1, ".0f"),
    ("trace_kb_cycle", "trace KB/cyc", 1, ".1f"),
)


def by_fifth(xs: list[float]) -> list[float]:
    """The median of each fifth of the cycles, in order (fewer parts for fewer than five
    cycles): how planning grows over a run. A warehouse's first cycles cost a fraction of
    its later ones (more known, more formations moving, more replanning; a
    128-robot warehouse's cycles 43-50 cost a hundred times its first)."""
    parts = np.array_split(np.asarray(xs, dtype=float), min(5, len(xs)))
    return [float(np.median(part)) for part in parts if len(part)]


def exponent(ns: list[int], ys: list[float]) -> float:
    """Slope of log y on log n (least squares), over the finite positive figures."""
    pts = [(math.log(n), math.log(y)) for n, y in zip(ns, ys, strict=True)
           if y is not None and math.isfinite(y) and y > 0]
    if len(pts) < 2:
        return math.nan
    x, y = np.array(pts).T
    return float(np.polyfit(x, y, 1)[0])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default=",".join(map(str, SIZES)),
                    help="robot counts, comma-separated (objects: a quarter of each)")
    ap.add_argument("--cycles", type=int, default=5, help="cycles run per size (default 5)")
    ap.add_argument("--seed", type=int, default=1, help="generator and run seed (default 1)")
    ap.add_argument("--objects", type=int, default=None, metavar="K",
                    help="objects in every size (default: a quarter of its robots)")
    ap.add_argument("--compress", action="store_true", help="write the trace gzip-compressed")
    ap.add_argument("--trace-detail", choices=TRACE_DETAILS, default="full",
                    help="the trace's detail (default full; docs/trace.md)")
    ap.add_argument("--timeout", type=float, default=None, metavar="S",
                    help="give up a size after S wall seconds (it is reported as not run; "
                         "the larger sizes are not tried)")
    ap.add_argument("--one", type=int, help=argparse.SUPPRESS)  # a size, in the subprocess
    args = ap.parse_args(argv)
    if args.cycles < 1:
        ap.error("--cycles must be at least 1")
    if args.objects is not None and args.objects < 1:
        ap.error("--objects must be at least 1")
    if args.one is not None:
        print(json.dumps(one(args.one, args.cycles, args.seed, args.compress, args.objects,
                             args.trace_detail)))
        return 0
    try:
        sizes = [int(s) for s in args.sizes.split(",") if s.strip()]
    except ValueError:
        ap.error(f"--sizes: expected robot counts like 16,32,64, got {args.sizes!r}")
    print(f"machine: {machine()}")
    print(f"load: {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} {os.getloadavg()[2]:.2f} "
          f"(1, 5, 15 min); {args.cycles} cycles a size, seed {args.seed}"
          + (f", {args.objects} objects a size" if args.objects is not None else "")
          + (f", trace {args.trace_detail}" if args.trace_detail != "full" else "")
          + (", trace compressed" if args.compress else ""))
    head = f"{'robots':>6} {'objects':>7} {'floor m':>13} " + " ".join(
        f"{h:>{max(7, len(h))}}" for _, h, _, _ in COLUMNS)
    print(head)
    print("-" * len(head))
    rows: list[dict[str, Any]] = []
    for n in sizes:
        cmd = [sys.executable, __file__, "--one", str(n), "--cycles", str(args.cycles),
               "--seed", str(args.seed), *(["--compress"] if args.compress else []),
               *(["--objects", str(args.objects)] if args.objects is not None else []),
               "--trace-detail", args.trace_detail]
        try:
            res = subprocess.run(cmd, capture_output=True, text=True, check=False,
                                 timeout=args.timeout)
        except subprocess.TimeoutExpired:
            print(f"{n:>6} not run: over --timeout {args.timeout:g} s")
            break
        if res.returncode != 0:
            tail = (res.stderr.strip().splitlines() or ["?"])[-1]
            print(f"{n:>6} failed: {tail}")
            continue
        r = json.loads(res.stdout.strip().splitlines()[-1])
        rows.append(r)
        print(f"{r['robots']:>6} {r['objects']:>7} {r['floor']:>13} " + " ".join(
            f"{r[k] * s:>{max(7, len(h))}{f}}" for k, h, s, f in COLUMNS), flush=True)
    if len(rows) >= 2:
        ns = [r["robots"] for r in rows]
        print(f"growth exponent k (N^k, log-log least squares over "
              f"{', '.join(map(str, ns))})")
        print(f"{'':>29}" + " ".join(
            f"{exponent(ns, [r[k] for r in rows]):>{max(7, len(h))}.2f}"
            for k, h, _, _ in COLUMNS))
    print("planning median s by fifth of the cycles, first to last: " + "; ".join(
        f"{r['robots']}: " + " ".join(f"{v:.3f}" for v in r["plan_by_fifth"]) for r in rows))
    print("\nper size: " + "; ".join(
        f"{r['robots']}: {r['cycles']} cycles, {r['walls']} racks, generated in "
        f"{r['gen_s']:.1f} s, set up in {r['setup_s']:.1f} s, trace header "
        f"{r['header_kb']:.0f} KB"
        + (f", trace {r['trace_raw_kb_cycle']:.1f} KB a cycle uncompressed"
           if args.compress else "") for r in rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
