"""Throughput against team size on the warehouse family: docs/scale.md.

    python benchmarks/scale_study.py [--sizes 4,8,16,32,64,128,256,512,1000] [--seeds 3]
                                     [--large 128:1] [--duration 900] [--workers 2]
                                     [--out benchmarks/results/scale] [--doc docs/scale.md]

For each team size N it runs the warehouse world of N robots and max(1, N/4) objects
(`cotransport generate --family warehouse --robots N --objects N/4 --seed S`) for seeds
1..`--seeds` (`--large N:K` gives sizes from N up K seeds instead: their runs take tens of
minutes), each to its end: every object delivered, or the `--duration` horizon (the same
for every size, so that throughputs compare). The runs are one sweep
(`cotransport.study`, on a Dask local cluster of `--workers` processes), resumable: its
folder keeps each finished run, and a second call runs only what is missing.

Throughput is objects delivered per simulated hour: delivered / the run's end time, where a
run ends at its last delivery or at the horizon. Per size the document gives its mean and
spread over the seeds, the same per robot, the share of objects delivered, when the first
and the last were delivered, and what a cycle cost (the planning median, the wall time of
a run); the figure docs/scale.png draws throughput and throughput per robot against N.
Everything is read from the sweep's table (`results.parquet`), which the runs' summaries
fill (`cotransport.metrics.run_metrics`).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from machine import machine

ROOT = Path(__file__).resolve().parent.parent
SIZES = (4, 8, 16, 32, 64, 128, 256, 512, 1000)


def objects_for(n: int) -> int:
    return max(1, n // 4)


def sweep_spec(sizes: list[int], seeds: int, large: tuple[int, int] | None,
               duration: float) -> list[dict[str, Any]]:
    """One sweep mapping per seed count (the sweep crosses scenarios with all its seeds);
    the largest sizes first, so that the longest runs start first on the cluster."""
    groups: dict[int, list[int]] = {}
    for n in sorted(sizes, reverse=True):
        k = large[1] if large is not None and n >= large[0] else seeds
        groups.setdefault(k, []).append(n)
    return [{"name": "scale", "duration": duration, "seeds": {"from": 1, "count": k},
             "scenarios": [{"generate": "warehouse", "robots": n, "objects": objects_for(n)}
                           for n in ns]}
            for k, ns in sorted(groups.items())]


def run(sizes: list[int], seeds: int, large: tuple[int, int] | None, duration: float,
        out: Path, workers: int | None, report_only: bool = False) -> Any:
    from cotransport.study import SweepSpec, results_table, run_sweep, sweep_from_dict

    # One sweep of every run, so that the cluster's workers are all busy to the end.
    parts = [sweep_from_dict(spec, file="scale_study")
             for spec in sweep_spec(sizes, seeds, large, duration)]
    runs = tuple(sorted((r for p in parts for r in p.runs),
                        key=lambda r: (-_generate_size(r.scenario), r.scenario, r.seed)))
    merged = SweepSpec("scale", runs, "scale_study", "\n".join(p.text for p in parts))
    if report_only:  # the runs already in `out`, none run now
        from cotransport.study import _write_table

        df = results_table(out, runs)
        if len(df):
            _write_table(df, out)
        return df
    return run_sweep(merged, out, workers=workers, progress=True, plots=False)


def _generate_size(scenario: str) -> int:
    from cotransport.study import _generate_parts

    return int(_generate_parts(scenario)[1]["robots"])


def per_size(df: Any) -> Any:
    """The table's rows grouped by team size: one row per N."""
    import pandas as pd

    from cotransport.study import _generate_parts

    d = df.copy()
    opts = d["source"].map(lambda s: _generate_parts(s)[1])
    d["n"] = opts.map(lambda o: int(o["robots"]))
    d["k"] = opts.map(lambda o: int(o["objects"]))
    if "objects_delivered" in d:
        delivered = d["objects_delivered"].astype(float)
    else:
        delivered = pd.Series(np.nan, index=d.index)
    # One object: the run's own status says whether it was delivered.
    single = d["k"] == 1
    delivered[single] = (d.loc[single, "status"] == "reached").astype(float)
    d["delivered"] = delivered
    d["throughput"] = d["delivered"] / d["time_s"] * 3600.0
    d["per_robot"] = d["throughput"] / d["n"]
    times = [c for c in d.columns if c.startswith("completion_time_o") and c.endswith("_s")]
    if "completion_time_s" in d:
        times.append("completion_time_s")
    done = d[times].apply(pd.to_numeric, errors="coerce") if times else None
    d["first_s"] = done.min(axis=1) if done is not None else np.nan
    d["last_s"] = done.max(axis=1) if done is not None else np.nan
    d["rtf"] = d["time_s"] / d["wall_s"]
    d["route_m"] = [_route_m(n, k, seed) for n, k, seed in zip(d["n"], d["k"], d["seed"],
                                                               strict=True)]
    # Where the objects' time went: each object's status a cycle (metrics' cycles_<status>),
    # over the object-cycles before delivery.
    status = [c for c in d.columns if c.startswith("cycles_") and c != "cycles_reached"]
    counts = d[status].apply(pd.to_numeric, errors="coerce").fillna(0.0)
    total = counts.sum(axis=1).replace(0.0, np.nan)
    d["moving"] = counts.get("cycles_move", 0.0) / total
    d["searching"] = counts.get("cycles_stop_unsearched", 0.0) / total
    d["waiting"] = counts.get("cycles_stop_waiting", 0.0) / total
    g = d.groupby("n")
    return pd.DataFrame({
        "objects": g["k"].first(), "runs": g.size(),
        "errors": g["status"].apply(lambda s: int((s == "error").sum())),
        "delivered_share": g.apply(lambda x: x["delivered"].sum() / x["k"].sum(),
                                   include_groups=False),
        "throughput": g["throughput"].mean(), "throughput_sd": g["throughput"].std(),
        "per_robot": g["per_robot"].mean(), "per_robot_sd": g["per_robot"].std(),
        "first_s": g["first_s"].median(), "last_s": g["last_s"].median(),
        "route_m": g["route_m"].median(),
        "moving": g["moving"].mean(), "searching": g["searching"].mean(),
        "waiting": g["waiting"].mean(),
        "planning_median_s": g["planning_time_median_s"].median(),
        "wall_s": g["wall_s"].median(), "rtf": g["rtf"].median(),
    }).reset_index()


def _route_m(n: int, k: int, seed: int) -> float:
    """The longest of a world's objects' routes (walls only), as the generator reports it."""
    from cotransport.worldgen import generate_world

    return float(generate_world(int(seed), family="warehouse", robots=int(n),
                                objects=int(k)).route.length)


def growth(ns: Any, ys: Any) -> float:
    ok = [(n, y) for n, y in zip(ns, ys, strict=True) if y > 0 and math.isfinite(y)]
    if len(ok) < 2:
        return math.nan
    x, y = np.log([n for n, _ in ok]), np.log([y for _, y in ok])
    return float(np.polyfit(x, y, 1)[0])


def _f(v: float, digits: int = 1) -> str:
    return "-" if v is None or not math.isfinite(float(v)) else f"{float(v):.{digits}f}"


def document(table: Any, duration: float, command: str, stamp: str,
             expected: dict[int, int] | None = None) -> str:
    rows = []
    for r in table.itertuples():
        want = (expected or {}).get(int(r.n), r.runs)
        runs = f"{r.runs} of {want}" if r.runs < want else f"{r.runs}"
        rows.append(
            f"| {r.n} | {r.objects} | {runs}{f' ({r.errors} errors)' if r.errors else ''} "
            f"| {_f(100 * r.delivered_share, 0)} % "
            f"| {_f(r.throughput)} ± {_f(r.throughput_sd)} "
            f"| {_f(r.per_robot, 2)} ± {_f(r.per_robot_sd, 2)} "
            f"| {_f(r.first_s, 0)} | {_f(r.last_s, 0)} "
            f"| {_f(100 * r.moving, 0)} / {_f(100 * r.searching, 0)} / {_f(100 * r.waiting, 0)} "
            f"| {_f(1000 * r.planning_median_s, 0)} | {_f(r.wall_s, 0)} | {_f(r.rtf)} |")
    k = growth(table["n"], table["throughput"])
    shown = {int(n) for n in table["n"]}
    missing = [f"{n} robots (0 of {want} runs)" for n, want in sorted((expected or {}).items())
               if n not in shown]
    return "\n".join([
        "# Throughput against team size: the warehouse family",
        "",
        "How many objects a team delivers per hour as the team grows, on",
        "the warehouse family of worlds (`cotransport generate --family warehouse --robots N",
        "--objects N/4`): racks in rows with aisles, docks where the objects wait, goals",
        "where they go, robots spread over the floor, boxes dropped in the aisles; the floor",
        "grows with the team (about 20 m^2 a robot), so each size has the same density.",
        "",
        f"Regenerated by `{command}` (runs on a Dask local cluster and resumes from",
        "`benchmarks/results/scale/`; the table of every run is",
        "`benchmarks/results/scale/results.parquet`).",
        "",
        f"Machine: {machine()}. Run {stamp}.",
        "",
        f"Every run ends when all its objects are delivered or at the {duration:.0f} s",
        "horizon, the same for every size. Throughput is objects delivered over the run's",
        "end time, per simulated hour, mean ± standard deviation over the seeds; 'first' and",
        "'last' are the median times of the first and last delivery (a run that delivered",
        "nothing has none). 'moving / stop1 / stop2' is where the objects' cycles went",
        "before delivery: moving, stopped for an unsearched area, waiting for holders (the",
        "rest: stopped for displacing, or no route), each object's status a cycle from the",
        "trace, over the runs of a size. Planning is the median of each run's Step 1-6 time",
        "a cycle; wall the median run's wall time; RTF simulated over wall seconds (the",
        "figures of when each run was made, under that load: a resumed study keeps earlier",
        "runs' rows).",
        "",
        "A size with fewer runs than asked ('1 of 2') is one whose other runs had not",
        "finished when the document was written (`--report-only`).",
        *([f"Asked for but not finished when this was written: {', '.join(missing)}."]
          if missing else []),
        "",
        "![Throughput and throughput per robot against the team](scale.png)",
        "",
        "| robots | objects | runs | delivered | objects / h | per robot / h | first [s] "
        "| last [s] | moving / stop1 / stop2 [%] | planning [ms] | wall [s] | RTF |",
        "| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
        *rows,
        "",
        f"Throughput grows as N^{_f(k, 2)} over these sizes (least squares on log-log).",
        *_reading(table, duration),
        "",
    ])


def _reading(table: Any, duration: float) -> list[str]:
    """What the table shows, in numbers read off it (so a rerun keeps it true)."""
    if len(table) < 2:
        return []
    lo, hi = table.iloc[0], table.iloc[-1]
    best = table.loc[table["per_robot"].idxmax()]
    n_lo, n_hi, n_best = int(lo.n), int(hi.n), int(best.n)
    return [
        "",
        "What the table shows:",
        "",
        f"- **Per robot, the team gets less done as it grows**: {_f(best.per_robot, 2)} "
        f"objects an hour a robot at {n_best} robots, {_f(hi.per_robot, 2)} at {n_hi}. "
        "The floor, the objects and the boxes grow with the team in proportion, and the "
        "longest route from a dock to its goal stays "
        f"{_f(table['route_m'].min(), 0)}-{_f(table['route_m'].max(), 0)} m at every size "
        "(the generator's figure, median over the seeds), so the drop is not a longer way.",
        f"- **Where the objects' time goes**: an object waits for holders (stop2) in "
        f"{_f(100 * lo.waiting, 0)} % of its cycles at {n_lo} robots and "
        f"{_f(100 * hi.waiting, 0)} % at {n_hi}; it moves in {_f(100 * lo.moving, 0)} "
        f"and {_f(100 * hi.moving, 0)} %, and stops for an unsearched area (stop1) in "
        f"{_f(100 * lo.searching, 0)} and {_f(100 * hi.searching, 0)} %.",
        f"- **The horizon cuts the large teams short**: {_f(100 * lo.delivered_share, 0)} % "
        f"of the objects are delivered within {duration:.0f} s at {n_lo} robots, "
        f"{_f(100 * hi.delivered_share, 0)} % at {n_hi}, whose last delivery comes at "
        f"{_f(hi.last_s, 0)} s (median). Throughput here is the rate over the run, "
        "horizon included.",
        f"- **What the largest team costs**: a {n_hi}-robot run took "
        f"{_f(hi.wall_s / 60, 0)} minutes of wall time on this machine for its "
        f"{duration:.0f} s (real-time factor {_f(hi.rtf, 2)}, planning "
        f"{_f(hi.planning_median_s, 1)} s a cycle, median, against the paper's 3 s cycle: "
        "docs/performance.md, 'Warehouse scale'), so it has "
        f"{'one seed' if int(hi.runs) == 1 else f'{int(hi.runs)} seeds'}.",
    ]


def plot(table: Any, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from cotransport.trace import atomic_write_bytes

    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    n = table["n"].to_numpy()
    a.errorbar(n, table["throughput"], yerr=table["throughput_sd"].fillna(0), marker="o",
               capsize=3)
    ideal = table["throughput"].iloc[0] * n / n[0]
    a.plot(n, ideal, ":", color="gray", label=f"linear from {n[0]} robots")
    positive = bool((table["throughput"] > 0).any())
    a.set(xscale="log", yscale="log" if positive else "linear", xlabel="robots",
          ylabel="objects delivered / h", title="Throughput")
    a.legend()
    b.errorbar(n, table["per_robot"], yerr=table["per_robot_sd"].fillna(0), marker="o",
               capsize=3)
    b.set(xscale="log", xlabel="robots", ylabel="objects / h / robot",
          title="Throughput per robot")
    b.set_ylim(bottom=0)
    from matplotlib.ticker import NullLocator

    for ax in (a, b):
        ax.xaxis.set_minor_locator(NullLocator())  # the sizes alone, no log-scale minors
        ax.set_xticks(n, [str(v) for v in n])
        ax.grid(alpha=0.3)
    fig.tight_layout()
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default=",".join(map(str, SIZES)))
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--large", default="128:1", help="N:K: sizes from N up run K seeds")
    ap.add_argument("--duration", type=float, default=900.0)
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "scale")
    ap.add_argument("--doc", type=Path, default=ROOT / "docs" / "scale.md")
    ap.add_argument("--report-only", action="store_true",
                    help="write the document from the runs already in --out; run none")
    a = ap.parse_args(argv)
    try:
        sizes = [int(s) for s in a.sizes.split(",") if s]
        large = None
        if a.large:
            lo, _, k = a.large.partition(":")
            large = (int(lo), int(k))
    except ValueError:
        ap.error(f"--sizes {a.sizes!r} / --large {a.large!r}: expected N,N,... and N:K "
                 "(whole numbers)")
    df = run(sizes, a.seeds, large, a.duration, a.out, a.workers, a.report_only)
    if df.empty:
        print(f"scale_study: no runs in {a.out}", file=sys.stderr)
        return 1
    table = per_size(df[df["source"].str.startswith("generate:warehouse")])
    table = table[table["n"].isin(sizes)]
    print(table.to_string(index=False))
    from cotransport.trace import atomic_write_text

    shown = [v for v in (argv if argv is not None else sys.argv[1:]) if v != "--report-only"]
    command = " ".join(["python benchmarks/scale_study.py", *shown])
    stamp = time.strftime("%Y-%m-%d")
    expected = {n: (large[1] if large is not None and n >= large[0] else a.seeds)
                for n in sizes}
    atomic_write_text(a.doc, document(table, a.duration, command, stamp, expected))
    plot(table, a.doc.with_name("scale.png"))
    print(f"wrote {a.doc} and {a.doc.with_name('scale.png')}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
