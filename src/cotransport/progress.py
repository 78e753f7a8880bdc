"""What `cotransport run` shows while it runs and when it is done.

`Progress` is a tqdm bar on stderr: simulated time against the scenario's duration, with
the cycle, the object's status and its distance to the goal. It is off when stderr is not
a terminal (logs and CI stay clean) unless asked for. `summary_lines` is the short report
printed at the end. Nothing here imports matplotlib.
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Any, TextIO, cast

from tqdm import tqdm

if TYPE_CHECKING:
    from cotransport.record import CycleRecord

# The bar counts simulated seconds; elapsed/remaining are wall-clock estimates by tqdm.
_BAR_FORMAT = "{percentage:3.0f}%|{bar}| {n:.0f}/{total:.0f} s [{elapsed}<{remaining}]{postfix}"


class Progress:
    """A progress display for one run.

    `duration` is the simulated time limit (s). `enabled` defaults to whether stderr is a
    terminal; disabled, it prints nothing at all. Give the trace `header` (or the `goal`
    directly) to show the distance to the goal. Use as a context manager or call `close`.
    """

    def __init__(self, duration: float, enabled: bool | None = None, *,
                 header: Mapping[str, Any] | None = None,
                 goal: Sequence[float] | None = None, desc: str | None = None,
                 file: TextIO | None = None) -> None:
        self.duration = float(duration)
        self.file = file if file is not None else sys.stderr
        if enabled is None:
            enabled = _isatty(self.file)
        self.enabled = bool(enabled)
        if goal is None and header is not None:
            listed = header.get("scenario", {}).get("objects") or [{}]
            goal = listed[0].get("goal")
        self.goal = (float(goal[0]), float(goal[1])) if goal is not None else None
        if desc is None and header is not None:
            desc = header.get("scenario", {}).get("name")
        self._bar: tqdm[Any] | None = None
        if self.enabled:
            fmt = ("{desc}: " if desc else "") + _BAR_FORMAT
            self._bar = tqdm(total=self.duration, desc=desc, file=self.file, unit="s",
                             bar_format=fmt, dynamic_ncols=True, leave=True)

    def update(self, record: CycleRecord) -> None:
        """Show one cycle's record."""
        if self._bar is None:
            return
        many = record.objects
        obj = many[0]
        parts = [f"cycle {record.cycle}", obj.status]
        if len(many) > 1:  # several objects: how many are delivered, not one's distance
            done = sum(1 for o in many if o.status == "reached")
            parts[1] = f"{done} of {len(many)} objects delivered"
        elif self.goal is not None:
            dist = math.hypot(self.goal[0] - obj.pose[0], self.goal[1] - obj.pose[1])
            parts.append(f"goal {dist:.2f} m")
        # The bar shows how far simulated time has got: to the end of this cycle's start.
        self._bar.n = min(record.t, self.duration)
        self._bar.set_postfix_str(", ".join(parts), refresh=False)
        self._bar.refresh()

    def write(self, message: str) -> None:
        """Print a line (a warning, say) without tearing the bar; to stderr when disabled."""
        if self._bar is not None:
            self._bar.write(message, file=self.file)
        else:
            print(message, file=self.file)

    def close(self, final_time: float | None = None) -> None:
        """Finish the bar (at `final_time` if given); safe to call twice."""
        if self._bar is None:
            return
        if final_time is not None:
            self._bar.n = min(float(final_time), self.duration)
            self._bar.refresh()
        self._bar.close()
        self._bar = None

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()


def _isatty(stream: TextIO) -> bool:
    try:
        return stream.isatty()
    except (AttributeError, ValueError):  # closed or not a real stream
        return False


def _fmt_s(value: Any) -> str:
    try:
        return f"{float(value):.3g} s"
    except (TypeError, ValueError):
        return "?"


def summary_lines(summary: Mapping[str, Any], out_dir: str | os.PathLike[str] | None) -> list[str]:
    """The short end-of-run report, one string per line.

    `summary` has the keys `scenario, seed, status, reason, time_s, cycles, object_path_m,
    planning_time_s {median, max}, robots, version` (missing ones are shown as "?").
    `out_dir` is where the outputs went; the files found there are listed.
    """
    get = summary.get
    robots = get("robots")
    listed = isinstance(robots, Sequence) and not isinstance(robots, str)
    n_robots = len(cast(Sequence[Any], robots)) if listed else robots
    about = f"seed {get('seed', '?')}" + (f", {n_robots} robots" if n_robots is not None else "")
    head = f"{get('scenario', '?')} ({about}): {get('status', '?')}"
    if get("reason"):
        head += f": {get('reason')}"
    time_s = get("time_s")
    path_m = get("object_path_m")
    line2 = f"  simulated {float(time_s):.1f} s" if time_s is not None else "  simulated ? s"
    line2 += f" in {get('cycles', '?')} cycles"
    if path_m is not None:
        line2 += f"; the object travelled {float(path_m):.2f} m"
    plan = get("planning_time_s") or {}
    line3 = (f"  planning time per cycle: median {_fmt_s(plan.get('median'))}, "
             f"max {_fmt_s(plan.get('max'))}")
    lines = [head, line2, line3]
    if out_dir is not None:
        out = Path(out_dir)
        names = sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) \
            if out.is_dir() else []
        lines.append(f"  outputs in {out}" + (f": {', '.join(names)}" if names else ""))
    if get("version"):
        lines.append(f"  cotransport {get('version')}")
    return lines
