"""The trace: one JSON line per cycle, the single source of truth (see docs/trace.md).

`TraceWriter` writes it as the run goes; `Trace` reads it back (from a file, or from the
records of a run still in memory) and turns it into the task table of Fig. 13. Nothing
here imports matplotlib: plotting lives in `cotransport.viz`.
"""

from __future__ import annotations

import bisect
import csv
import gzip
import io
import json
import math
import os
import secrets
import zlib
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, BinaryIO

from cotransport.trace_light import LIGHT_FORMAT, Expander, Lightener, check_detail


class TraceWriter:
    """Writes `trace.jsonl` as the run goes: every line is flushed whole, so an interrupted
    or crashed run leaves a valid partial trace (each line a complete JSON object).

    A path ending in `.gz` (`trace.jsonl.gz`) is written compressed, as one gzip member
    whose deflate stream is sync-flushed after every line: the bytes on disk always decode
    to whole lines, and only `close` writes the gzip trailer, so a reader tells a run that
    was killed (no trailer: `Trace.load` warns that the stream ends early) from a whole
    file. The header carries no name and no time (`mtime=0`): one seed, one file.

    `detail="light"` writes a light trace (format 7, `cotransport.trace_light`): each
    record without its per-pair detail, its id-keyed lists as changes.
    """

    def __init__(self, path: str | os.PathLike[str], *, compresslevel: int = 6,
                 detail: str = "full") -> None:
        self._lighten = Lightener() if check_detail(detail) == "light" else None
        self.path = Path(path)
        self._fh: BinaryIO | None = self.path.open("wb")
        self._gz: gzip.GzipFile | None = None
        if is_compressed(self.path):
            # Level 6, zlib's default: on sim1, 9 is a third slower for 2 % less, 1 is 42 %
            # larger (1.4 ms a line at 6).
            self._gz = gzip.GzipFile(filename="", mode="wb", fileobj=self._fh, mtime=0,
                                     compresslevel=compresslevel)

    @property
    def compressed(self) -> bool:
        return self._gz is not None

    def _write(self, obj: dict[str, Any]) -> None:
        assert self._fh is not None, "trace already closed"
        # One write call per line, then flush: a reader never sees half a line unless the
        # process dies inside the write itself; readers skip a torn last line.
        data = (json.dumps(obj, separators=(",", ":"), allow_nan=False) + "\n").encode()
        if self._gz is not None:
            self._gz.write(data)
            self._gz.flush()  # zlib.Z_SYNC_FLUSH, then the file's own flush
        else:
            self._fh.write(data)
            self._fh.flush()

    def header(self, header: dict[str, Any]) -> None:
        if self._lighten is not None:  # what a reader needs to tell a light trace
            header = {**header, "format": LIGHT_FORMAT, "detail": "light"}
        self._write({"header": header})

    def record(self, record: dict[str, Any]) -> None:
        self._write(self._lighten(record) if self._lighten is not None else record)

    def end(self, end: dict[str, Any]) -> None:
        self._write({"end": end})

    def close(self) -> None:
        if self._fh is not None:
            if self._gz is not None:
                self._gz.close()  # the trailer (CRC, length); leaves self._fh open
                self._gz = None
            self._fh.flush()
            os.fsync(self._fh.fileno())
            self._fh.close()
            self._fh = None


# --- reading -----------------------------------------------------------------------------

#: File name of the trace inside a run directory; `TRACE_NAME_GZ` when written compressed.
TRACE_NAME = "trace.jsonl"
TRACE_NAME_GZ = "trace.jsonl.gz"

#: The header's `format` of a full trace (a light one is `LIGHT_FORMAT`, 7, and says
#: `"detail": "light"`: docs/trace.md, "Light traces"): 6 lists every object under
#: `objects`, in the header's scenario and in each record (one object is a one-element
#: list), and names each instance's `object` and each holder's `holding`; 4 stores
#: `weights` sparsely, only the pairs the assignment program considered (docs/trace.md);
#: 3 adds the sampled true motion (`truth.motion`), the object's `why` and the tasks'
#: `priority` levels, all optional to a reader; 2 groups the wall-clock fields under
#: `wall` (a trace without `format` is 1, with `started`, `planning_time_s` and
#: `solver.time_s` at top level). `Trace.load` reads each one's records as format 6 writes
#: them; the header keeps the format the file was written in (format 1 says 2).
TRACE_FORMAT = 6

#: The first format that lists every object (`objects`) in every record and header.
OBJECTS_FORMAT = 6

#: The first two bytes of a gzip file: `Trace.load` reads by content, not by name.
GZIP_MAGIC = b"\x1f\x8b"


def is_compressed(path: str | os.PathLike[str]) -> bool:
    """Whether a trace at `path` is written gzip-compressed: its name ends in `.gz`."""
    return Path(path).name.endswith(".gz")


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


#: The key under which the header and every record keep their wall-clock fields: the only
#: ones in which two runs of one scenario and seed may differ.
WALL = "wall"


def without_wall_clock(line: Mapping[str, Any]) -> dict[str, Any]:
    """A trace line (header, cycle record or end) without its wall-clock fields: what must
    be equal, byte for byte, between two runs with the same seed."""
    out = {k: v for k, v in line.items() if k != WALL}
    if isinstance(out.get("header"), Mapping):
        out["header"] = {k: v for k, v in out["header"].items() if k != WALL}
    return out


def _upgrade(header: dict[str, Any], records: list[dict[str, Any]],
             end: dict[str, Any] | None = None) -> None:
    """An older trace read in place as format 6 (docs/trace.md, "Formats"): format 1's
    wall-clock fields moved under `wall` (format 2), then one object's `object` made the
    one-element `objects` (`_upgrade_objects`). What format 3 adds is optional, and the
    dense `weights` of formats 2 and 3 have the shape of format 4's sparse ones, every
    pair present."""
    fmt = header.get("format", 1)
    if "format" not in header:
        _upgrade_wall(header, records)
    if isinstance(fmt, int) and fmt < OBJECTS_FORMAT:
        _upgrade_objects(header, records, end)


def _upgrade_wall(header: dict[str, Any], records: list[dict[str, Any]]) -> None:
    """Format 1 -> 2 in place: move the wall-clock fields under `wall`."""
    header["format"] = 2
    if "started" in header:
        header[WALL] = {"started": header.pop("started")}
    for rec in records:
        wall: dict[str, Any] = {}
        if "planning_time_s" in rec:
            wall["planning_time_s"] = rec.pop("planning_time_s")
        solver = rec.get("solver")
        if isinstance(solver, dict) and "time_s" in solver:
            wall["solver_time_s"] = solver.pop("time_s")
        if wall:
            rec[WALL] = wall


def _upgrade_objects(header: dict[str, Any], records: list[dict[str, Any]],
                     end: dict[str, Any] | None) -> None:
    """Formats 1-5 -> 6 in place. The header's scenario lists its one object under
    `objects` (a file that described it beyond pose and goal did already); a record of
    one object gets its `object` as the one-element `objects` (with `reached_t` when it
    reached), its instances their `object` and its holders their `holding`, as format 6
    writes them; a record of several drops `object`, the first of its `objects`; an end
    line of one object gets its `objects` (name, status, time_s). The ground truth's
    `object_pose` and sampled `motion.object` become `object_poses` and
    `motion.objects` (the first of them when several were written)."""
    scenario = header.get("scenario")
    name = "o1"
    if isinstance(scenario, dict):
        listed = scenario.get("objects")
        first = scenario.get("object")
        if not listed and isinstance(first, dict):
            listed = scenario["objects"] = [{"name": "o1", **first}]
        scenario.pop("object", None)
        if listed and isinstance(listed[0], dict):
            name = str(listed[0].get("name", name))
    for k, rec in enumerate(records):
        truth = rec.get("truth")
        if isinstance(truth, dict):
            _listed(truth, "object_pose", "object_poses")
            if isinstance(truth.get("motion"), dict):
                _listed(truth["motion"], "object", "objects")
        one = rec.get("object")
        if "objects" in rec:
            rec.pop("object", None)
            continue
        if not isinstance(one, dict):
            continue
        entry = {"name": name, **one}
        if one.get("status") == "reached":
            entry["reached_t"] = rec.get("t")
        # The same place among the record's keys as format 6 writes it.
        records[k] = rec = {("objects" if key == "object" else key):
                            ([entry] if key == "object" else value)
                            for key, value in rec.items()}
        for inst in rec.get("instances") or []:
            if isinstance(inst, dict):
                inst.setdefault("object", name)
        for rob in rec.get("robots") or []:
            if isinstance(rob, dict) and rob.get("grasping") is not None:
                rob.setdefault("holding", name)
    if end is not None and "objects" not in end:
        reached = end.get("status") == "reached"
        end["objects"] = [{"name": name, "status": "reached" if reached else "not reached",
                           "time_s": end.get("time_s") if reached else None}]


def _listed(d: dict[str, Any], one: str, many: str) -> None:
    """`d[one]` as the one-element list `d[many]`, in its place (dropped when `d` has the
    list already: its first element)."""
    if one not in d:
        return
    if many in d:
        del d[one]
        return
    items = list(d.items())
    d.clear()
    d.update((many, [v]) if k == one else (k, v) for k, v in items)


def record_objects(record: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Every object's entry of a cycle record (name, pose, status, subgoals, holders,
    why): the record's `objects` (format 6, and every trace as `Trace.load` reads it);
    a record of an older format made by hand, its one `object`."""
    many = record.get("objects")
    if many:
        return [dict(o) for o in many]
    return [{"name": "o1", **record.get("object", {})}]


def _check_record(obj: dict[str, Any], where: str) -> None:
    """Enough of a cycle record's shape that the readers here can use it."""
    if not isinstance(obj.get("cycle"), int) or isinstance(obj.get("cycle"), bool):
        raise TraceError(f"{where}: not a cycle record (`cycle` is not an integer)")
    if not isinstance(obj.get("t"), int | float) or isinstance(obj.get("t"), bool):
        raise TraceError(f"{where}: not a cycle record (`t` is not a number)")
    many = obj.get("objects") if "objects" in obj else [obj.get("object")]
    poses = [ob.get("pose") if isinstance(ob, dict) else None
             for ob in (many if isinstance(many, list) and many else [None])]
    if not all(isinstance(pose, list) and len(pose) == 3
               and all(isinstance(v, int | float) for v in pose) for pose in poses):
        raise TraceError(f"{where}: not a cycle record (no `objects[].pose` [x, y, theta])")
    if not isinstance(obj.get("robots", []), list):
        raise TraceError(f"{where}: not a cycle record (`robots` is not a list)")

#: Fig. 13's letters for the built-in tasks; plugin tasks get their name's first letter.
TASK_LETTERS: dict[str, str] = {"search": "S", "displace": "D", "handle": "H"}

#: Fig. 13's names for the object-motion statuses ("Stop1", "Stop2" in its legend).
STATUS_LABELS: dict[str, str] = {
    "move": "move",
    "stop_unsearched": "stop1 (unsearched area)",
    "stop_waiting": "stop2 (waiting for a robot)",
    "stop_displacing": "stop (displacing on the path)",
    "reached": "reached",
}


class TraceError(ValueError):
    """A trace file that cannot be read: missing, no header, or corrupt before its end."""


def task_letter(task: str | None) -> str:
    """Fig. 13's letter for a task ("S", "D", "H"): the one it declares
    (`Capabilities.letter`), else its name's first letter, upper case."""
    if not task:
        return ""
    from cotransport.tasks import capabilities_of

    declared = capabilities_of(task)
    return (declared.letter if declared is not None else "") \
        or TASK_LETTERS.get(task, task[:1].upper())


def holds_object(task: str | None) -> bool:
    """Whether robots assigned `task` act by holding the object (`Capabilities`)."""
    from cotransport.tasks import capabilities_of

    declared = capabilities_of(task) if task else None
    return declared is not None and declared.holds_object


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write `data` to `path` through a temp file in the same directory and `os.replace`,
    so a reader (or a crash) never sees a half-written file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = temp_path_for(path)
    try:
        with tmp.open("xb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def temp_path_for(path: Path) -> Path:
    """A fresh hidden name next to `path`, keeping its extension (writers pick the format
    by it). Not `mkstemp`: that makes the file 0600, and outputs should honour the umask."""
    return path.with_name(f".{path.stem}.{os.getpid()}.{secrets.token_hex(4)}.tmp{path.suffix}")


def atomic_write_text(path: str | os.PathLike[str], text: str) -> Path:
    """`atomic_write_bytes` for UTF-8 text."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def _unwrap(value: Any) -> Any:
    # configs/paper.yaml spells each parameter {value, unit, source, reason}; a resolved
    # header holds bare values, but accept either so hand-made headers work too.
    if isinstance(value, Mapping) and "value" in value:
        return value["value"]
    return value


@dataclass
class Trace:
    """A run as recorded: the header, one dict per cycle, and the end line (if any).

    `end` is None for a run that crashed (or is still running); `warnings` notes what the
    reader tolerated, e.g. a torn last line. Records are the dicts of docs/trace.md, as is.
    """

    header: dict[str, Any]
    records: list[dict[str, Any]]
    end: dict[str, Any] | None = None
    warnings: list[str] = field(default_factory=list)
    path: Path | None = None

    # --- construction --------------------------------------------------------------------

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Trace:
        """Read a `trace.jsonl` or `trace.jsonl.gz` (or a run directory holding one); a
        compressed file is told by its content, whatever its name.

        A torn final line (the process died inside a write) is skipped with a warning; a
        corrupt line anywhere else, or a missing header, raises `TraceError`.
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
        records: list[dict[str, Any]] = []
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
                _check_record(obj, f"{path}:{n}")
                records.append(obj)
            else:
                warnings.append(f"{path}: a line that is neither a cycle nor the end skipped")
        if end is None:
            warnings.append(f"{path}: no end line: the run was interrupted or crashed")
        _upgrade(header, records, end)
        return cls(header, records, end, warnings, path)

    @classmethod
    def from_records(cls, header: dict[str, Any], records: Iterable[dict[str, Any]],
                     end: dict[str, Any] | None = None) -> Trace:
        """A trace from a run held in memory (`result.trace` of a run with `keep_records`)."""
        return cls(dict(header), list(records), end)

    # --- what the header says ------------------------------------------------------------

    @property
    def detail(self) -> str:
        """"full", or "light" for a light trace (formats 5 and 7: `cotransport.trace_light`)."""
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
            ids += [str(r["id"]) for r in rec.get("robots", []) if str(r["id"]) not in ids]
        return ids

    def task_names(self) -> list[str]:
        """Tasks in the scenario's order, then any others that generated instances."""
        names = [str(t) for t in self.scenario.get("tasks", [])]
        for rec in self.records:
            # A light record's counts list every task its instances had, in their order.
            for task in rec.get("instance_counts") or [i["task"] for i in
                                                       rec.get("instances", [])]:
                if task not in names:
                    names.append(task)
            for rob in rec.get("robots", []):
                if rob.get("task") and rob["task"] not in names:
                    names.append(rob["task"])
        return names

    # --- time ----------------------------------------------------------------------------

    def times(self) -> list[float]:
        """Start time of every cycle, in order."""
        return [float(r["t"]) for r in self.records]

    def index_at(self, t: float) -> int:
        """Index of the last record that starts at or before `t` (the first if none)."""
        if not self.records:
            raise LookupError("the trace has no cycle records")
        # A tolerance, so that at(48) finds the cycle stamped 47.999999 too.
        k = bisect.bisect_right(self.times(), float(t) + 1e-6) - 1
        return max(0, k)

    def at(self, t: float) -> dict[str, Any]:
        """The record in force at time `t`: the last one starting at or before it."""
        return self.records[self.index_at(t)]

    # --- the Fig. 13 table -----------------------------------------------------------------

    def instance_tasks(self) -> dict[str, str]:
        """Instance id -> task, over the whole run.

        A robot bound to an indefinite instance (displacing) points at an instance that
        may have been generated cycles ago, so one cycle's list is not enough to look it up.
        """
        return {str(i["id"]): str(i["task"])
                for rec in self.records for i in rec.get("instances", [])}

    def roles(self, index: int, lookup: Mapping[str, str] | None = None) -> dict[str, str]:
        """Each robot's role in record `index`, Fig. 13's way: "S", "H", "S+H", "D" ...

        The sensing task's letter, then the acting task's if it is another instance; "h"
        when the robot is assigned handling while apart from the object (not grasping);
        "-" when it has nothing.
        """
        rec = self.records[index]
        if lookup is None:
            lookup = self.instance_tasks()
        roles: dict[str, str] = {}
        for rob in rec.get("robots", []):
            sense, act = rob.get("sense"), rob.get("act")
            parts: list[str] = []
            if sense is not None:
                parts.append(task_letter(lookup.get(str(sense), "?")))
            if act is not None and act != sense:
                task = rob.get("task") or lookup.get(str(act), "?")
                letter = task_letter(task)
                if holds_object(task) and rob.get("grasping") is None:
                    letter = letter.lower()
                parts.append(letter)
            roles[str(rob["id"])] = "+".join(parts) or "-"
        return roles

    def table(self) -> list[dict[str, Any]]:
        """Fig. 13, one dict per cycle.

        Keys: `cycle`, `time`; per task `<task>` (instances generated this cycle) and
        `<task>_required` (those of them that "should be done at least", Fig. 13's "O");
        `role_<robot>` (see `roles`); `status` (the object's, the first's with several,
        and then, with several, `status_<name>` for each); `events` ("; "-joined).
        """
        tasks = self.task_names()
        robots = self.robot_ids()
        rows: list[dict[str, Any]] = []
        lookup = self.instance_tasks()
        for k, rec in enumerate(self.records):
            row: dict[str, Any] = {"cycle": int(rec["cycle"]), "time": float(rec["t"])}
            counts = rec.get("instance_counts")  # a light trace's (its instances are a part)
            for task in tasks:
                if isinstance(counts, dict):
                    row[task], row[f"{task}_required"] = counts.get(task, (0, 0))
                    continue
                mine = [i for i in rec.get("instances", []) if i["task"] == task]
                row[task] = len(mine)
                row[f"{task}_required"] = sum(1 for i in mine if i.get("required"))
            roles = self.roles(k, lookup)
            for rid in robots:
                row[f"role_{rid}"] = roles.get(rid, "")
            objects = rec.get("objects") or [{}]
            row["status"] = objects[0].get("status", "")
            if len(objects) > 1:  # several objects: each one's status too
                for o in objects:
                    row[f"status_{o['name']}"] = o.get("status", "")
            row["events"] = "; ".join(rec.get("events", []))
            rows.append(row)
        return rows

    def table_csv(self) -> str:
        """The table as CSV text (the keys of `table` as the header row)."""
        rows = self.table()
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=self._columns(), lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
        return buf.getvalue()

    def table_markdown(self, limit: int | None = None) -> str:
        """The table as a Markdown page laid out like Fig. 13, with its legend.

        `limit` keeps only the first `limit` cycles (for a quick look in a notebook).
        """
        tasks, robots = self.task_names(), self.robot_ids()
        heads = ["t [s]"]
        for task in tasks:
            heads += [task_letter(task), f"{task_letter(task)} (O)"]
        names = self._object_names()
        heads += [*robots, *(names or ["object"]), "events"]
        name = self.scenario.get("name", "run")
        lines = [f"# Generated task instances and assigned roles: {name}", "",
                 "| " + " | ".join(heads) + " |",
                 "|" + "|".join(["---:"] * (1 + 2 * len(tasks)) + [":---:"] * len(robots)
                                + [":---"] * max(1, len(names)) + [":---"]) + "|"]
        rows = self.table()
        for row in rows[:limit]:
            cells = [f"{row['time']:g}"]
            for task in tasks:
                cells += [str(row[task]), str(row[f"{task}_required"])]
            cells += [row[f"role_{rid}"] for rid in robots]
            cells += [row.get(f"status_{n}", "") for n in names] if names else [row["status"]]
            cells += [row["events"].replace("|", "\\|")]
            lines.append("| " + " | ".join(cells) + " |")
        if limit is not None and len(rows) > limit:
            lines += ["", f"*... {len(rows) - limit} more cycles.*"]
        if self.end is None:
            lines += ["", "*The trace has no end line: the run was interrupted or crashed.*"]
        else:
            lines += ["", f"End: {self.end.get('status', '?')} at {self.end.get('time_s', '?')} s"
                      f" ({self.end.get('reason', '')})."]
        letters = ", ".join(f"{task_letter(t)}: {t}" for t in tasks)
        statuses = ", ".join(f"{k}: {v}" for k, v in STATUS_LABELS.items())
        lines += ["", f"Legend. Instances per task ({letters}); (O): of them, the ones that "
                  "should be done at least (required). Roles: sensing task, then acting "
                  "task, joined by +; h: assigned handling while apart from the object "
                  f"(not grasping); -: nothing assigned. Object status: {statuses}.", ""]
        return "\n".join(lines)

    def _columns(self) -> list[str]:
        cols = ["cycle", "time"]
        for task in self.task_names():
            cols += [task, f"{task}_required"]
        cols += [f"role_{rid}" for rid in self.robot_ids()]
        return [*cols, "status", *(f"status_{n}" for n in self._object_names()), "events"]

    def _object_names(self) -> list[str]:
        """The objects' names when the records list several objects, else []."""
        first = self.records[0].get("objects") or [] if self.records else []
        return [str(o["name"]) for o in first] if len(first) > 1 else []

    def write_table(self, out_dir: str | os.PathLike[str]) -> list[Path]:
        """Write `tasks.csv` and `tasks.md` into `out_dir` (atomically); return their paths."""
        out = Path(out_dir)
        return [atomic_write_text(out / "tasks.csv", self.table_csv()),
                atomic_write_text(out / "tasks.md", self.table_markdown())]

    # --- small derived series --------------------------------------------------------------

    def object_path(self, upto: int | None = None, k: int = 0) -> list[tuple[float, float]]:
        """Object `k`'s estimated positions, cycle by cycle, up to record `upto` included."""
        recs = self.records if upto is None else self.records[: upto + 1]
        return [(float(r["objects"][k]["pose"][0]), float(r["objects"][k]["pose"][1]))
                for r in recs]

    def goal_distance(self, index: int) -> float | None:
        """Distance from the first object's estimated position to its goal in record
        `index`."""
        goal = self.goal
        if goal is None:
            return None
        x, y = self.records[index]["objects"][0]["pose"][:2]
        return math.hypot(goal[0] - x, goal[1] - y)

    def first_index(self, predicate: Callable[[dict[str, Any]], bool]) -> int | None:
        """Index of the first record for which `predicate(record)` is true, or None."""
        return next((k for k, r in enumerate(self.records) if predicate(r)), None)

    def __len__(self) -> int:
        return len(self.records)

    def __repr__(self) -> str:
        name = self.scenario.get("name", "?")
        state = self.end.get("status", "?") if self.end else "no end line"
        return f"<Trace {name!r}: {len(self.records)} cycles, {state}>"

