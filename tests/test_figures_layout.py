"""The static figures' layout: no blank snapshot panels, titles kept to the panel, robot
ids that fit their bodies, displaced boxes drawn removable, faults marked on roles.png.
Everything is checked on the figure objects, not on pixels."""

from __future__ import annotations

import copy
import dataclasses
import itertools
from typing import Any

import pytest

from cotransport import viz
from cotransport.record import RobotEntry
from cotransport.trace import Trace
from cotransport.viz import layout, style
from cotransport.viz.figures import (
    TITLE_CHARS_PER_INCH,
    band_height,
    fault_marks,
    panel_grid,
    panel_titles,
)
from cotransport.viz.scene import MIN_ROBOT_LABEL_PT, SceneStyle, draw_scene, robot_label_size
from tests.helpers.tracegen import make_trace, reclassed_box_trace

pytest.importorskip("matplotlib")
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure
from matplotlib.patches import Polygon


def _trace(n_cycles: int = 40, world: tuple[float, float] | None = None) -> Trace:
    header, records, end = make_trace(n_cycles=n_cycles)
    if world is not None:
        header = copy.deepcopy(header)
        header["scenario"]["world"]["size"] = list(world)
    return Trace.from_records(header, records, end)


# --- the snapshot grid ------------------------------------------------------------------------


@pytest.mark.parametrize("shape", [(8.0, 5.0), (5.0, 8.0)])
def test_the_grid_leaves_the_fewest_slots_blank(shape: tuple[float, float]) -> None:
    widest = 3 if shape[0] >= shape[1] else 4
    for n in range(1, 13):
        cols, rows = panel_grid(n, *shape)
        assert cols <= widest and cols * rows >= n
        best = min(c * -(-n // c) - n for c in range(1, min(n, widest) + 1))
        assert cols * rows - n == best, (n, cols, rows)
    # Six panels of a tall world: two rows of three, not a 4 x 2 grid with two blank.
    assert panel_grid(6, 5.0, 8.0) == (3, 2)
    with pytest.raises(ValueError):
        panel_grid(0, *shape)


@pytest.mark.parametrize(("shape", "full"), [((8.0, 5.0), 6), ((8.0, 12.0), 8)])
@pytest.mark.parametrize("n_cycles", [3, 7, 40])
def test_no_snapshot_panel_is_blank(shape: tuple[float, float], full: int,
                                    n_cycles: int) -> None:
    """With at least as many cycles as the grid has slots every slot shows one; a
    shorter run gets one panel per cycle, in a grid with the fewest blank slots."""
    trace = _trace(n_cycles, shape)
    fig = viz.snapshots(trace)
    shown = [ax for ax in fig.axes if ax.get_visible()]
    want = min(full, len(trace.records))
    assert len(shown) == want
    cols, rows = panel_grid(want, *shape)
    assert len(fig.axes) == cols * rows
    if len(trace.records) >= full:
        assert len(fig.axes) == full  # a full grid: nothing blank
    for ax in shown:
        assert ax.patches and ax.get_title(loc="left")  # drawn, and titled
    # Every panel a different cycle.
    titles = [ax.get_title(loc="left").split(" (cycle ")[1].split(")")[0] for ax in shown]
    assert len(set(titles)) == len(titles)


# --- titles -----------------------------------------------------------------------------------


def test_titles_fit_on_one_line_or_all_take_two() -> None:
    heads = ["(a) t = 0 s (cycle 0)", "(b) t = 42 s (cycle 14)"]
    short = panel_titles(heads, ["stop2: waiting for a robot", "move"], 61)
    assert short == ["(a) t = 0 s (cycle 0): stop2: waiting for a robot",
                     "(b) t = 42 s (cycle 14): move"]
    long = panel_titles(heads, ["8 objects: 3 stop2, 2 stop1, 2 move, 1 stop", "move"], 61)
    assert [t.split("\n")[0] for t in long] == heads  # every one on two lines: level rows
    assert long[0].split("\n")[1] == "8 objects: 3 stop2, 2 stop1, 2 move, 1 stop"
    cut = panel_titles(heads, ["x" * 30 + " " + "y" * 40, ""], 40)
    assert all(len(line) <= 40 for t in cut for line in t.split("\n"))
    assert cut[0].endswith("...")


def _many_objects(trace: Trace, n: int) -> Trace:
    statuses = ["move", "stop_unsearched", "stop_waiting", "stop_displacing", "reached"]
    records = []
    for k, rec in enumerate(trace.records):
        first = rec.objects[0]
        objects = [dataclasses.replace(first, name=f"o{j + 1}",
                                       status=statuses[(j + k) % len(statuses)])
                   for j in range(n)]
        records.append(dataclasses.replace(rec, objects=objects))
    return Trace.from_records(trace.header, records, trace.end)


def test_snapshot_titles_keep_to_the_panel() -> None:
    """Eight objects in four statuses ran a title past the wrap width; now every panel's
    title has the same number of lines, none longer than the panel holds."""
    trace = _many_objects(_trace(20), 8)
    fig = viz.snapshots(trace)
    titles = [ax.get_title(loc="left") for ax in fig.axes if ax.get_visible()]
    width = int(4.4 * TITLE_CHARS_PER_INCH)
    assert len({t.count("\n") for t in titles}) == 1
    assert all(len(line) <= width for t in titles for line in t.split("\n"))
    assert all(" objects: " in t for t in titles)


# --- robot ids --------------------------------------------------------------------------------


def test_robot_ids_fit_their_bodies() -> None:
    st = SceneStyle(_trace(5))  # r1..r4, radius 0.2 m: a body 0.4 m across
    # A big picture: the largest size asked for.
    assert robot_label_size(st, 0.01, 6.5) == 6.5
    # Smaller bodies (0.1 m a point: 4 pt across): a digit as wide as the body.
    assert robot_label_size(st, 0.1, 6.5) == pytest.approx(4.0 / 0.7)
    assert robot_label_size(st, 0.2, 6.5) is None  # unreadable: not written
    # Two-digit ids need twice the room: the whole team's ids take the same size.
    st.robot_ids = [f"r{k}" for k in range(1, 33)]
    assert robot_label_size(st, 0.06, 6.5) == pytest.approx(0.4 / 0.06 / 1.4)
    assert robot_label_size(st, 0.1, 6.5) is None


def _crowd(trace: Trace, n: int, spacing: float) -> Trace:
    """`n` robots standing in a tight grid round the object (a warehouse's crowd)."""
    records = []
    for rec in trace.records:
        x0, y0 = rec.objects[0].pose[0] - 1.0, rec.objects[0].pose[1] - 1.5
        robots = [RobotEntry(id=f"r{k + 1}", pose=[x0 + spacing * (k % 8),
                                                   y0 + spacing * (k // 8), 0.0], free=True)
                  for k in range(n)]
        records.append(dataclasses.replace(rec, robots=robots, truth=None))
    return Trace.from_records(trace.header, records, trace.end)


@pytest.mark.parametrize("world", [(8.0, 5.0), (25.0, 25.0)])
def test_robot_ids_do_not_run_into_each_other(world: tuple[float, float]) -> None:
    trace = _crowd(_trace(3, world), 32, 0.42)
    fig = viz.snapshots(trace, times=[0])
    FigureCanvasAgg(fig)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
    ax = fig.axes[0]
    ids = {str(k) for k in range(1, 33)}
    texts = [t for t in ax.texts if t.get_text() in ids]
    boxes = [t.get_window_extent(renderer) for t in texts]
    for a, b in itertools.combinations(boxes, 2):
        assert not a.overlaps(b)
    for t in texts:
        assert t.get_fontsize() >= MIN_ROBOT_LABEL_PT
    if world == (8.0, 5.0):
        assert len(texts) == 32  # room enough: every robot named


# --- displaced boxes --------------------------------------------------------------------------


def _obstacle_patch(ax: Any, ring: list[list[float]]) -> Polygon:
    want = [tuple(p) for p in ring]
    for patch in ax.patches:
        if isinstance(patch, Polygon):
            xy = [tuple(p) for p in patch.get_xy()[: len(want)]]
            if xy == [pytest.approx(p) for p in want] and patch.get_zorder() == 4:
                return patch
    raise AssertionError("no patch for the obstacle")


def test_a_displaced_box_is_drawn_removable_even_when_reclassed() -> None:
    """The planner reclasses a box unremovable when its pushes make no progress; once it
    has been seen moved it is still drawn (and labelled) in the removable style, with a
    dashed rim, and the legend says what that means."""
    header, records, end = make_trace()
    trace = Trace.from_records(header, records, end)
    moved = layout.displaced_obstacles(trace)
    names = layout.obstacle_names(trace)
    # The same notion as the labels' "displaced".
    for ids, label in zip(moved, names, strict=True):
        assert ids == {k for k, v in label.items() if "displaced" in v}
    header, records, end, late = reclassed_box_trace()
    assert "ob1" in moved[late] and not any("ob1" in ids for ids in moved[:late])
    trace = Trace.from_records(header, records, end)
    st = SceneStyle(trace)
    assert st.reclassed
    fig = Figure(figsize=(6, 4))
    ax = fig.subplots()
    draw_scene(ax, trace, late, st)
    rec = trace.records[late]
    box = next(o for o in rec.known_obstacles if o.id == "ob1")
    wall = next(o for o in rec.known_obstacles if not o.removable and o.id != "ob1")
    patch = _obstacle_patch(ax, box.polygon)
    assert patch.get_facecolor()[:3] == pytest.approx(to_rgba(style.KNOWN_REMOVABLE_COLOUR)[:3])
    assert patch.get_hatch() == "///" and patch.get_linestyle() == "--"
    fixed = _obstacle_patch(ax, wall.polygon)
    assert fixed.get_facecolor()[:3] == pytest.approx(to_rgba(style.KNOWN_FIXED_COLOUR)[:3])
    assert not fixed.get_hatch()
    label = next(t for t in ax.texts if t.get_text().startswith("ob1 "))
    assert "displaced" in label.get_text()
    assert to_rgba(label.get_color()) == to_rgba(style.KNOWN_REMOVABLE_COLOUR)
    legend = [t.get_text() for t in viz.snapshots(trace).legends[0].get_texts()]
    assert any("reclassed" in t for t in legend)
    # A run without a reclassed box has no such entry.
    plain = [t.get_text() for t in viz.snapshots(_trace()).legends[0].get_texts()]
    assert not any("reclassed" in t for t in plain)


def test_without_ground_truth_a_finished_displacing_marks_the_box() -> None:
    """A real fleet's trace has no truth: the planner's event (the format of
    `cotransport.planner`: "r1 finished displace d-ob4") is the evidence."""
    header, records, end = make_trace()
    done = 20
    for rec in records:
        rec.pop("truth", None)
    records[done]["events"].append("r2 finished displace d-ob1")
    trace = Trace.from_records(header, records, end)
    moved = layout.displaced_obstacles(trace)
    assert not any(moved[:done]) and all("ob1" in m for m in moved[done:])
    names = layout.obstacle_names(trace)
    assert names[done]["ob1"] == "ob1 (displaced)"


# --- faults on roles.png ----------------------------------------------------------------------


def _with_faults(faults: dict[int, list[str]]) -> Trace:
    header, records, end = make_trace(n_cycles=30)
    for k, rec in enumerate(records):
        rec["faults"] = faults.get(k, [])
    return Trace.from_records(header, records, end)


def test_fault_marks_read_the_trace() -> None:
    trace = _with_faults({3: ["r1 silent: reports and commands lost until 18 s"],
                          5: ["report of r3 lost", "command to r4 lost"],
                          6: ["r1 no longer silent"],
                          9: ["r2 broke down and let go of the object"],
                          11: ["the sky fell"]})
    marks = fault_marks(trace)
    assert [(m.t, m.robot, m.kind) for m in marks] == [
        (9.0, "r1", "silent"), (15.0, "r3", "lost"), (15.0, "r4", "lost"),
        (18.0, "r1", "silent_end"), (27.0, "r2", "breakdown"), (33.0, None, "other")]
    assert fault_marks(_trace()) == []


def test_a_robot_id_is_matched_whole() -> None:
    header, records, end = make_trace(n_cycles=4)
    header = copy.deepcopy(header)
    for rec in records:
        rec["robots"][0]["id"] = "r10"  # r10 beside r2..r4: "r1" must not match it
        rec["faults"] = ["report of r10 lost"] if rec["cycle"] == 2 else []
    marks = fault_marks(Trace.from_records(header, records, end))
    assert [(m.robot, m.kind) for m in marks] == [("r10", "lost")]


def test_roles_marks_the_faults() -> None:
    trace = _with_faults({3: ["r1 silent: reports and commands lost until 18 s"],
                          6: ["r1 no longer silent"],
                          9: ["r2 broke down and let go of the object"],
                          12: ["report of r3 lost"]})
    fig = viz.roles(trace)
    ax = fig.axes[0]
    rows = {t.get_text(): t.get_position()[1] for t in ax.get_yticklabels()}

    def marker_at(marker: str, t: float, rid: str) -> bool:
        low, high = rows[f"{rid} acting"], rows[f"{rid} sensing"]
        return any(line.get_marker() == marker and list(line.get_xdata()) == [t]
                   and low < line.get_ydata()[0] < high for line in ax.lines)

    assert marker_at("X", 27.0, "r2")  # the breakdown, on r2's row
    assert marker_at("v", 36.0, "r3")
    assert marker_at(">", 9.0, "r1") and marker_at("<", 18.0, "r1")
    spans = [seg for coll in ax.collections for seg in getattr(coll, "get_segments", list)()
             if len(seg) == 2 and seg[0][1] == seg[1][1]]
    assert any(s[0][0] == 9.0 and s[1][0] == 18.0 for s in spans)  # the silent spell
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "fault: broke down" in legend and "fault: a report or a command lost" in legend
    # No faults, no markers.
    plain = viz.roles(_trace())
    assert not any(line.get_marker() in ("X", "v", ">", "<") for line in plain.axes[0].lines)
    assert not any(t.get_text().startswith("fault") for t in plain.legends[0].get_texts())


# --- the status band --------------------------------------------------------------------------


def test_status_band_names_do_not_overlap() -> None:
    trace = _many_objects(_trace(12), 8)
    for fig in (viz.roles(trace), viz.instances(trace)):
        FigureCanvasAgg(fig)
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
        band = fig.axes[-1]
        labels = [t for t in band.get_yticklabels() if t.get_text()]
        assert len(labels) == 8
        boxes = [t.get_window_extent(renderer) for t in labels]
        for a, b in itertools.combinations(boxes, 2):
            assert not a.overlaps(b)
    assert band_height(1) < band_height(8) <= band_height(1000)
    huge = _many_objects(_trace(4), 40)
    fig = viz.roles(huge)
    names = [t.get_text() for t in fig.axes[-1].get_yticklabels() if t.get_text()]
    assert 1 < len(names) < 40  # thinned, not crammed
