"""One picture of the workspace at one cycle, the way Figs. 6-8 draw it.

Shared by the snapshot panels and the animation frames. Everything drawn comes from the
trace: the planner's view (estimated poses, known obstacles, gray cells, sensor shots),
with the simulator's ground truth (obstacles not yet known) drawn faint underneath.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from matplotlib.axes import Axes
from matplotlib.collections import PolyCollection
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch, Polygon, Rectangle

from cotransport.geometry import rect_ring
from cotransport.trace import Trace
from cotransport.viz import style

# Drawing order, bottom to top.
Z_CELLS, Z_TRUTH, Z_KNOWN, Z_PATH, Z_OBJECT, Z_SENSOR, Z_ROBOT, Z_TEXT = 2, 3, 4, 5, 6, 7, 8, 9


class SceneStyle:
    """What a scene needs to know once per trace: sizes from the header, task colours."""

    def __init__(self, trace: Trace) -> None:
        p = trace.params
        self.world = _world_size(trace)
        self.cell = float(p.get("grid.cell", 0.2))
        self.robot_radius = float(p.get("robot.radius", 0.2))
        self.object_size = tuple(float(v) for v in p.get("object.size", (1.2, 0.6)))
        self.goal_tolerance = float(p.get("goal_tolerance", 0.15))
        self.sensor_range = float(p.get("sensor.range", 1.5))
        self.sensor_angle = float(p.get("sensor.angle_deg", 20.0))
        self.goal = trace.goal
        self.colours = style.task_colours(trace.task_names())
        self.instance_tasks = trace.instance_tasks()
        self.path = trace.object_path()


def _world_size(trace: Trace) -> tuple[float, float]:
    size = trace.scenario.get("world", {}).get("size")
    if size:
        return (float(size[0]), float(size[1]))
    # No size in the header: the extent of everything the records mention.
    xs, ys = [0.0], [0.0]
    for rec in trace.records:
        for r in rec.get("robots", []):
            xs.append(r["pose"][0])
            ys.append(r["pose"][1])
        xs.append(rec["object"]["pose"][0])
        ys.append(rec["object"]["pose"][1])
    return (max(xs) + 1.0, max(ys) + 1.0)


def sector_ring(apex: Sequence[float], radius: float, angle_deg: float, n: int = 16
                ) -> list[tuple[float, float]]:
    """The full sensing sector (Table II), for its outline."""
    x, y, th = apex[0], apex[1], apex[2]
    half = math.radians(angle_deg) / 2.0
    return [(x, y)] + [(x + radius * math.cos(th - half + 2 * half * k / n),
                        y + radius * math.sin(th - half + 2 * half * k / n)) for k in range(n + 1)]


def robot_tasks(robot: Mapping[str, Any], lookup: Mapping[str, str]
                ) -> tuple[str | None, str | None]:
    """(sensing task, acting task) of one robot record; None where it has nothing."""
    sense = lookup.get(str(robot["sense"]), "?") if robot.get("sense") is not None else None
    act = None
    if robot.get("act") is not None:
        act = robot.get("task") or lookup.get(str(robot["act"]), "?")
    return sense, act


def _short_id(rid: str) -> str:
    digits = "".join(ch for ch in rid if ch.isdigit())
    return digits or rid[:2]


def draw_scene(ax: Axes, trace: Trace, index: int, st: SceneStyle | None = None, *,
               title: str | None = None, fontsize: float = 8.0) -> None:
    """Draw record `index` of `trace` on `ax` (which is not cleared first)."""
    st = st or SceneStyle(trace)
    rec = trace.records[index]
    W, H = st.world
    ax.add_patch(Rectangle((0, 0), W, H, fill=False, lw=1.6, ec="black", zorder=Z_TRUTH))

    # Gray cells: the area that needs searching (Sec. V-B: "small squares in gray color").
    h = st.cell / 2.0
    cells = [[(x - h, y - h), (x + h, y - h), (x + h, y + h), (x - h, y + h)]
             for x, y in rec.get("gray_cells", [])]
    if cells:
        ax.add_collection(PolyCollection(cells, facecolors=style.GRAY_CELL_COLOUR, alpha=0.55,
                                         edgecolors="white", linewidths=0.3, zorder=Z_CELLS))

    # Ground truth faint underneath, the planner's map solid on top.
    truth = rec.get("truth", {}).get("obstacles", trace.scenario.get("obstacles", []))
    for ob in truth:
        ax.add_patch(Polygon(ob["polygon"], closed=True, fc=style.TRUTH_COLOUR, ec="#8C8C8C",
                             lw=0.8, ls="--", alpha=0.6, zorder=Z_TRUTH))
    for ob in rec.get("known_obstacles", []):
        removable = bool(ob.get("removable"))
        colour = style.KNOWN_REMOVABLE_COLOUR if removable else style.KNOWN_FIXED_COLOUR
        ax.add_patch(Polygon(ob["polygon"], closed=True, fc=colour, ec="black", lw=0.8,
                             alpha=0.85, hatch="///" if removable else None, zorder=Z_KNOWN))
        cx = sum(p[0] for p in ob["polygon"]) / len(ob["polygon"])
        cy = max(p[1] for p in ob["polygon"])
        ax.text(cx, cy + 0.05, str(ob["id"]), ha="center", va="bottom", fontsize=fontsize - 1.5,
                color=colour, zorder=Z_TEXT)

    # The object's path so far, its planned subgoals and the goal.
    path = st.path[: index + 1]
    if len(path) > 1:
        ax.plot(*zip(*path, strict=True), color="black", lw=1.0, zorder=Z_PATH)
    obj = rec["object"]
    pose = obj["pose"]
    subgoals = obj.get("subgoals") or []
    if subgoals:
        line = [(pose[0], pose[1])] + [(s[0], s[1]) for s in subgoals]
        # Crosses on the intermediate subgoals only: the last one is the goal, drawn below.
        ax.plot(*zip(*line, strict=True), color="black", lw=0.9, ls=(0, (3, 2)), marker="x",
                markersize=4, markevery=list(range(1, len(line) - 1)), zorder=Z_PATH)
    if st.goal is not None:
        ax.add_patch(Circle(st.goal, st.goal_tolerance, fill=False, ec="black", lw=1.2,
                            zorder=Z_PATH))
        ax.plot(*st.goal, marker=".", color="black", markersize=3, zorder=Z_PATH)
    ax.add_patch(Polygon(rect_ring((pose[0], pose[1], pose[2]), st.object_size), closed=True,
                         fc=style.OBJECT_COLOUR, ec="black", lw=1.0, zorder=Z_OBJECT))

    # Robots: the sector and its visible part coloured by the sensing task, the body by
    # the acting task; a thick rim while grasping.
    lookup = st.instance_tasks
    for rob in rec.get("robots", []):
        sense, act = robot_tasks(rob, lookup)
        sensor = rob.get("sensor")
        if sensor and sense is not None:
            colour = st.colours.get(sense, "#777777")
            for ring in sensor.get("visible", []):
                ax.add_patch(Polygon(ring, closed=True, fc=colour, ec="none", alpha=0.28,
                                     zorder=Z_SENSOR))
            ax.add_patch(Polygon(sector_ring(sensor["apex"], st.sensor_range, st.sensor_angle),
                                 closed=True, fill=False, ec=colour, lw=0.6, alpha=0.8,
                                 zorder=Z_SENSOR))
        x, y = rob["pose"][0], rob["pose"][1]
        fc = st.colours.get(act, "#777777") if act else style.IDLE_COLOUR
        grasping = rob.get("grasping") is not None
        apart = act == "handle" and not grasping
        ax.add_patch(Circle((x, y), st.robot_radius, fc=fc, ec="black",
                            lw=1.6 if grasping else 0.8, ls="--" if apart else "-",
                            alpha=0.55 if apart else 1.0, zorder=Z_ROBOT))
        ax.text(x, y, _short_id(str(rob["id"])), ha="center", va="center",
                fontsize=fontsize - 1.5, color="white" if act else "black",
                fontweight="bold", zorder=Z_TEXT)

    ax.set_xlim(-0.15, W + 0.15)
    ax.set_ylim(-0.15, H + 0.15)
    ax.set_aspect("equal", adjustable="box")
    ax.tick_params(labelsize=fontsize - 1)
    if title is None:
        title = scene_title(trace, index)
    ax.set_title(title, fontsize=fontsize + 1, loc="left")


def scene_title(trace: Trace, index: int) -> str:
    rec = trace.records[index]
    status = style.status_name(rec["object"].get("status", "?"))
    text = f"t = {float(rec['t']):g} s (cycle {rec['cycle']}): {status}"
    if index == len(trace.records) - 1 and trace.end is None:
        text += ", trace ends here (no end line)"
    return text


def legend_handles(st: SceneStyle) -> list[Any]:
    """The shared legend of the scene pictures."""
    handles: list[Any] = [
        Patch(fc=colour, ec="black", label=f"robot / sector: {style.task_label(task)}")
        for task, colour in st.colours.items()
    ]
    handles += [
        Patch(fc=style.IDLE_COLOUR, ec="black", label="robot: no acting task"),
        Patch(fc=style.GRAY_CELL_COLOUR, alpha=0.55, ec="white", label="cell that needs searching"),
        Patch(fc=style.KNOWN_REMOVABLE_COLOUR, ec="black", hatch="///", alpha=0.85,
              label="known obstacle, removable"),
        Patch(fc=style.KNOWN_FIXED_COLOUR, ec="black", alpha=0.85,
              label="known obstacle, unremovable"),
        Patch(fc=style.TRUTH_COLOUR, ec="#8C8C8C", ls="--", alpha=0.6,
              label="obstacle (ground truth)"),
        Patch(fc=style.OBJECT_COLOUR, ec="black", label="handling object"),
        Line2D([], [], color="black", lw=1.0, label="object path so far"),
        Line2D([], [], color="black", lw=0.9, ls=(0, (3, 2)), marker="x", markersize=4,
               label="planned subgoals"),
        Line2D([], [], color="black", lw=0, marker="o", markersize=7, mfc="none",
               label="goal (tolerance)"),
        Line2D([], [], color="black", lw=0, marker="o", markersize=7, mfc="#DDDDDD", mew=1.8,
               label="thick rim: grasping; dashed: handling, apart"),
    ]
    return handles
