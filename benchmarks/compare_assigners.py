"""The assigner comparison of docs/assigners.md: run it, print it, write the tables.

    python benchmarks/compare_assigners.py [--seeds 10] [--workers N] [--duration S]
                                           [--out results/compare_assigners] [--no-write]

Runs every built-in assigner on sim1-3 as committed (noise-free, Sec. V: one seed) and with
the experiment's noise (Sec. VI: sensor.position_noise 0.1 m, odometry.drift 0.02 m/m,
landmark correction) over `--seeds` seeds, as one `cotransport.sweep` on a local Dask
cluster (resumable: the same --out skips runs already done). Prints per scenario and
assigner the success rate, the completion time of the runs that reached the goal (median,
min-max), the planning time (Steps 1-6) and the assignment time (Step 4) per cycle
(medians over runs of each run's median; the max over runs of each run's max), and
replaces the text between the results markers of docs/assigners.md (unless --no-write).
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "assigners.md"
BEGIN, END = "<!-- results:begin -->", "<!-- results:end -->"
ASSIGNERS = ["paper", "greedy", "hungarian", "auction", "random"]
NOISE = {"sensor.position_noise": 0.1, "odometry.drift": 0.02,
         "odometry.landmark_correction": True}


def spec(seeds: int, duration: float | None) -> list[dict]:
    scen = [str(ROOT / "scenarios" / f"sim{k}.yaml") for k in (1, 2, 3)]
    extra = {"duration": duration} if duration else {}
    return [
        {"name": "noise-free", "scenarios": scen, "seeds": [1], "assigner": ASSIGNERS,
         **extra},
        {"name": "noisy", "scenarios": scen, "seeds": {"from": 1, "count": seeds},
         "assigner": ASSIGNERS, "params": NOISE, **extra},
    ]


def table(df: pd.DataFrame, title: str) -> str:
    lines = [f"**{title}**", "",
             "| scenario | assigner | runs | reached | completion s (median, min-max) "
             "| planning ms (median, max) | assignment ms (median, max) | displacements |",
             "|---|---|---:|---:|---|---|---|---:|"]
    for (scen, name), g in df.groupby(["scenario", "assigner"], sort=False):
        ok = g[g["status"] == "reached"]["completion_time_s"]
        comp = (f"{ok.median():.0f} ({ok.min():.0f}-{ok.max():.0f})" if len(ok) else "-")
        errors = (g["status"] == "error").sum()
        lines.append(
            f"| {scen} | {name} | {len(g)} | {len(ok) / len(g):.0%}"
            + (f" ({errors} errors)" if errors else "")
            + f" | {comp} | {1e3 * g['planning_time_median_s'].median():.1f}, "
            f"{1e3 * g['planning_time_max_s'].max():.1f} "
            f"| {1e3 * g['solver_time_median_s'].median():.2f}, "
            f"{1e3 * g['solver_time_max_s'].max():.2f} | {g['displacements'].mean():.1f} |")
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--duration", type=float, default=None,
                    help="cut every run to this many s (quick checks; default: as committed)")
    ap.add_argument("--out", default=str(ROOT / "results" / "compare_assigners"))
    ap.add_argument("--no-write", action="store_true", help="print only")
    args = ap.parse_args()

    from cotransport.study import sweep

    t0 = time.perf_counter()
    frames = []
    for s in spec(args.seeds, args.duration):
        df = sweep(s, Path(args.out) / s["name"], workers=args.workers, progress=True)
        frames.append((s["name"], df))
    wall = time.perf_counter() - t0
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    order = {a: k for k, a in enumerate(ASSIGNERS)}
    parts = []
    for name, df in frames:
        df = df.sort_values(["scenario", "assigner"], key=lambda c: c.map(order)
                            if c.name == "assigner" else c, kind="stable")
        n_seeds = df["seed"].nunique()
        title = ("sim1-3 as committed (noise-free, seed 1)" if name == "noise-free" else
                 f"sim1-3 with the experiment's noise, seeds 1-{n_seeds}")
        parts.append(table(df, title))
    total = sum(len(df) for _, df in frames)
    note = (f"{total} runs, {wall:.0f} s wall on {os.cpu_count()} cores, Python "
            f"{platform.python_version()}, load average {load:.1f} at the end "
            f"(`python benchmarks/compare_assigners.py --seeds {args.seeds}"
            + (f" --duration {args.duration:g}" if args.duration else "") + "`, "
            + time.strftime("%Y-%m-%d") + ")."
            + (" The machine was shared (load above its core count): the times are inflated;"
               " compare them within a table, and see docs/performance.md for planning time"
               " on an idle machine." if load > (os.cpu_count() or 1) else ""))
    text = "\n\n".join([*parts, note])
    print(text)
    if not args.no_write:
        doc = DOC.read_text(encoding="utf-8")
        if BEGIN not in doc or END not in doc:
            print(f"{DOC}: no results markers; not written", file=sys.stderr)
            return 1
        head, rest = doc.split(BEGIN, 1)
        _, tail = rest.split(END, 1)
        DOC.write_text(f"{head}{BEGIN}\n{text}\n{END}{tail}", encoding="utf-8")
        print(f"wrote {DOC}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
