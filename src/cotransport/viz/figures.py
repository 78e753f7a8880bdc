"""The run's pictures: snapshots (Figs. 6-8), instances (Fig. 9), roles (Fig. 13, right).

Every function takes a `Trace` and returns a `matplotlib.figure.Figure` built without
pyplot: nothing is registered with a GUI, so the CLI can draw headless and a notebook
shows the figure as its result. `write_figures` saves them (Agg) with the Fig. 13 table.
"""

from __future__ import annotations

import io
import math
import os
import re
import textwrap
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.layout_engine import ConstrainedLayoutEngine
from matplotlib.legend_handler import HandlerTuple
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from cotransport.trace import Trace, atomic_write_bytes
from cotransport.viz import style
from cotransport.viz.scene import (
    SceneStyle,
    draw_scene,
    legend_handles,
    robot_tasks,
    scene_title_parts,
)

DPI = 130


def _require_records(trace: Trace) -> None:
    if not trace.records:
        raise ValueError("the trace has no cycle records: nothing to draw")


def default_indices(trace: Trace, n: int = 6) -> list[int]:
    """Six records spread over the run: the first, the end, the first cycle with a
    displacing assignment (if any), and the rest as far from those as possible."""
    _require_records(trace)
    last = len(trace.records) - 1
    picks = {0, last}
    first_displace = trace.first_index(
        lambda r: any(rob.task == "displace" for rob in r.robots))
    if first_displace is not None:
        picks.add(first_displace)
    while len(picks) < min(n, last + 1):
        # Farthest-point sampling over cycle indices: the gaps get split evenly.
        best = max((k for k in range(last + 1) if k not in picks),
                   key=lambda k: min(abs(k - p) for p in picks))
        picks.add(best)
    return sorted(picks)


def panel_grid(n: int, width: float, height: float) -> tuple[int, int]:
    """(columns, rows) for `n` snapshot panels of a `width` x `height` workspace.

    At most three columns for a wide world and four for a tall one; among those, the
    grid with the fewest empty slots, then the widest. (Always the widest left a tall
    world's six panels in a 4 x 2 grid with two slots blank.)
    """
    if n <= 0:
        raise ValueError(f"need at least one panel, got {n}")
    widest = min(n, 3 if width >= height else 4)
    return min(((c, -(-n // c)) for c in range(1, widest + 1)),
               key=lambda cr: (cr[0] * cr[1] - n, -cr[0]))


def default_panels(trace: Trace, bounds: tuple[float, float, float, float]) -> int:
    """How many panels the snapshots show by default: a full grid (two rows of three for
    a wide world, of four for a tall one), or one per record of a shorter run."""
    x0, y0, x1, y1 = bounds
    full = 2 * (3 if x1 - x0 >= y1 - y0 else 4)
    return min(full, len(trace.records))


def snapshot_indices(trace: Trace, times: Sequence[float] | None = None,
                     n: int = 6) -> list[int]:
    """Record indices for the given times (see `Trace.at`), or `n` by default."""
    if times is None:
        return default_indices(trace, n)
    _require_records(trace)
    return [trace.index_at(t) for t in times]


#: Room (in) above and below each row of snapshot panels, beyond what the layout counts.
ROW_PAD = 0.08

#: Characters of a 9-point panel title an inch of panel holds (DejaVu Sans, about 5 pt a
#: character): the width a snapshot's title must keep to.
TITLE_CHARS_PER_INCH = 14


def panel_titles(heads: Sequence[str], statuses: Sequence[str], width: int) -> list[str]:
    """The snapshot panels' titles, each at most `width` characters a line.

    One line each ("(a) t = 0 s (cycle 0): status") when every one fits; otherwise two
    lines in every panel, the time over the status, so that a row's titles stay level
    (wrapping where the text happened to run over put the break anywhere and gave the
    panels of one row different heights); a status longer than a line is shortened.
    """
    one = [f"{h}: {s}" if s else h for h, s in zip(heads, statuses, strict=True)]
    if all(len(t) <= width for t in one):
        return one
    return [f"{textwrap.shorten(h, width, placeholder=' ...')}\n"
            f"{textwrap.shorten(s, width, placeholder=' ...')}"
            for h, s in zip(heads, statuses, strict=True)]


def snapshots(trace: Trace, times: Sequence[float] | None = None, *,
              crop: bool = False) -> Figure:
    """Panels of the workspace at several times, like Figs. 6-8, with one shared legend.

    `times` in seconds; each panel shows the record in force then. By default a full grid
    of panels (six for a wide world, eight for a tall one; `default_panels`) spread over
    the run, including the first displacing assignment and the end. `crop` shows only the
    region where things happened (`layout.activity_bounds`).
    """
    _require_records(trace)
    st = SceneStyle(trace, crop=crop)
    x0, y0, x1, y1 = st.bounds
    W, H = x1 - x0, y1 - y0
    indices = snapshot_indices(trace, times, default_panels(trace, st.bounds))
    n = len(indices)
    ncols, nrows = panel_grid(n, W, H)
    # One panel alone as wide as three: the legend's three columns need it.
    panel_w = 4.4 if ncols >= 3 else 5.5 if ncols == 2 else 11.0
    width = int(panel_w * TITLE_CHARS_PER_INCH)
    letters = "abcdefghijklmnopqrstuvwxyz"
    parts = [scene_title_parts(trace, k) for k in indices]
    titles = panel_titles([f"({letters[j % 26]}) {head}" for j, (head, _) in enumerate(parts)],
                          [status for _, status in parts], width)
    lines = max(t.count("\n") + 1 for t in titles)
    # Height from the workspace's aspect, plus room for titles and the legend.
    height = nrows * (panel_w * H / W + 0.25 + 0.15 * lines + 2 * ROW_PAD) + 1.3
    fig = Figure(figsize=(panel_w * ncols, height), dpi=DPI, layout="constrained")
    # The shared x axis hides the upper rows' tick labels but not their ticks, which the
    # layout does not count: without more room a lower row's titles touch them.
    cast(ConstrainedLayoutEngine, fig.get_layout_engine()).set(h_pad=ROW_PAD)  # (as made)
    axes = fig.subplots(nrows, ncols, squeeze=False, sharex=True, sharey=True)
    for k, ax in enumerate(axes.flat):
        if k >= n:
            ax.set_visible(False)
            continue
        draw_scene(ax, trace, indices[k], st, title=titles[k])
        ax.set_title(titles[k], fontsize=9, loc="left")
    for ax in axes[-1, :]:
        ax.set_xlabel("x [m]", fontsize=8)
    for ax in axes[:, 0]:
        ax.set_ylabel("y [m]", fontsize=8)
    fig.legend(handles=legend_handles(st), loc="outside lower center", ncol=3, fontsize=8,
               frameon=False)
    fig.suptitle(_figure_title(trace, "snapshots"), fontsize=11)
    return fig


def _figure_title(trace: Trace, what: str) -> str:
    name = trace.scenario.get("name", "run")
    seed = trace.header.get("seed", trace.scenario.get("seed", "?"))
    if trace.end is not None:
        state = f"{trace.end.get('status', '?')} at {trace.end.get('time_s', '?')} s"
    else:
        state = "interrupted (no end line)"
    return f"{name} (seed {seed}): {what}; {state}"


#: Inches of the status band per object, up to BAND_MAX_IN in all; at least BAND_MIN_IN.
BAND_ROW_IN, BAND_MIN_IN, BAND_MAX_IN = 0.14, 0.3, 2.0
#: Inches between two object names on the band's axis (7-point text is 0.1 in tall).
BAND_LABEL_IN = 0.13


def band_height(objects: int) -> float:
    """Height (in) of the status band for `objects` objects (one row each)."""
    return min(BAND_MAX_IN, max(BAND_MIN_IN, BAND_ROW_IN * objects))


def _band_rows(trace: Trace) -> int:
    return len(trace.records[0].objects) if trace.records else 1


def _status_band(ax: Any, trace: Trace, cycle: float) -> list[Patch]:
    """The object's motion status as a coloured band (one row per object when there are
    several, the first on top); returns legend handles."""
    seen: list[str] = []
    names = [o.name for o in trace.records[0].objects] if trace.records else []
    many = names if len(names) > 1 else []  # one object's row is "object"
    rows = len(many) or 1
    for k in range(rows):
        values = [r.objects[k].status for r in trace.records]
        y = (rows - 1 - k) / rows
        for start, stop, status in _runs(values, trace.times(), cycle):
            ax.broken_barh([(start, stop - start)], (y, 1 / rows),
                           facecolors=style.status_colour(status), edgecolors="none")
            if status not in seen:
                seen.append(status)
    ax.set_ylim(0, 1)
    if many:
        # Every name while they have room (BAND_ROW_IN a row), else every step-th: a
        # warehouse's eight names in the one-row band ran into each other.
        step = max(1, math.ceil(BAND_LABEL_IN / (band_height(rows) / rows)))
        ticks = list(range(0, rows, step))
        ax.set_yticks([(rows - 1 - k + 0.5) / rows for k in ticks], [many[k] for k in ticks],
                      fontsize=7 if rows > 1 else 8)
    else:
        ax.set_yticks([0.5], ["object"], fontsize=8)
    ax.tick_params(axis="y", length=0)
    order = [s for s in style.STATUS_COLOURS if s in seen] + \
        [s for s in seen if s not in style.STATUS_COLOURS]
    return [Patch(fc=style.status_colour(s), label=f"object: {style.status_name(s)}")
            for s in order]


def _runs(values: Sequence[Any], times: Sequence[float], cycle: float
          ) -> list[tuple[float, float, Any]]:
    """Merge consecutive equal values into (start, stop, value) spans of time."""
    spans: list[tuple[float, float, Any]] = []
    for k, (v, t) in enumerate(zip(values, times, strict=True)):
        stop = times[k + 1] if k + 1 < len(times) else t + cycle
        if spans and spans[-1][2] == v and abs(spans[-1][1] - t) < 1e-6:
            spans[-1] = (spans[-1][0], stop, v)
        else:
            spans.append((t, stop, v))
    return spans


def instances(trace: Trace) -> Figure:
    """The number of generated instances per task and cycle over time (Fig. 9).

    One row per task; the solid part of each bar counts the required instances (the ones
    that "should be done at least", Fig. 13's O), the light part the optional ones. The
    object's motion status runs beneath, to show the stop-search-move rhythm.
    """
    _require_records(trace)
    tasks = trace.task_names()
    colours = style.task_colours(tasks)
    rows = trace.table()
    times = trace.times()
    cycle = trace.cycle_s
    band_in = band_height(_band_rows(trace))
    fig = Figure(figsize=(11, 1.55 * len(tasks) + 1.5 + band_in), dpi=DPI,
                 layout="constrained")
    axes = fig.subplots(len(tasks) + 1, 1, sharex=True,
                        gridspec_kw={"height_ratios": [1.3] * len(tasks) + [band_in]})
    # Gaps between bars help to count a few cycles; over hundreds they only flicker.
    width = cycle * (0.8 if len(times) <= 80 else 1.0)
    lw = 0.5 if len(times) <= 80 else 0.0
    for ax, task in zip(axes[:-1], tasks, strict=True):
        req = [row[f"{task}_required"] for row in rows]
        opt = [row[task] - row[f"{task}_required"] for row in rows]
        colour = colours[task]
        ax.bar(times, req, width=width, align="edge", color=colour, edgecolor=colour, lw=lw)
        ax.bar(times, opt, width=width, align="edge", bottom=req, color=colour, alpha=0.3,
               edgecolor=colour, lw=lw, hatch="//")
        top = max((r + o for r, o in zip(req, opt, strict=True)), default=0)
        # Headroom for the task's name in the top left corner: it sat on full bars.
        ax.set_ylim(0, max(1, top) * 1.3 + 0.2)
        ax.yaxis.get_major_locator().set_params(integer=True)
        ax.set_ylabel("instances", fontsize=8)
        ax.text(0.005, 0.93, style.task_label(task), transform=ax.transAxes, ha="left",
                va="top", fontsize=9, fontweight="bold", color=colour)
        ax.grid(axis="y", alpha=0.3)
        ax.tick_params(labelsize=8)
    # One swatch per task colour in each entry: "required" must not read as a fifth colour.
    handles: list[Any] = [
        tuple(Patch(fc=colours[t], ec=colours[t]) for t in tasks),
        tuple(Patch(fc=colours[t], ec=colours[t], alpha=0.3, hatch="//") for t in tasks)]
    labels = ["required (should be done at least, O)", "optional (look-ahead)"]
    band = _status_band(axes[-1], trace, cycle)
    handles += band
    # (The stubs type an artist's label as any object: the band's are its statuses.)
    labels += [cast(str, h.get_label()) for h in band]
    axes[-1].set_xlabel("time [s]", fontsize=9)
    axes[-1].tick_params(labelsize=8)
    axes[-1].set_xlim(times[0], times[-1] + cycle)
    fig.legend(handles, labels, loc="outside lower center", ncol=4, fontsize=8, frameon=False,
               handler_map={tuple: HandlerTuple(ndivide=None, pad=0.0)}, handlelength=3.0)
    fig.suptitle(_figure_title(trace, "generated task instances per cycle"), fontsize=11)
    return fig


def roles(trace: Trace) -> Figure:
    """Each robot's sensing and acting assignments over time, coloured by task, with the
    object's status as a band beneath (the right half of Fig. 13).

    A sensing+acting instance (displacing) fills both lanes; handling while apart from
    the object (Fig. 13's "h") is drawn light and hatched. The injected faults of the
    trace (`CycleRecord.faults`, which the planner never sees) are marked on the robot
    they happened to, between its two lanes (`fault_marks`).
    """
    _require_records(trace)
    tasks = trace.task_names()
    colours = style.task_colours(tasks)
    robots = trace.robot_ids()
    times = trace.times()
    cycle = trace.cycle_s
    lookup = trace.instance_tasks()
    band_in = band_height(_band_rows(trace))
    lanes_in = max(1.0, 0.6 * len(robots))
    fig = Figure(figsize=(11, lanes_in + band_in + 1.6), dpi=DPI, layout="constrained")
    ax, band = fig.subplots(2, 1, sharex=True,
                            gridspec_kw={"height_ratios": [lanes_in, band_in]})
    yticks: list[float] = []
    ylabels: list[str] = []
    used: list[str] = []
    apart_seen = False
    for k, rid in enumerate(robots):
        base = (len(robots) - 1 - k) * 2.6  # first robot on top
        sense_lane: list[str | None] = []
        act_lane: list[tuple[str, bool] | None] = []
        for rec in trace.records:
            rob = next((r for r in rec.robots if r.id == rid), None)
            if rob is None:
                sense_lane.append(None)
                act_lane.append(None)
                continue
            sense, act = robot_tasks(rob, lookup)
            sense_lane.append(sense)
            apart = act == "handle" and rob.grasping is None
            act_lane.append((act, apart) if act else None)
        for lane, y0, values in ((0, base + 1.25, sense_lane), (1, base, act_lane)):
            for start, stop, value in _runs(values, times, cycle):
                if value is None:
                    continue
                task, apart = value if lane == 1 else (value, False)
                colour = colours.get(task, "#777777")
                ax.broken_barh([(start, stop - start)], (y0, 1.0), facecolors=colour,
                               edgecolors="white" if not apart else colour, linewidth=0.4,
                               alpha=0.35 if apart else 1.0, hatch="///" if apart else None)
                apart_seen |= apart
                if task not in used:
                    used.append(task)
        yticks += [base + 1.75, base + 0.5]
        ylabels += [f"{rid} sensing", f"{rid} acting"]
        if k:
            ax.axhline(base + 2.43, color="#BBBBBB", lw=0.6)
    fault_handles = _fault_marks(ax, trace, {rid: (len(robots) - 1 - k) * 2.6
                                             for k, rid in enumerate(robots)})
    ax.set_yticks(yticks, ylabels, fontsize=8)
    ax.set_ylim(-0.2, len(robots) * 2.6 - 0.15)
    ax.tick_params(axis="y", length=0)
    ax.tick_params(labelsize=8)
    ax.grid(axis="x", alpha=0.3)
    handles: list[Any] = [Patch(fc=colours[t], label=style.task_label(t))
                          for t in tasks if t in used]
    if apart_seen:
        handles.append(Patch(fc=colours.get("handle", "#777777"), alpha=0.35, hatch="///",
                             ec=colours.get("handle", "#777777"),
                             label="handle, apart from the object (h)"))
    handles += fault_handles
    handles += _status_band(band, trace, cycle)
    band.set_xlabel("time [s]", fontsize=9)
    band.tick_params(labelsize=8)
    band.set_xlim(times[0], times[-1] + cycle)
    fig.legend(handles=handles, loc="outside lower center", ncol=4, fontsize=8, frameon=False)
    fig.suptitle(_figure_title(trace, "assignments of each robot"), fontsize=11)
    return fig


#: The kinds of injected fault the roles figure marks (`cotransport.faults`; docs/trace.md,
#: the `faults` field), told apart by the words of the trace's text: (words, kind).
FAULT_KINDS: tuple[tuple[str, str], ...] = (
    ("broke down", "breakdown"),
    ("no longer silent", "silent_end"),
    ("silent", "silent"),
    ("lost", "lost"),
)
#: How each kind is drawn: marker, colour, size, legend label.
FAULT_STYLE: dict[str, tuple[str, str, float, str]] = {
    "breakdown": ("X", "#000000", 9.0, "fault: broke down"),
    "silent": (">", "#B2182B", 6.0, "fault: silent (reports and commands lost)"),
    "silent_end": ("<", "#B2182B", 6.0, "fault: silent (reports and commands lost)"),
    "lost": ("v", "#B2182B", 4.5, "fault: a report or a command lost"),
    "other": ("*", "#6A3D9A", 7.0, "fault: other"),
}


@dataclass(frozen=True)
class FaultMark:
    """One injected fault of the trace: when it was recorded, the robot it names (None:
    the whole fleet), its kind (`FAULT_KINDS`, or "other") and its text."""

    t: float
    robot: str | None
    kind: str
    text: str


def fault_marks(trace: Trace) -> list[FaultMark]:
    """Every injected fault in the trace's records (`CycleRecord.faults`: those since the
    record before), at the record's time; the robot is the robot id the text names."""
    ids = set(trace.robot_ids())
    out: list[FaultMark] = []
    for rec in trace.records:
        for text in rec.faults or []:
            named = [w for w in re.split(r"[^A-Za-z0-9_.-]+", text) if w in ids]
            kind = next((k for words, k in FAULT_KINDS if words in text), "other")
            out.append(FaultMark(rec.t, named[0] if named else None, kind, text))
    return out


def _fault_marks(ax: Any, trace: Trace, base: dict[str, float]) -> list[Any]:
    """Mark the trace's faults on the roles axes, between each robot's sensing (above) and
    acting lanes (`base`: a robot's acting lane's bottom); a silent spell as a bar from
    its start to its end (or the trace's). Returns legend handles, one per kind drawn."""
    marks = fault_marks(trace)
    if not marks:
        return []
    end = trace.times()[-1] + trace.cycle_s
    seen: dict[str, Any] = {}
    silent_from: dict[str, float] = {}
    for m in marks:
        if m.robot is None or m.robot not in base:  # the whole fleet's
            ax.axvline(m.t, color=FAULT_STYLE["other"][1], lw=1.0, ls="--", zorder=4)
        elif m.kind == "silent":
            silent_from.setdefault(m.robot, m.t)
        elif m.kind == "silent_end" and m.robot in silent_from:
            t0 = silent_from.pop(m.robot)
            ax.hlines(base[m.robot] + 1.125, t0, m.t, color=FAULT_STYLE["silent"][1], lw=2.5,
                      zorder=4)
        marker, colour, size, _ = FAULT_STYLE[m.kind]
        if m.robot in base:
            ax.plot(m.t, base[m.robot] + 1.125, ls="none", marker=marker, color=colour,
                    markersize=size, mec="white", mew=0.5, zorder=5)
        kind = "silent" if m.kind == "silent_end" else m.kind
        if kind not in seen:
            marker, colour, size, label = FAULT_STYLE[kind]
            seen[kind] = Line2D([], [], ls="-" if kind == "silent" else "none", lw=2.5,
                                marker=marker, color=colour, markersize=size, label=label)
    for rid, t0 in silent_from.items():  # silent to the end of the trace
        ax.hlines(base[rid] + 1.125, t0, end, color=FAULT_STYLE["silent"][1], lw=2.5,
                  zorder=4)
    return list(seen.values())


def save_figure(fig: Figure, path: str | os.PathLike[str], dpi: float | None = None) -> Path:
    """Save `fig` as PNG with the Agg canvas, atomically (temp file + os.replace)."""
    FigureCanvasAgg(fig)  # Agg whatever the session's backend is: files need no display
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi or fig.dpi)
    return atomic_write_bytes(path, buf.getvalue())


def write_figures(trace: Trace, out_dir: str | os.PathLike[str],
                  times: Sequence[float] | None = None, *, crop: bool = False) -> list[Path]:
    """Write snapshots.png, instances.png, roles.png, tasks.csv and tasks.md into `out_dir`
    (`crop`: the snapshots show only where things happened)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = [save_figure(snapshots(trace, times, crop=crop), out / "snapshots.png"),
             save_figure(instances(trace), out / "instances.png"),
             save_figure(roles(trace), out / "roles.png")]
    return paths + trace.write_table(out)
