"""Light traces (trace format 9): a fleet's run recorded without the per-pair detail.

A full trace (format 8) writes every cycle's whole record: at a thousand robots that is
about 6 MB a cycle (1.6 MB compressed), mostly the assignment's considered weights, the
sensors' visible rings, the gray cells and the sampled true motion (docs/performance.md).
A run of an hour would write gigabytes. `cotransport run --trace-detail light` writes, for
each cycle, what a fleet's analysis reads (docs/trace.md, "Light traces"):

- every robot (pose, free, sense, act, task, grasping, heard; its sensor's apex, not the
  visible rings), every object (pose, status, why, subgoals, holders), the events, the
  faults, n_min, priorities, relaxation, objective, solver status and wall clock, as in a
  full trace;
- of the instances, those a robot senses or acts on and those assigned, and per task the
  count generated and required (`instance_counts`), so Fig. 13's table is the same;
- the number of gray cells (`gray_cell_count`), not their centres;
- the ground truth's poses, not its sampled motion (`truth.motion`: the animation then
  moves each body in a straight line between cycles);
- no `weights` and no `terms`.

The known obstacles and the true obstacles (boxes, walls) change little from one cycle to
the next, so a light record writes them as a change to the record before
(`known_obstacles_delta`, `truth.obstacles_delta`: the entries changed or new, and the ids
gone). `expand` restores the whole lists while reading, so `Trace.load` gives records of
the same shape as a full trace's, less what was dropped. The writer checks each change
against the list it stands for and writes the whole list when the change would not
restore it (a reordering), so the lists read back are always the lists the planner had.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from cotransport.record import CycleRecord

#: What `detail` may be: "full" (format 8) or "light" (format 9).
TRACE_DETAILS = ("full", "light")

#: The trace format of a light trace: 9, the light form of a full trace's 8 (7 was the
#: light form of 6, before the weights' `terms` and the known obstacles' `truth_id`; 5 of
#: 4, before every record listed its `objects`).
LIGHT_FORMAT = 9

#: The id-keyed lists a light record writes as a change to the record before: (the
#: record's key path, the key that holds the change).
DELTA_LISTS: tuple[tuple[tuple[str, ...], str], ...] = (
    (("known_obstacles",), "known_obstacles_delta"),
    (("truth", "obstacles"), "obstacles_delta"),
)


def check_detail(detail: str) -> str:
    """`detail` if it is one of `TRACE_DETAILS`, else a ValueError naming the choices."""
    if detail not in TRACE_DETAILS:
        raise ValueError(f"trace detail {detail!r}: expected one of "
                         f"{', '.join(TRACE_DETAILS)}")
    return detail


def list_delta(prev: Sequence[Mapping[str, Any]], cur: Sequence[Mapping[str, Any]]
               ) -> dict[str, Any] | None:
    """`cur` as a change to `prev` (lists of mappings with unique `id`s): the entries new
    or different (`changed`) and the ids gone (`gone`); None when `apply_delta` would not
    give `cur` back (ids reordered, or not unique)."""
    before = {e["id"]: e for e in prev}
    ids = [e["id"] for e in cur]
    if len(before) != len(prev) or len(set(ids)) != len(ids):
        return None
    kept = set(ids)
    delta = {"changed": [dict(e) for e in cur if before.get(e["id"]) != e],
             "gone": [i for i in before if i not in kept]}
    return delta if apply_delta(prev, delta) == list(cur) else None


def apply_delta(prev: Sequence[Mapping[str, Any]], delta: Mapping[str, Any]
                ) -> list[dict[str, Any]]:
    """The list `delta` stands for: `prev` without the ids gone, each changed entry in its
    place (a new id at the end, in the change's order)."""
    gone = set(delta.get("gone", []))
    changed = {e["id"]: e for e in delta.get("changed", [])}
    out = [dict(changed.pop(e["id"], e)) for e in prev if e["id"] not in gone]
    return out + [dict(e) for e in changed.values()]


def _parent(record: dict[str, Any], path: tuple[str, ...]) -> dict[str, Any] | None:
    node: Any = record
    for key in path[:-1]:
        node = node.get(key) if isinstance(node, dict) else None
    return node if isinstance(node, dict) else None


def reduce_record(record: Mapping[str, Any] | CycleRecord) -> dict[str, Any]:
    """What a light trace keeps of a full record, as JSON (before the lists are written
    as changes): the record a light trace's reader gets back. `record` (a `CycleRecord`
    or its `to_dict`) is left as it is: the parts kept are shared with it, and only what
    differs is copied (a record at a thousand robots is megabytes)."""
    if isinstance(record, CycleRecord):
        record = record.to_dict()
    out = {k: v for k, v in record.items() if k not in ("weights", "terms")}
    robots = out.get("robots")
    if isinstance(robots, list):
        out["robots"] = [
            {**rob, "sensor": {k: v for k, v in rob["sensor"].items() if k != "visible"}}
            if isinstance(rob.get("sensor"), dict) else rob for rob in robots]
    if "gray_cells" in out:
        out["gray_cell_count"] = len(out.pop("gray_cells"))
    truth = out.get("truth")
    if isinstance(truth, dict):
        out["truth"] = {k: v for k, v in truth.items() if k != "motion"}
    instances = out.get("instances")
    if isinstance(instances, list):
        counts: dict[str, list[int]] = {}
        for inst in instances:
            c = counts.setdefault(str(inst["task"]), [0, 0])
            c[0] += 1
            c[1] += bool(inst.get("required"))
        used = {rob.get(k) for rob in out.get("robots", []) for k in ("sense", "act")}
        out["instance_counts"] = counts
        out["instances"] = [i for i in instances
                            if i["id"] in used or i.get("assigned") is not None]
    return out


class Lightener:
    """Turns a run's full records, in order, into its light trace's lines."""

    def __init__(self) -> None:
        self._last: dict[tuple[str, ...], list[dict[str, Any]]] = {}

    def __call__(self, record: Mapping[str, Any]) -> dict[str, Any]:
        out = reduce_record(record)
        for path, key in DELTA_LISTS:
            parent = _parent(out, path)
            cur = parent.get(path[-1]) if parent is not None else None
            if not isinstance(cur, list):
                continue
            prev = self._last.get(path)
            self._last[path] = cur
            delta = list_delta(prev, cur) if prev is not None else None
            if delta is not None:
                assert parent is not None
                del parent[path[-1]]
                parent[key] = delta
        return out


class Expander:
    """Reads a light trace's records, in order, back into whole records (`Trace.load`)."""

    def __init__(self) -> None:
        self._last: dict[tuple[str, ...], list[dict[str, Any]]] = {}

    def __call__(self, record: dict[str, Any], where: str = "") -> dict[str, Any]:
        for path, key in DELTA_LISTS:
            parent = _parent(record, path)
            if parent is None:
                continue
            if key in parent:
                prev = self._last.get(path)
                if prev is None:
                    raise ValueError(f"{where}: `{key}` with no earlier "
                                     f"`{'.'.join(path)}` to change")
                parent[path[-1]] = apply_delta(prev, parent.pop(key))
            cur = parent.get(path[-1])
            if isinstance(cur, list):
                self._last[path] = cur
        return record
