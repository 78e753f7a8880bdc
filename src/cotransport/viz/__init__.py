"""Pictures of a run, drawn from its trace alone.

    from cotransport import viz
    viz.snapshots(trace)          # Figs. 6-8: the workspace at six (tall world: eight) times
    viz.instances(trace)          # Fig. 9: generated instances per task and cycle
    viz.roles(trace)              # Fig. 13 (right): each robot's assignments over time
    viz.animate(trace)            # smooth: a frame every pose sample (0.5 s)
    viz.write_figures(trace, out_dir)      # snapshots/instances/roles.png, tasks.csv/.md
    viz.write_animation(trace, "run.gif")  # or .mp4 with ffmpeg
    viz.render_run("out/")        # all of it from out/trace.jsonl (`cotransport render`)
    viz.write_view("out/")        # out/view.html: the run replayed (`cotransport view`)
    viz.sweep(df, x="assigner")   # a sweep's results table: completion time, success rate

Importing this package does not import matplotlib; the drawing modules are loaded the
first time one of their functions is asked for.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from importlib import import_module
from pathlib import Path
from typing import TYPE_CHECKING, Any

from cotransport.viz.video import AnimationTargetError, check_animation_target, find_ffmpeg

if TYPE_CHECKING:
    from cotransport.viz.animation import animate, write_animation
    from cotransport.viz.figures import instances, roles, save_figure, snapshots, write_figures
    from cotransport.viz.study import sweep
    from cotransport.viz.viewer import view_html, write_view

# Lazy attributes (PEP 562): name -> module that defines it.
_LAZY = {
    "snapshots": "figures", "instances": "figures", "roles": "figures",
    "write_figures": "figures", "save_figure": "figures",
    "animate": "animation", "write_animation": "animation",
    "sweep": "study",
    "write_view": "viewer", "view_html": "viewer",
}

__all__ = ["AnimationTargetError", "animate", "check_animation_target", "find_ffmpeg",
           "instances", "render_run", "roles", "save_figure", "snapshots", "sweep",
           "view_html", "write_animation", "write_figures", "write_view"]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(import_module(f"cotransport.viz.{_LAZY[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def render_run(run_dir: str | os.PathLike[str], times: Sequence[float] | None = None,
               animate: str | os.PathLike[str] | None = None, *, crop: bool = False,
               **animation: Any) -> list[Path]:
    """Draw everything for a run directory from its `trace.jsonl`; return the files written.

    Works on an interrupted run (no end line) too; a trace that cannot be read, or holds
    no cycle, raises `cotransport.trace.TraceError`. `times` picks the snapshot panels;
    `animate` is a .gif/.mp4 path (relative to the working directory) to write as well,
    with `animation` passed to `write_animation` (fps, dpi, frame_step). `crop` limits
    the snapshots and the animation to where things happened.
    """
    from cotransport.trace import Trace, TraceError
    from cotransport.viz.figures import write_figures

    if animate is not None:
        check_animation_target(animate)  # before drawing anything: fail fast
    run_dir = Path(run_dir)
    trace = Trace.load(run_dir)
    if not trace.records:
        raise TraceError(f"{trace.path}: holds no cycle records, nothing to draw (the run "
                         "ended before its first cycle)")
    out_dir = run_dir if run_dir.is_dir() else run_dir.parent
    paths = write_figures(trace, out_dir, times, crop=crop)
    if animate is not None:
        from cotransport.viz.animation import write_animation

        paths.append(write_animation(trace, animate, crop=crop, **animation))
    return paths
