"""A synthetic but realistic trace (format 6), following docs/trace.md line by line.

A small fake of Simulation 1 (Sec. V-B): four robots hold the object and search around
it; the object stops while cells remain unsearched, moves right, and stops again while
robot r2 leaves to displace a box that lies on its path, then waits for r2 to come back.
A wall above the path is detected too and makes the handling path bend (a subgoal). No
physics: just enough geometry that every key of the trace has a plausible value.

`make_trace()` returns (header, records, end); `write_trace(path, ...)` writes trace.jsonl,
optionally without the end line and with a torn last line (a crash inside a write).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
from shapely.geometry import Point as SPoint
from shapely.geometry import Polygon
from shapely.ops import unary_union

PARAMS: dict[str, Any] = {
    "cycle_s": 3.0, "goal_tolerance": 0.15, "object.size": [1.2, 0.6],
    "object.grasp_positions": [[0.3, 0.5], [-0.3, 0.5], [0.3, -0.5], [-0.3, -0.5]],
    "object.min_holders": 2, "robot.radius": 0.2, "robot.speed_alone": 0.2,
    "robot.speed_handling": 0.1, "sensor.range": 1.5, "sensor.angle_deg": 20.0,
    "grid.cell": 0.2, "box.size": [0.6, 0.4], "search.R_s": 1.6, "search.T_old": 15.0,
    "displace.R_c": 2.0, "C0": 100.0, "C1": 1.0,
}
WORLD = (8.0, 5.0)
GOAL = (6.6, 2.4)
BOX0 = (3.9, 2.6)
WALL = [[4.6, 3.3], [5.4, 3.3], [5.4, 4.6], [4.6, 4.6]]
SUBGOAL = (5.0, 2.1)


def _rect(cx: float, cy: float, w: float, h: float) -> list[list[float]]:
    return [[cx - w / 2, cy - h / 2], [cx + w / 2, cy - h / 2],
            [cx + w / 2, cy + h / 2], [cx - w / 2, cy + h / 2]]


def _r(x: float) -> float:
    return round(float(x), 4)


def _ring(poly: Polygon) -> list[list[float]]:
    return [[_r(x), _r(y)] for x, y in list(poly.exterior.coords)[:-1]]


def _visible(apex: tuple[float, float, float], blockers: list[Polygon]) -> list[list[list[float]]]:
    """The sector minus the obstacles and their shadows, as rings (one or more)."""
    x, y, th = apex
    rng, half = PARAMS["sensor.range"], math.radians(PARAMS["sensor.angle_deg"]) / 2
    pts = [(x, y)] + [(x + rng * math.cos(th - half + 2 * half * k / 12),
                       y + rng * math.sin(th - half + 2 * half * k / 12)) for k in range(13)]
    region = Polygon(pts)
    for ob in blockers:
        if not region.intersects(ob):
            continue
        # A shadow: the obstacle's corners pushed far away from the apex, hulled with it.
        far = [(cx + 5 * (cx - x), cy + 5 * (cy - y)) for cx, cy in ob.exterior.coords]
        shadow = unary_union([ob, Polygon(list(ob.exterior.coords) + far).convex_hull])
        region = region.difference(shadow)
    parts = getattr(region, "geoms", [region])
    return [_ring(p) for p in parts if isinstance(p, Polygon) and p.area > 1e-4]


def make_trace(n_cycles: int = 40, seed: int = 1, extra_task: str | None = None
               ) -> tuple[dict[str, Any], list[dict[str, Any]], dict[str, Any]]:
    """A fake run of up to `n_cycles` cycles; it ends early when the goal is reached.

    `extra_task` adds a plugin task (e.g. "inspect") that generates a sensing instance
    now and then, to exercise the fallback colours.
    """
    rng = np.random.default_rng(seed)
    cycle = PARAMS["cycle_s"]
    ids = ["r1", "r2", "r3", "r4"]
    grasps = PARAMS["object.grasp_positions"]
    obj = [1.5, 2.4, 0.0]
    tasks = ["search", "displace", "handle"] + ([extra_task] if extra_task else [])
    scenario = {
        "name": "synthetic", "description": "tests/tracegen.py: a fake of Simulation 1",
        "seed": seed, "duration": 150.0, "world": {"size": list(WORLD)},
        "objects": [{"name": "o1", "pose": list(obj), "goal": list(GOAL)}],
        "robots": [{"id": rid, "pose": [obj[0] + gx, obj[1] + gy, 0.0]}
                   for rid, (gx, gy) in zip(ids, grasps, strict=True)],
        "obstacles": [
            {"id": "box1", "type": "box", "polygon": _rect(*BOX0, 0.6, 0.4),
             "pose": [*BOX0, 0.0], "size": [0.6, 0.4]},
            {"id": "wall1", "type": "wall", "polygon": WALL, "pose": None, "size": None},
        ],
        "tasks": tasks, "params": dict(PARAMS), "extra": {}, "source": "tracegen",
    }
    header = {"format": 6, "version": "0.1.0", "seed": seed, "scenario": scenario,
              "params": dict(PARAMS), "wall": {"started": "2026-12-14T01:00:00+00:00"}}

    box = list(BOX0)
    pose = {rid: [obj[0] + gx, obj[1] + gy, 0.0] for rid, (gx, gy) in zip(ids, grasps, strict=True)}
    grasping: dict[str, int | None] = dict(zip(ids, range(4), strict=True))
    known: list[dict[str, Any]] = []
    subgoals = [list(GOAL)]
    records: list[dict[str, Any]] = []
    displace_id = None
    status = "stop_unsearched"
    reached = False
    for c in range(n_cycles):
        t = c * cycle
        events: list[str] = []
        # --- the story, cycle by cycle -----------------------------------------------------
        if c == 4:
            known.append({"id": "ob1", "polygon": _rect(box[0] + 0.03, box[1] - 0.02, 0.6, 0.4),
                          "removable": True})
            events.append(f"r1 detected removable obstacle ob1 at ({box[0]:.2f}, {box[1]:.2f})")
        if c == 6:
            known.append({"id": "ob2", "polygon": WALL, "removable": False})
            events.append("r3 detected unremovable obstacle ob2 at (5.00, 3.95)")
            subgoals = [list(SUBGOAL), list(GOAL)]
            events.append(f"subgoal ({SUBGOAL[0]:.2f}, {SUBGOAL[1]:.2f}) added to avoid ob2")
        if c == 7:
            displace_id = "displace-7-ob1"
            grasping["r2"] = None
            events += ["r2 released the object", "r2 started displacing ob1"]
        if 9 <= c <= 12:  # r2 pushes the box up, out of the swept area
            box[1] += 0.22
            known[0]["polygon"] = _rect(box[0] + 0.03, box[1] - 0.02, 0.6, 0.4)
        if c == 13:
            events.append("r2 finished displacing ob1")
            displace_id = None
        if c == 17:
            grasping["r2"] = 1
            events.append("r2 grasped the object at grasp position 1")
        if subgoals and len(subgoals) > 1 and math.dist(obj[:2], subgoals[0]) < 0.05:
            events.append(f"subgoal ({subgoals[0][0]:.2f}, {subgoals[0][1]:.2f}) reached")
            subgoals = subgoals[1:]

        # --- the object's status, as the planner would decide it -----------------------------
        if math.dist(obj[:2], GOAL) <= PARAMS["goal_tolerance"]:
            status, reached = "reached", True
            events.append("the object reached the goal")
        elif c < 3 or c in (15, 16) or (c >= 22 and c % 6 == 0):
            status = "stop_unsearched"
        elif 7 <= c <= 13:
            status = "stop_displacing"
        elif 14 <= c <= 17 and grasping["r2"] is None:
            status = "stop_waiting"
        else:
            status = "move"

        # --- instances ----------------------------------------------------------------------
        instances: list[dict[str, Any]] = []
        n_search = [5, 4, 3, 0, 2, 4, 5, 2][c % 8] if status != "reached" else 0
        n_req = min(n_search, 2 if status != "move" else 1)
        for k in range(n_search):
            a = 2 * math.pi * k / max(n_search, 1) + 0.3 * c
            instances.append({
                "id": f"search-{c}-{k}", "task": "search", "ability": "sense", "priority": 1,
                "required": k < n_req,
                "target": [_r(obj[0] + 1.2 * math.cos(a)), _r(obj[1] + 1.2 * math.sin(a))],
                "assigned": None})
        if displace_id is not None:
            instances.append({"id": displace_id, "task": "displace", "ability": "sense+act",
                              "priority": 2, "required": True, "target": [_r(box[0]), _r(box[1])],
                              "assigned": "r2"})
        if status != "reached":
            for g, (gx, gy) in enumerate(grasps):
                instances.append({
                    "id": f"handle-{c}-{g}", "task": "handle", "ability": "act", "priority": 3,
                    "required": g < 2, "target": [_r(obj[0] + gx), _r(obj[1] + gy)],
                    "assigned": None})
        if extra_task and c % 5 == 2:
            instances.append({"id": f"{extra_task}-{c}", "task": extra_task, "ability": "sense",
                              "priority": 4, "required": False,
                              "target": [_r(obj[0] - 1.0), _r(obj[1])], "assigned": None})

        # --- assignment: grasping robots handle; sensors take the searches in order ----------
        by_id = {i["id"]: i for i in instances}
        handles = [i for i in instances if i["task"] == "handle"]
        senses = [i for i in instances if i["ability"] == "sense"]
        robots = []
        for rid in ids:
            sense = act = task = None
            if rid == "r2" and displace_id is not None:
                sense = act = displace_id
                task = "displace"
            else:
                g = grasping[rid] if grasping[rid] is not None else 1
                if rid == "r2" and 14 <= c <= 16:
                    g = 1  # on its way back: assigned handling while apart ("h")
                if handles and status != "reached":
                    h = handles[g]
                    act, task = h["id"], "handle"
                    h["assigned"] = rid
                if senses:
                    s = senses.pop(0)
                    s["assigned"] = rid
                    sense = s["id"]
            # Motion: holders follow the object; r2 walks to the box and back.
            if grasping[rid] is not None:
                gx, gy = grasps[grasping[rid]]
                pose[rid] = [obj[0] + gx, obj[1] + gy, 0.0]
            elif rid == "r2":
                target = (box[0], box[1] - 0.45) if displace_id else (obj[0] + grasps[1][0],
                                                                     obj[1] + grasps[1][1])
                dx, dy = target[0] - pose[rid][0], target[1] - pose[rid][1]
                d = math.hypot(dx, dy)
                step = min(d, PARAMS["robot.speed_alone"] * cycle)
                if d > 1e-9:
                    pose[rid] = [pose[rid][0] + dx / d * step, pose[rid][1] + dy / d * step,
                                 math.atan2(dy, dx)]
            sensor = None
            aim = by_id[sense]["target"] if sense else None
            if aim is not None:
                heading = math.atan2(aim[1] - pose[rid][1], aim[0] - pose[rid][0])
                apex = (pose[rid][0], pose[rid][1], heading)
                blockers = [Polygon(_rect(*box, 0.6, 0.4)), Polygon(WALL)]
                sensor = {"apex": [_r(v) for v in apex], "visible": _visible(apex, blockers)}
            robots.append({
                "id": rid, "pose": [_r(v) for v in pose[rid]],
                "free": not (rid == "r2" and displace_id is not None),
                "sense": sense, "act": act, "task": task, "grasping": grasping[rid],
                "sensor": sensor,
                **({"holding": "o1"} if grasping[rid] is not None else {})})

        free = [r["id"] for r in robots if r["free"]]
        weights = {i["id"]: {rid: _r(100.0 * (4 - i["priority"]) - rng.uniform(0.2, 3.0))
                             for rid in free} for i in instances}
        n_min = {"search": n_req, "displace": 1 if displace_id else 0, "handle": 2}
        if extra_task:
            n_min[extra_task] = 0
        # Gray cells: a ragged ring around the object that thins out as it is searched.
        cell = PARAMS["grid.cell"]
        gray = []
        if status != "reached":
            fraction = {"stop_unsearched": 0.35, "move": 0.12}.get(status, 0.2)
            for i in range(int(WORLD[0] / cell)):
                for j in range(int(WORLD[1] / cell)):
                    cx, cy = (i + 0.5) * cell, (j + 0.5) * cell
                    d = math.hypot(cx - obj[0], cy - obj[1])
                    if 0.75 < d < PARAMS["search.R_s"] and rng.random() < fraction:
                        gray.append([_r(cx), _r(cy)])
        holders = [rid for rid in ids if grasping[rid] is not None]
        truth_obs = [{"id": "box1", "type": "box", "polygon": _rect(*box, 0.6, 0.4)},
                     {"id": "wall1", "type": "wall", "polygon": WALL}]
        for inst in instances:
            inst["object"] = "o1"  # format 6: each instance names its object
        records.append({
            "cycle": c, "t": t,
            "objects": [{"name": "o1", "pose": [_r(v) for v in obj], "status": status,
                         "subgoals": [list(s) for s in subgoals], "holders": holders,
                         **({"reached_t": t} if status == "reached" else {})}],
            "robots": robots, "instances": instances, "weights": weights, "n_min": n_min,
            "relaxed": ["handle"] if status == "stop_waiting" else [],
            "objective": _r(sum(max(w.values(), default=0.0) for w in weights.values())),
            "solver": {"status": "optimal"},
            "wall": {"planning_time_s": _r(rng.uniform(0.01, 0.05)),
                     "solver_time_s": _r(rng.uniform(0.002, 0.01))},
            "known_obstacles": [dict(k) for k in known], "events": events,
            "gray_cells": gray,  # the search task's field, after the planner's own
            "truth": {"object_poses": [[_r(v) for v in obj]],
                      "robots": [{"id": r["id"], "pose": r["pose"]} for r in robots],
                      "obstacles": truth_obs},
        })
        if reached:
            break
        # --- Step 7: the object translates 0.3 m towards its subgoal when it moves ---------
        if status == "move":
            sx, sy = subgoals[0]
            dx, dy = sx - obj[0], sy - obj[1]
            d = math.hypot(dx, dy)
            step = min(d, PARAMS["robot.speed_handling"] * cycle)
            obj = [obj[0] + dx / d * step, obj[1] + dy / d * step, 0.0]
    last = records[-1]
    end = {"status": "reached" if reached else "timeout",
           "reason": "the object is within 0.15 m of the goal" if reached else "duration over",
           "time_s": last["t"] + cycle, "cycles": len(records)}
    end["objects"] = [{"name": "o1", "status": "reached" if reached else "not reached",
                       "time_s": end["time_s"] if reached else None}]
    # A point of the footprint must stay clear of the wall: a cheap sanity check.
    assert not Polygon(WALL).intersects(SPoint(obj[0], obj[1]).buffer(0.3))
    return header, records, end


def reclassed_box_trace() -> tuple[dict[str, Any], list[dict[str, Any]], dict[str, Any], int]:
    """`make_trace` with box ob1 reclassed unremovable by the planner (its pushes made no
    progress) from the first record where it is seen moved on: header, records, end and
    that record's index."""
    from cotransport.trace import Trace
    from cotransport.viz import layout

    header, records, end = make_trace()
    moved = layout.displaced_obstacles(Trace.from_records(header, records, end))
    late = next(k for k, ids in enumerate(moved) if "ob1" in ids)
    for rec in records[late:]:
        for ob in rec["known_obstacles"]:
            if ob["id"] == "ob1":
                ob["removable"] = False
    return header, records, end, late


def as_format_2(header: dict[str, Any], records: list[dict[str, Any]],
                end: dict[str, Any]) -> tuple[dict, list[dict], dict]:
    """The same run as 0.1.x wrote it (format 2, before every record listed its
    `objects`): one `object` in the header's scenario and in each record, instances and
    holders that name no object, the true `object_pose`, an end line without objects."""
    header, records, end = json.loads(json.dumps([header, records, end]))
    header["format"] = 2
    scenario = header["scenario"]
    first = scenario.pop("objects")[0]
    scenario["object"] = {"pose": first["pose"], "goal": first["goal"]}
    old = []
    for rec in records:
        obj = {k: v for k, v in rec["objects"][0].items() if k not in ("name", "reached_t")}
        rec = {("object" if k == "objects" else k): (obj if k == "objects" else v)
               for k, v in rec.items()}
        for inst in rec["instances"]:
            del inst["object"]
        for rob in rec["robots"]:
            rob.pop("holding", None)
        truth = rec["truth"]
        rec["truth"] = {("object_pose" if k == "object_poses" else k):
                        (v[0] if k == "object_poses" else v) for k, v in truth.items()}
        old.append(rec)
    del end["objects"]
    return header, old, end


def write_trace(path: str | Path, *, end: bool = True, torn: bool = False,
                n_cycles: int = 40, extra_task: str | None = None,
                format_2: bool = False) -> Path:
    """Write a synthetic trace.jsonl at `path` (a file, or a directory to hold one).

    `end=False` leaves out the end line (a crash); `torn=True` also cuts the last line in
    half, as if the process died inside a write; `format_2=True` writes it as 0.1.x did
    (`as_format_2`).
    """
    path = Path(path)
    if path.is_dir() or not path.suffix:
        path.mkdir(parents=True, exist_ok=True)
        path = path / "trace.jsonl"
    header, records, end_line = make_trace(n_cycles, extra_task=extra_task)
    if format_2:
        header, records, end_line = as_format_2(header, records, end_line)
    lines = [json.dumps({"header": header})] + [json.dumps(r) for r in records]
    if end:
        lines.append(json.dumps({"end": end_line}))
    text = "\n".join(lines) + "\n"
    if torn:
        text = text[: len(text) - len(lines[-1]) // 2 - 1]
    path.write_text(text, encoding="utf-8")
    return path
