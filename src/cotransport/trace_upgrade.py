"""Older traces read as format 6 (docs/trace.md, "Formats"), a line at a time.

`Trace.load` gives every reader the records of today's format: an older file's lines are
rewritten here, as JSON objects, before they are checked and read as `CycleRecord`s.
Format 1's wall-clock fields move under `wall` (format 2); one object's `object` becomes
the one-element `objects` (format 6). What format 3 adds is optional, and the dense
`weights` of formats 2 and 3 have the shape of format 4's sparse ones, every pair present.
"""

from __future__ import annotations

from typing import Any

#: The key under which the header and every record keep their wall-clock fields: the only
#: ones in which two runs of one scenario and seed may differ.
WALL = "wall"

#: The first format that lists every object (`objects`) in every record and header.
OBJECTS_FORMAT = 6


class Upgrade:
    """The upgrade of one trace: made from its header (upgraded in place: the header keeps
    the format it was written in, format 1's reading as 2), then applied to each record
    and to the end line."""

    def __init__(self, header: dict[str, Any]) -> None:
        fmt = header.get("format", 1)
        self.wall = "format" not in header
        self.objects = isinstance(fmt, int) and fmt < OBJECTS_FORMAT
        #: The one object's name (the header's first, else `o1`).
        self.name = "o1"
        if self.wall:
            header["format"] = 2
            if "started" in header:
                header[WALL] = {"started": header.pop("started")}
        if self.objects:
            # The header's scenario lists its one object under `objects` (a file that
            # described it beyond pose and goal did already).
            scenario = header.get("scenario")
            if isinstance(scenario, dict):
                listed = scenario.get("objects")
                first = scenario.get("object")
                if not listed and isinstance(first, dict):
                    listed = scenario["objects"] = [{"name": "o1", **first}]
                scenario.pop("object", None)
                if listed and isinstance(listed[0], dict):
                    self.name = str(listed[0].get("name", self.name))

    @property
    def needed(self) -> bool:
        return self.wall or self.objects

    def record(self, rec: dict[str, Any]) -> dict[str, Any]:
        """One cycle record as format 6 writes it (the same dict, or a new one)."""
        if self.wall:
            _wall(rec)
        return _objects(rec, self.name) if self.objects else rec

    def end(self, end: dict[str, Any]) -> None:
        """An end line of one object gets its `objects` (name, status, time_s)."""
        if self.objects and "objects" not in end:
            reached = end.get("status") == "reached"
            end["objects"] = [{"name": self.name,
                               "status": "reached" if reached else "not reached",
                               "time_s": end.get("time_s") if reached else None}]


def _wall(rec: dict[str, Any]) -> None:
    """Format 1 -> 2 in place: move the wall-clock fields under `wall`."""
    wall: dict[str, Any] = {}
    if "planning_time_s" in rec:
        wall["planning_time_s"] = rec.pop("planning_time_s")
    solver = rec.get("solver")
    if isinstance(solver, dict) and "time_s" in solver:
        wall["solver_time_s"] = solver.pop("time_s")
    if wall:
        rec[WALL] = wall


def _objects(rec: dict[str, Any], name: str) -> dict[str, Any]:
    """Formats 1-5 -> 6. A record of one object gets its `object` as the one-element
    `objects` (with `reached_t` when it reached), its instances their `object` and its
    holders their `holding`; a record of several drops `object`, the first of its
    `objects`. The ground truth's `object_pose` and sampled `motion.object` become
    `object_poses` and `motion.objects` (the first of them when several were written)."""
    truth = rec.get("truth")
    if isinstance(truth, dict):
        _listed(truth, "object_pose", "object_poses")
        if isinstance(truth.get("motion"), dict):
            _listed(truth["motion"], "object", "objects")
    one = rec.get("object")
    if "objects" in rec:
        rec.pop("object", None)
        return rec
    if not isinstance(one, dict):
        return rec
    entry = {"name": name, **one}
    if one.get("status") == "reached":
        entry["reached_t"] = rec.get("t")
    # The same place among the record's keys as format 6 writes it.
    rec = {("objects" if key == "object" else key): ([entry] if key == "object" else value)
           for key, value in rec.items()}
    for inst in rec.get("instances") or []:
        if isinstance(inst, dict):
            inst.setdefault("object", name)
    for rob in rec.get("robots") or []:
        if isinstance(rob, dict) and rob.get("grasping") is not None:
            rob.setdefault("holding", name)
    return rec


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
