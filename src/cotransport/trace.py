"""Reading a trace: `Trace`, a run as recorded (docs/trace.md), from a file or from the
records of a run held in memory, with what the figures and the Fig. 13 table ask of it.

Each cycle line is read as a `cotransport.record.CycleRecord`, checked as it is read (a
line that is not one is refused with the line and the field); older formats are read as
format 6 (`cotransport.trace_upgrade`). Writing is `cotransport.trace_write`, the table
`cotransport.trace_table`; their names are importable from here too. Nothing here imports
matplotlib: plotting lives in `cotransport.viz`.
"""

from __future__ import annotations

import bisect
import json
import math
import os
import zlib
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from cotransport import trace_table
from cotransport.record import CycleRecord, parse_record
from cotransport.trace_light import LIGHT_FORMAT, Expander
from cotransport.trace_table import STATUS_LABELS, TASK_LETTERS, holds_object, task_letter
from cotransport.trace_upgrade import OBJECTS_FORMAT, WALL, Upgrade
from cotransport.trace_write import (
    TraceWriter,
    atomic_write_bytes,
    atomic_write_text,
    is_compressed,
    temp_path_for,
)

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "GZIP_MAGIC", "OBJECTS_FORMAT", "STATUS_LABELS", "TASK_LETTERS", "TRACE_FORMAT",
    "TRACE_NAME", "TRACE_NAME_GZ", "WALL", "Trace", "TraceError", "TraceWriter",
    "atomic_write_bytes", "atomic_write_text", "find_trace", "holds_object",
    "is_compressed", "record_objects", "task_letter", "temp_path_for", "without_wall_clock",
]


class TraceError(ValueError):
    """A trace file that cannot be read: missing, no header, or corrupt before its end."""


#: File name of the trace inside a run directory; `TRACE_NAME_GZ` when written compressed.
TRACE_NAME = "trace.jsonl"
TRACE_NAME_GZ = "trace.jsonl.gz"

#: The header's `format` of a full trace (a light one is `LIGHT_FORMAT`, 9, and says
#: `"detail": "light"`: docs/trace.md, "Light traces"): 8 adds each considered weight's
#: `terms` and each known obstacle's `truth_id`, both optional to a reader; 6 lists every
#: object under `objects`, in the header's scenario and in each record (one object is a
#: one-element list), and names each instance's `object` and each holder's `holding`; 4
#: stores `weights` sparsely, only the pairs the assignment program considered
#: (docs/trace.md); 3 adds the sampled true motion (`truth.motion`), the object's `why`
#: and the tasks' `priority` levels, all optional to a reader; 2 groups the wall-clock
#: fields under `wall` (a trace without `format` is 1, with `started`, `planning_time_s`
#: and `solver.time_s` at top level). `Trace.load` reads each one's records as format 6
#: writes them; the header keeps the format the file was written in (format 1 says 2).
TRACE_FORMAT = 8


#: The first two bytes of a gzip file: `Trace.load` reads by content, not by name.
GZIP_MAGIC = b"\x1f\x8b"


def find_trace(path: str | os.PathLike[str]) -> Path:
    """The trace file of `path`: `path` itself when it is a file, else the run directory's
    `trace.jsonl` or `trace.jsonl.gz` (`TraceError` when it holds neither, or both)."""
    path = Path(path)
    if not path.is_dir():
        return path
    found = [path / name for name in (TRACE_NAME, TRACE_NAME_GZ) if (path / name).is_file()]
    if len(found) == 2:
        raise TraceError(f"{path}: holds both {TRACE_NAME} and {TRACE_NAME_GZ}; give the "
                         "file to read")
    if not found:
        raise TraceError(f"{path}: holds no {TRACE_NAME} or {TRACE_NAME_GZ} (not a run "
                         "directory or a trace file)")
    return found[0]


def _gunzip(data: bytes, path: Path) -> tuple[bytes, bool]:
    """The bytes of a gzip file (every member, as `gzip` reads them) and whether it ended
    properly. A stream cut short (a run killed while writing: the trailer is missing, or
    part of the last line) gives what it holds so far and False; corrupt data raises."""
    out: list[bytes] = []
    rest = data
    while rest:
        z = zlib.decompressobj(wbits=31)  # 31: a gzip header and trailer
        try:
            out.append(z.decompress(rest))
        except zlib.error as exc:
            raise TraceError(f"{path}: corrupt compressed data ({exc})") from None
        if not z.eof:
            return b"".join(out), False
        rest = z.unused_data.lstrip(b"\0")  # gzip tolerates zero padding between members
    return b"".join(out), True


def without_wall_clock(line: Mapping[str, Any] | CycleRecord) -> dict[str, Any]:
    """A trace line (header, cycle record or end) without its wall-clock fields: what must
    be equal, byte for byte, between two runs with the same seed."""
    items = line.to_dict() if isinstance(line, CycleRecord) else line
    out = {k: v for k, v in items.items() if k != WALL}
    if isinstance(out.get("header"), Mapping):
        out["header"] = {k: v for k, v in out["header"].items() if k != WALL}
    return out


def record_objects(record: Mapping[str, Any] | CycleRecord) -> list[dict[str, Any]]:
    """Every object's entry of a cycle record (name, pose, status, subgoals, holders,
    why), as JSON: a `CycleRecord`'s `objects`; a record of an older format made by
    hand, its one `object`."""
    if isinstance(record, CycleRecord):
        return [o.to_dict() for o in record.objects]
    many = record.get("objects")
    if many:
        return [dict(o) for o in many]
    return [{"name": "o1", **record.get("object", {})}]


def _unwrap(value: Any) -> Any:
    # configs/paper.yaml spells each parameter {value, unit, source, reason}; a resolved
    # header holds bare values, but accept either so hand-made headers work too.
    if isinstance(value, Mapping) and "value" in value:
        return value["value"]
    return value


@dataclass
class Trace:
    """A run as recorded: the header, one `CycleRecord` per cycle, and the end line (if
    any). The header and the end line are the JSON objects of docs/trace.md, as is.

    `end` is None for a run that crashed (or is still running); `warnings` notes what the
    reader tolerated, e.g. a torn last line.
    """

    header: dict[str, Any]
    records: list[CycleRecord]
    end: dict[str, Any] | None = None
    warnings: list[str] = field(default_factory=list)
    path: Path | None = None

    # --- construction --------------------------------------------------------------------

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Trace:
        """Read a `trace.jsonl` or `trace.jsonl.gz` (or a run directory holding one); a
        compressed file is told by its content, whatever its name.

        A torn final line (the process died inside a write) is skipped with a warning; a
        corrupt line anywhere else, a cycle line that is not a record (the line and the
        fields it gets wrong), or a missing header, raises `TraceError`.
        """
        path = find_trace(path)
        warnings: list[str] = []
        try:
            data = path.read_bytes()
        except FileNotFoundError:
            raise TraceError(f"{path}: no such trace file") from None
        except OSError as exc:
            raise TraceError(f"{path}: cannot read ({exc.strerror or exc})") from None
        if data.startswith(GZIP_MAGIC):
            data, whole = _gunzip(data, path)
            if not whole:
                warnings.append(f"{path}: the compressed stream ends early (the run was "
                                "killed while writing, or the file was cut); the whole "
                                "lines before are read")
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise TraceError(f"{path}: not a UTF-8 text file ({exc.reason})") from None
        lines = [(n, line) for n, line in enumerate(text.splitlines(), 1) if line.strip()]
        objs: list[dict[str, Any]] = []
        for k, (n, line) in enumerate(lines):
            try:
                obj = json.loads(line)
            except json.JSONDecodeError as exc:
                if k == len(lines) - 1:
                    warnings.append(f"{path}:{n}: torn last line skipped ({exc.msg})")
                    break
                raise TraceError(f"{path}:{n}: corrupt line before the end ({exc.msg})") from None
            except RecursionError:  # `[[[[...` thousands deep: no trace line nests so
                raise TraceError(f"{path}:{n}: nested too deep for a trace line") from None
            if not isinstance(obj, dict):
                raise TraceError(f"{path}:{n}: expected a JSON object, got {type(obj).__name__}")
            objs.append(obj)
        if not objs or not isinstance(objs[0].get("header"), dict):
            raise TraceError(f"{path}: no header line (is this a cotransport trace?)")
        header = objs[0]["header"]
        if not isinstance(header.get("scenario", {}), dict):
            raise TraceError(f"{path}: the header's scenario is not a mapping")
        fmt = header.get("format", 1)
        newest = max(TRACE_FORMAT, LIGHT_FORMAT)
        if not isinstance(fmt, int) or fmt > newest:
            raise TraceError(f"{path}: trace format {fmt!r}; this cotransport reads up to "
                             f"{newest} (upgrade cotransport)")
        expand = Expander() if header.get("detail") == "light" else None
        upgrade = Upgrade(header)
        records: list[CycleRecord] = []
        end: dict[str, Any] | None = None
        for (n, _), obj in zip(lines[1:], objs[1:], strict=False):
            if end is not None:
                warnings.append(f"{path}: lines after the end line ignored")
                break
            if "end" in obj and "cycle" not in obj:
                end = obj["end"] if isinstance(obj["end"], dict) else {}
            elif "cycle" in obj:
                if expand is not None:
                    try:
                        obj = expand(obj, f"{path}:{n}")
                    except (ValueError, KeyError, TypeError) as exc:
                        raise TraceError(f"{path}:{n}: a light record that cannot be read "
                                         f"({exc})") from None
                if upgrade.needed:
                    obj = upgrade.record(obj)
                try:
                    records.append(parse_record(obj))
                except ValueError as exc:
                    raise TraceError(f"{path}:{n}: not a cycle record ({exc})") from None
            else:
                warnings.append(f"{path}: a line that is neither a cycle nor the end skipped")
        if end is None:
            warnings.append(f"{path}: no end line: the run was interrupted or crashed")
        else:
            upgrade.end(end)
        return cls(header, records, end, warnings, path)

    @classmethod
    def from_records(cls, header: dict[str, Any],
                     records: Iterable[CycleRecord | Mapping[str, Any]],
                     end: dict[str, Any] | None = None) -> Trace:
        """A trace from a run held in memory (`result.trace` of a run with `keep_records`);
        records given as JSON objects (format 6) are read as `Trace.load` reads a line."""
        return cls(dict(header), [r if isinstance(r, CycleRecord) else parse_record(r)
                                  for r in records], end)

    # --- what the header says ------------------------------------------------------------

    @property
    def detail(self) -> str:
        """"full", or "light" for a light trace (formats 5, 7 and 9: `cotransport.trace_light`)."""
        return str(self.header.get("detail", "full"))

    @property
    def complete(self) -> bool:
        """True when the run wrote its end line."""
        return self.end is not None

    @property
    def scenario(self) -> dict[str, Any]:
        return self.header.get("scenario", {})

    @property
    def params(self) -> dict[str, Any]:
        """The flat parameter table (header `params`, falling back to the scenario's)."""
        merged = {k: _unwrap(v) for k, v in self.scenario.get("params", {}).items()}
        merged.update({k: _unwrap(v) for k, v in self.header.get("params", {}).items()})
        return merged

    def param(self, key: str, default: Any = None) -> Any:
        return self.params.get(key, default)

    @property
    def cycle_s(self) -> float:
        """The cycle length; from the records' spacing when the header does not say."""
        value = self.param("cycle_s")
        if value is not None:
            return float(value)
        ts = self.times()
        return float(ts[1] - ts[0]) if len(ts) > 1 and ts[1] > ts[0] else 3.0

    @property
    def goal(self) -> tuple[float, float] | None:
        """The first object's goal."""
        listed = self.scenario.get("objects") or [self.scenario.get("object") or {}]
        goal = listed[0].get("goal")
        return (float(goal[0]), float(goal[1])) if goal else None

    def objects(self) -> list[dict[str, Any]]:
        """Every object of the scenario: name, pose (at the start), goal, size and grasp
        positions (from the header; those it does not give, the parameters')."""
        p = self.params
        size = [float(v) for v in p.get("object.size", (1.2, 0.6))]
        grasps = [list(g) for g in p.get("object.grasp_positions", [])]
        listed = self.scenario.get("objects") or [
            {"name": "o1", **self.scenario.get("object", {})}]
        return [{"name": str(o.get("name", f"o{k + 1}")), "pose": o.get("pose"),
                 "goal": o.get("goal"), "size": [float(v) for v in o.get("size", size)],
                 "grasp_positions": o.get("grasp_positions", grasps)}
                for k, o in enumerate(listed)]

    def robot_ids(self) -> list[str]:
        """Robot ids in the scenario's order (then any that only the records name)."""
        ids = [str(r["id"]) for r in self.scenario.get("robots", [])]
        for rec in self.records[:1]:
            ids += [r.id for r in rec.robots if r.id not in ids]
        return ids

    def task_names(self) -> list[str]:
        """Tasks in the scenario's order, then any others that generated instances."""
        names = [str(t) for t in self.scenario.get("tasks", [])]
        for rec in self.records:
            # A light record's counts list every task its instances had, in their order.
            for task in rec.instance_counts or [i.task for i in rec.instances]:
                if task not in names:
                    names.append(task)
            for rob in rec.robots:
                if rob.task and rob.task not in names:
                    names.append(rob.task)
        return names

    # --- time ----------------------------------------------------------------------------

    def times(self) -> list[float]:
        """Start time of every cycle, in order."""
        return [r.t for r in self.records]

    def index_at(self, t: float) -> int:
        """Index of the last record that starts at or before `t` (the first if none)."""
        if not self.records:
            raise LookupError("the trace has no cycle records")
        # A tolerance, so that at(48) finds the cycle stamped 47.999999 too.
        k = bisect.bisect_right(self.times(), float(t) + 1e-6) - 1
        return max(0, k)

    def at(self, t: float) -> CycleRecord:
        """The record in force at time `t`: the last one starting at or before it."""
        return self.records[self.index_at(t)]

    # --- the Fig. 13 table -----------------------------------------------------------------

    def instance_tasks(self) -> dict[str, str]:
        """Instance id -> task, over the whole run.

        A robot bound to an indefinite instance (displacing) points at an instance that
        may have been generated cycles ago, so one cycle's list is not enough to look it up.
        """
        return {i.id: i.task for rec in self.records for i in rec.instances}

    def roles(self, index: int, lookup: Mapping[str, str] | None = None) -> dict[str, str]:
        """Each robot's role in record `index`, Fig. 13's way: "S", "H", "S+H", "D" ...

        The sensing task's letter, then the acting task's if it is another instance; "h"
        when the robot is assigned handling while apart from the object (not grasping);
        "-" when it has nothing.
        """
        return trace_table.roles(self, index, lookup)

    def table(self) -> list[dict[str, Any]]:
        """Fig. 13, one dict per cycle.

        Keys: `cycle`, `time`; per task `<task>` (instances generated this cycle) and
        `<task>_required` (those of them that "should be done at least", Fig. 13's "O");
        `role_<robot>` (see `roles`); `status` (the object's, the first's with several,
        and then, with several, `status_<name>` for each); `events` ("; "-joined).
        """
        return trace_table.table(self)

    def table_csv(self) -> str:
        """The table as CSV text (the keys of `table` as the header row)."""
        return trace_table.table_csv(self)

    def table_markdown(self, limit: int | None = None) -> str:
        """The table as a Markdown page laid out like Fig. 13, with its legend.

        `limit` keeps only the first `limit` cycles (for a quick look in a notebook).
        """
        return trace_table.table_markdown(self, limit)

    def write_table(self, out_dir: str | os.PathLike[str]) -> list[Path]:
        """Write `tasks.csv` and `tasks.md` into `out_dir` (atomically); return their paths."""
        return trace_table.write_table(self, out_dir)

    # --- DataFrames ------------------------------------------------------------------------

    def frame(self) -> pd.DataFrame:
        """One row per robot per cycle, as a pandas DataFrame (Mesa's agent table), from
        the records alone (docs/trace.md, "DataFrames"): `cycle`, `t`, `robot`; `x`, `y`,
        `theta` (the planner's pose, odometry) and `true_x`, `true_y`, `true_theta`,
        `broken` (the ground truth's; NaN / NA without one); `free`, `heard` (whether the
        planner heard it that cycle; NA where the trace does not say); `sense` and `act`
        (instance ids) with `sense_task` and `act_task`; `grasping` (grasp-position index,
        NA when not grasping) and `holding` (the object); `distance_m`, the distance
        travelled up to the cycle's start (`cotransport.metrics`).

        pandas is imported here (`cotransport.trace_frame.MissingPandas` without it).
        """
        from cotransport import trace_frame

        return trace_frame.frame(self)

    def objects_frame(self) -> pd.DataFrame:
        """One row per object per cycle, as a pandas DataFrame: `cycle`, `t`, `object`;
        `x`, `y`, `theta` (the planner's estimate) and `true_x`, `true_y`, `true_theta`;
        `status`, `why`; `holders` (ids) and `n_holders`; `subgoals_left`; `goal_x`,
        `goal_y`, `goal_distance_m` (from the estimate) and `true_goal_distance_m`;
        `reached_t` (NaN until it reached its goal). See `frame`."""
        from cotransport import trace_frame

        return trace_frame.objects_frame(self)

    # --- small derived series --------------------------------------------------------------

    def object_path(self, upto: int | None = None, k: int = 0) -> list[tuple[float, float]]:
        """Object `k`'s estimated positions, cycle by cycle, up to record `upto` included."""
        recs = self.records if upto is None else self.records[: upto + 1]
        return [(r.objects[k].pose[0], r.objects[k].pose[1]) for r in recs]

    def goal_distance(self, index: int) -> float | None:
        """Distance from the first object's estimated position to its goal in record
        `index`."""
        goal = self.goal
        if goal is None:
            return None
        x, y = self.records[index].objects[0].pose[:2]
        return math.hypot(goal[0] - x, goal[1] - y)

    def first_index(self, predicate: Callable[[CycleRecord], bool]) -> int | None:
        """Index of the first record for which `predicate(record)` is true, or None."""
        return next((k for k, r in enumerate(self.records) if predicate(r)), None)

    def __len__(self) -> int:
        return len(self.records)

    def __repr__(self) -> str:
        name = self.scenario.get("name", "?")
        state = self.end.get("status", "?") if self.end else "no end line"
        return f"<Trace {name!r}: {len(self.records)} cycles, {state}>"

