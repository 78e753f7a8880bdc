"""Sweep efficiency: the same 40-run sweep on 1 worker and on one worker per core.

    python benchmarks/bench_sweep.py [--runs 40] [--duration 120] [--scenario sim2] [--threads]

The runs are one scenario with the experiment's noise (so each seed is a different run)
cut to `--duration` s. Each cluster (the one `cotransport sweep` starts,
`cotransport.study_cluster`: single-threaded worker processes) is started and warmed
(imports done, here and in the workers) before its clock starts; the clock stops when
the table is written. Parallel efficiency = T(1 worker) / (n x T(n workers)); the target
is 90 % on 2 cores. "workers busy" is the summed run time over n x wall: 1 minus it is
what the engine itself loses (scheduling, writing rows, the table). Figures are printed,
never asserted; record them in docs/performance.md with the machine and its load (the
2-core VM is shared).
"""

from __future__ import annotations

import argparse
import logging
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def timed(n_workers: int, spec: dict, out: Path, *, threads: bool = False
          ) -> tuple[float, float, float, int]:
    """The sweep on the cluster `cotransport sweep` makes (`SweepCluster`: worker
    processes that never import this script), or with `threads` on one process of
    `n_workers` threads (LocalCluster(processes=False): what the GIL allows)."""
    from dask.distributed import Client, LocalCluster

    from cotransport.study import _warm, sweep
    from cotransport.study_cluster import start_cluster

    if threads:
        cluster = LocalCluster(n_workers=1, threads_per_worker=n_workers, processes=False,
                               dashboard_address=None, silence_logs=logging.ERROR)
        client = Client(cluster)
    else:
        client, cluster = start_cluster(n_workers)
    try:
        client.run(_warm)
        t0, c0 = time.perf_counter(), time.process_time()
        df = sweep(spec, out, client=client)
        wall, here = time.perf_counter() - t0, time.process_time() - c0
    finally:
        client.close()
        cluster.close()
    # A thread's cpu_s is its whole process's: the threads' CPU is this process's.
    cpu = here if threads else float(df["cpu_s"].sum())
    return (wall, float(df["wall_s"].sum()), cpu, int((df["status"] == "error").sum()))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=40)
    ap.add_argument("--duration", type=float, default=120.0)
    ap.add_argument("--scenario", default="sim2")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--threads", action="store_true",
                    help="also time one process of --workers threads (the GIL's share)")
    args = ap.parse_args()
    spec = {"name": "bench", "scenarios": [str(ROOT / "scenarios" / f"{args.scenario}.yaml")],
            "seeds": {"from": 1, "count": args.runs}, "duration": args.duration,
            "params": {"sensor.position_noise": 0.1, "odometry.drift": 0.02}}
    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python "
          f"{platform.python_version()}; {args.runs} runs of {args.scenario} cut to "
          f"{args.duration:g} s; load average before {os.getloadavg()[0]:.2f}")
    import pandas  # noqa: F401  (the table's imports, once, before either clock)
    import pyarrow  # noqa: F401

    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        for n in (1, args.workers):
            wall, busy, cpu, errors = timed(n, spec, Path(tmp) / f"w{n}")
            results[n] = (wall, cpu)
            print(f"{n} worker(s): {wall:7.2f} s wall, runs {busy:7.2f} s wall and "
                  f"{cpu:7.2f} s CPU summed ({cpu / wall:.2f} cores busy), workers busy "
                  f"{busy / (n * wall):4.0%}, "
                  f"{args.runs / wall:5.2f} runs/s, {errors} errors, load average now "
                  f"{os.getloadavg()[0]:.2f}")
        if args.threads:
            wall, busy, cpu, errors = timed(args.workers, spec, Path(tmp) / "threads",
                                            threads=True)
            print(f"1 process of {args.workers} threads: {wall:7.2f} s wall, runs "
                  f"{busy:7.2f} s wall summed, {cpu:7.2f} s CPU ({cpu / wall:.2f} cores "
                  f"busy), {args.runs / wall:5.2f} runs/s, {errors} "
                  f"errors, load average now {os.getloadavg()[0]:.2f}; speed-up "
                  f"{results[1][0] / wall:.2f} over 1 worker process")
    n = args.workers
    (w1, c1), (wn, cn) = results[1], results[n]
    print(f"speed-up {w1 / wn:.2f} on {n} workers; parallel efficiency {w1 / (n * wn):.0%} "
          f"(target 90 %); CPU per run {c1 / args.runs:.2f} s and {cn / args.runs:.2f} s "
          "(a low efficiency at equal CPU per run means the cores were shared)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
