"""`cotransport view`: one self-contained HTML file that replays a run, cycle by cycle.

The page holds the trace (as JSON, inline) and the viewer's script and style (package data
in `viewer_assets/`, inlined when the page is written): no server, no network. What it
shows is the trace as it is, plus what `cotransport.viz.layout` derives from it (obstacle
names, label positions, which task aimed each shot), computed here once so that the
figures and the page agree.
"""

from __future__ import annotations

import html
import json
import os
from importlib import resources
from pathlib import Path
from typing import Any

from cotransport import naming
from cotransport._version import __version__
from cotransport.geometry import rect_ring
from cotransport.trace import Trace, TraceError, atomic_write_text
from cotransport.viz import layout, style

#: File name of the page inside a run directory.
VIEW_NAME = "view.html"

#: Label text height in the page, as a fraction of the world's longer side.
LABEL_FONT = 1 / 75


def _asset(name: str) -> str:
    return (resources.files("cotransport.viz") / "viewer_assets" / name).read_text("utf-8")


def _priorities(trace: Trace) -> dict[str, int]:
    """Each task's level P: the records' own `priority` (format 3), else the parameters'."""
    out: dict[str, int] = {}
    for task in trace.task_names():
        value = trace.param(f"{task}.priority")
        if isinstance(value, int | float):
            out[task] = int(value)
    for rec in trace.records:
        for inst in rec.instances:
            out.setdefault(inst.task, inst.priority)
    return out


def _coefficients(trace: Trace) -> dict[str, Any]:
    """C0, C1, alpha_occluded and each task's C_surp and C_lack, as the run had them."""
    out: dict[str, Any] = {}
    for key in ("C0", "C1", "alpha_occluded"):
        value = trace.param(key)
        if isinstance(value, int | float):
            out[key] = float(value)
    for which in ("C_surp", "C_lack"):
        per = {task: float(v) for task in trace.task_names()
               if isinstance(v := trace.param(f"{task}.{which}"), int | float)}
        out[which] = per
    return out


def view_data(trace: Trace) -> dict[str, Any]:
    """Everything the page shows, JSON-ready: `meta`, the `records` as the trace has them
    (`CycleRecord.to_dict`), and per record what is derived from the trace (`derived`)."""
    if not trace.records:
        raise TraceError(f"{trace.path or 'trace'}: holds no cycle records, nothing to view")
    p = trace.params
    size = trace.scenario.get("world", {}).get("size")
    from cotransport.viz.scene import _world_size

    W, H = (float(size[0]), float(size[1])) if size else _world_size(trace)
    radius = float(p.get("robot.radius", 0.2))
    s_range = float(p.get("sensor.range", 1.5))
    s_angle = float(p.get("sensor.angle_deg", 20.0))
    objects = trace.objects()
    obj_size = [float(v) for v in objects[0]["size"]]  # the first object's
    font = max(W, H) * LABEL_FONT
    tasks = trace.task_names()
    lookup = trace.instance_tasks()
    names, displaced = layout.obstacle_labels(trace)
    derived: list[dict[str, Any]] = []
    for k, rec in enumerate(trace.records):
        items = [(ob.id, ob.polygon, names[k].get(ob.id, ob.id)) for ob in rec.known_obstacles]
        spots: dict[str, tuple[float, float]] = {}
        if items:
            body = rect_ring(tuple(rec.objects[0].pose[:3]), obj_size)  # type: ignore[arg-type]
            blocked = layout.blockers(rec, robot_radius=radius, sensor_range=s_range,
                                      sensor_angle=s_angle, object_ring=body)
            spots = layout.place_labels(items, blocked, 0.6 * font, 1.3 * font,
                                        (0.0, 0.0, W, H))
        aliases = naming.aliases(rec)
        derived.append({
            "labels": {key: [text, round(spots[key][0], 3), round(spots[key][1], 3)]
                       for key, _, text in items if key in spots},
            "shot_task": layout.shot_tasks(trace, k, lookup),
            # Boxes seen moved that the planner reclassed unremovable: drawn as boxes.
            "displaced": sorted(ob.id for ob in rec.known_obstacles
                                if ob.id in displaced[k] and not ob.removable),
            # The scenario's obstacle names (`truth_id`) after the planner's ids.
            "events": [naming.in_text(e, aliases) for e in rec.events],
            "why": naming.in_text(rec.objects[0].why or "", aliases),
            "inst_names": {i.id: shown for i in rec.instances
                           if (shown := naming.in_text(i.id, aliases)) != i.id},
        })
    warnings = list(trace.warnings)
    if trace.detail == "light":
        warnings.append("a light trace (--trace-detail light): it records no weights, no "
                        "visible areas, no gray cells and no pose samples within cycles, "
                        "and only the instances a robot names or that are assigned")
    elif not any(r.truth is not None and r.truth.motion is not None for r in trace.records):
        warnings.append("the trace has no pose samples within cycles (truth.motion: a trace "
                        "before format 3, or trace.motion_hz = 0): motion jumps a cycle at "
                        "a time")
    end = trace.end
    meta = {
        "name": trace.scenario.get("name", "run"),
        "description": trace.scenario.get("description", ""),
        "seed": trace.header.get("seed", trace.scenario.get("seed")),
        "assigner": (trace.header.get("assigner") or {}).get("name", "paper"),
        "version": trace.header.get("version", "?"),
        "format": trace.header.get("format", 1),
        "detail": trace.detail,
        "viewer_version": __version__,
        "end": end,
        "warnings": warnings,
        "cycle_s": trace.cycle_s,
        "world": [W, H],
        "goal": list(trace.goal) if trace.goal else None,
        "goal_tolerance": float(p.get("goal_tolerance", 0.15)),
        "object_size": obj_size,
        "objects": objects,
        "robot_radius": radius,
        "sensor_range": s_range,
        "sensor_angle": s_angle,
        "cell": float(p.get("grid.cell", 0.2)),
        "min_holders": int(p.get("object.min_holders", 2)),
        "obstacles": trace.scenario.get("obstacles", []),
        "tasks": tasks,
        "colours": style.task_colours(tasks),
        "task_labels": {t: style.task_label(t) for t in tasks},
        "status_names": {**style.STATUS_NAMES, "stop_no_route": "stop: no route",
                         "unreachable": "unreachable (proven)"},
        "status_colours": style.STATUS_COLOURS,
        "priorities": _priorities(trace),
        # What the pair panel needs to split config_task into C0, C_num, C_config-task
        # and config_rob into C1, alpha, d (Sec. III-C, Table I(e), (f)).
        "coefficients": _coefficients(trace),
        "robot_ids": trace.robot_ids(),
        "activity": [round(v, 3) for v in layout.activity_bounds(trace, robot_radius=radius)],
        "label_font": round(font, 4),
        "truth_apart": layout.TRUTH_APART_M,
        "colour": {"idle": style.IDLE_COLOUR, "object": style.OBJECT_COLOUR,
                   "gray": style.GRAY_CELL_COLOUR, "removable": style.KNOWN_REMOVABLE_COLOUR,
                   "fixed": style.KNOWN_FIXED_COLOUR, "truth": style.TRUTH_COLOUR,
                   "no_sensing": style.NO_SENSING_COLOUR},
    }
    return {"meta": meta, "records": [r.to_dict() for r in trace.records], "derived": derived,
            "instance_tasks": lookup}


def _inline_json(data: Any) -> str:
    # Inside <script>, "</script>" or "<!--" in a string would end or confuse the block;
    # "<" occurs in JSON only inside strings, where \u003c means the same.
    text = json.dumps(data, separators=(",", ":"), allow_nan=False)
    return text.replace("<", "\\u003c").replace("\u2028", "\\u2028").replace("\u2029", "\\u2029")


def view_html(trace: Trace) -> str:
    """The page for `trace`, as one string."""
    data = view_data(trace)
    meta = data["meta"]
    title = f"{meta['name']} (seed {meta['seed']}): cotransport view"
    page = _asset("viewer.html")
    parts = {
        "{{TITLE}}": html.escape(title),
        "{{STYLE}}": _asset("viewer.css"),
        "{{DATA}}": _inline_json(data),
        "{{SCRIPT}}": _asset("viewer.js"),
    }
    for key, value in parts.items():
        before, sep, after = page.partition(key)
        if not sep:
            raise RuntimeError(f"viewer.html has no {key}")
        page = before + value + after  # not str.replace: the data may hold "{{...}}"
    return page


def write_view(source: Trace | str | os.PathLike[str],
               path: str | os.PathLike[str] | None = None) -> Path:
    """Write the page (atomically) and return its path.

    `source` is a `Trace` or a run directory / trace file; `path` defaults to
    `view.html` beside the trace.
    """
    trace = source if isinstance(source, Trace) else Trace.load(source)
    if path is None:
        if trace.path is None:
            raise ValueError("a trace held in memory needs a `path` to write its view to")
        path = trace.path.parent / VIEW_NAME
    return atomic_write_text(path, view_html(trace))
