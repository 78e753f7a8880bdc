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

`--mode split` (default sizes 16, 64, 256, 1000) times instead the whole program against
split-and-prune (shortcut 6 of `assignment`: the independent parts solved separately) on
warehouse-like problems (`make_warehouse`): objects = robots / 4 on a floor of 24 m^2 a
robot (sim1's density), each with six grasp positions (handling, required, one N_min row
of 2 per object summed over the objects), two required search groups and two look-ahead
instances around it (N_min = all required groups), and a box to displace per eight robots
(N_min = the number of boxes); weights by `weight_matrix` (objects and boxes occlude).
It solves each twice: with the paper's weights as they are (every pair possible) and with
the floor cut into square zones of about `--zone` robots each, a pair across zones being
impossible (w = -inf; robots that keep to their own aisles, which the paper does not
have), to show what the split gives when possible pairs are sparse. It prints the median
and max solve time of each, the number of parts at the top level and the largest part.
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
from cotransport.planner import milp, program, shortcuts, weights
from cotransport.planner.assignment import Assignment, assign, task_priorities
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
        with mock.patch.object(milp, "LP_FIRST", lp_first), \
                mock.patch.object(program, "EXACT_PRUNING", pruning):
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


WAREHOUSE_GRASPS = ((-0.8, 0.0), (0.8, 0.0), (-0.3, 0.6), (0.3, 0.6), (-0.3, -0.6),
                    (0.3, -0.6))


def make_warehouse(n: int, seed: int) -> tuple[list[TaskInstance], list[RobotState],
                                                dict[str, int], list[Polygon]]:
    """A warehouse-like problem for `n` free robots (see `--mode split` in the docstring)."""
    rng = np.random.default_rng(seed)
    side = math.sqrt(24.0 * n)
    n_obj, n_boxes = max(1, n // 4), max(1, n // 8)

    def pt() -> tuple[float, float]:
        return (float(rng.uniform(0, side)), float(rng.uniform(0, side)))

    robots = [RobotState(f"r{j}", (*pt(), 0.0)) for j in range(n)]
    insts: list[TaskInstance] = []
    occ: list[Polygon] = []
    for o in range(n_obj):
        cx, cy = (min(max(c, 1.0), side - 1.0) for c in pt())  # grasps on the floor
        occ.append(box(cx - 0.6, cy - 0.4, cx + 0.6, cy + 0.4))
        for g, (gx, gy) in enumerate(WAREHOUSE_GRASPS):
            insts.append(TaskInstance(f"h{o}.{g}", "handle", Ability.ACT, 3, True,
                                      (cx + gx, cy + gy)))
        for k in range(2):  # search areas on the floor
            near = tuple(np.clip(np.array([cx, cy]) + rng.uniform(-3, 3, 2), 0.0, side).tolist())
            ahead = tuple(np.clip(np.array([cx, cy]) + rng.uniform(-5, 5, 2), 0.0, side).tolist())
            insts.append(TaskInstance(f"s{o}.{k}", "search", Ability.SENSE, 1, True, near,
                                      float(rng.uniform(5, 10))))
            insts.append(TaskInstance(f"la{o}.{k}", "search", Ability.SENSE, 1, False, ahead,
                                      float(rng.uniform(1, 5))))
    for b in range(n_boxes):
        c = pt()
        occ.append(box(c[0] - 0.3, c[1] - 0.2, c[0] + 0.3, c[1] + 0.2))
        insts.append(TaskInstance(f"d{b}", "displace", Ability.BOTH, 2, True, c, 1.0,
                                  "indefinite"))
    n_min = {"search": 2 * n_obj, "displace": n_boxes, "handle": 2 * n_obj}
    return insts, robots, n_min, occ


def top_parts(insts: Sequence[TaskInstance], ids: Sequence[str], w: np.ndarray,
              n_min: dict[str, int], relaxed: Sequence[str]) -> tuple[int, int]:
    """How many parts the program of the level `assign` ended at (`relaxed` dropped)
    splits into at the top level, and the largest one's robots."""
    prob = program._problem(insts, ids, w, task_priorities(insts, n_min))
    need = {k: n for k, n in n_min.items() if n > 0 and k not in relaxed}
    prog = program._program(prob, need)
    parts = shortcuts._parts(prob, prog) or []
    return len(parts), max((int(prog.cand[p].any(axis=0).sum()) for p in parts), default=0)


def bench_split(n: int, repeats: int, seed: int, zone: int) -> list[str]:
    insts, robots, n_min, occ = make_warehouse(n, seed)
    cn = {k: c_num(C_SURP[k], C_LACK[k], n, n_min[k]) for k in PRIO}
    ids = [r.id for r in robots]
    t0 = time.perf_counter()
    w_all = weight_matrix(insts, robots, cn, occ, **KW)
    t_w = time.perf_counter() - t0
    per_side = max(1, round(math.sqrt(n / zone)))  # zones along a side of the floor
    size = math.sqrt(24.0 * n) / per_side

    def cell(xy: np.ndarray) -> np.ndarray:
        c = np.minimum(np.floor(xy / size), per_side - 1)
        return c[:, 0] * per_side + c[:, 1]

    across = cell(np.array([i.target for i in insts]))[:, None] != \
        cell(np.array([r.position[:2] for r in robots]))[None, :]
    lines = []
    for label, w in (("all pairs", w_all), (f"zones of {zone}", np.where(across, -np.inf, w_all))):
        times: dict[str, list[float]] = {"whole": [], "split": []}
        got: dict[str, Assignment] = {}
        for _ in range(repeats):
            for name, on in (("whole", False), ("split", True)):
                with mock.patch.object(milp, "SPLIT", on):
                    got[name] = timed(lambda w=w: assign(insts, ids, w, n_min, time_limit=60.0),
                                      times[name])
        a, b = got["whole"], got["split"]
        if a.relaxed != b.relaxed or not math.isclose(a.objective, b.objective, rel_tol=1e-9,
                                                      abs_tol=1e-6):
            lines.append(f"  !! n={n} {label}: split {b.objective} {b.relaxed} differs from "
                         f"whole {a.objective} {a.relaxed}")
        n_parts, largest = top_parts(insts, ids, w, n_min, b.relaxed)
        lines.append(
            f"{n:>6} {len(insts):>5} {label:>13} | {1e3 * statistics.median(times['whole']):8.1f} "
            f"{1e3 * max(times['whole']):8.1f} | {1e3 * statistics.median(times['split']):8.1f} "
            f"{1e3 * max(times['split']):8.1f} | {n_parts:>5} {largest:>7} | "
            f"{a.status} / {b.status}, {','.join(b.relaxed) or '-'} (weights {t_w:.1f} s)")
    return lines


def main_split(args: argparse.Namespace) -> None:
    sizes = args.sizes or [16, 64, 256, 1000]
    print(f"--mode split: repeats {args.repeats}, seed {args.seed}, zones of {args.zone}; "
          "wall-clock ms, median and max")
    head = (f"{'robots':>6} {'inst':>5} {'pairs':>13} | {'whole':>17} | {'split+prune':>17} | "
            f"{'parts':>5} {'largest':>7} | status (whole / split), relaxed")
    print(head)
    print("-" * len(head))
    for n in sizes:
        for line in bench_split(n, args.repeats, args.seed, args.zone):
            print(line, flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--seed", type=int, default=2002)
    ap.add_argument("--sizes", type=lambda s: [int(x) for x in s.split(",")], default=None)
    ap.add_argument("--mode", choices=["variants", "split"], default="variants")
    ap.add_argument("--zone", type=int, default=16,
                    help="--mode split: robots per zone in the second run (pairs across zones "
                         "impossible)")
    args = ap.parse_args()
    if args.mode == "split":
        main_split(args)
        return
    args.sizes = args.sizes or [4, 16, 64, 128]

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
