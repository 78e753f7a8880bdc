"""The picture of a sweep: completion time as box plots and the success rate, per value.

    df = cotransport.sweep("sweeps/assigners.yaml", out="results/")
    fig = viz.sweep(df, x="assigner", hue="scenario")
    viz.save_figure(fig, "sweep.png")
"""

from __future__ import annotations

from typing import Any

from matplotlib.figure import Figure

from cotransport.viz import style


def _default_x(df: Any) -> str:
    """The first input column that varies (the study's axis), else the scenario."""
    params = [c for c in df.columns if c.startswith("param.")]
    for c in ("assigner", *params, "robots", "duration", "scenario", "seed"):
        if c in df.columns and df[c].astype(str).nunique() > 1:
            return c
    return "scenario"


def sweep(df: Any, x: str | None = None, y: str = "completion_time_s",
          hue: str | None = None) -> Figure:
    """Box plots of `y` (of the runs that reached the goal) and the success rate, per value of
    `x` (default: the first varying input), one box/bar per value of `hue` side by side."""
    x = x or _default_x(df)
    if hue is None and x != "scenario" and "scenario" in df.columns \
            and df["scenario"].nunique() > 1:
        hue = "scenario"
    xs = sorted(df[x].astype(str).unique(), key=_natural)
    hues = sorted(df[hue].astype(str).unique(), key=_natural) if hue else [""]
    colours = style.FALLBACK_COLOURS
    fig = Figure(figsize=(max(6.0, 1.1 * len(xs) * max(1, len(hues)) + 2), 6.5),
                 layout="constrained")
    ax_t, ax_s = fig.subplots(2, 1, sharex=True, height_ratios=(2, 1))
    width = 0.8 / len(hues)
    for h, hv in enumerate(hues):
        sub = df if not hue else df[df[hue].astype(str) == hv]
        data, rate, pos = [], [], []
        for k, xv in enumerate(xs):
            cell = sub[sub[x].astype(str) == xv]
            ok = cell[cell["status"] == "reached"] if "status" in cell else cell
            data.append(ok[y].dropna().to_numpy() if y in ok else [])
            rate.append(len(ok) / len(cell) if len(cell) else float("nan"))
            pos.append(k + (h - (len(hues) - 1) / 2) * width)
        colour = colours[h % len(colours)]
        kept = [(p, d) for p, d in zip(pos, data, strict=True) if len(d)]
        if kept:
            bp = ax_t.boxplot([d for _, d in kept], positions=[p for p, _ in kept],
                              widths=width * 0.85, patch_artist=True, manage_ticks=False)
            for box in bp["boxes"]:
                box.set(facecolor=colour, alpha=0.55)
        ax_s.bar(pos, rate, width=width * 0.85, color=colour, alpha=0.8,
                 label=hv if hue else None)
    ax_t.set_ylabel(y.replace("_", " "))
    ax_t.set_title(f"runs that reached the goal, by {x}" + (f" and {hue}" if hue else ""))
    ax_s.set_ylabel("success rate")
    ax_s.set_ylim(0, 1.05)
    ax_s.set_xticks(range(len(xs)), xs)
    ax_s.set_xlabel(x)
    if hue:
        ax_s.legend(title=hue, fontsize="small", loc="lower right")
    return fig


def _natural(text: str) -> tuple[int, float, str]:
    try:
        return (0, float(text), text)
    except ValueError:
        return (1, 0.0, text)
