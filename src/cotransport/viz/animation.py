"""The run as a film, each frame drawn like a snapshot panel: smooth, a frame every pose
sample of the trace (`truth.motion`, 0.5 s by default), or one per cycle without them."""

from __future__ import annotations

import math
import os
import textwrap
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.animation import AbstractMovieWriter, FFMpegWriter, FuncAnimation, PillowWriter
from matplotlib.artist import Artist
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from cotransport.trace import Trace, temp_path_for
from cotransport.viz.scene import SceneStyle, draw_scene, legend_handles
from cotransport.viz.video import check_animation_target, find_ffmpeg

LEGEND_W = 3.6  # inches to the right of the map for the legend
MAP_IN = 6.4  # inches of the map's longer side
FONT = 10.0  # the scene's text (points): readable in a GIF at its own size

#: Defaults of `cotransport run/render --animate`.
DEFAULT_FPS = 10.0
DEFAULT_DPI = 100.0


def motion_step(trace: Trace) -> float | None:
    """The trace's pose sampling interval (s), or None when it has none."""
    for rec in trace.records:
        motion = rec.truth.motion if rec.truth is not None else None
        if motion is not None and motion.dt:
            return motion.dt
    return None


def frame_times(trace: Trace, frame_step: float | None = None, step: int = 1
                ) -> list[tuple[int, float]]:
    """(record index, seconds into its cycle) of every frame.

    Frames every `frame_step` simulated seconds (default: the pose sampling, 0.5 s, or
    `step` cycles when the trace has no samples), the last at the end of the trace. A
    moment past a cycle's samples shows the cycle's end (nothing moves further).
    """
    if not trace.records:
        raise ValueError("the trace has no cycle records: nothing to animate")
    cycle = trace.cycle_s
    if frame_step is None:
        frame_step = motion_step(trace) if step == 1 else None
        frame_step = frame_step or max(1, int(step)) * cycle
    if frame_step <= 0:
        raise ValueError(f"frame_step must be positive, got {frame_step}")
    times = trace.times()
    last = trace.records[-1]
    motion = last.truth.motion if last.truth is not None else None
    end = times[-1] + ((len(motion.objects[0]) - 1) * motion.dt if motion is not None else 0.0)
    out: list[tuple[int, float]] = []
    n = math.floor((end - times[0]) / frame_step + 1e-9)
    for j in range(n + 1):
        t = times[0] + j * frame_step
        k = trace.index_at(t)
        out.append((k, max(0.0, round(t - times[k], 6))))
    final = (len(times) - 1, round(end - times[-1], 6))
    if out[-1] != final:
        out.append(final)
    return out


class _Film:
    """The figure of the animation and a function drawing a frame on it.

    The axes, the legend and the ticks are made once; a frame only swaps the artists of
    the scene (a full clear would redo the ticks and the layout every frame).
    """

    def __init__(self, trace: Trace, dpi: float, *, crop: bool = False) -> None:
        if not trace.records:
            raise ValueError("the trace has no cycle records: nothing to animate")
        self.trace = trace
        self.st = SceneStyle(trace, crop=crop)
        x0, y0, x1, y1 = self.st.bounds
        W, H = x1 - x0, y1 - y0
        mw, mh = MAP_IN * W / max(W, H), MAP_IN * H / max(W, H)
        fw, fh = mw + 0.9 + LEGEND_W, max(mh + 1.7, 5.2)
        # Even pixel sizes: H.264 in yuv420p refuses odd frame dimensions.
        fw, fh = (2 * round(v * dpi / 2) / dpi for v in (fw, fh))
        self.fig = Figure(figsize=(fw, fh), dpi=dpi)
        FigureCanvasAgg(self.fig)
        # A fixed layout (no constrained layout): the map must not jitter between frames.
        # Name, why and the frame's title above the map; the map right under them.
        self.ax = self.fig.add_axes((0.75 / fw, (fh - 1.1 - mh) / fh, mw / fw, mh / fh))
        self.ax.set_xlabel("x [m]", fontsize=FONT - 1)
        self.ax.set_ylabel("y [m]", fontsize=FONT - 1)
        name = trace.scenario.get("name", "run")
        seed = trace.header.get("seed", trace.scenario.get("seed", "?"))
        self.fig.text(0.75 / fw, 1 - 0.12 / fh, f"{name} (seed {seed})", ha="left", va="top",
                      fontsize=FONT + 2, fontweight="bold")
        self.why = self.fig.text(0.75 / fw, 1 - 0.45 / fh, "", ha="left", va="top",
                                 fontsize=FONT - 2, color="#333333")
        # The legend never changes: render it once and paste it as an image, or its text
        # would be drawn again in every frame (half the time of a frame).
        legend = Figure(figsize=(LEGEND_W, fh), dpi=dpi)
        FigureCanvasAgg(legend)
        legend.legend(handles=legend_handles(self.st), loc="center left", fontsize=7.5,
                      frameon=False, bbox_to_anchor=(0.0, 0.5))
        legend.canvas.draw()
        pixels = np.asarray(legend.canvas.buffer_rgba())  # type: ignore[attr-defined]
        self.fig.figimage(pixels, xo=round((mw + 0.9) * dpi), yo=0, origin="upper")

    def frames(self, step: int = 1, frame_step: float | None = None) -> list[tuple[int, float]]:
        return frame_times(self.trace, frame_step, step)

    def draw(self, frame: tuple[int, float]) -> list[Artist]:
        index, tau = frame
        ax = self.ax
        for artist in [*ax.patches, *ax.lines, *ax.texts, *ax.collections]:
            artist.remove()
        draw_scene(ax, self.trace, index, self.st, fontsize=FONT, tau=tau)
        rec = self.trace.records[index]
        objects = rec.objects
        why = objects[0].why or ""
        if len(objects) > 1:  # several objects: each one's that has a why
            why = "; ".join(f"{o.name}: {o.why}" for o in objects
                            if o.why and o.status != "reached")
        self.why.set_text(textwrap.shorten(f"why: {why}", 150) if why else "")
        return []


def animate(trace: Trace, fps: float = DEFAULT_FPS, *, step: int = 1,
            frame_step: float | None = None, dpi: float = DEFAULT_DPI,
            crop: bool = False) -> FuncAnimation:
    """An animation of the run: a frame every `frame_step` simulated seconds (default the
    trace's pose sampling, so motion is smooth; every `step`-th cycle without samples);
    the last frame at the end. In a notebook show it with
    `IPython.display.HTML(anim.to_jshtml())`; `write_animation` saves one to a file. Save
    it at its own `dpi` (the legend is a pasted image).
    """
    film = _Film(trace, dpi, crop=crop)
    return FuncAnimation(film.fig, film.draw, frames=film.frames(step, frame_step),
                         init_func=lambda: [], interval=1000.0 / fps, blit=False,
                         repeat=False, cache_frame_data=False)


def write_animation(trace: Trace, path: str | os.PathLike[str], fps: float = DEFAULT_FPS, *,
                    step: int = 1, frame_step: float | None = None, dpi: float = DEFAULT_DPI,
                    crop: bool = False) -> Path:
    """Write the animation (see `animate`) to `path`: `.gif` (Pillow) or `.mp4` (ffmpeg),
    atomically.

    Raises `AnimationTargetError` (a ValueError) for an unknown extension or an .mp4
    without ffmpeg; call `check_animation_target` first to fail early.
    """
    path = check_animation_target(path)
    film = _Film(trace, dpi, crop=crop)
    frames = film.frames(step, frame_step)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = temp_path_for(path)
    try:
        if path.suffix.lower() == ".gif":
            # (matplotlib's stubs take an int; a writer takes any frame rate.)
            writer: AbstractMovieWriter = PillowWriter(fps=fps)  # type: ignore[arg-type]
            _record(film, writer, tmp, dpi, frames)
        else:
            # PATH's ffmpeg or the one imageio-ffmpeg bundles; checked above.
            with matplotlib.rc_context({"animation.ffmpeg_path": find_ffmpeg()}):
                writer = FFMpegWriter(fps=fps,  # type: ignore[arg-type]  # (as above)
                                      codec="h264", extra_args=["-pix_fmt", "yuv420p"])
                _record(film, writer, tmp, dpi, frames)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def _record(film: _Film, writer: AbstractMovieWriter, path: Path, dpi: float,
            frames: list[tuple[int, float]]) -> None:
    # The writer's own loop rather than FuncAnimation.save: that one draws every frame
    # twice on a non-GUI canvas (draw_idle, then grab_frame).
    with writer.saving(film.fig, str(path), dpi):
        for frame in frames:
            film.draw(frame)
            writer.grab_frame()
