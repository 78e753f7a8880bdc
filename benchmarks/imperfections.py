"""sim1-3 with the experiment's imperfections (Sec. VI: noise and drift), over seeds.

    python benchmarks/imperfections.py [--seeds 10] [--jobs 2]

Each of the paper's three simulations is run with Sec. VI's imperfections added: sensor
position noise 0.1 m, odometry drift 0.02 m/m, landmark noise 0.01 m, landmark
correction on and the localize task (the paper's task (2)) in the task list, exactly as
`scenarios/experiment.yaml` has them. The outcome per seed goes to docs/imperfections.md
(written atomically); figures are printed, never asserted.
"""

from __future__ import annotations

import argparse
import datetime as dt
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import yaml

from cotransport.trace import atomic_write_text
from machine import machine

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "imperfections.md"
SCENARIOS = ("sim1", "sim2", "sim3")
IMPERFECTIONS = {"sensor.position_noise": 0.1, "odometry.drift": 0.02,
                 "sensor.landmark_noise": 0.01, "odometry.landmark_correction": True}


def with_imperfections(name: str) -> dict[str, Any]:
    """The scenario's mapping with the experiment's imperfections and the localize task."""
    data = yaml.safe_load((ROOT / "scenarios" / f"{name}.yaml").read_text())
    data["params"] = {**(data.get("params") or {}), **IMPERFECTIONS}
    # The question is whether they reach the goal, not by when: with the localize task
    # and noisy search the team is slower (sim2's two robots by about half), so the run
    # gets twice the noise-free scenario's time limit, the same rule for all three.
    data["duration"] = 2 * float(data["duration"])
    tasks = list(data.get("tasks") or ["search", "displace", "handle"])
    data["tasks"] = [*tasks, "localize"] if "localize" not in tasks else tasks
    return data


def run(name: str, seed: int) -> tuple[str, int, str, float, str]:
    from cotransport import Simulation
    from cotransport.scenario import scenario_from_dict

    scenario = scenario_from_dict(with_imperfections(name), file=f"scenarios/{name}.yaml",
                                  seed=seed)
    result = Simulation(scenario).run()
    return name, seed, result.status, float(result.summary["time_s"]), result.reason


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    t0 = time.perf_counter()
    jobs = [(n, s) for n in SCENARIOS for s in range(1, args.seeds + 1)]
    with ProcessPoolExecutor(args.jobs) as pool:
        rows = list(pool.map(run, *zip(*jobs, strict=True)))
    for r in rows:
        print(*r[:4])
    lines = [
        "# sim1-3 with the experiment's imperfections",
        "",
        f"`python benchmarks/imperfections.py --seeds {args.seeds}` on "
        f"{dt.datetime.now(dt.UTC):%Y-%m-%d %H:%M} UTC; {machine()}; "
        f"{time.perf_counter() - t0:.0f} s of wall time.",
        "",
        "Each simulation with sensor.position_noise 0.1 m, odometry.drift 0.02 m/m, "
        "sensor.landmark_noise 0.01 m, odometry.landmark_correction on and the localize "
        "task added (Sec. VI's imperfections, as scenarios/experiment.yaml has them). "
        "Each run has twice its scenario's time limit: the question is whether the team "
        "reaches the goal with them, not by when (sim2's two robots are the slowest).",
        "",
        "| scenario | seeds | reached | time to goal, s (median / max) | not reached |",
        "|---|---:|---:|---:|---|",
    ]
    for n in SCENARIOS:
        mine = [r for r in rows if r[0] == n]
        ok = sorted(r[3] for r in mine if r[2] == "reached")
        med = f"{ok[len(ok) // 2]:.0f} / {ok[-1]:.0f}" if ok else "-"
        bad = ", ".join(f"seed {r[1]}: {r[2]} ({r[4]})" for r in mine if r[2] != "reached")
        lines.append(f"| {n} | {len(mine)} | {len(ok)} | {med} | {bad or '-'} |")
    atomic_write_text(DOC, "\n".join(lines) + "\n")
    print(f"wrote {DOC}")


if __name__ == "__main__":
    main()
