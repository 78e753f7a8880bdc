"""Path planning and sensing per cycle as the team grows.

    python benchmarks/bench_paths.py [--robots 16,64,128,256] [--cycles 5] [--seed 1]
                                     [--work DIR]

Generated worlds scaled up (`cotransport generate`, family `any`, no noise), the floor's
longer side 12 m x sqrt(robots / 4) (the area grows with the team), robots / 2 boxes and
robots / 16 walls. The generator's own limits (64 robots, 100 m) are lifted here for the
bigger worlds; each world is written to --work and reused on the next run. Each world runs
--cycles planning cycles from its start; printed per size: `routing.shortest_path`
(calls per cycle, ms per cycle median and max, the slowest call) and
`SimZenDriver.shoot` (shots per cycle, ms per cycle median and max, us per shot), and
the planning step (Steps 1-6) per cycle.

The same file runs against any checkout (it uses the public modules only): for a before /
after table run it with PYTHONPATH pointing at each. Figures are printed, never asserted;
record them with the machine and its load (`uptime`) in docs/performance.md.
"""

from __future__ import annotations

import argparse
import functools
import os
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from cotransport import Simulation, load_scenario
from cotransport.world.zen import SimZenDriver
from cotransport.worldgen import families as worldgen
from cotransport.worldgen import generate_world
from machine import machine

ROOT = Path(__file__).resolve().parents[1]


def world_file(robots: int, seed: int, work: Path) -> Path:
    """The scaled-up world for `robots` (generated once, then read back)."""
    size = round(12.0 * (robots / 4.0) ** 0.5)
    path = work / f"scaled-{robots}-seed{seed}.yaml"
    if not path.exists():
        # Lift the generator's limits (meant to keep `cotransport generate` quick).
        worldgen.LIMITS.update(
            robots=(2, 10_000), boxes=(0, 10_000), walls=(0, 1_000), size=(4.0, 1_000.0)
        )
        world = generate_world(
            seed,
            robots=robots,
            boxes=robots // 2,
            walls=max(2, robots // 16),
            size=float(size),
            noise=False,
        )
        work.mkdir(parents=True, exist_ok=True)
        path.write_text(world.yaml_text(str(path)))
    return path


class Clock:
    """Wall time spent in one function, per cycle."""

    def __init__(self) -> None:
        self.calls = 0
        self.total = 0.0
        self.slowest = 0.0
        self.per_cycle: list[tuple[int, float]] = []

    def wrap(self, fn: Callable[..., Any]) -> Callable[..., Any]:
        @functools.wraps(fn)
        def timed(*args: Any, **kwargs: Any) -> Any:
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                dt = time.perf_counter() - t0
                self.calls += 1
                self.total += dt
                self.slowest = max(self.slowest, dt)

        return timed

    def cut(self) -> None:
        self.per_cycle.append((self.calls, self.total))
        self.calls, self.total = 0, 0.0


def bench(path: Path, cycles: int) -> dict[str, Any]:
    scenario = load_scenario(path)
    paths, shots = Clock(), Clock()
    # Every planner module that imported shortest_path by name.
    for name, module in list(sys.modules.items()):
        if name.startswith("cotransport.planner") and hasattr(module, "shortest_path"):
            module.shortest_path = paths.wrap(module.shortest_path)
    real_shoot = SimZenDriver.shoot
    SimZenDriver.shoot = shots.wrap(real_shoot)  # type: ignore[method-assign]
    try:
        sim = Simulation(scenario)
        plan: list[float] = []
        for _ in range(cycles):
            if sim.done:
                break
            paths.cut()
            shots.cut()
            wall = sim.step().wall
            assert wall is not None
            plan.append(wall.planning_time_s)
        paths.cut()
        shots.cut()
    finally:
        SimZenDriver.shoot = real_shoot  # type: ignore[method-assign]
        for name, module in list(sys.modules.items()):
            if name.startswith("cotransport.planner") and hasattr(module, "shortest_path"):
                module.shortest_path = getattr(
                    module.shortest_path, "__wrapped__", module.shortest_path
                )
    # per_cycle[0] is empty (before the first cycle); a cycle's shots follow its plan.
    p = paths.per_cycle[1:]
    s = shots.per_cycle[1:]
    n_shots = sum(c for c, _ in s)
    return {
        "robots": len(scenario.robots),
        "obstacles": len(scenario.obstacles),
        "size": scenario.world_size,
        "cycles": len(plan),
        "path_calls": statistics.mean(c for c, _ in p),
        "path_med": 1e3 * statistics.median(t for _, t in p),
        "path_max": 1e3 * max(t for _, t in p),
        "path_call_max": 1e3 * paths.slowest,
        "shots": statistics.mean(c for c, _ in s),
        "shoot_med": 1e3 * statistics.median(t for _, t in s),
        "shoot_max": 1e3 * max(t for _, t in s),
        "per_shot_us": 1e6 * sum(t for _, t in s) / max(n_shots, 1),
        "plan_med": 1e3 * statistics.median(plan),
        "plan_max": 1e3 * max(plan),
    }


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", default="16,64,128,256", help="team sizes (comma-separated)")
    ap.add_argument("--cycles", type=int, default=5, help="planning cycles per world")
    ap.add_argument("--seed", type=int, default=1, help="generator seed")
    ap.add_argument(
        "--work",
        type=Path,
        default=ROOT / "benchmarks" / "results" / "scaled",
        help="where the generated worlds are kept",
    )
    args = ap.parse_args(argv)
    import cotransport

    print(
        f"machine: {machine()}; load {os.getloadavg()[0]:.1f}; "
        f"cotransport from {Path(cotransport.__file__).parent}"
    )
    head = (
        f"{'robots':>6} {'obst':>5} {'floor m':>11} {'cyc':>3} | {'path calls':>10} "
        f"{'ms/cycle med':>12} {'max':>8} {'call max':>8} | {'shots':>5} "
        f"{'ms/cycle med':>12} {'max':>7} {'us/shot':>7} | {'plan med':>8} {'max':>8}"
    )
    print(head)
    print("-" * len(head))
    for n in (int(v) for v in args.robots.split(",")):
        r = bench(world_file(n, args.seed, args.work), args.cycles)
        floor = f"{r['size'][0]:g} x {r['size'][1]:g}"
        print(
            f"{r['robots']:>6} {r['obstacles']:>5} {floor:>11} {r['cycles']:>3} | "
            f"{r['path_calls']:>10.1f} {r['path_med']:>12.1f} {r['path_max']:>8.1f} "
            f"{r['path_call_max']:>8.1f} | {r['shots']:>5.0f} {r['shoot_med']:>12.1f} "
            f"{r['shoot_max']:>7.1f} {r['per_shot_us']:>7.0f} | {r['plan_med']:>8.1f} "
            f"{r['plan_max']:>8.1f}",
            flush=True,
        )


if __name__ == "__main__":
    main()
