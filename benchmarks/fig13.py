"""Fig. 13 of Miyata et al. (2002) side by side with our experiment, cycle by cycle.

Sec. VI-B: "Generated and assigned task instances at each cycle are shown in Fig. 13."
The figure is a table, 0 to 117 s every 3 s: the number of generated S, D and H
instances, the role of each robot, the object's motion status and remarks. Its
transcription is `benchmarks/data/fig13.csv` (`load_paper`), one row a cycle, with a
`note` on every row whose reading is not the printed cell alone. The CSV holds data only;
the readings that hold for the whole table are here:

- **The four count columns.** The text of the paper prints them under the labels
  "S D H H". Read as printed, the second column ("D") would be 2 at 12 s, 24 s, 66-72 s,
  84 s and 102 s, when no box is near the object and the object moves, and the
  displace instance the text puts at 15 s ("continued moving for 3 s. Then, ... the
  'displace movable object' task instance was generated") would not appear. We read
  them as **S (required, the legend's "O") | S (not required) | D | H**: the S heading
  spans two sub-columns, the "O" ones ("instance that should be done at least": N_min of
  Table I(b), one per group of gray cells) and the others (Table I(b): N_max = N_min +
  N_freerob). What supports it: (1) the third column is 1 exactly from 15 to 24 s, when the
  text has the displace instance generated and robot 2 leave to do it; (2) in all 39 rows
  the first two columns add up to the number of sensors free that cycle whenever the
  first is below it (2, or 1 from 27 to 48 s while robot 2 displaces with its sensor),
  and the second is 0 whenever the first reaches it: the non-required instances fill the
  free sensors, as N_max = N_min + N_freerob lets them. D and H instances are all
  required (Table I(b): N_min of displacing is the number of removable obstacles, of
  handling 2), so those columns need no "O" split.
- **D while displacing.** D is 0 from 27 s although robot 2 displaces until 48-51 s: the
  displace instance's term is "not pre-determined" (Table I(b)); the robot holds it and it
  is not generated again. Our trace does the same (a record's `instances` lists the
  instances generated that cycle), so the counts compare as they are.
- **H.** 2 from 3 to 24 s, 1 from 27 s (robot 2 gone), but still 1 from 75 to 93 s
  while both robots handle (the object moves at 75, 84 and 87 s), then 2 from 96 s. We
  keep the printed values; the 75-93 s rows are unexplained by the text.
- **Roles.** The text prints "S" under rob1 and "H" under rob2 in every row, which cannot
  be the roles (robot 2 displaces from 24 s, Sec. VI-B): the role cells were symbols the
  text lost. The roles in the CSV are reconstructed from Sec. VI-B, in `Trace.roles`'
  notation (sensing task's letter, "+", acting task's; "D" for displacing, which takes
  both; "h" when assigned handling while apart from the object, as the legend says):
  both robots "S+H" ("Both of the robots searched around" while holding the truck), robot
  2 "D" from 24 s ("robot 2 left the object and went on to the displace task") to 51 s
  ("At 51 s, robot 2 finished displacing ... and declared that fact"), "S+h" from 54 s
  ("robot 2 was assigned to search around, and went back to the handling object to
  handle again") to 69 s, "S+H" from its grasp at 72 s. Robot 1 "stayed still just
  searching around": "S+H" all along (it kept its grasp; H is 1, its own, while robot 2
  is away).
- **Status.** Blank from 27 to 72 s: read "stop2", the object waiting for robot 2
  ("robot 1 ... waited for robot 2 to handle the object together"); the printed stop2 at
  24 s starts it and "move" at 75 s ends it.
- **Row 0** is empty: the figure gives nothing at 0 s, so the agreement figures count
  the 39 cycles from 3 to 117 s.
- **Times.** A row's time is its cycle's start; our record at `t` is compared with the
  paper's row at `t`. Robot 1 and 2 are the scenario's first and second robots (r1, r2):
  in our run, as in the paper's, r1 finds the box and r2 displaces it.

`side_by_side(paper, trace)` pairs the rows, `agreement(rows)` gives the agreement
fractions, `event_times(trace)` the times of Fig. 13's events in a trace,
`render_section(...)` the Markdown that benchmarks/reproduction.py puts into
docs/reproduction.md and `plot(...)` docs/fig13.png. Every number of ours is read from
the trace (its records' `instances`, `robots`, `object.status` and `events`), never from
the simulator.
"""

from __future__ import annotations

import csv
import io
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from cotransport import Trace
from cotransport.record import CycleRecord

PAPER_CSV = Path(__file__).resolve().parent / "data" / "fig13.csv"

#: Our statuses in Fig. 13's names (its legend: Stop1, Stop2); others keep their own.
STATUS = {"move": "move", "stop_unsearched": "stop1", "stop_waiting": "stop2"}

#: The tolerance for S (instances a cycle) within which a cycle agrees.
S_TOLERANCE = 2

#: Fig. 13's robots and ours: the scenario's first and second robot.
ROBOTS = (("rob1", 0), ("rob2", 1))

#: Where the comparison that the first search does not decide starts (s): Fig. 13's
#: first search (0-39 s) depends on what the lost map of Fig. 12(a) left unknown
#: (docs/decisions.md, "Why our first search is longer than Fig. 13's").
AFTER_FIRST_SEARCH = 42.0


@dataclass(frozen=True)
class PaperRow:
    """One row of Fig. 13 as transcribed (None: the cell is empty)."""

    t: float
    s_required: int | None
    s_optional: int | None
    d: int | None
    h: int | None
    roles: tuple[str, str]  # rob1, rob2 (reconstructed; see the module docstring)
    status: str
    remark: str
    note: str

    @property
    def s_total(self) -> int | None:
        if self.s_required is None or self.s_optional is None:
            return None
        return self.s_required + self.s_optional

    @property
    def has_counts(self) -> bool:
        return None not in (self.s_required, self.s_optional, self.d, self.h)


def _int(cell: str) -> int | None:
    return int(cell) if cell.strip() else None


def load_paper(path: Path = PAPER_CSV) -> list[PaperRow]:
    """The transcription of Fig. 13, in time order."""
    with path.open(newline="", encoding="utf-8") as fh:
        return [
            PaperRow(
                t=float(r["t"]),
                s_required=_int(r["s_required"]),
                s_optional=_int(r["s_optional"]),
                d=_int(r["d"]),
                h=_int(r["h"]),
                roles=(r["rob1"], r["rob2"]),
                status=r["status"],
                remark=r["remark"],
                note=r["note"],
            )
            for r in csv.DictReader(fh)
        ]


def status_name(status: str) -> str:
    """Our object status in Fig. 13's names."""
    return STATUS.get(status, status)


@dataclass(frozen=True)
class OurRow:
    """One record of our trace, counted as Fig. 13 counts."""

    t: float
    s_required: int
    s_optional: int
    d: int
    d_required: int
    h: int
    h_required: int
    roles: tuple[str, ...]  # the scenario's robots in order (Trace.roles' notation)
    status: str  # Fig. 13's name (status_name)
    events: tuple[str, ...]

    @property
    def s_total(self) -> int:
        return self.s_required + self.s_optional


def our_rows(trace: Trace) -> list[OurRow]:
    """Every record of `trace` as a Fig. 13 row (Trace.table: instances generated that
    cycle, the required ones, each robot's role, the object's status)."""
    robots = trace.robot_ids()
    rows = []
    for rec, row in zip(trace.records, trace.table(), strict=True):
        n = {
            k: int(row.get(k, 0))
            for task in ("search", "displace", "handle")
            for k in (task, f"{task}_required")
        }
        rows.append(
            OurRow(
                t=rec.t,
                s_required=n["search_required"],
                s_optional=n["search"] - n["search_required"],
                d=n["displace"],
                d_required=n["displace_required"],
                h=n["handle"],
                h_required=n["handle_required"],
                roles=tuple(row[f"role_{rid}"] for rid in robots),
                status=status_name(str(row["status"])),
                events=tuple(rec.events),
            )
        )
    return rows


@dataclass
class Pair:
    """A row of Fig. 13 next to ours (None: our run has no record at that time)."""

    paper: PaperRow
    ours: OurRow | None
    differs: list[str] = field(default_factory=list)  # what differs: "S", "D", ... "rob1"

    @property
    def compared(self) -> bool:
        """The paper gives counts for this cycle (every row but 0 s)."""
        return self.paper.has_counts


def _compare(p: PaperRow, o: OurRow | None) -> list[str]:
    if not p.has_counts:
        return []
    if o is None:
        return ["S", "D", "H", "status", "rob1", "rob2"]
    out = []
    assert p.s_required is not None
    if abs(o.s_required - p.s_required) > S_TOLERANCE:
        out.append("S")
    if o.d != p.d:
        out.append("D")
    if o.h != p.h:
        out.append("H")
    if o.status != p.status:
        out.append("status")
    for name, k in ROBOTS:
        if k >= len(o.roles) or o.roles[k] != p.roles[k]:
            out.append(name)
    return out


def side_by_side(paper: Sequence[PaperRow], trace: Trace) -> list[Pair]:
    """Each row of Fig. 13 with our record at the same time, and what differs: S when our
    required S count is more than S_TOLERANCE from the paper's, D and H when the counts
    are not equal, the status and each robot's role when they are not the same."""
    ours = {round(r.t, 6): r for r in our_rows(trace)}
    pairs = []
    for p in paper:
        o = ours.get(round(p.t, 6))
        pairs.append(Pair(p, o, _compare(p, o)))
    return pairs


@dataclass(frozen=True)
class Agreement:
    """Fractions of the compared cycles (those the paper gives counts for)."""

    cycles: int
    s_required: float  # our required S within S_TOLERANCE of the paper's (the target's S)
    s_total: float  # all our S within S_TOLERANCE of the paper's two S columns' sum
    d: float  # D exactly equal
    h: float  # H exactly equal
    status: float  # the same motion status
    roles: float  # both robots' roles the same


def agreement(pairs: Iterable[Pair], since: float = 0.0) -> Agreement:
    """The agreement figures (the target: 80 % of cycles), over the cycles the paper gives
    counts for (from `since` s on); a cycle our run has no record for counts as a
    disagreement."""
    rows = [p for p in pairs if p.compared and p.paper.t >= since - 1e-9]
    n = len(rows)

    def frac(ok: Iterable[bool]) -> float:
        return sum(ok) / n if n else float("nan")

    def s_total_ok(p: Pair) -> bool:
        total = p.paper.s_total
        return (
            p.ours is not None and total is not None and abs(p.ours.s_total - total) <= S_TOLERANCE
        )

    return Agreement(
        cycles=n,
        s_required=frac("S" not in p.differs for p in rows),
        s_total=frac(s_total_ok(p) for p in rows),
        d=frac("D" not in p.differs for p in rows),
        h=frac("H" not in p.differs for p in rows),
        status=frac("status" not in p.differs for p in rows),
        roles=frac(not {"rob1", "rob2"} & set(p.differs) for p in rows),
    )


# --- the events of Fig. 13 --------------------------------------------------------------


@dataclass(frozen=True)
class Event:
    key: str
    what: str  # the paper's event
    paper: tuple[float, float]  # its time, or the range it gives
    where: str  # where the paper says it
    ours: str  # how we read it from a trace


#: The events of Fig. 13 we compare, with the paper's times.
EVENTS = (
    Event(
        "found",
        "Robot 1 finds the box",
        (3.0, 3.0),
        "Fig. 13 remark; Sec. VI-B 'At 3 s, robot 1 found the movable object'",
        "first record with an event 'detected removable obstacle'",
    ),
    Event(
        "first_move",
        "The object first moves",
        (12.0, 12.0),
        "Fig. 13 status 'move'; Sec. VI-B 'From 12 s, the robots started and continued moving'",
        "first record whose object status is move",
    ),
    Event(
        "displace_instance",
        "The box becomes a displace instance",
        (12.0, 15.0),
        "Sec. VI-B 'continued moving for 3 s. Then ... the task instance was "
        "generated'; Fig. 13's D column is 1 from 15 s",
        "first record with a displace instance",
    ),
    Event(
        "leaves",
        "Robot 2 leaves to displace",
        (24.0, 24.0),
        "Fig. 13 remark 'Rob2 started displacing'",
        "first record in which a robot's acting task is displace",
    ),
    Event(
        "finished",
        "Robot 2 finishes displacing",
        (45.0, 45.0),
        "Fig. 13 remark; the text says 'At 51 s, robot 2 finished ... and declared that fact'",
        "first record with an event 'finished displace'",
    ),
    Event(
        "back",
        "Robot 2 goes back to handle",
        (54.0, 54.0),
        "Sec. VI-B 'At 54 s, robot 2 was assigned to \"search around,\" and went back to "
        "the handling object to \"handle\" again'",
        "first record from the finish on in which the displacer's acting task is handle",
    ),
    Event(
        "grasps_again",
        "Robot 2 grasps the object again",
        (72.0, 72.0),
        "Fig. 13 remark 'Rob2 grasped the object again'",
        "first record after the displacer's last displacing in which it grasps",
    ),
    Event(
        "moves_again",
        "The object moves again",
        (75.0, 75.0),
        "Fig. 13 status 'move' at 75 s",
        "first record from the grasp again on whose object status is move",
    ),
)

#: The events timed from the object's first move (Fig. 13: 12 s), with the paper's
#: intervals: robot 2 leaves at 24 s, finishes displacing and declares it at 45 s (the
#: table's remark) to 51 s (the text), goes back to handle at 54 s and grasps again at
#: 72 s (Sec. VI-B; the text names robot 1, the remark robot 2: read robot 2).
AFTER_MOVE: tuple[tuple[str, tuple[float, float]], ...] = (
    ("leaves", (12.0, 12.0)),
    ("finished", (33.0, 39.0)),
    ("back", (42.0, 42.0)),
    ("grasps_again", (60.0, 60.0)),
)


def intervals(events: dict[str, float | None]) -> dict[str, float | None]:
    """The AFTER_MOVE events' times after the first move in `events` (s; negative when
    before it; None when either did not happen)."""
    first = events.get("first_move")
    out: dict[str, float | None] = {}
    for key, _ in AFTER_MOVE:
        t = events.get(key)
        out[key] = None if t is None or first is None else t - first
    return out


_FOUND = re.compile(r"^\S+ detected removable obstacle ")
_FINISHED = re.compile(r"^\S+ finished displace ")


def _first(records: Iterable[CycleRecord], pred: Any) -> float | None:
    return next((r.t for r in records if pred(r)), None)


def _displacers(rec: CycleRecord) -> list[str]:
    return [r.id for r in rec.robots if r.task == "displace"]


def event_times(trace: Trace) -> dict[str, float | None]:
    """The times (record starts, s) of EVENTS in `trace`; None when it did not happen."""
    recs = trace.records
    out: dict[str, float | None] = {
        "found": _first(recs, lambda r: any(_FOUND.search(e) for e in r.events)),
        "first_move": _first(recs, lambda r: r.objects[0].status == "move"),
        "displace_instance": _first(
            recs, lambda r: any(i.task == "displace" for i in r.instances)
        ),
        "leaves": _first(recs, lambda r: bool(_displacers(r))),
        "finished": _first(recs, lambda r: any(_FINISHED.search(e) for e in r.events)),
    }
    leaver = next((d for r in recs for d in _displacers(r)), None)
    grasp = None
    finished = out["finished"]
    out["back"] = None if leaver is None or finished is None else _first(
        recs, lambda r: r.t >= finished and any(
            x.id == leaver and x.task == "handle" for x in r.robots))
    if leaver is not None:
        last = max(r.t for r in recs if leaver in _displacers(r))
        grasp = _first(
            recs,
            lambda r: (
                r.t > last
                and any(x.id == leaver and x.grasping is not None for x in r.robots)
            ),
        )
    out["grasps_again"] = grasp
    out["moves_again"] = (
        None
        if grasp is None
        else _first(recs, lambda r: r.t >= grasp and r.objects[0].status == "move")
    )
    return out


def difference(ours: float | None, paper: tuple[float, float]) -> float | None:
    """Ours minus the paper's time (s); 0 inside a range the paper gives, else the
    distance to its nearer end, signed; None when ours did not happen."""
    if ours is None:
        return None
    lo, hi = paper
    return ours - lo if ours < lo else ours - hi if ours > hi else 0.0


# --- the Markdown section and the figure ------------------------------------------------

BEGIN = "<!-- fig13: begin; written by benchmarks/reproduction.py (benchmarks/fig13.py) -->"
END = "<!-- fig13: end -->"

_EVENT_RX = re.compile(r"detected|displace|grasped|released|merged|corrected")


def _counts(req: int, opt: int) -> str:
    return f"{req} + {opt}"


def _task(n: int, required: int) -> str:
    return str(n) if required == n else f"{n} ({required} O)"


def _t(t: float | None) -> str:
    return "never" if t is None else f"{t:g} s"


def _bold(text: str, on: bool) -> str:
    return f"**{text}**" if on and text else text


def _pct(x: float) -> str:
    return f"{100 * x:.0f} %"


def _of(x: float, n: int) -> str:
    return f"{_pct(x)} ({round(x * n)} of {n})" if n else "- (no cycle)"


def _cycles(pairs: Sequence[Pair], what: str, since: float = AFTER_FIRST_SEARCH) -> str:
    """The times from `since` on at which `what` ("S", "D", ...) differs, or "none"."""
    ts = [f"{p.paper.t:g}" for p in pairs
          if p.compared and p.paper.t >= since - 1e-9 and what in p.differs]
    return "none" if not ts else ", ".join(ts) + " s"


def _sum(pairs: Sequence[Pair], lo: float, hi: float) -> tuple[int, int]:
    """The paper's and our required S summed over the compared cycles in [lo, hi] s."""
    rows = [p for p in pairs if p.compared and p.ours is not None and lo <= p.paper.t <= hi]
    return (sum(p.paper.s_required or 0 for p in rows), sum(p.ours.s_required for p in rows
                                                            if p.ours is not None))


def why_counts(pairs: Sequence[Pair], events: dict[str, float | None],
               t_old: float = 90.0) -> list[str]:
    """Why the required S counts differ after the first search, as measured in our
    experiment (search instances' targets by cycle; docs/decisions.md "The experiment's
    given map"), with the numbers read from `pairs` and `events`."""
    ours = {p.paper.t: p.ours for p in pairs if p.ours is not None}
    out = []
    done = events.get("finished")
    if done is not None and done in ours:
        out.append(
            f"- Our displacing ends at {done:g} s (the paper's 45-51 s). The cells under "
            "the box's first place, inside a known obstacle until it is pushed away and "
            f"never seen, turn gray then: {ours[done].s_required} required searches at "
            f"{done:g} s; the paper's gray area comes back at 51 s.")
    again = events.get("moves_again")
    if again is not None:
        paper_n, our_n = _sum(pairs, again, 99.0)
        first_end = next((t for t, o in sorted(ours.items()) if t > 0 and o.s_required == 0),
                         None)
        out.append(
            f"- From the object's move again ({again:g} s; the paper's 75 s) to 99 s the "
            f"paper counts {paper_n} required searches and we count {our_n}. Ours are all of "
            "cells never seen (the truck's first place, behind the displaced box, and ahead "
            "beyond what the sensors reached from the start): what our first search (until "
            f"{_t(first_end)}) saw of the disc ahead, up to the 2.0 m sensor range, stays "
            f"fresh for T_old = {t_old:g} s. The paper's larger counts fit a first search of "
            "six shots that left more of it unseen.")
    paper_n, our_n = _sum(pairs, 102.0, 117.0)
    out.append(
        f"- The cells our first search saw pass T_old from about {t_old + 3:g} s on and "
        f"join the gray area: at 102-117 s we count {our_n} required searches, the paper "
        f"{paper_n}. So the counts after the first search are not the templates' alone: "
        "the timers carry what the first search saw, for T_old, here to the end of the run.")
    return out


def why_events(events: dict[str, float | None]) -> str:
    """Why the events timed from the first move differ (read from `events`)."""
    first, leaves = events.get("first_move"), events.get("leaves")
    done, grasp = events.get("finished"), events.get("grasps_again")
    if first is None or leaves is None or first > leaves:
        text = (f"Our object first moves at {_t(first)}, after robot 2 has left to displace "
                f"({_t(leaves)}): the box lies within R_c and across the formation's "
                "corridor from the first cycle, so it obstructs before the object can move "
                "(note 2 above), and the events the paper times after its first move come "
                "before ours.")
    else:
        text = f"Our object first moves at {first:g} s, robot 2 leaves at {leaves:g} s."
    if leaves is not None and done is not None:
        text += (f" Between our own events robot 2 displaces for {done - leaves:g} s (the "
                 "paper's 21-27 s)")
        if grasp is not None:
            text += (f" and grasps again {grasp - done:g} s after finishing (the paper's "
                     "21-27 s): it pushes the box 0.65 m at 0.2 m/s and is back within a "
                     "few cycles")
        text += "."
    return text


def render_section(
    pairs: Sequence[Pair],
    events: dict[str, float | None],
    robots: Sequence[str],
    figure: str = "fig13.png",
    t_old: float = 90.0,
) -> str:
    """The page's Fig. 13 section, between BEGIN and END (robots: ours, in order; t_old:
    our run's search.T_old, s)."""
    agree = agreement(pairs)
    late = agreement(pairs, AFTER_FIRST_SEARCH)
    r1, r2 = [*robots, "?", "?"][:2]
    lines = [
        BEGIN,
        "## Fig. 13 cycle by cycle: the experiment's instances, roles and status",
        "",
        "The paper's Fig. 13 (transcribed in `benchmarks/data/fig13.csv`; the readings of "
        "its cells are in benchmarks/fig13.py) next to our experiment's trace, record by "
        'record. S: required ("O", N_min) + other search instances; D, H: instances '
        'generated that cycle (all required, unless marked "(k O)"); roles: the sensing '
        'task\'s letter + the acting task\'s, "D" displacing (both), "h" handling while '
        'apart from the object, "L" localising from the landmark; status: move, stop1 '
        "(stop_unsearched), stop2 (stop_waiting), others by our name. The paper's roles are "
        "reconstructed from Sec. VI-B (its text lost the role cells) and its blank status "
        "cells from 27 to 72 s are read stop2. "
        f"Robot 1 and 2 are our {r1} and {r2}. **Bold**: differs (S: our required count "
        f"more than {S_TOLERANCE} from the paper's; the rest: not equal).",
        "",
        f"![Fig. 13's instance counts and status, the paper's and ours]({figure})",
        "",
        f"Agreement over the {agree.cycles} cycles the paper gives counts for (3-117 s), "
        f"and over the {late.cycles} from {AFTER_FIRST_SEARCH:g} s on, after the first "
        "search (the target is 80 % of these):",
        "",
        f"| measure | 3-117 s | {AFTER_FIRST_SEARCH:g}-117 s |",
        "| --- | --- | --- |",
        f"| S required within {S_TOLERANCE} of Fig. 13's first S column | "
        f"{_pct(agree.s_required)} | {_of(late.s_required, late.cycles)} |",
        f"| S, all, within {S_TOLERANCE} of the sum of its two S columns | "
        f"{_pct(agree.s_total)} | {_of(late.s_total, late.cycles)} |",
        f"| D exactly | {_pct(agree.d)} | {_of(late.d, late.cycles)} |",
        f"| H exactly | {_pct(agree.h)} | {_of(late.h, late.cycles)} |",
        f"| object status the same | {_pct(agree.status)} | "
        f"{_of(late.status, late.cycles)} |",
        f"| both robots' roles the same | {_pct(agree.roles)} | "
        f"{_of(late.roles, late.cycles)} |",
        "",
        f"From {AFTER_FIRST_SEARCH:g} s on, S differs at "
        f"{_cycles(pairs, 'S')}; D at {_cycles(pairs, 'D')}. Why:",
        "",
        *why_counts(pairs, events, t_old),
        "",
        "The events of Fig. 13 (the target is each within 6 s):",
        "",
        "| event | paper | where | ours | difference | read from the trace as |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for ev in EVENTS:
        lo, hi = ev.paper
        paper = f"{lo:g} s" if lo == hi else f"{lo:g}-{hi:g} s"
        ours = events.get(ev.key)
        diff = difference(ours, ev.paper)
        dtext = "-" if diff is None else f"{diff:+g} s"
        lines.append(
            f"| {ev.what} | {paper} | {ev.where} | {_t(ours)} | "
            f"{_bold(dtext, diff is None or abs(diff) > 6)} | {ev.ours} |"
        )
    gaps = intervals(events)
    lines += [
        "",
        "The events timed from the object's first move (the paper's at 12 s, ours at "
        f"{_t(events.get('first_move'))}; the target is each within 6 s of the paper's "
        "interval):",
        "",
        "| event | paper, after the first move | ours, after the first move | difference |",
        "| --- | --- | --- | --- |",
    ]
    what = {ev.key: ev.what for ev in EVENTS}
    for key, (lo, hi) in AFTER_MOVE:
        gap = gaps[key]
        diff = difference(gap, (lo, hi))
        paper = f"{lo:+g} s" if lo == hi else f"{lo:+g} to {hi:+g} s"
        lines.append(
            f"| {what[key]} | {paper} | {'-' if gap is None else f'{gap:+g} s'} | "
            f"{_bold('-' if diff is None else f'{diff:+g} s', diff is None or abs(diff) > 6)} |"
        )
    lines += ["", why_events(events)]
    lines += [
        "",
        f"| t [s] | S paper | S ours | D paper | D ours | H paper | H ours | rob1 paper | "
        f"{r1} | rob2 paper | {r2} | status paper | status ours | differs | paper's remark "
        "| our events |",
        "| ---: | ---: | ---: | ---: | ---: | ---: | ---: | :---: | :---: | :---: | :---: "
        "| :--- | :--- | :--- | :--- | :--- |",
    ]
    for pair in pairs:
        p, o, bad = pair.paper, pair.ours, set(pair.differs)
        ps = "-" if p.s_total is None else _counts(p.s_required or 0, p.s_optional or 0)

        def num(x: int | None) -> str:
            return "-" if x is None else str(x)

        if o is None:
            mine = ["(no record)"] * 3 + ["", ""]
            status, evs = "", ""
        else:
            mine = [
                _bold(_counts(o.s_required, o.s_optional), "S" in bad),
                _bold(_task(o.d, o.d_required), "D" in bad),
                _bold(_task(o.h, o.h_required), "H" in bad),
                _bold(o.roles[0] if o.roles else "", "rob1" in bad),
                _bold(o.roles[1] if len(o.roles) > 1 else "", "rob2" in bad),
            ]
            status = _bold(o.status, "status" in bad)
            evs = "; ".join(e for e in o.events if _EVENT_RX.search(e)).replace("|", "\\|")
        lines.append(
            f"| {p.t:g} | {ps} | {mine[0]} | {num(p.d)} | {mine[1]} | {num(p.h)} | {mine[2]} "
            f"| {p.roles[0] or '-'} | {mine[3]} | {p.roles[1] or '-'} | {mine[4]} | "
            f"{p.status or '-'} | {status} | {', '.join(pair.differs)} | {p.remark} | "
            f"{evs} |"
        )
    lines += ["", END]
    return "\n".join(lines)


#: Fig. 13's statuses and ours, in the strip's colours.
_COLOURS = {
    "move": "#4daf4a",
    "stop1": "#ff7f00",
    "stop2": "#377eb8",
    "stop_displacing": "#984ea3",
    "stop_no_route": "#e41a1c",
    "reached": "#999999",
}
_OTHER = "#cccccc"
#: Legends beside the axes, where they hide no line.
_OUTSIDE = {"loc": "upper left", "bbox_to_anchor": (1.01, 1.0), "borderaxespad": 0.0}


def plot(pairs: Sequence[Pair], path: Path | None = None) -> bytes:
    """docs/fig13.png: the S, D and H counts over time, Fig. 13's and ours, and the
    object's status of each as a strip. Returns the PNG's bytes (written to `path` too,
    when given, only if they changed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    ts = [p.paper.t for p in pairs]
    fig, axes = plt.subplots(
        4, 1, figsize=(11, 8), sharex=True, gridspec_kw={"height_ratios": [3, 1.4, 1.4, 1.1]}
    )
    paper_style = {"color": "black", "where": "post", "lw": 1.6}
    ours_style = {"color": "tab:blue", "where": "post", "lw": 1.6}

    def series(get: Any, of_paper: bool) -> tuple[list[float], list[float]]:
        xs, ys = [], []
        for p in pairs:
            row = p.paper if of_paper else p.ours
            v = None if row is None else get(row)
            if v is not None:
                xs.append(p.paper.t)
                ys.append(v)
        if xs:  # the last cycle lasts 3 s too
            xs.append(xs[-1] + 3.0)
            ys.append(ys[-1])
        return xs, ys

    ax = axes[0]
    ax.step(*series(lambda r: r.s_required, True), label="Fig. 13, required (O)", **paper_style)
    ax.step(*series(lambda r: r.s_total, True), label="Fig. 13, all", ls=":", **paper_style)
    ax.step(*series(lambda r: r.s_required, False), label="ours, required", **ours_style)
    ax.step(*series(lambda r: r.s_total, False), label="ours, all", ls=":", **ours_style)
    ax.set_ylabel("S instances")
    ax.legend(fontsize=8, **_OUTSIDE)
    for ax, get, name in ((axes[1], lambda r: r.d, "D"), (axes[2], lambda r: r.h, "H")):
        ax.step(*series(get, True), label="Fig. 13", **paper_style)
        ax.step(*series(get, False), label="ours", ls="--", **ours_style)
        ax.set_ylabel(f"{name} instances")
        top = max([1, *series(get, True)[1], *series(get, False)[1]])
        ax.set_ylim(-0.3, top + 0.5)
        ax.set_yticks(range(0, int(top) + 1))
        ax.legend(fontsize=8, **_OUTSIDE)
    ax = axes[3]
    seen: set[str] = set()
    for lane, of_paper in ((1, True), (0, False)):
        for p in pairs:
            row = p.paper if of_paper else p.ours
            status = "" if row is None else row.status
            if not status:
                continue
            seen.add(status)
            ax.broken_barh(
                [(p.paper.t, 3.0)], (lane - 0.4, 0.8), facecolors=_COLOURS.get(status, _OTHER)
            )
    ax.set_yticks([0, 1], ["ours", "Fig. 13"])
    ax.set_ylim(-0.6, 1.6)
    ax.set_xlabel("time [s] (cycle start)")
    shown = [s for s in _COLOURS if s in seen] + sorted(seen - set(_COLOURS))
    ax.legend(
        handles=[Patch(color=_COLOURS.get(s, _OTHER), label=s) for s in shown],
        fontsize=8,
        **_OUTSIDE,
    )
    for ax in axes:
        ax.grid(axis="x", alpha=0.3)
        ax.set_xlim(0, max(ts) + 3 if ts else 120)
    axes[0].set_title("Fig. 13 (Miyata et al. 2002, Sec. VI-B) and our experiment, cycle by cycle")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100, metadata={"Software": None})
    plt.close(fig)
    data = buf.getvalue()
    if path is not None and (not path.is_file() or path.read_bytes() != data):
        from cotransport.trace import atomic_write_bytes

        atomic_write_bytes(path, data)
    return data


def main() -> int:
    """Run the experiment (scenarios/experiment.yaml, its seed) and print the section
    docs/reproduction.md shows: the agreement, the events, the table side by side."""
    from cotransport import Simulation, load_scenario

    trace = Simulation(load_scenario("experiment"), keep_records=True).run().trace
    pairs = side_by_side(load_paper(), trace)
    print(render_section(pairs, event_times(trace), trace.robot_ids(),
                         t_old=float(trace.param("search.T_old", 90.0))))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
