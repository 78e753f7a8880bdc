"""Timing of Step 4 (Sec. III-C): the weight matrix and the 0-1 program, 4 to 128 robots.

Run `python benchmarks/bench_assignment.py [--repeats N] [--seed S]`. For each group size
it builds a fixed-seed problem with about three instances per robot, mixed as the
templates of Table I would make them:

- search around (sensing, P=1): 5n/8 required groups (N_min = 5n/8) plus n optional
  look-ahead instances (N_max = N_min + N_freerob);
- displace obstacle (sensing + acting, P=2): n/4 boxes, all required (N_min = n/4);
- handle an object (acting, P=3): n grasp positions (N_max = N_freerob), all required,
  N_min = 2.

It prints the median and the maximum over the repeats of the weight-matrix time and of
the solve time, with HiGHS's presolve off (the default of `assign`) and on, and the
median planning-step time (weights + solve). Times are wall-clock; the solve's process
time is shown too, as a shared machine inflates wall-clock. No asserts.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np
from shapely.geometry import Polygon, box

from cotransport.geometry import rect_polygon
from cotransport.planner.assignment import assign
from cotransport.planner.belief import RobotState
from cotransport.planner.instances import Ability, TaskInstance
from cotransport.planner.weights import c_num, weight_matrix

PRIO = {"search": 1, "displace": 2, "handle": 3}
C_SURP = {"search": 1.0, "displace": 1.0, "handle": 4.0}
C_LACK = {"search": 8.0, "displace": 8.0, "handle": 1.0}


def make_problem(n: int, seed: int) -> tuple[list[TaskInstance], list[RobotState],
                                              dict[str, int], list[Polygon]]:
    """A random but realistic problem for `n` free robots (see the module docstring)."""
    rng = np.random.default_rng(seed)
    side = 4.0 * math.sqrt(n)  # keep the density of robots roughly constant
    centre = (side / 2, side / 2)
    obj = rect_polygon((*centre, 0.0), (0.3 * side, 0.15 * side))

    def pt() -> tuple[float, float]:
        return (float(rng.uniform(0, side)), float(rng.uniform(0, side)))

    robots = [RobotState(f"r{j}", (*pt(), 0.0)) for j in range(n)]
    insts: list[TaskInstance] = []
    n_groups, n_boxes = max(1, 5 * n // 8), max(1, n // 4)
    for g in range(n_groups):
        insts.append(TaskInstance(f"s{g}", "search", Ability.SENSE, 1, True, pt(),
                                  float(rng.uniform(5, 10))))
    for g in range(n):
        insts.append(TaskInstance(f"la{g}", "search", Ability.SENSE, 1, False, pt(),
                                  float(rng.uniform(1, 5))))
    boxes = []
    for b in range(n_boxes):
        c = pt()
        boxes.append(box(c[0] - 0.3, c[1] - 0.2, c[0] + 0.3, c[1] + 0.2))
        insts.append(TaskInstance(f"d{b}", "displace", Ability.BOTH, 2, True, c, 1.0,
                                  "indefinite"))
    x0, y0, x1, y1 = obj.bounds
    for h in range(n):
        # grasp positions around the object's border, a robot radius outside
        t = h / n
        per = 2 * ((x1 - x0) + (y1 - y0))
        s = t * per
        if s < x1 - x0:
            g = (x0 + s, y0 - 0.2)
        elif s < (x1 - x0) + (y1 - y0):
            g = (x1 + 0.2, y0 + s - (x1 - x0))
        elif s < 2 * (x1 - x0) + (y1 - y0):
            g = (x1 - (s - (x1 - x0) - (y1 - y0)), y1 + 0.2)
        else:
            g = (x0 - 0.2, y1 - (s - 2 * (x1 - x0) - (y1 - y0)))
        insts.append(TaskInstance(f"h{h}", "handle", Ability.ACT, 3, True, g))
    n_min = {"search": n_groups, "displace": n_boxes, "handle": 2}
    walls = [box(side * 0.1, side * 0.8, side * 0.4, side * 0.82)]
    return insts, robots, n_min, [obj, *boxes, *walls]


def bench(n: int, repeats: int, seed: int) -> dict[str, object]:
    insts, robots, n_min, occ = make_problem(n, seed)
    cn = {k: c_num(C_SURP[k], C_LACK[k], n, n_min[k]) for k in PRIO}
    ids = [r.id for r in robots]
    t_w, t_off, cpu_off, t_on = [], [], [], []
    w = weight_matrix(insts, robots, cn, occ, C0=100.0, C1=1.0, alpha_occluded=10.0,
                      robot_radius=0.2)
    assign(insts, ids, w, n_min)  # warm-up: first calls pay for imports and caches
    for k in range(repeats):
        t0 = time.perf_counter()
        w = weight_matrix(insts, robots, cn, occ, C0=100.0, C1=1.0, alpha_occluded=10.0,
                          robot_radius=0.2)
        t_w.append(time.perf_counter() - t0)
        t0, c0 = time.perf_counter(), time.process_time()
        off = assign(insts, ids, w, n_min, time_limit=30.0, presolve=False)
        t_off.append(time.perf_counter() - t0)
        cpu_off.append(time.process_time() - c0)
        if k < max(1, repeats // 3):  # presolve on is slow: fewer repeats
            t0 = time.perf_counter()
            on = assign(insts, ids, w, n_min, time_limit=30.0, presolve=True)
            t_on.append(time.perf_counter() - t0)
            if on.status == "optimal" and not math.isclose(on.objective, off.objective,
                                                           rel_tol=1e-9, abs_tol=1e-6):
                print(f"  !! n={n}: presolve on/off optima differ: {on.objective} vs "
                      f"{off.objective}")
    step = [a + b for a, b in zip(t_w, t_off, strict=True)]
    return {"n": n, "inst": len(insts), "w": t_w, "off": t_off, "cpu": cpu_off, "on": t_on,
            "step": step, "status": off.status, "on_status": on.status,
            "relaxed": ",".join(off.relaxed) or "-"}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--seed", type=int, default=2002)
    ap.add_argument("--sizes", type=lambda s: [int(x) for x in s.split(",")],
                    default=[4, 16, 64, 128])
    args = ap.parse_args()

    def ms(xs: list[float]) -> str:
        return f"{1e3 * statistics.median(xs):7.1f} {1e3 * max(xs):7.1f}"

    print(f"repeats {args.repeats} (presolve on: {max(1, args.repeats // 3)}), "
          f"seed {args.seed}; wall-clock ms, median and max; cpu = process time, median")
    head = (f"{'robots':>6} {'inst':>5} | {'weights':>15} | {'solve, presolve off':>15} "
            f"{'cpu':>7} | {'step':>7} | {'solve, presolve on':>18} | status (off / on), relaxed")
    print(head)
    print("-" * len(head))
    for n in args.sizes:
        r = bench(n, args.repeats, args.seed)
        on = r["on"]
        on_s = f"{1e3 * statistics.median(on):9.1f} {1e3 * max(on):8.1f}"
        print(f"{r['n']:>6} {r['inst']:>5} | {ms(r['w']):>15} | {ms(r['off']):>15} "
              f"{1e3 * statistics.median(r['cpu']):7.1f} | "
              f"{1e3 * statistics.median(r['step']):7.1f} | {on_s:>18} | "
              f"{r['status']} / {r['on_status']}, {r['relaxed']}")


if __name__ == "__main__":
    main()
