"""The run as a film: one frame per cycle, each drawn like a snapshot panel."""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.animation import AbstractMovieWriter, FFMpegWriter, FuncAnimation, PillowWriter
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from cotransport.trace import Trace, temp_path_for
from cotransport.viz.scene import SceneStyle, draw_scene, legend_handles
from cotransport.viz.video import check_animation_target, find_ffmpeg

LEGEND_W = 3.0  # inches to the right of the map for the legend


class _Film:
    """The figure of the animation and a function drawing frame `index` on it.

    The axes, the legend and the ticks are made once; a frame only swaps the artists of
    the scene (a full clear would redo the ticks and the layout every frame).
    """

    def __init__(self, trace: Trace, dpi: float) -> None:
        if not trace.records:
            raise ValueError("the trace has no cycle records: nothing to animate")
        self.trace = trace
        self.st = SceneStyle(trace)
        W, H = self.st.world
        mw, mh = 6.0 * W / max(W, H), 6.0 * H / max(W, H)
        fw, fh = mw + 0.8 + LEGEND_W, max(mh + 0.9, 4.2)
        # Even pixel sizes: H.264 in yuv420p refuses odd frame dimensions.
        fw, fh = (2 * round(v * dpi / 2) / dpi for v in (fw, fh))
        self.fig = Figure(figsize=(fw, fh), dpi=dpi)
        FigureCanvasAgg(self.fig)
        # A fixed layout (no constrained layout): the map must not jitter between frames.
        self.ax = self.fig.add_axes((0.65 / fw, 0.5 / fh, mw / fw, mh / fh))
        self.ax.set_xlabel("x [m]", fontsize=7)
        self.ax.set_ylabel("y [m]", fontsize=7)
        # The legend never changes: render it once and paste it as an image, or its text
        # would be drawn again in every frame (half the time of a frame).
        legend = Figure(figsize=(LEGEND_W, fh), dpi=dpi)
        FigureCanvasAgg(legend)
        legend.legend(handles=legend_handles(self.st), loc="center left", fontsize=7,
                      frameon=False, bbox_to_anchor=(0.0, 0.5))
        legend.canvas.draw()
        pixels = np.asarray(legend.canvas.buffer_rgba())  # type: ignore[attr-defined]
        self.fig.figimage(pixels, xo=round((mw + 0.8) * dpi), yo=0, origin="upper")

    def frames(self, step: int) -> list[int]:
        frames = list(range(0, len(self.trace.records), max(1, int(step))))
        if frames[-1] != len(self.trace.records) - 1:
            frames.append(len(self.trace.records) - 1)
        return frames

    def draw(self, index: int) -> list[object]:
        ax = self.ax
        for artist in [*ax.patches, *ax.lines, *ax.texts, *ax.collections]:
            artist.remove()
        draw_scene(ax, self.trace, index, self.st, fontsize=8.0)
        return []


def animate(trace: Trace, fps: float = 4.0, *, step: int = 1, dpi: float = 90) -> FuncAnimation:
    """An animation of the run, one frame per cycle (every `step`-th; the last always).

    In a notebook show it with `IPython.display.HTML(anim.to_jshtml())`; `write_animation`
    saves one to a file. Save it at its own `dpi` (the legend is a pasted image).
    """
    film = _Film(trace, dpi)
    return FuncAnimation(film.fig, film.draw, frames=film.frames(step), init_func=lambda: [],
                         interval=1000.0 / fps, blit=False, repeat=False,
                         cache_frame_data=False)


def write_animation(trace: Trace, path: str | os.PathLike[str], fps: float = 4.0, *,
                    step: int = 1, dpi: float = 90) -> Path:
    """Write the animation to `path`: `.gif` (Pillow) or `.mp4` (ffmpeg), atomically.

    Raises `AnimationTargetError` (a ValueError) for an unknown extension or an .mp4
    without ffmpeg; call `check_animation_target` first to fail early.
    """
    path = check_animation_target(path)
    film = _Film(trace, dpi)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = temp_path_for(path)
    try:
        if path.suffix.lower() == ".gif":
            writer: AbstractMovieWriter = PillowWriter(fps=fps)
            _record(film, writer, tmp, dpi, step)
        else:
            # PATH's ffmpeg or the one imageio-ffmpeg bundles; checked above.
            with matplotlib.rc_context({"animation.ffmpeg_path": find_ffmpeg()}):
                writer = FFMpegWriter(fps=fps, codec="h264", extra_args=["-pix_fmt", "yuv420p"])
                _record(film, writer, tmp, dpi, step)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def _record(film: _Film, writer: AbstractMovieWriter, path: Path, dpi: float, step: int) -> None:
    # The writer's own loop rather than FuncAnimation.save: that one draws every frame
    # twice on a non-GUI canvas (draw_idle, then grab_frame).
    with writer.saving(film.fig, str(path), dpi):
        for index in film.frames(step):
            film.draw(index)
            writer.grab_frame()
