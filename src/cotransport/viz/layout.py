"""What a picture of one cycle needs beyond the trace's own fields, shared by the figures,
the animation and `cotransport view` (no matplotlib here).

- `poses_at`: where to draw the truck and the robots at any time within a cycle. The
  planner's estimate (the record) carried along by the true motion sampled since the
  cycle's start (`truth.motion`), so motion is smooth between cycles and exact at each.
- `obstacle_labels`: a known obstacle's label, saying when it was displaced and when the
  planner's map renamed a box it had lost and found again (matched on the ground truth),
  and which known obstacles were seen moved.
- `place_labels`: label positions off the robots, the sectors, the truck and the bodies.
- `activity_bounds`: the region where things happened, for a cropped picture.
- `shot_tasks`: the sensing task that aimed each robot's last shot.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import shapely
from shapely.geometry import Point as SPoint
from shapely.geometry import Polygon, box

from cotransport import naming
from cotransport.record import CycleRecord
from cotransport.trace import Trace

Pose = tuple[float, float, float]

#: The true truck (or robot) is drawn faintly when it is this far (m) from the estimate.
TRUTH_APART_M = 0.03
#: A box counts as displaced once its true centre moved this far (m) from its start.
DISPLACED_M = 0.05


# --- poses within a cycle ------------------------------------------------------------------


def _pose(p: Sequence[float]) -> Pose:
    return (float(p[0]), float(p[1]), float(p[2]))


def gray_cells(record: CycleRecord) -> list[list[float]]:
    """The centres of the cells that need searching (the search task's field; none in a
    light trace, or without the search task)."""
    cells = record.task_field("gray_cells")
    return cells if isinstance(cells, list) else []


def _lerp_pose(track: Sequence[Sequence[float]], dt: float, tau: float) -> Pose:
    """Linear interpolation of a sampled pose track at `tau` s after its first sample."""
    if not track:
        raise ValueError("empty track")
    u = max(0.0, tau / dt) if dt > 0 else 0.0
    k = min(int(u), len(track) - 1)
    if k >= len(track) - 1:
        x, y, th = track[-1][:3]
        return (float(x), float(y), float(th))
    f = u - k
    a, b = track[k], track[k + 1]
    dth = (b[2] - a[2] + math.pi) % (2 * math.pi) - math.pi
    return (a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]), a[2] + f * dth)


def _carried(belief: Sequence[float], start: Sequence[float], now: Sequence[float]) -> Pose:
    # The true displacement since the cycle's start applied to the estimate at its start.
    return (belief[0] + now[0] - start[0], belief[1] + now[1] - start[1],
            belief[2] + now[2] - start[2])


@dataclass(frozen=True)
class CyclePoses:
    """Poses to draw at one moment: the planner's (carried) and the true ones."""

    object: Pose
    true_object: Pose | None
    robots: dict[str, Pose]
    true_robots: dict[str, Pose]
    #: Boxes the true motion moved: id -> (dx, dy, dtheta about the start centre, centre).
    boxes: dict[str, tuple[float, float, float, tuple[float, float]]]
    #: Every object (the first is `object`), the planner's and the true.
    objects: tuple[Pose, ...] = ()
    true_objects: tuple[Pose | None, ...] = ()


def poses_at(record: CycleRecord, tau: float = 0.0) -> CyclePoses:
    """Poses `tau` seconds into the cycle of `record` (0: the record's own poses).

    Without `truth.motion` (an older trace, sampling off, the last cycle) nothing moves
    within the cycle.
    """
    many = record.objects
    obj = _pose(many[0].pose)
    truth = record.truth
    motion = truth.motion if truth is not None and tau > 0 else None
    robots = {r.id: _pose(r.pose) for r in record.robots}
    true_robots = {r.id: _pose(r.pose) for r in truth.robots} if truth is not None else {}
    true_many = truth.object_poses if truth is not None else []
    true_obj = _pose(true_many[0]) if true_many else None
    boxes: dict[str, tuple[float, float, float, tuple[float, float]]] = {}
    objs = [_pose(o.pose) for o in many[1:]]
    trues: list[Pose | None] = [_pose(q) for q in true_many[1:]]
    trues += [None] * (len(objs) - len(trues))
    if motion is not None and truth is not None:
        dt = motion.dt
        tracks = motion.objects
        track = tracks[0] if tracks else []
        if track:
            now = _lerp_pose(track, dt, tau)
            obj = _carried(obj, track[0], now)
            true_obj = now
        for k, otrack in enumerate(tracks[1:len(objs) + 1]):
            if otrack:
                now = _lerp_pose(otrack, dt, tau)
                objs[k] = _carried(objs[k], otrack[0], now)
                trues[k] = now
        ids = [r.id for r in truth.robots]
        for rid, rtrack in zip(ids, motion.robots, strict=False):
            if not rtrack:
                continue
            now = _lerp_pose(rtrack, dt, tau)
            if rid in robots:
                robots[rid] = _carried(robots[rid], rtrack[0], now)
            true_robots[rid] = now
        for bid, btrack in motion.boxes.items():
            now = _lerp_pose(btrack, dt, tau)
            x0, y0, th0 = btrack[0][:3]
            boxes[bid] = (now[0] - x0, now[1] - y0, now[2] - th0, (x0, y0))
    return CyclePoses(obj, true_obj, robots, true_robots, boxes, (obj, *objs),
                      (true_obj, *trues))


def moved_ring(ring: Sequence[Sequence[float]],
               move: tuple[float, float, float, tuple[float, float]] | None
               ) -> list[tuple[float, float]]:
    """A polygon moved rigidly by a `CyclePoses.boxes` entry (rotation about its start)."""
    if move is None:
        return [(float(p[0]), float(p[1])) for p in ring]
    dx, dy, dth, (cx, cy) = move
    c, s = math.cos(dth), math.sin(dth)
    return [(cx + c * (p[0] - cx) - s * (p[1] - cy) + dx,
             cy + s * (p[0] - cx) + c * (p[1] - cy) + dy) for p in ring]


def apart(a: Sequence[float] | None, b: Sequence[float] | None,
          limit: float = TRUTH_APART_M) -> bool:
    """Whether two poses are further apart than `limit` (position only)."""
    if a is None or b is None:
        return False
    return math.hypot(a[0] - b[0], a[1] - b[1]) > limit


# --- which sensing task aimed a shot ---------------------------------------------------------


def shot_tasks(trace: Trace, index: int, lookup: Mapping[str, str] | None = None
               ) -> dict[str, str | None]:
    """Robot id -> the sensing task that aimed the last shot in record `index`.

    A record's `sensor` is the last shot of the cycle before (the view the plan was made
    from): the previous record's sensing instance aimed it. None at the first cycle or
    when the robot had no sensing instance then.
    """
    lookup = lookup if lookup is not None else trace.instance_tasks()
    out: dict[str, str | None] = {}
    prev = trace.records[index - 1] if index > 0 else None
    before = {r.id: r for r in prev.robots} if prev else {}
    for rob in trace.records[index].robots:
        was = before.get(rob.id)
        sense = was.sense if was else None
        out[rob.id] = lookup.get(sense, "?") if sense is not None else None
    return out


# --- obstacle names ---------------------------------------------------------------------------


def _poly(ring: Sequence[Sequence[float]]) -> Polygon | None:
    if len(ring) < 3:
        return None
    poly = Polygon([(float(p[0]), float(p[1])) for p in ring])
    return poly if poly.is_valid else poly.buffer(0)


def obstacle_labels(trace: Trace) -> tuple[list[dict[str, str]], list[set[str]]]:
    """Per record, known obstacle id -> its label, and the ids of the known obstacles seen
    moved; one pass over the trace for both (`obstacle_names`, `displaced_obstacles`).

    A label is the scenario's name of the obstacle where the record links it
    (`truth_id`, format 8: `cotransport.naming`), with the planner's id in parentheses
    (`box1 (ob2)`), else the planner's id; then, in the parentheses: "displaced" once the
    box it is has moved from where the scenario put it, and "was ob2" when the map lost a
    box (e.g. pushed out of view) and now knows it under a new id. Both come from the
    ground truth (the records' `truth_id`; in a trace before format 8, matched here by
    the same rule); a trace without it (a real fleet) gets the ids, and "displaced" after
    a displacing instance on the obstacle finished (an event).

    A moved obstacle is a box, removable by the evidence, even when the planner's map
    has since reclassed it unremovable (its pushes made no progress): the pictures draw
    it as removable.
    """
    start: dict[str, tuple[float, float]] = {}
    for ob in trace.scenario.get("obstacles", []):
        poly = _poly(ob.get("polygon", []))
        if poly is not None:
            start[str(ob["id"])] = (poly.centroid.x, poly.centroid.y)
    fmt = trace.header.get("format", 1)
    linked = isinstance(fmt, int) and fmt >= naming.TRUTH_ID_FORMAT
    first_name: dict[str, str] = {}  # truth id -> the first known id matched to it
    finished: set[str] = set()
    labels: list[dict[str, str]] = []
    displaced: list[set[str]] = []
    for rec in trace.records:
        truth_obs = rec.truth.obstacles if rec.truth is not None else None
        truth = {t.id: p for t in truth_obs or [] if (p := _poly(t.polygon)) is not None}
        for ev in rec.events:
            if " finished displace d-" in ev:
                finished.add(ev.rsplit(" d-", 1)[1])
        if linked:
            tids = [ob.truth_id for ob in rec.known_obstacles]
        else:
            tids = naming.match_ids([None if ob.robot is not None else _poly(ob.polygon)
                                     for ob in rec.known_obstacles], truth)
        names: dict[str, str] = {}
        moved: set[str] = set()
        for ob, tid in zip(rec.known_obstacles, tids, strict=True):
            kid = ob.id
            notes: list[str] = []
            if tid is not None and tid in truth:
                was = first_name.setdefault(tid, kid)
                if was != kid:
                    notes.append(f"was {was}")
                c = truth[tid].centroid
                s = start.get(tid)
                if s is not None and math.hypot(c.x - s[0], c.y - s[1]) > DISPLACED_M:
                    moved.add(kid)
            elif truth_obs is None and kid in finished:
                moved.add(kid)
            if kid in moved:
                notes.append("displaced")
            shown = ob.truth_id if ob.truth_id is not None else kid
            if shown != kid:
                notes.insert(0, kid)
            names[kid] = shown + (f" ({', '.join(notes)})" if notes else "")
        labels.append(names)
        displaced.append(moved)
    return labels, displaced


def obstacle_names(trace: Trace) -> list[dict[str, str]]:
    """Per record, known obstacle id -> its label (`obstacle_labels`)."""
    return obstacle_labels(trace)[0]


def displaced_obstacles(trace: Trace) -> list[set[str]]:
    """Per record, the ids of the known obstacles seen moved: the ones whose label notes
    "displaced" (`obstacle_labels`)."""
    return obstacle_labels(trace)[1]


# --- label placement --------------------------------------------------------------------------


def sector_ring(apex: Sequence[float], radius: float, angle_deg: float, n: int = 16
                ) -> list[tuple[float, float]]:
    """The full sensing sector (Table II), for its outline."""
    x, y, th = apex[0], apex[1], apex[2]
    half = math.radians(angle_deg) / 2.0
    return [(x, y)] + [(x + radius * math.cos(th - half + 2 * half * k / n),
                        y + radius * math.sin(th - half + 2 * half * k / n)) for k in range(n + 1)]


def blockers(record: CycleRecord, *, robot_radius: float, sensor_range: float,
             sensor_angle: float, object_ring: Sequence[Sequence[float]] | None = None,
             extra: Sequence[Any] = ()) -> Any:
    """What a label must not cover in a record: robots (along their sampled motion too),
    sensor sectors, the truck and the known obstacles' bodies; one shapely geometry."""
    geoms: list[Any] = []
    for rob in record.robots:
        geoms.append(SPoint(rob.pose[0], rob.pose[1]).buffer(robot_radius * 1.15))
        if rob.sensor is not None:
            geoms.append(Polygon(sector_ring(rob.sensor.apex, sensor_range, sensor_angle)))
    motion = record.truth.motion if record.truth is not None else None
    for track in motion.robots if motion is not None else []:
        if len(track) > 1:
            line = shapely.LineString([(p[0], p[1]) for p in track])
            geoms.append(line.buffer(robot_radius * 1.15))
    if object_ring is not None:
        geoms.append(Polygon([(p[0], p[1]) for p in object_ring]))
    for ob in record.known_obstacles:
        poly = _poly(ob.polygon)
        if poly is not None:
            geoms.append(poly)
    geoms += list(extra)
    return shapely.union_all(geoms) if geoms else Polygon()


def place_labels(items: Sequence[tuple[str, Sequence[Sequence[float]], str]], blocked: Any,
                 char_w: float, char_h: float,
                 bounds: tuple[float, float, float, float] | None = None
                 ) -> dict[str, tuple[float, float]]:
    """Centres of the text boxes of `items` (key, the body's polygon, text), each beside
    its body where it covers the least of `blocked`, of the labels placed before and of
    what lies outside `bounds` (x0, y0, x1, y1).

    Candidates go round the body (above, below, right, left, then the corners) and then
    further out; the first with nothing covered wins, else the least covered.
    """
    placed: list[Any] = []
    out: dict[str, tuple[float, float]] = {}
    frame = box(*bounds) if bounds is not None else None
    for key, ring, text in items:
        poly = _poly(ring)
        if poly is None:
            continue
        x0, y0, x1, y1 = poly.bounds
        cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
        w, h = max(1, len(text)) * char_w, char_h
        best: tuple[float, int, tuple[float, float]] | None = None
        order = 0
        for gap in (0.4 * char_h, 1.6 * char_h, 3.2 * char_h):
            for px, py in ((cx, y1 + gap + h / 2), (cx, y0 - gap - h / 2),
                           (x1 + gap + w / 2, cy), (x0 - gap - w / 2, cy),
                           (x1 + gap + w / 2, y1 + gap + h / 2),
                           (x0 - gap - w / 2, y1 + gap + h / 2),
                           (x1 + gap + w / 2, y0 - gap - h / 2),
                           (x0 - gap - w / 2, y0 - gap - h / 2)):
                # A little clearance round the text: touching a sector's edge reads as on it.
                pad = 0.2 * char_h
                rect = box(px - w / 2 - pad, py - h / 2 - pad, px + w / 2 + pad, py + h / 2 + pad)
                cost = rect.intersection(blocked).area if not blocked.is_empty else 0.0
                cost += sum(rect.intersection(p).area for p in placed)
                if frame is not None:
                    cost += rect.area - rect.intersection(frame).area
                order += 1
                if best is None or cost < best[0] - 1e-12:
                    best = (cost, order, (px, py))
                if cost <= 1e-12:
                    break
            if best is not None and best[0] <= 1e-12:
                break
        assert best is not None
        px, py = best[2]
        out[key] = (px, py)
        placed.append(box(px - w / 2, py - h / 2, px + w / 2, py + h / 2))
    return out


# --- the region where things happened -----------------------------------------------------------


def activity_bounds(trace: Trace, *, margin: float = 0.6, robot_radius: float = 0.2
                    ) -> tuple[float, float, float, float]:
    """(x0, y0, x1, y1) holding every robot, the object's path, its goal, the subgoals,
    the known obstacles and the gray cells of the run, plus `margin`, within the world."""
    xs: list[float] = []
    ys: list[float] = []

    def add(x: float, y: float, r: float = 0.0) -> None:
        xs.extend((x - r, x + r))
        ys.extend((y - r, y + r))

    for rec in trace.records:
        for obj in rec.objects:
            ox, oy = obj.pose[:2]
            add(ox, oy, 0.8)
            for s in obj.subgoals:
                add(s[0], s[1])
        for rob in rec.robots:
            add(rob.pose[0], rob.pose[1], robot_radius)
            if rob.sensor is not None:
                for ring in rob.sensor.visible or []:
                    for p in ring:
                        add(p[0], p[1])
        for ob in rec.known_obstacles:
            for p in ob.polygon:
                add(p[0], p[1])
        for c in gray_cells(rec):
            add(c[0], c[1])
    for o in trace.objects():
        if o.get("goal"):
            add(float(o["goal"][0]), float(o["goal"][1]), 0.3)
    size = trace.scenario.get("world", {}).get("size")
    if not xs:
        return (0.0, 0.0, float(size[0]) if size else 1.0, float(size[1]) if size else 1.0)
    x0, y0, x1, y1 = min(xs) - margin, min(ys) - margin, max(xs) + margin, max(ys) + margin
    if size:
        x0, y0 = max(x0, -0.15), max(y0, -0.15)
        x1, y1 = min(x1, float(size[0]) + 0.15), min(y1, float(size[1]) + 0.15)
    return (x0, y0, x1, y1)
