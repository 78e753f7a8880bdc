"""Timing of Step 4 (Sec. III-C): the weight matrix and the 0-1 program, 4 to 128 robots.

Run `python benchmarks/bench_assignment.py [--repeats N] [--seed S] [--sizes 4,16,...]`.
For each group size it builds a fixed-seed problem with about three instances per robot,
mixed as the templates of Table I would make them:

- search around (sensing, P=1): 5n/8 required groups (N_min = 5n/8) plus n optional
  look-ahead instances (N_max = N_min + N_freerob);
- displace obstacle (sensing + acting, P=2): n/4 boxes, all required (N_min = n/4);
- handle an object (acting, P=3): n grasp positions (N_max = N_freerob), all required,
  N_min = 2.

It prints the median and the maximum over the repeats (wall-clock ms) of

- weights: `weight_matrix` as it is, and "before": `weight_matrix` with the earlier
  occlusion test (shapely segments against the prepared union of the buffered occluders,
  kept here as `occlusion_before`); `occ diff` counts the w_ij on which the two disagree
  (the old test approximated the arcs of the grown occluders);
- solve: `assign` as it is (shortcuts 1-5 of `assignment`; cpu = its process time,
  median, as a shared machine inflates wall-clock), "plain milp": the earlier program
  (shortcuts 4 and 5 off: HiGHS's branch-and-bound on every pair), "pruned milp":
  shortcut 4 on, the LP stage off;
- step: weights + solve, as they are;
- presolve on: `assign` with HiGHS's presolve on (fewer repeats).

Every variant must reach the same optimum; a line starting "!!" says where one does not.
No asserts.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from collections.abc import Callable, Sequence
from unittest import mock

import numpy as np
import shapely
from shapely.geometry import Polygon, box
from shapely.geometry.base import BaseGeometry

from cotransport.geometry import rect_polygon
from cotransport.planner import assignment, weights
from cotransport.planner.assignment import Assignment, assign
from cotransport.planner.belief import RobotState
from cotransport.planner.instances import Ability, TaskInstance
from cotransport.planner.weights import c_num, weight_matrix

PRIO = {"search": 1, "displace": 2, "handle": 3}
C_SURP = {"search": 1.0, "displace": 1.0, "handle": 4.0}
C_LACK = {"search": 8.0, "displace": 8.0, "handle": 1.0}
KW = {"C0": 100.0, "C1": 1.0, "alpha_occluded": 10.0, "robot_radius": 0.2}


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


def occlusion_before(robot_xy: np.ndarray, target_xy: np.ndarray,
                     occluders: Sequence[BaseGeometry], *, robot_radius: float,
                     graze: float = 0.05) -> np.ndarray:
    """The earlier `weights.occlusion_matrix`, for the "before" column: shortened segments
    tested against the prepared union of the occluders buffered by robot_radius - graze
    (8 segments a quarter circle), the pairs with an exclusion refined by an STRtree."""
    n_t, n_r = len(target_xy), len(robot_xy)
    occluded = np.zeros((n_t, n_r), dtype=bool)
    occ = np.asarray([g for g in occluders if g is not None and not g.is_empty], dtype=object)
    if n_t == 0 or n_r == 0 or len(occ) == 0:
        return occluded
    m = len(occ)
    delta = target_xy[:, None, :] - robot_xy[None, :, :]
    d = np.hypot(delta[..., 0], delta[..., 1])
    ti, rj = np.nonzero(d > 2.0 * robot_radius)
    if len(ti) == 0:
        return occluded
    u = delta[ti, rj] / d[ti, rj, None]
    a = robot_xy[rj] + robot_radius * u
    b = target_xy[ti] - robot_radius * u
    segments = shapely.linestrings(np.stack([a, b], axis=1))
    grown = shapely.buffer(occ, max(0.0, robot_radius - graze), quad_segs=8)
    raw_tree = shapely.STRtree(occ)
    t_in, t_occ = raw_tree.query(shapely.points(target_xy), predicate="within")
    r_in, r_occ = raw_tree.query(shapely.points(robot_xy), predicate="within")
    special = np.isin(ti, t_in) | np.isin(rj, r_in)
    union = shapely.union_all(grown)
    shapely.prepare(union)
    hit = shapely.intersects(union, segments)
    plain = np.flatnonzero(hit & ~special)
    occluded[ti[plain], rj[plain]] = True
    spec = np.flatnonzero(hit & special)
    if len(spec):
        s_idx, o_idx = shapely.STRtree(grown).query(segments[spec])
        seg = spec[s_idx]
        keep = ~np.isin(ti[seg] * m + o_idx, t_in * m + t_occ)
        keep &= ~np.isin(rj[seg] * m + o_idx, r_in * m + r_occ)
        seg, o_idx = seg[keep], o_idx[keep]
        shapely.prepare(grown)
        hit2 = shapely.intersects(grown[o_idx], segments[seg])
        occluded[ti[seg[hit2]], rj[seg[hit2]]] = True
    return occluded


def weights_before(insts: Sequence[TaskInstance], robots: Sequence[RobotState],
                   cn: dict[str, float], occ: Sequence[BaseGeometry]) -> np.ndarray:
    """`weight_matrix` with `occlusion_before` in place of `occlusion_matrix`."""
    with mock.patch.object(weights, "occlusion_matrix", occlusion_before):
        return weight_matrix(insts, robots, cn, occ, **KW)


def timed(f: Callable[[], Assignment], wall: list[float], cpu: list[float] | None = None
          ) -> Assignment:
    t0, c0 = time.perf_counter(), time.process_time()
    res = f()
    wall.append(time.perf_counter() - t0)
    if cpu is not None:
        cpu.append(time.process_time() - c0)
    return res


def bench(n: int, repeats: int, seed: int) -> dict[str, object]:
    insts, robots, n_min, occ = make_problem(n, seed)
    cn = {k: c_num(C_SURP[k], C_LACK[k], n, n_min[k]) for k in PRIO}
    ids = [r.id for r in robots]
    t: dict[str, list[float]] = {k: [] for k in ("w", "w0", "new", "cpu", "plain", "pruned",
                                                "on")}
    w = weight_matrix(insts, robots, cn, occ, **KW)
    assign(insts, ids, w, n_min)  # warm-up: first calls pay for imports and caches
    optima: dict[str, float] = {}
    res: dict[str, Assignment] = {}

    def variant(name: str, lp_first: bool, pruning: bool, presolve: bool = False) -> None:
        with mock.patch.object(assignment, "LP_FIRST", lp_first), \
                mock.patch.object(assignment, "EXACT_PRUNING", pruning):
            r = timed(lambda: assign(insts, ids, w, n_min, time_limit=30.0,
                                     presolve=presolve), t[name], t["cpu"] if name == "new"
                      else None)
        res[name] = r
        if r.status == "optimal":
            optima.setdefault(name, r.objective)

    for k in range(repeats):
        t0 = time.perf_counter()
        w = weight_matrix(insts, robots, cn, occ, **KW)
        t["w"].append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        w0 = weights_before(insts, robots, cn, occ)
        t["w0"].append(time.perf_counter() - t0)
        variant("new", True, True)
        variant("plain", False, False)
        variant("pruned", False, True)
        if k < max(1, repeats // 3):  # presolve on: fewer repeats
            variant("on", True, True, presolve=True)
    ref = optima.get("plain")
    for name, value in optima.items():
        if ref is not None and not math.isclose(value, ref, rel_tol=1e-9, abs_tol=1e-6):
            print(f"  !! n={n}: {name} optimum {value} differs from the plain milp's {ref}")
    occ_diff = int((~np.isclose(w, w0, rtol=0.0, atol=1e-9)).sum())
    step = [a + b for a, b in zip(t["w"], t["new"], strict=True)]
    return {"n": n, "inst": len(insts), **t, "step": step, "occ_diff": occ_diff,
            "status": f"{res['new'].status} / {res['plain'].status} / {res['on'].status}",
            "relaxed": ",".join(res["new"].relaxed) or "-"}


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
    head = (f"{'robots':>6} {'inst':>5} | {'weights':>15} {'before':>15} {'occ diff':>8} | "
            f"{'solve':>15} {'cpu':>7} {'plain milp':>15} {'pruned milp':>15} | "
            f"{'step':>7} | {'presolve on':>15} | status (solve / plain / on), relaxed")
    print(head)
    print("-" * len(head))
    for n in args.sizes:
        r = bench(n, args.repeats, args.seed)
        print(f"{r['n']:>6} {r['inst']:>5} | {ms(r['w']):>15} {ms(r['w0']):>15} "
              f"{r['occ_diff']:>8} | {ms(r['new']):>15} "
              f"{1e3 * statistics.median(r['cpu']):7.1f} {ms(r['plain']):>15} "
              f"{ms(r['pruned']):>15} | {1e3 * statistics.median(r['step']):7.1f} | "
              f"{ms(r['on']):>15} | {r['status']}, {r['relaxed']}", flush=True)


if __name__ == "__main__":
    main()
