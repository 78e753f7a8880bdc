"""One picture of the workspace at one cycle, the way Figs. 6-8 draw it.

Shared by the snapshot panels and the animation frames. Everything drawn comes from the
trace: the planner's view (estimated poses, known obstacles, gray cells, sensor shots),
with the simulator's ground truth (obstacles not yet known) drawn faint underneath.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping, Sequence
from typing import Any

from matplotlib.axes import Axes
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch, Polygon, Rectangle
from shapely.geometry import Polygon as SPolygon

from cotransport.geometry import rect_ring
from cotransport.record import KnownObstacleEntry, ObjectEntry, RobotEntry
from cotransport.trace import Trace
from cotransport.viz import layout, style

# Drawing order, bottom to top.
Z_CELLS, Z_TRUTH, Z_KNOWN, Z_PATH, Z_OBJECT, Z_SENSOR, Z_ROBOT, Z_TEXT = 2, 3, 4, 5, 6, 7, 8, 9
#: Up to this many objects a scene's title names each one's status; above, it counts them.
TITLE_OBJECTS = 4


class SceneStyle:
    """What a scene needs to know once per trace: sizes from the header, task colours,
    obstacle names; `crop` limits the pictures to where things happened."""

    def __init__(self, trace: Trace, *, crop: bool = False) -> None:
        p = trace.params
        self.world = _world_size(trace)
        self.cell = float(p.get("grid.cell", 0.2))
        self.robot_radius = float(p.get("robot.radius", 0.2))
        self.goal_tolerance = float(p.get("goal_tolerance", 0.15))
        self.sensor_range = float(p.get("sensor.range", 1.5))
        self.sensor_angle = float(p.get("sensor.angle_deg", 20.0))
        #: A light trace records no visible areas and no gray cells (docs/trace.md).
        self.light = trace.detail == "light"
        self.goal = trace.goal
        self.colours = style.task_colours(trace.task_names())
        self.instance_tasks = trace.instance_tasks()
        #: Every object: name, goal, size (the first's is `object_size`); each one's path.
        self.objects = trace.objects()
        self.object_size = tuple(float(v) for v in self.objects[0]["size"])
        listed = len(trace.records[0].objects) if trace.records else 1
        self.paths = [trace.object_path(k=k) for k in range(min(listed, len(self.objects)))]
        self.path = self.paths[0] if self.paths else []
        #: Per record, the known obstacles' labels and those seen moved.
        self.names, self.displaced = layout.obstacle_labels(trace)
        self.robot_ids = trace.robot_ids()
        #: Whether some record holds a displaced box the planner reclassed unremovable.
        self.reclassed = any(not ob.removable and ob.id in moved
                             for rec, moved in zip(trace.records, self.displaced, strict=True)
                             for ob in rec.known_obstacles)
        self.label_spots: dict[tuple[int, float, float], dict[str, tuple[float, float]]] = {}
        W, H = self.world
        self.bounds: tuple[float, float, float, float] = \
            layout.activity_bounds(trace, robot_radius=self.robot_radius) if crop \
            else (-0.15, -0.15, W + 0.15, H + 0.15)


def _world_size(trace: Trace) -> tuple[float, float]:
    size = trace.scenario.get("world", {}).get("size")
    if size:
        return (float(size[0]), float(size[1]))
    # No size in the header: the extent of everything the records mention.
    xs, ys = [0.0], [0.0]
    for rec in trace.records:
        for r in rec.robots:
            xs.append(r.pose[0])
            ys.append(r.pose[1])
        for obj in rec.objects:
            xs.append(obj.pose[0])
            ys.append(obj.pose[1])
    return (max(xs) + 1.0, max(ys) + 1.0)


def robot_tasks(robot: RobotEntry, lookup: Mapping[str, str]
                ) -> tuple[str | None, str | None]:
    """(sensing task, acting task) of one robot's entry; None where it has nothing."""
    sense = lookup.get(robot.sense, "?") if robot.sense is not None else None
    act = None
    if robot.act is not None:
        act = robot.task or lookup.get(robot.act, "?")
    return sense, act


def _short_id(rid: str) -> str:
    digits = "".join(ch for ch in rid if ch.isdigit())
    return digits or rid[:2]


#: Robot ids smaller than this (points) are not written on the bodies: unreadable, and a
#: crowd of them ran into each other (the roles figure names every robot).
MIN_ROBOT_LABEL_PT = 4.0
#: Width of a bold digit (DejaVu Sans Bold) in ems.
DIGIT_EM = 0.7


def robot_label_size(st: SceneStyle, upp: float, largest: float) -> float | None:
    """The font size (pt) of the ids written on the robots' bodies: `largest`, or less so
    that the team's longest id fits inside a body drawn `upp` data units a point; None
    when that is under `MIN_ROBOT_LABEL_PT` (a large team on a large map)."""
    chars = max((len(_short_id(rid)) for rid in st.robot_ids), default=1)
    diameter_pt = 2 * st.robot_radius / max(upp, 1e-9)
    size = min(largest, diameter_pt / (DIGIT_EM * chars))
    return size if size >= MIN_ROBOT_LABEL_PT else None


def _other_bodies(st: SceneStyle, objects: Sequence[ObjectEntry], pad: float) -> list[Any]:
    """The bodies of the handling objects after the first (whose body `layout.blockers`
    takes), grown by `pad`: obstacle labels sat on a warehouse's other trucks.

    The routes are not blockers: a warehouse's dashed routes run everywhere, and labels
    kept off them went metres from their boxes; a label over one has a light backing.
    """
    out: list[Any] = []
    for k, obj in enumerate(objects[1:], start=1):
        spec = st.objects[k] if k < len(st.objects) else {}
        size = tuple(float(v) for v in spec.get("size", st.object_size))
        ring = rect_ring((obj.pose[0], obj.pose[1], obj.pose[2]), size)
        out.append(SPolygon(ring).buffer(pad))
    return out


def _units_per_point(ax: Axes) -> float:
    """Data units per typographic point on `ax` (equal aspect), for sizing labels."""
    fig = ax.get_figure()
    assert isinstance(fig, Figure)  # (the scenes' axes are a figure's own, not a subfigure's)
    pos = ax.get_position()
    fw, fh = fig.get_size_inches()
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    return max(abs(x1 - x0) / max(pos.width * fw * 72, 1e-6),
               abs(y1 - y0) / max(pos.height * fh * 72, 1e-6))


def draw_scene(ax: Axes, trace: Trace, index: int, st: SceneStyle | None = None, *,
               title: str | None = None, fontsize: float = 8.0, tau: float = 0.0) -> None:
    """Draw record `index` of `trace` on `ax` (which is not cleared first), `tau` seconds
    into its cycle (the poses of `layout.poses_at`)."""
    st = st or SceneStyle(trace)
    rec = trace.records[index]
    poses = layout.poses_at(rec, tau)
    W, H = st.world
    x0, y0, x1, y1 = st.bounds
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal", adjustable="box")
    ax.add_patch(Rectangle((0, 0), W, H, fill=False, lw=1.6, ec="black", zorder=Z_TRUTH))

    # Gray cells: the area that needs searching (Sec. V-B: "small squares in gray color").
    h = st.cell / 2.0
    cells = [[(x - h, y - h), (x + h, y - h), (x + h, y + h), (x - h, y + h)]
             for x, y in layout.gray_cells(rec)]
    if cells:
        ax.add_collection(PolyCollection(cells, facecolors=style.GRAY_CELL_COLOUR, alpha=0.55,
                                         edgecolors="white", linewidths=0.3, zorder=Z_CELLS))

    # Ground truth faint underneath, the planner's map solid on top.
    truth = [(o.id, o.polygon) for o in rec.truth.obstacles] if rec.truth is not None \
        else [(str(o["id"]), o["polygon"]) for o in trace.scenario.get("obstacles", [])]
    for oid, polygon in truth:
        ring = layout.moved_ring(polygon, poses.boxes.get(oid))
        ax.add_patch(Polygon(ring, closed=True, fc=style.TRUTH_COLOUR, ec="#8C8C8C",
                             lw=0.8, ls="--", alpha=0.6, zorder=Z_TRUTH))
    known = rec.known_obstacles
    displaced = st.displaced[index] if index < len(st.displaced) else set()

    def removable(ob: KnownObstacleEntry) -> bool:
        # A box seen moved is removable whatever the planner's map now holds (it reclasses
        # a box unremovable when its pushes make no progress): drawn as one, with a
        # dashed rim for the reclassed (`legend_handles`).
        return ob.removable or ob.id in displaced

    for ob in known:
        box_ = removable(ob)
        colour = style.KNOWN_REMOVABLE_COLOUR if box_ else style.KNOWN_FIXED_COLOUR
        held = box_ and not ob.removable
        ax.add_patch(Polygon(ob.polygon, closed=True, fc=colour, ec="black",
                             lw=1.3 if held else 0.8, ls="--" if held else "-",
                             alpha=0.85, hatch="///" if box_ else None, zorder=Z_KNOWN))

    # Each object's path so far, its planned subgoals and its goal; the truck where the
    # planner believes it, the true one faint when they differ.
    entries = rec.objects
    for k, obj in enumerate(entries):
        here = poses.objects[k] if k < len(poses.objects) else tuple(obj.pose[:3])
        true_here = poses.true_objects[k] if k < len(poses.true_objects) else None
        spec = st.objects[k] if k < len(st.objects) else {}
        size = tuple(spec.get("size", st.object_size))
        goal = tuple(spec["goal"]) if spec.get("goal") else None
        track = st.paths[k] if k < len(st.paths) else []
        path = [*track[:index + 1], (here[0], here[1])] if tau > 0 else track[: index + 1]
        if len(path) > 1:
            ax.plot(*zip(*path, strict=True), color="black", lw=1.0, zorder=Z_PATH)
        subgoals = obj.subgoals
        if subgoals:
            line = [(here[0], here[1])] + [(sg[0], sg[1]) for sg in subgoals]
            # Crosses on the intermediate subgoals only: the last is the goal, drawn below.
            ax.plot(*zip(*line, strict=True), color="black", lw=0.9, ls=(0, (3, 2)),
                    marker="x", markersize=4, markevery=list(range(1, len(line) - 1)),
                    zorder=Z_PATH)
        if goal is not None:
            ax.add_patch(Circle(goal, st.goal_tolerance, fill=False, ec="black", lw=1.2,
                                zorder=Z_PATH))
            ax.plot(*goal, marker=".", color="black", markersize=3, zorder=Z_PATH)
        if layout.apart(true_here, here):
            assert true_here is not None  # (apart: False without it)
            ax.add_patch(Polygon(rect_ring(true_here, size), closed=True,
                                 fill=False, ec="#6B6B6B", lw=0.9, ls=":", zorder=Z_OBJECT))
        body = rect_ring((here[0], here[1], here[2]), size)
        ax.add_patch(Polygon(body, closed=True, fc=style.OBJECT_COLOUR, ec="black", lw=1.0,
                             zorder=Z_OBJECT))
        if len(entries) > 1:  # which is which, and whether it is delivered
            done = obj.status == "reached"
            ax.text(here[0], here[1], obj.name + (" \u2713" if done else ""),
                    ha="center", va="center", fontsize=fontsize - 2, zorder=Z_TEXT)
    obj = entries[0]

    # Robots: the body coloured by the acting task, a thick rim while grasping; the last
    # shot's sector by the sensing task that aimed it (its visible part filled), and a
    # thin line to where this cycle's sensing instance will look.
    lookup = st.instance_tasks
    aimed = layout.shot_tasks(trace, index, lookup)
    upp = _units_per_point(ax)
    id_size = robot_label_size(st, upp, fontsize - 1.5)
    targets = {i.id: i.target for i in rec.instances}
    for rob in rec.robots:
        rid = rob.id
        sense, act = robot_tasks(rob, lookup)
        sensor = rob.sensor
        x, y = poses.robots.get(rid, rob.pose)[:2]
        if sensor is not None:
            colour = st.colours.get(aimed.get(rid) or "", style.NO_SENSING_COLOUR)
            for seen in sensor.visible or []:
                ax.add_patch(Polygon(seen, closed=True, fc=colour, ec="none", alpha=0.28,
                                     zorder=Z_SENSOR))
            ax.add_patch(Polygon(layout.sector_ring(sensor.apex, st.sensor_range,
                                                    st.sensor_angle),
                                 closed=True, fill=False, ec=colour, lw=0.6, alpha=0.8,
                                 zorder=Z_SENSOR))
        target = targets.get(rob.sense) if rob.sense is not None else None
        if sense is not None and target is not None and rob.sense != rob.act:
            ax.plot([x, target[0]], [y, target[1]], color=st.colours.get(sense, "#777777"),
                    lw=0.7, ls=(0, (1, 1.5)), zorder=Z_SENSOR)
        true_pose = poses.true_robots.get(rid)
        if layout.apart(true_pose, (x, y)):
            assert true_pose is not None
            ax.add_patch(Circle(true_pose[:2], st.robot_radius, fill=False, ec="#6B6B6B",
                                lw=0.7, ls=":", zorder=Z_ROBOT))
        fc = st.colours.get(act, "#777777") if act else style.IDLE_COLOUR
        grasping = rob.grasping is not None
        apart = act == "handle" and not grasping
        ax.add_patch(Circle((x, y), st.robot_radius, fc=fc, ec="black",
                            lw=1.6 if grasping else 0.8, ls="--" if apart else "-",
                            alpha=0.55 if apart else 1.0, zorder=Z_ROBOT))
        if id_size is not None:
            ax.text(x, y, _short_id(rid), ha="center", va="center", fontsize=id_size,
                    color="white" if act else "black", fontweight="bold", zorder=Z_TEXT)

    # Obstacle labels beside their bodies, off the robots, the sectors and the truck.
    label_size = fontsize - 1.5
    names = st.names[index] if index < len(st.names) else {}
    items = [(ob.id, ob.polygon, names.get(ob.id, ob.id)) for ob in known]
    if items:
        # Placed against the whole cycle's motion: the same spots for every frame of it.
        spots_key = (index, round(upp, 6), label_size)
        spots = st.label_spots.get(spots_key)
        if spots is None:
            start_body = rect_ring(tuple(obj.pose[:3]), st.object_size)  # type: ignore[arg-type]
            blocked = layout.blockers(rec, robot_radius=st.robot_radius,
                                      sensor_range=st.sensor_range,
                                      sensor_angle=st.sensor_angle, object_ring=start_body,
                                      extra=_other_bodies(st, rec.objects, 0.3 * label_size * upp))
            spots = layout.place_labels(items, blocked, 0.62 * label_size * upp,
                                        1.25 * label_size * upp, st.bounds)
            st.label_spots[spots_key] = spots
        for (key, _, text), ob in zip(items, known, strict=True):
            if key not in spots:
                continue
            colour = style.KNOWN_REMOVABLE_COLOUR if removable(ob) else style.KNOWN_FIXED_COLOUR
            ax.text(*spots[key], text, ha="center", va="center", fontsize=label_size,
                    color=colour, zorder=Z_TEXT,
                    bbox={"boxstyle": "square,pad=0.1", "fc": "white", "ec": "none",
                          "alpha": 0.7})

    ax.tick_params(labelsize=fontsize - 1)
    if title is None:
        title = scene_title(trace, index, tau)
    ax.set_title(title, fontsize=fontsize + 1, loc="left")


def scene_title(trace: Trace, index: int, tau: float = 0.0) -> str:
    """The scene's title: the time and cycle, then the objects' status."""
    head, status = scene_title_parts(trace, index, tau)
    return f"{head}: {status}" if status else head


def scene_title_parts(trace: Trace, index: int, tau: float = 0.0) -> tuple[str, str]:
    """(time and cycle, status) of `scene_title`, for a caller that lays them out."""
    rec = trace.records[index]
    objects = rec.objects
    status = style.status_name(objects[0].status)
    short = [style.status_name(o.status).split(":")[0] for o in objects]
    if len(objects) > TITLE_OBJECTS:
        # A warehouse's: how many in each status (one per object ran the title, and the
        # saved figure's tight bounds, metres past the panel).
        counts = Counter(short)
        status = f"{len(objects)} objects: " + ", ".join(
            f"{n} {name}" for name, n in sorted(counts.items(), key=lambda kv: -kv[1]))
    elif len(objects) > 1:
        # Several objects: each one's status, short (the legend of the band says more).
        status = ", ".join(f"{o.name} {name}" for o, name in zip(objects, short, strict=True))
    t = rec.t + tau
    head = f"t = {t:.1f} s (cycle {rec.cycle})" if tau > 0 \
        else f"t = {t:g} s (cycle {rec.cycle})"
    if index == len(trace.records) - 1 and trace.end is None:
        status += ", trace ends here (no end line)"
    return head, status


def legend_handles(st: SceneStyle) -> list[Any]:
    """The shared legend of the scene pictures: the task colours first, then what the
    colours mean on a robot and its sector, then the map."""
    handles: list[Any] = [
        Patch(fc=colour, ec="black", label=f"task: {style.task_label(task)}")
        for task, colour in st.colours.items()
    ]
    shots = [  # a light trace has the sectors, not what they saw
        Patch(fill=False, ec="#555555",
              label="sector: its last shot, colour of the sensing\ntask that aimed it "
                    "(light trace: what it\nsaw and the gray cells not recorded)"),
    ] if st.light else [
        Patch(fc="#BBBBBB", ec="#555555", alpha=0.6,
              label="sector: its last shot, colour of the sensing\ntask that aimed it; "
                    "filled: what it saw"),
        Patch(fill=False, ec="#555555",
              label="outline-only sector: the shot saw nothing\n(all hidden, or the shot lost)"),
    ]
    handles += [
        Line2D([], [], color="black", lw=0, marker="o", markersize=8, mfc="#BBBBBB",
               label="robot body: colour of its acting task\n(white: none)"),
        *shots,
        Line2D([], [], color="#555555", lw=0.9, ls=(0, (1, 1.5)),
               label="to where this cycle's sensing instance looks"),
        Line2D([], [], color="black", lw=0, marker="o", markersize=7, mfc="#DDDDDD", mew=1.8,
               label="thick rim: grasping; dashed: handling, apart"),
        *([] if st.light else [Patch(fc=style.GRAY_CELL_COLOUR, alpha=0.55, ec="white",
                                     label="cell that needs searching")]),
        Patch(fc=style.KNOWN_REMOVABLE_COLOUR, ec="black", hatch="///", alpha=0.85,
              label="known obstacle, removable"),
        *([Patch(fc=style.KNOWN_REMOVABLE_COLOUR, ec="black", hatch="///", alpha=0.85,
                 ls="--", lw=1.3, label="known box, displaced, that the planner\n"
                                        "reclassed unremovable (pushes made no progress)")]
          if st.reclassed else []),
        Patch(fc=style.KNOWN_FIXED_COLOUR, ec="black", alpha=0.85,
              label="known obstacle, unremovable"),
        Patch(fc=style.TRUTH_COLOUR, ec="#8C8C8C", ls="--", alpha=0.6,
              label="obstacle (ground truth)"),
        Patch(fc=style.OBJECT_COLOUR, ec="black", label="handling object (planner's estimate)"),
        Patch(fill=False, ec="#6B6B6B", ls=":",
              label=f"true truck / robot, where > {layout.TRUTH_APART_M * 100:.0f} cm off"),
        Line2D([], [], color="black", lw=1.0, label="object path so far"),
        Line2D([], [], color="black", lw=0.9, ls=(0, (3, 2)), marker="x", markersize=4,
               label="planned subgoals"),
        Line2D([], [], color="black", lw=0, marker="o", markersize=7, mfc="none",
               label="goal (tolerance)"),
    ]
    return handles
