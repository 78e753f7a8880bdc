"""The pictures: every file is written, is a real image of a sensible size, and the
animation targets are checked before anything is drawn."""

from __future__ import annotations

import dataclasses
import itertools
import sys
from pathlib import Path

import pytest
from PIL import Image
from shapely.geometry import box

from cotransport import viz
from cotransport.record import ObjectEntry
from cotransport.trace import Trace
from cotransport.viz import layout, video
from cotransport.viz.animation import frame_times
from cotransport.viz.figures import default_indices
from cotransport.viz.style import FALLBACK_COLOURS, TASK_COLOURS, task_colours
from tests.helpers.tracegen import make_trace, write_trace

pytest.importorskip("matplotlib")


@pytest.fixture(scope="module")
def trace() -> Trace:
    return Trace.from_records(*make_trace())


def _check_png(path: Path) -> tuple[int, int]:
    with Image.open(path) as im:
        im.verify()
    with Image.open(path) as im:
        assert im.format == "PNG"
        w, h = im.size
    assert w > 400 and h > 400, (path.name, w, h)
    return w, h


def test_write_figures(tmp_path: Path, trace: Trace) -> None:
    paths = viz.write_figures(trace, tmp_path / "out")
    names = [p.name for p in paths]
    assert names == ["snapshots.png", "instances.png", "roles.png", "tasks.csv", "tasks.md"]
    for p in paths[:3]:
        _check_png(p)
    # Atomic writes leave no temp files behind.
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == sorted(names)


def test_render_run_on_interrupted_torn_trace(tmp_path: Path) -> None:
    run = tmp_path / "run"
    write_trace(run, end=False, torn=True, n_cycles=12)
    paths = viz.render_run(run, times=[0, 9, 21])
    assert {p.name for p in paths} == {"snapshots.png", "instances.png", "roles.png",
                                       "tasks.csv", "tasks.md"}
    assert all(p.parent == run for p in paths)
    _check_png(run / "snapshots.png")
    assert "no end line" in (run / "tasks.md").read_text()


def test_snapshot_panels(trace: Trace) -> None:
    picks = default_indices(trace)
    first_displace = next(k for k, r in enumerate(trace.records)
                          if any(rob.task == "displace" for rob in r.robots))
    assert len(picks) == 6 and picks[0] == 0 and picks[-1] == len(trace.records) - 1
    assert first_displace in picks
    fig = viz.snapshots(trace, times=[0, 48, 90])
    panels = [ax for ax in fig.axes if ax.get_visible()]
    assert len(panels) == 3
    assert panels[1].get_title(loc="left").startswith("(b) t = 48 s")
    for ax in panels:
        assert ax.get_aspect() == 1.0  # equal axis scale
    assert fig.legends and len(fig.legends[0].get_texts()) >= 10
    short = Trace.from_records(trace.header, trace.records[:3], None)
    assert default_indices(short) == [0, 1, 2]


def test_instances_and_roles_figures(trace: Trace) -> None:
    fig = viz.instances(trace)
    assert len(fig.axes) == len(trace.task_names()) + 1  # a row per task + the status band
    fig = viz.roles(trace)
    labels = [t.get_text() for t in fig.axes[0].get_yticklabels()]
    assert labels[:2] == ["r1 sensing", "r1 acting"] and len(labels) == 8


def test_plugin_task_gets_a_fallback_colour(tmp_path: Path) -> None:
    trace = Trace.from_records(*make_trace(n_cycles=10, extra_task="inspect"))
    colours = task_colours(trace.task_names())
    assert colours["search"] == TASK_COLOURS["search"]
    assert colours["inspect"] == FALLBACK_COLOURS[0]
    fig = viz.instances(trace)
    assert len(fig.axes) == 5
    viz.save_figure(fig, tmp_path / "i.png")
    _check_png(tmp_path / "i.png")


def test_nothing_to_draw() -> None:
    header = make_trace(n_cycles=2)[0]
    with pytest.raises(ValueError, match="no cycle records"):
        viz.snapshots(Trace.from_records(header, []))


def test_gif(tmp_path: Path) -> None:
    trace = Trace.from_records(*make_trace(n_cycles=5))
    anim = viz.animate(trace, fps=5, step=2, dpi=30)
    # No pose samples in this trace: a frame every `step` cycles, the last one always.
    assert list(anim.new_frame_seq()) == [(0, 0.0), (2, 0.0), (4, 0.0)]
    assert "<img" in anim.to_jshtml()  # what a notebook shows
    path = viz.write_animation(trace, tmp_path / "run.gif", fps=5, dpi=50)
    with Image.open(path) as im:
        assert im.format == "GIF" and im.n_frames == 5
        assert im.size[0] > 200
    assert [p.name for p in tmp_path.iterdir()] == ["run.gif"]


def _with_motion(header: dict, records: list[dict], end: dict, dt: float = 0.5) -> Trace:
    """The fake trace with `truth.motion`: straight lines between the records' true poses."""
    for rec, nxt in itertools.pairwise(records):
        n = round((nxt["t"] - rec["t"]) / dt)

        def track(a: list[float], b: list[float], n: int = n) -> list[list[float]]:
            return [[a[i] + (b[i] - a[i]) * j / n for i in range(3)] for j in range(n + 1)]

        truth, later = rec["truth"], nxt["truth"]
        rec["truth"]["motion"] = {
            "dt": dt, "objects": [track(truth["object_poses"][0], later["object_poses"][0])],
            "robots": [track(r["pose"], q["pose"])
                       for r, q in zip(truth["robots"], later["robots"], strict=True)],
            "boxes": {}}
    return Trace.from_records(header, records, end)


def test_smooth_frames_follow_the_sampled_motion() -> None:
    trace = _with_motion(*make_trace(n_cycles=6))
    frames = frame_times(trace)
    # Six frames a cycle (0.5 s samples of a 3 s cycle), the last cycle once.
    assert frames[:7] == [(0, 0.0), (0, 0.5), (0, 1.0), (0, 1.5), (0, 2.0), (0, 2.5), (1, 0.0)]
    assert frames[-1] == (len(trace.records) - 1, 0.0)
    assert frame_times(trace, frame_step=6.0)[:3] == [(0, 0.0), (2, 0.0), (4, 0.0)]
    rec, nxt = trace.records[1], trace.records[2]
    half = layout.poses_at(rec, 1.5)
    # The estimate carried by the true motion: halfway at half the cycle, exact at its ends.
    for rob in rec.robots:
        true0 = next(r.pose for r in rec.truth.robots if r.id == rob.id)
        true1 = next(r.pose for r in nxt.truth.robots if r.id == rob.id)
        want = [rob.pose[i] + (true1[i] - true0[i]) / 2 for i in range(2)]
        assert half.robots[rob.id][:2] == pytest.approx(want, abs=1e-9)
    assert layout.poses_at(rec, 0.0).object == tuple(rec.objects[0].pose)


def test_labels_off_robots_and_sectors() -> None:
    trace = Trace.from_records(*make_trace())
    for index in (10, 20, 30):
        rec = trace.records[index]
        blocked = layout.blockers(rec, robot_radius=0.2, sensor_range=1.5, sensor_angle=20.0)
        items = [(o.id, o.polygon, o.id) for o in rec.known_obstacles]
        spots = layout.place_labels(items, blocked, 0.12, 0.25, (0.0, 0.0, 8.0, 5.0))
        assert set(spots) == {o.id for o in rec.known_obstacles}
        for key, (x, y) in spots.items():
            w = 0.12 * len(key)
            label = box(x - w / 2, y - 0.125, x + w / 2, y + 0.125)
            assert label.intersection(blocked).area < 1e-9, (index, key)


def test_obstacle_names_keep_the_story() -> None:
    """A box displaced keeps its id with a note; a box lost and found again under a new
    id says which it was."""
    header, records, end = make_trace()
    trace = Trace.from_records(header, records, end)
    names = layout.obstacle_names(trace)
    moved = [n for n in names if any("displaced" in v for v in n.values())]
    assert moved, "the fake run displaces box ob1"
    # Rename the box in the later records, as the planner does after losing it.
    late = next(k for k, n in enumerate(names) if "displaced" in n.get("ob1", ""))
    for rec in records[late:]:
        for ob in rec["known_obstacles"]:
            if ob["id"] == "ob1":
                ob["id"] = "ob9"
    names = layout.obstacle_names(Trace.from_records(header, records, end))
    assert names[late]["ob9"] == "ob9 (was ob1, displaced)"
    # Format 8: the records link each known obstacle to the scenario's (`truth_id`), and
    # the label leads with the scenario's name.
    for rec in records:
        for ob in rec["known_obstacles"]:
            ob["truth_id"] = "box1" if ob["id"] in ("ob1", "ob9") else None
    names = layout.obstacle_names(Trace.from_records({**header, "format": 8}, records, end))
    assert names[late]["ob9"] == "box1 (ob9, was ob1, displaced)"
    assert names[0].get("ob1", "box1 (ob1)") == "box1 (ob1)"
    assert all(v.startswith("ob2") for n in names for k, v in n.items() if k == "ob2")


def test_crop_and_readable_frames(tmp_path: Path) -> None:
    trace = _with_motion(*make_trace(n_cycles=8))
    x0, y0, x1, y1 = layout.activity_bounds(trace)
    # Within the world's frame, and smaller: nothing happened near its right edge.
    assert (x0, y0) >= (-0.15 - 1e-9, -0.15 - 1e-9) and (x1, y1) <= (8.15 + 1e-9, 5.15 + 1e-9)
    assert x1 - x0 < 8.3 - 0.5
    fig = viz.snapshots(trace, times=[0, 12], crop=True)
    ax = next(a for a in fig.axes if a.get_visible())
    assert ax.get_xlim() == pytest.approx((x0, x1))
    path = viz.write_animation(trace, tmp_path / "a.gif", fps=8, dpi=40, frame_step=1.5,
                               crop=True)
    with Image.open(path) as im:
        assert im.n_frames == len(frame_times(trace, frame_step=1.5))


def _no_ffmpeg(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(video.shutil, "which", lambda name: None)
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)  # import now fails


def test_mp4_refused_without_ffmpeg(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    _no_ffmpeg(monkeypatch)
    assert viz.find_ffmpeg() is None
    with pytest.raises(viz.AnimationTargetError) as info:
        viz.check_animation_target(tmp_path / "run.mp4")
    message = str(info.value)
    assert "\n" not in message and 'pip install "cotransport[video]"' in message
    assert "ffmpeg" in message and isinstance(info.value, ValueError)
    trace = Trace.from_records(*make_trace(n_cycles=2))
    with pytest.raises(viz.AnimationTargetError):
        viz.write_animation(trace, tmp_path / "run.mp4")
    with pytest.raises(viz.AnimationTargetError):  # render_run checks before drawing
        viz.render_run(write_trace(tmp_path / "run", n_cycles=2), animate=tmp_path / "a.mp4")
    assert not (tmp_path / "run" / "snapshots.png").exists()
    assert not list(tmp_path.glob("*.mp4"))


def test_imageio_ffmpeg_is_used_when_present(monkeypatch: pytest.MonkeyPatch) -> None:
    class FakeImageioFfmpeg:
        @staticmethod
        def get_ffmpeg_exe() -> str:
            return "/opt/fake/ffmpeg"

    monkeypatch.setattr(video.shutil, "which", lambda name: None)
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", FakeImageioFfmpeg)
    assert viz.find_ffmpeg() == "/opt/fake/ffmpeg"
    assert viz.check_animation_target("out/run.mp4") == Path("out/run.mp4")


def test_unknown_extension_refused(tmp_path: Path) -> None:
    for name in ("run.avi", "run", "."):
        with pytest.raises(viz.AnimationTargetError, match=r"\.gif or \.mp4"):
            viz.check_animation_target(tmp_path / name)
    assert viz.check_animation_target(tmp_path / "RUN.GIF") == tmp_path / "RUN.GIF"


@pytest.mark.skipif(video.find_ffmpeg() is None, reason="no ffmpeg here")
def test_mp4(tmp_path: Path) -> None:
    trace = Trace.from_records(*make_trace(n_cycles=4))
    path = viz.write_animation(trace, tmp_path / "run.mp4", fps=4, dpi=50)
    assert path.stat().st_size > 1000


def test_a_scene_title_counts_the_statuses_of_many_objects(trace: Trace) -> None:
    """A few objects are named with their statuses; a warehouse's are counted, so that
    the title (and the saved figure's tight bounds) stays the panel's width."""
    from cotransport.viz.scene import TITLE_OBJECTS, scene_title

    def titled(n: int) -> str:
        rec = dataclasses.replace(trace.records[0], objects=[
            ObjectEntry(name=f"o{k + 1}", pose=[0.0, 0.0, 0.0],
                        status="move" if k % 3 else "reached") for k in range(n)])
        return scene_title(Trace.from_records(trace.header, [rec], None), 0)

    few = titled(TITLE_OBJECTS)
    assert "o1 reached, o2 move" in few
    many = titled(32)
    assert "): 32 objects: 21 move, 11 reached" in many
    assert "o1" not in many
