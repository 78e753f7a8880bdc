"""Robustness: run generated worlds and write docs/robustness.md.

    python benchmarks/robustness.py [--worlds 200] [--jobs 2] [--timeout 300]
                                    [--family few,many,...] [--label after] [--work DIR]

World k (k = 0, 1, ...) is family FAMILIES[k % len(FAMILIES)] with seed k // len(FAMILIES)
(plus --seed-base), so the same options always run the same worlds. Each world is written
by the generator (cotransport.worldgen, as `cotransport generate` writes it) and run as a
subprocess `cotransport run FILE --out DIR --quiet --no-plots` under a wall-clock
timeout: a run past it is killed and recorded as `hang`, and never blocks the benchmark.
The outcome is read from the run's summary.json (reached / unreachable / timeout / deadlock /
error); the completion time is compared with the ideal, the formation's shortest route (walls
only) at handling speed.

docs/robustness.md holds one section per --label (e.g. `before` and `after` a fix): a
run replaces its own label's section and keeps the others. The raw per-run table goes to
benchmarks/results/robustness-<label>.parquet (pandas; `pip install -e ".[bench]"`).
Both are written atomically. Figures are printed and written, never asserted.
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path
from typing import Any

from cotransport.trace import atomic_write_text, temp_path_for
from cotransport.worldgen import BENCHMARK_FAMILIES, FAMILIES, generate_world
from cotransport.worldgen.families import count_text
from machine import machine

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "robustness.md"
RESULTS = ROOT / "benchmarks" / "results"
STATUSES = ("reached", "unreachable", "timeout", "deadlock", "error", "hang")
_LABEL = re.compile(r"[A-Za-z0-9_.-]+")


def plan(worlds: int, families: list[str], seed_base: int) -> list[tuple[str, int]]:
    """(family, seed) of world k: families in turn, seeds counting up per family."""
    n = len(families)
    return [(families[k % n], seed_base + k // n) for k in range(worlds)]


def run_one(family: str, seed: int, work: Path, timeout: float) -> dict[str, Any]:
    """Generate one world, run it as a subprocess, and return its row of the table."""
    name = f"{family}-{seed}"
    world = generate_world(seed, family=family)
    scenario = world.scenario()
    path = work / f"{name}.yaml"
    atomic_write_text(path, world.yaml_text("w.yaml"))
    out = work / "runs" / name
    if out.exists():
        shutil.rmtree(out)
    cmd = [sys.executable, "-m", "cotransport", "run", str(path), "--out", str(out), "--quiet",
           "--no-plots"]
    boxes = sum(o.type == "box" for o in scenario.obstacles)
    row: dict[str, Any] = {
        "family": family, "seed": seed, "robots": len(scenario.robots), "boxes": boxes,
        "walls": len(scenario.obstacles) - boxes,
        "wall_vertices": max((len(o.polygon) for o in scenario.obstacles if o.type == "wall"),
                             default=0),
        "world_w": scenario.world_size[0], "world_h": scenario.world_size[1],
        "noise": scenario.params["sensor.position_noise"] > 0,
        "route_m": world.route.length, "ideal_s": world.ideal_time_s,
        "duration_s": scenario.duration,
        "command": f"{world.command('w.yaml')} && cotransport run w.yaml --out runs/w",
    }
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        row.update(status="hang", reason=f"no end within {timeout:g} s of wall time",
                   exit_code=None, time_s=None, cycles=None, wall_s=time.perf_counter() - t0)
        return row
    row["wall_s"] = time.perf_counter() - t0
    row["exit_code"] = proc.returncode
    summary_path = out / "summary.json"
    summary = json.loads(summary_path.read_text()) if summary_path.is_file() else {}
    status = summary.get("status", "error")
    reason = summary.get("reason", "")
    if status not in STATUSES or proc.returncode not in (0, 1):
        last = (proc.stderr.strip().splitlines() or [""])[-1]
        reason = reason or last or f"exit code {proc.returncode}, no summary"
        if status not in STATUSES or proc.returncode >= 2:
            status = "error"
    row.update(status=status, reason=reason, time_s=summary.get("time_s"),
               cycles=summary.get("cycles"), **last_state(out / "trace.jsonl",
                                                          scenario.goal))
    return row


def last_state(trace: Path, goal: tuple[float, float]) -> dict[str, Any]:
    """The object's planning status, holders and true distance to the goal at the end."""
    try:
        lines = trace.read_text(encoding="utf-8").splitlines()
        last = next(json.loads(x) for x in reversed(lines) if x.startswith('{"cycle"'))
    except (OSError, StopIteration, ValueError):
        return {}
    # The first object (trace format 6 lists every one; older traces had `object`).
    obj = (last.get("objects") or [last.get("object") or {}])[0]
    truth = last.get("truth") or {}
    pose = ((truth.get("object_poses") or [None])[0] or truth.get("object_pose")
            or obj.get("pose"))
    out: dict[str, Any] = {"object_status": obj.get("status"),
                           "holders": len(obj.get("holders") or [])}
    if pose:
        out["goal_distance_m"] = round(float(((pose[0] - goal[0]) ** 2
                                              + (pose[1] - goal[1]) ** 2) ** 0.5), 3)
    return out


def _fmt_ratio(values: list[float]) -> str:
    if not values:
        return "-"
    return f"{statistics.median(values):.2f} / {max(values):.2f}"


def section(label: str, rows: list[dict[str, Any]], families: list[str], argv: str,
            took: float) -> str:
    """The markdown section of one labelled run."""
    when = dt.datetime.now(dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    lines = [
        f"<!-- section: {label} -->",
        f"## {label}",
        "",
        f"`python benchmarks/robustness.py {argv}` on {when}; machine: {machine()}; "
        f"{len(rows)} worlds in {took / 60:.1f} min of wall time.",
        "",
        "| family | worlds | reached | unreachable | timeout | deadlock | error | hang | "
        "time / ideal (median / max, reached) |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    groups = [(f, [r for r in rows if r["family"] == f]) for f in families] + [("all", rows)]
    for fam, group in groups:
        if not group:
            continue
        counts = [sum(r["status"] == s for r in group) for s in STATUSES]
        ratios = [r["time_s"] / r["ideal_s"] for r in group
                  if r["status"] == "reached" and r["ideal_s"] > 0]
        name = f"**{fam}**" if fam == "all" else fam
        lines.append(f"| {name} | {len(group)} | " + " | ".join(map(str, counts))
                     + f" | {_fmt_ratio(ratios)} |")
    reached = sum(r["status"] == "reached" for r in rows)
    lines += ["", f"Reached: {reached} of {len(rows)} ({100 * reached / max(1, len(rows)):.0f} %)."]
    failures = [r for r in rows if r["status"] != "reached"]
    lines += ["", f"### Failures ({len(failures)})", ""]
    if not failures:
        lines.append("None.")
    for r in sorted(failures, key=lambda r: (r["family"], r["seed"])):
        end = ""
        if r.get("object_status"):
            end = (f"; at the end the object was {r['object_status']} with "
                   f"{count_text(r.get('holders', 0), 'holder')}, "
                   f"{r.get('goal_distance_m', float('nan')):.2f} m "
                   "from the goal")
        lines.append(
            f"- {r['family']} seed {r['seed']}: **{r['status']}** ({r['reason']}{end}); "
            f"{count_text(r['robots'], 'robot')}, {count_text(r['boxes'], 'box', 'boxes')}, "
            f"{count_text(r['walls'], 'wall')}, "
            f"{r['world_w']:g} x {r['world_h']:g} m, ideal {r['ideal_s']:.0f} s. "
            f"`{r['command']}`")
    lines += [f"<!-- end: {label} -->", ""]
    return "\n".join(lines)


HEAD = """# Robustness

Generated worlds (`cotransport generate`, see README and docs/decisions.md, "World
generator"), each run as `cotransport run FILE --out DIR --quiet --no-plots` under a
wall-clock timeout, by `python benchmarks/robustness.py`. Every world is valid
and solvable: the formation has a route around the walls once the boxes are removed.
*time / ideal* is the run's completion time over the formation's shortest route at
handling speed (0.1 m/s). Every failure is listed with the commands that reproduce it.
Each `--label` keeps its own section below; the raw per-run tables are in
`benchmarks/results/robustness-<label>.parquet`.

"""


def write_doc(doc: Path, label: str, text: str) -> None:
    """Replace (or append) the section of `label` in `doc`, keeping the others."""
    old = doc.read_text(encoding="utf-8") if doc.is_file() else HEAD
    pattern = re.compile(rf"<!-- section: {re.escape(label)} -->.*?<!-- end: {re.escape(label)}"
                         r" -->\n?", re.S)
    if pattern.search(old):
        new = pattern.sub(lambda _: text, old, count=1)
    else:
        new = old.rstrip("\n") + "\n\n" + text
    atomic_write_text(doc, new)


def write_parquet(rows: list[dict[str, Any]], path: Path) -> None:
    import pandas as pd

    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = temp_path_for(path)
    try:
        pd.DataFrame(rows).to_parquet(tmp, index=False)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--worlds", type=int, default=200)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--timeout", type=float, default=300.0, help="wall-clock s per run")
    ap.add_argument("--family", default=",".join(BENCHMARK_FAMILIES),
                    help="comma-separated families (default: %(default)s)")
    ap.add_argument("--seed-base", type=int, default=0)
    ap.add_argument("--label", default="current", help="section of the doc to (re)write")
    ap.add_argument("--doc", type=Path, default=DOC)
    ap.add_argument("--results", type=Path, default=RESULTS)
    ap.add_argument("--work", type=Path, help="keep worlds and runs here (default: a temp dir)")
    args = ap.parse_args(argv)
    families = [f.strip() for f in args.family.split(",") if f.strip()]
    bad = [f for f in families if f not in FAMILIES]
    if bad or not families:
        ap.error(f"unknown family {bad[0] if bad else ''!r}; known: {', '.join(FAMILIES)}")
    if not _LABEL.fullmatch(args.label):
        ap.error("--label: letters, digits, '.', '_' and '-' only")
    if args.worlds < 1 or args.jobs < 1 or args.timeout <= 0:
        ap.error("--worlds and --jobs must be at least 1, --timeout positive")
    shown = " ".join(a for a in (argv if argv is not None else sys.argv[1:]))
    work = args.work or Path(tempfile.mkdtemp(prefix="robustness-"))
    work.mkdir(parents=True, exist_ok=True)
    todo = plan(args.worlds, families, args.seed_base)
    print(f"machine: {machine()}")
    print(f"{len(todo)} worlds ({', '.join(families)}), {args.jobs} jobs, timeout "
          f"{args.timeout:g} s, work dir {work}")
    rows: list[dict[str, Any]] = []
    lock = threading.Lock()
    t0 = time.perf_counter()
    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        futures = {pool.submit(run_one, f, s, work, args.timeout): (f, s) for f, s in todo}
        for fut in as_completed(futures):
            fam, seed = futures[fut]
            try:
                row = fut.result()
            except Exception as exc:  # the generator itself failed: record it, go on
                row = {"family": fam, "seed": seed, "status": "error",
                       "reason": f"generate: {type(exc).__name__}: {exc}", "robots": 0,
                       "boxes": 0, "walls": 0, "world_w": 0.0, "world_h": 0.0, "ideal_s": 0.0,
                       "command": f"cotransport generate --seed {seed} --family {fam} -o w.yaml"}
            with lock:
                rows.append(row)
                ideal = row.get("ideal_s") or 0.0
                took = f"{row['time_s']:.0f} s (ideal {ideal:.0f} s)" if row.get("time_s") else ""
                print(f"[{len(rows):>3}/{len(todo)}] {fam:<9} seed {seed:<4} {row['status']:<8} "
                      f"{took:<22} {row.get('wall_s', 0.0):5.1f} s wall"
                      + ("" if row["status"] == "reached" else f"  {row['reason']}"), flush=True)
    took = time.perf_counter() - t0
    rows.sort(key=lambda r: (families.index(r["family"]), r["seed"]))
    write_parquet(rows, args.results / f"robustness-{args.label}.parquet")
    write_doc(args.doc, args.label, section(args.label, rows, families, shown, took))
    counts = {s: sum(r["status"] == s for r in rows) for s in STATUSES}
    print(" ".join(f"{k} {v}" for k, v in counts.items()) + f"; {took / 60:.1f} min")
    print(f"wrote {args.doc} and {args.results / f'robustness-{args.label}.parquet'}")
    if args.work is None:
        shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
