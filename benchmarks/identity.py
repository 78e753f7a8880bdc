"""The identity check: a change meant to change nothing gives the same runs, record by record.

    python benchmarks/identity.py record --out DIR [--case sim1,...] [--jobs 2]
    python benchmarks/identity.py compare BASE NEW
    python benchmarks/identity.py check [--ref a8ac692] [--jobs 2]

`record` runs the identity cases with the code importable as `cotransport` and writes each
case's trace (`DIR/<case>.jsonl.gz`) and outcome (`DIR/<case>.json`: status, time, cycles,
object path, objects). `compare` loads both sides with today's `Trace.load`, which reads
every older format, so a baseline recorded before a format change is compared modulo that
change; it compares the headers and every record field by field (wall-clock fields and the
version and format numbers aside) and prints the first differences of each case. `check`
records the baseline at a git ref once (in `benchmarks/identity-cache/<ref>`, by running
this script against that ref's `src/` in a temporary worktree), records the working tree,
and compares the two. Exit 0 when every case is identical, 1 otherwise.

The cases: every committed scenario (the thousand-robot warehouse for its first cycles),
the paper's experiment at two seeds, one generated world of each single-object family and
a generated 16-robot warehouse. Cases with a cycle cap stop there (status `capped`).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
#: Baselines by git ref; IDENTITY_CACHE moves it (several worktrees can share one).
CACHE = Path(os.environ.get("IDENTITY_CACHE", ROOT / "benchmarks" / "identity-cache"))

#: name -> (source, seed or None for the scenario's own, cycle cap or None).
#: A source is a shipped scenario's name or "gen:<family>:<seed>[:robots:objects]".
CASES: dict[str, tuple[str, int | None, int | None]] = {
    "sim1": ("sim1", None, None),
    "sim2": ("sim2", None, None),
    "sim3": ("sim3", None, None),
    "experiment": ("experiment", None, None),
    "experiment-s3": ("experiment", 3, None),
    "two-objects": ("two-objects", None, None),
    "warehouse-32": ("warehouse-32", None, 120),
    "warehouse-1000": ("warehouse-1000", None, 2),
    "gen-few-1": ("gen:few:1", None, None),
    "gen-many-1": ("gen:many:1", None, None),
    "gen-cluttered-1": ("gen:cluttered:1", None, None),
    "gen-walled-1": ("gen:walled:1", None, None),
    "gen-noisy-1": ("gen:noisy:1", None, None),
    "gen-mixed-1": ("gen:mixed:1", None, None),
    "gen-warehouse-16": ("gen:warehouse:3:16:4", None, 100),
}

#: Fields of a trace line that may differ between two runs of one seed or two versions.
IGNORED_HEADER = {"wall", "version", "format"}
IGNORED_RECORD = {"wall"}
#: Keys of the header's scenario that say nothing about the run.
IGNORED_SCENARIO = {"source", "description"}


def _scenario(source: str, seed: int | None) -> Any:
    from cotransport import load_scenario

    if source.startswith("gen:"):
        from cotransport.worldgen import generate_world

        parts = source.split(":")
        family, world_seed = parts[1], int(parts[2])
        kwargs: dict[str, Any] = {"family": family}
        if len(parts) == 5:
            kwargs.update(robots=int(parts[3]), objects=int(parts[4]))
        return generate_world(world_seed, **kwargs).scenario()
    if seed is None:
        return load_scenario(source)
    return load_scenario(source, seed=seed)


def record_case(name: str, out: str) -> dict[str, Any]:
    """Run one case, write its trace and outcome under `out`, and return the outcome."""
    from cotransport import Simulation

    source, seed, cap = CASES[name]
    scenario = _scenario(source, seed)
    trace = Path(out) / f"{name}.jsonl.gz"
    sim = Simulation(scenario, trace_path=trace)
    while not sim.done and (cap is None or sim.cycle < cap):
        sim.step()
    result = sim.finish(None if sim.done else "capped", "" if sim.done else f"{cap} cycles")
    s = result.summary
    outcome = {k: s[k] for k in ("status", "reason", "time_s", "cycles", "object_path_m",
                                 "objects")}
    outcome["planning_median_s"] = s["planning_time_s"]["median"]
    (Path(out) / f"{name}.json").write_text(json.dumps(outcome, indent=1) + "\n")
    return outcome


def cmd_record(out: Path, cases: list[str], jobs: int) -> None:
    out.mkdir(parents=True, exist_ok=True)
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        for name, outcome in zip(cases, pool.map(record_case, cases, [str(out)] * len(cases)),
                                 strict=True):
            print(f"{name}: {outcome['status']} at {outcome['time_s']} s, "
                  f"{outcome['cycles']} cycles, path {outcome['object_path_m']} m, "
                  f"planning median {outcome['planning_median_s']:.3f} s", flush=True)


def _diffs(a: Any, b: Any, path: str) -> Iterator[str]:
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b), key=str):
            if k not in a:
                yield f"{path}.{k}: only in the new run"
            elif k not in b:
                yield f"{path}.{k}: only in the baseline"
            else:
                yield from _diffs(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            yield f"{path}: length {len(a)} != {len(b)}"
        for i, (x, y) in enumerate(zip(a, b, strict=False)):
            yield from _diffs(x, y, f"{path}[{i}]")
    elif a != b or type(a) is not type(b):  # 1 and 1.0 are written differently
        yield f"{path}: {str(a)[:80]} != {str(b)[:80]}"


def compare_case(base: Path, new: Path, name: str, limit: int = 8) -> list[str]:
    """The differences between one case's two runs (empty when identical)."""
    from cotransport.trace import Trace

    out: list[str] = []
    ob, on = (json.loads((d / f"{name}.json").read_text()) for d in (base, new))
    ob.pop("planning_median_s", None)
    on.pop("planning_median_s", None)
    out += [f"outcome{d[len('x'):]}" for d in _diffs(ob, on, "x")]
    tb, tn = (Trace.load(d / f"{name}.jsonl.gz") for d in (base, new))
    hb, hn = ({k: v for k, v in t.header.items() if k not in IGNORED_HEADER} for t in (tb, tn))
    # Where the file was read from (the baseline's is a temporary worktree) and its prose
    # description (text for people, which no run reads) may differ.
    for h in (hb, hn):
        if isinstance(h.get("scenario"), dict):
            h["scenario"] = {k: v for k, v in h["scenario"].items()
                             if k not in IGNORED_SCENARIO}
    out += [f"header{d[len('x'):]}" for d in _diffs(hb, hn, "x")]
    if len(tb.records) != len(tn.records):
        out.append(f"records: {len(tb.records)} != {len(tn.records)}")
    # A baseline before format 8 has no `terms` and no `truth_id` (additions: the records
    # are otherwise the same), so the new side is compared without them.
    fmt = tb.header.get("format", 1)
    before_8 = isinstance(fmt, int) and fmt < 8
    for rb, rn in zip(tb.records, tn.records, strict=False):
        a = {k: v for k, v in rb.to_dict().items() if k not in IGNORED_RECORD}
        b = {k: v for k, v in rn.to_dict().items() if k not in IGNORED_RECORD}
        if before_8:
            b.pop("terms", None)
            for ob in b.get("known_obstacles", []):
                ob.pop("truth_id", None)
        out += [f"cycle {rb.cycle}{d[len('x'):]}" for d in _diffs(a, b, "x")]
        if len(out) >= limit:
            break
    return out[:limit]


def cmd_compare(base: Path, new: Path, cases: list[str]) -> int:
    bad = 0
    for name in cases:
        if not (base / f"{name}.json").exists() or not (new / f"{name}.json").exists():
            print(f"{name}: missing on one side")
            bad += 1
            continue
        diffs = compare_case(base, new, name)
        o = json.loads((new / f"{name}.json").read_text())
        ob = json.loads((base / f"{name}.json").read_text())
        speed = f"planning median {ob['planning_median_s']:.3f} -> {o['planning_median_s']:.3f} s"
        if diffs:
            bad += 1
            print(f"{name}: DIFFERENT ({speed})")
            for d in diffs:
                print(f"    {d}")
        else:
            print(f"{name}: identical ({o['status']}, {o['time_s']} s, {o['cycles']} cycles; "
                  f"{speed})")
    print(f"{len(cases) - bad} of {len(cases)} cases identical")
    return 1 if bad else 0


def _record_at(ref: str, out: Path, cases: list[str], jobs: int) -> None:
    """Record the cases with the code of git ref `ref` (its src/, in a temporary worktree)."""
    tmp = Path(tempfile.mkdtemp(prefix="identity-"))
    wt = tmp / "wt"
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(wt), ref],
                   check=True, capture_output=True)
    try:
        # The ref's src/ first on the path; its shipped scenarios and paper.yaml are then
        # found beside it (cotransport.shipped, cotransport.params read the checkout's).
        env = {**os.environ, "PYTHONPATH": str(wt / "src")}
        subprocess.run([sys.executable, str(Path(__file__).resolve()), "record", "--out",
                        str(out), "--case", ",".join(cases), "--jobs", str(jobs)],
                       check=True, env=env)
    finally:
        subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(wt)],
                       capture_output=True)
        shutil.rmtree(tmp, ignore_errors=True)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    rec = sub.add_parser("record")
    rec.add_argument("--out", type=Path, required=True)
    rec.add_argument("--case", default=",".join(CASES))
    rec.add_argument("--jobs", type=int, default=2)
    cmp_ = sub.add_parser("compare")
    cmp_.add_argument("base", type=Path)
    cmp_.add_argument("new", type=Path)
    cmp_.add_argument("--case", default=",".join(CASES))
    chk = sub.add_parser("check")
    chk.add_argument("--ref", default="a8ac692")
    chk.add_argument("--case", default=",".join(CASES))
    chk.add_argument("--jobs", type=int, default=2)
    chk.add_argument("--out", type=Path, help="where to record the working tree's runs")
    args = ap.parse_args(argv)
    cases = [c for c in args.case.split(",") if c]
    unknown = [c for c in cases if c not in CASES]
    if unknown:
        print(f"identity.py: --case: unknown case {unknown[0]!r}; known: {', '.join(CASES)}",
              file=sys.stderr)
        return 2
    if args.cmd == "record":
        cmd_record(args.out, cases, args.jobs)
        return 0
    if args.cmd == "compare":
        return cmd_compare(args.base, args.new, cases)
    base = CACHE / args.ref
    missing = [c for c in cases if not (base / f"{c}.json").exists()]
    if missing:
        print(f"recording the baseline at {args.ref} ({len(missing)} cases) in {base}")
        _record_at(args.ref, base, missing, args.jobs)
    new = args.out or Path(tempfile.mkdtemp(prefix="identity-new-"))
    print(f"recording the working tree in {new}")
    cmd_record(new, cases, args.jobs)
    return cmd_compare(base, new, cases)


if __name__ == "__main__":
    sys.exit(main())
