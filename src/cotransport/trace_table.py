"""The table of Fig. 13 (Sec. V-B): per cycle, the task instances generated (and of them
the ones that "should be done at least") and each robot's role, from a trace's records.

`Trace.table`, `Trace.table_csv`, `Trace.table_markdown` and `Trace.write_table` are these
functions; `cotransport render` writes `tasks.csv` and `tasks.md` with them.
"""

from __future__ import annotations

import csv
import io
import os
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from cotransport.naming import aliases, in_text
from cotransport.trace_write import atomic_write_text

if TYPE_CHECKING:
    from cotransport.trace import Trace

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


def roles(trace: Trace, index: int, lookup: Mapping[str, str] | None = None
          ) -> dict[str, str]:
    """Each robot's role in record `index`, Fig. 13's way: "S", "H", "S+H", "D" ...

    The sensing task's letter, then the acting task's if it is another instance; "h"
    when the robot is assigned handling while apart from the object (not grasping);
    "-" when it has nothing.
    """
    rec = trace.records[index]
    if lookup is None:
        lookup = trace.instance_tasks()
    out: dict[str, str] = {}
    for rob in rec.robots:
        sense, act = rob.sense, rob.act
        parts: list[str] = []
        if sense is not None:
            parts.append(task_letter(lookup.get(sense, "?")))
        if act is not None and act != sense:
            task = rob.task or lookup.get(act, "?")
            letter = task_letter(task)
            if holds_object(task) and rob.grasping is None:
                letter = letter.lower()
            parts.append(letter)
        out[rob.id] = "+".join(parts) or "-"
    return out


def table(trace: Trace) -> list[dict[str, Any]]:
    """Fig. 13, one dict per cycle (see `Trace.table`)."""
    tasks = trace.task_names()
    robots = trace.robot_ids()
    rows: list[dict[str, Any]] = []
    lookup = trace.instance_tasks()
    for k, rec in enumerate(trace.records):
        row: dict[str, Any] = {"cycle": rec.cycle, "time": rec.t}
        counts = rec.instance_counts  # a light trace's (its instances are a part)
        for task in tasks:
            if counts is not None:
                row[task], row[f"{task}_required"] = counts.get(task, (0, 0))
                continue
            mine = [i for i in rec.instances if i.task == task]
            row[task] = len(mine)
            row[f"{task}_required"] = sum(1 for i in mine if i.required)
        them = roles(trace, k, lookup)
        for rid in robots:
            row[f"role_{rid}"] = them.get(rid, "")
        objects = rec.objects
        row["status"] = objects[0].status
        if len(objects) > 1:  # several objects: each one's status too
            for o in objects:
                row[f"status_{o.name}"] = o.status
        # The scenario's obstacle names after the planner's ids (`truth_id`, format 8).
        names = aliases(rec)
        row["events"] = "; ".join(in_text(e, names) for e in rec.events)
        rows.append(row)
    return rows


def _object_names(trace: Trace) -> list[str]:
    """The objects' names when the records list several objects, else []."""
    first = trace.records[0].objects if trace.records else []
    return [o.name for o in first] if len(first) > 1 else []


def _columns(trace: Trace) -> list[str]:
    cols = ["cycle", "time"]
    for task in trace.task_names():
        cols += [task, f"{task}_required"]
    cols += [f"role_{rid}" for rid in trace.robot_ids()]
    return [*cols, "status", *(f"status_{n}" for n in _object_names(trace)), "events"]


def table_csv(trace: Trace) -> str:
    """The table as CSV text (the keys of `table` as the header row)."""
    rows = table(trace)
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=_columns(trace), lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buf.getvalue()


def table_markdown(trace: Trace, limit: int | None = None) -> str:
    """The table as a Markdown page laid out like Fig. 13, with its legend; `limit`
    keeps only the first `limit` cycles."""
    tasks, robots = trace.task_names(), trace.robot_ids()
    heads = ["t [s]"]
    for task in tasks:
        heads += [task_letter(task), f"{task_letter(task)} (O)"]
    names = _object_names(trace)
    heads += [*robots, *(names or ["object"]), "events"]
    name = trace.scenario.get("name", "run")
    lines = [f"# Generated task instances and assigned roles: {name}", "",
             "| " + " | ".join(heads) + " |",
             "|" + "|".join(["---:"] * (1 + 2 * len(tasks)) + [":---:"] * len(robots)
                            + [":---"] * max(1, len(names)) + [":---"]) + "|"]
    rows = table(trace)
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
    end = trace.end
    if end is None:
        lines += ["", "*The trace has no end line: the run was interrupted or crashed.*"]
    else:
        lines += ["", f"End: {end.get('status', '?')} at {end.get('time_s', '?')} s"
                  f" ({end.get('reason', '')})."]
    letters = ", ".join(f"{task_letter(t)}: {t}" for t in tasks)
    statuses = ", ".join(f"{k}: {v}" for k, v in STATUS_LABELS.items())
    lines += ["", f"Legend. Instances per task ({letters}); (O): of them, the ones that "
              "should be done at least (required). Roles: sensing task, then acting "
              "task, joined by +; h: assigned handling while apart from the object "
              f"(not grasping); -: nothing assigned. Object status: {statuses}.", ""]
    return "\n".join(lines)


def write_table(trace: Trace, out_dir: str | os.PathLike[str]) -> list[Path]:
    """Write `tasks.csv` and `tasks.md` into `out_dir` (atomically); return their paths."""
    out = Path(out_dir)
    return [atomic_write_text(out / "tasks.csv", table_csv(trace)),
            atomic_write_text(out / "tasks.md", table_markdown(trace))]
