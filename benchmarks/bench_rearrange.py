"""How long a push sequence takes to plan (`cotransport.planner.rearrange.plan_pushes`).

    python benchmarks/bench_rearrange.py [--layouts 20] [--boxes 2,4,6,8] [--seed 0]

The planner runs the search only when no route is known and the layout has changed, so
what matters is the cost of one search at its budget (4 pushes, 30 expanded states). Each
layout is a corridor 1.6 m wide along y = 3, walled above and below except for pockets,
with boxes dropped at random (seeded) in the corridor and the pockets, none overlapping.
For each box count this prints the median and the largest time of one search, and how
many searches found a sequence, gave up at the budget, or had nothing to do. Figures are
recorded in docs/performance.md with the machine.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np
import shapely
from shapely.geometry import Polygon, box

from cotransport.planner.rearrange import plan_pushes
from machine import machine

RADIUS = 0.2
CLEARANCE = 0.25
WORKSPACE = box(0.0, 0.0, 12.0, 6.0)
AREA = box(0.5, 2.6, 11.5, 3.4)  # what the formation sweeps along the corridor


def layout(rng: np.random.Generator, n: int) -> tuple[dict[str, Polygon], Polygon]:
    """Walls with pockets, and `n` boxes 0.6 x 0.4 m in the corridor and the pockets."""
    walls = [box(0.0, 1.6, 12.0, 2.0), box(0.0, 4.0, 12.0, 4.4)]
    for x in rng.uniform(1.0, 11.0, size=3):  # pockets: gaps 1 m wide in the walls
        walls = [w.difference(box(x - 0.5, 1.5, x + 0.5, 4.5)) for w in walls]
    fixed = shapely.union_all(walls)
    boxes: dict[str, Polygon] = {}
    tries = 0
    while len(boxes) < n and tries < 1000:
        tries += 1
        x, y = rng.uniform(0.8, 11.2), rng.uniform(1.9, 4.1)
        th = rng.uniform(0.0, np.pi)
        c, s = np.cos(th), np.sin(th)
        corners = [(x + c * dx - s * dy, y + s * dx + c * dy)
                   for dx, dy in ((-0.3, -0.2), (0.3, -0.2), (0.3, 0.2), (-0.3, 0.2))]
        poly = Polygon(corners)
        if poly.intersects(fixed) or any(poly.distance(b) < 0.05 for b in boxes.values()):
            continue
        boxes[f"ob{len(boxes) + 1}"] = poly
    return boxes, fixed


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--layouts", type=int, default=20)
    ap.add_argument("--boxes", default="2,4,6,8")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    counts = [int(k) for k in args.boxes.split(",")]
    print(f"machine: {machine()}; load {os.getloadavg()[0]:.1f}; {args.layouts} layouts "
          f"per count, seed {args.seed}")
    print("| boxes | median s | max s | found | budget out | nothing to do |")
    print("|---:|---:|---:|---:|---:|---:|")
    for n in counts:
        rng = np.random.default_rng([args.seed, n])
        times, found, out, none = [], 0, 0, 0
        for _ in range(args.layouts):
            boxes, fixed = layout(rng, n)
            t0 = time.perf_counter()
            steps = plan_pushes(boxes, fixed, WORKSPACE, AREA, CLEARANCE, RADIUS)
            times.append(time.perf_counter() - t0)
            if steps is None:
                out += 1
            elif steps:
                found += 1
            else:
                none += 1
        print(f"| {n} | {statistics.median(times):.3f} | {max(times):.3f} | {found} | "
              f"{out} | {none} |")


if __name__ == "__main__":
    main()
