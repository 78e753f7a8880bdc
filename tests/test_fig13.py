"""Fig. 13 side by side (benchmarks/fig13.py, benchmarks/data/fig13.csv).

The transcription of the paper's table is checked for what a transcription can get wrong
(rows, times, counts, the cells the text names); the table builder, the agreement
figures and the event times on a hand-made trace of a few cycles, where every expected
number can be counted by eye. Nothing here asks our run to agree with the paper (benchmarks/fig13.py prints how it
compares, docs/reproduction.md shows it).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import fig13
from cotransport import Trace

# --- the paper's data -------------------------------------------------------------------


@pytest.fixture(scope="module")
def paper() -> list[fig13.PaperRow]:
    return fig13.load_paper()


def test_forty_rows_every_three_seconds(paper: list[fig13.PaperRow]) -> None:
    assert len(paper) == 40
    assert [p.t for p in paper] == [3.0 * k for k in range(40)]


def test_counts_non_negative_and_only_row_zero_empty(paper: list[fig13.PaperRow]) -> None:
    assert not paper[0].has_counts  # the figure gives nothing at 0 s
    for p in paper[1:]:
        assert p.has_counts, p
        for v in (p.s_required, p.s_optional, p.d, p.h):
            assert isinstance(v, int) and v >= 0, p
        assert p.status in ("move", "stop1", "stop2"), p
        assert set(p.roles) <= {"S+H", "S+h", "D"}, p


def test_cells_the_text_names(paper: list[fig13.PaperRow]) -> None:
    """Sec. VI-B and the figure's remarks, cell by cell."""
    at = {p.t: p for p in paper}
    assert (at[3].s_required, at[3].s_optional, at[3].d, at[3].h) == (5, 0, 0, 2)
    assert "found the obstacle" in at[3].remark
    assert "started displacing" in at[24].remark and at[24].roles[1] == "D"
    assert "finished displacing" in at[45].remark
    assert "grasped the object again" in at[72].remark
    assert at[24].status == "stop2"


def test_paper_event_times_follow_from_its_table(paper: list[fig13.PaperRow]) -> None:
    """The EVENTS' paper times are those the transcribed table shows."""
    times = {e.key: e.paper for e in fig13.EVENTS}
    first_move = next(p.t for p in paper if p.status == "move")
    first_d = next(p.t for p in paper if p.has_counts and p.d)
    again = next(p.t for p in paper if p.t >= 72 and p.status == "move")
    assert times["first_move"] == (first_move, first_move) == (12.0, 12.0)
    assert times["displace_instance"][0] <= first_d <= times["displace_instance"][1]
    assert times["moves_again"] == (again, again) == (75.0, 75.0)
    remarks = {
        "found": "found the obstacle",
        "leaves": "started displacing",
        "finished": "finished displacing",
        "grasps_again": "grasped the object",
    }
    for key, words in remarks.items():
        t = next(p.t for p in paper if words in p.remark)
        assert times[key] == (t, t), key


def test_non_required_search_fills_the_free_sensors(paper: list[fig13.PaperRow]) -> None:
    """The reading of the first two count columns (benchmarks/fig13.py): S required, then
    S not required, which fill the sensors the required ones leave free (two, one while
    robot 2 displaces with its sensor, 27-48 s)."""
    for p in paper[1:]:
        assert p.s_required is not None and p.s_optional is not None
        sensors = 1 if 27 <= p.t <= 48 else 2
        assert p.s_required + p.s_optional == max(p.s_required, sensors), p


# --- a hand-made trace ------------------------------------------------------------------


def _robot(
    rid: str, sense: str | None, act: str | None, task: str | None, grasping: int | None
) -> dict[str, Any]:
    return {"id": rid, "pose": [0.0, 0.0, 0.0], "free": True, "sense": sense, "act": act,
            "task": task, "grasping": grasping}


def _inst(iid: str, task: str, required: bool = True) -> dict[str, Any]:
    ability = {"search": "sense", "displace": "sense+act"}.get(task, "act")
    return {"id": iid, "task": task, "ability": ability, "priority": 1, "required": required,
            "target": [0.0, 0.0], "assigned": None}


def _record(
    cycle: int,
    instances: list[dict[str, Any]],
    robots: list[dict[str, Any]],
    status: str,
    events: list[str] | None = None,
) -> dict[str, Any]:
    return {
        "cycle": cycle,
        "t": 3.0 * cycle,
        "instances": instances,
        "robots": robots,
        "objects": [{"name": "o1", "pose": [0.0, 0.0, 0.0], "status": status}],
        "events": events or [],
    }


def _trace() -> Trace:
    """Five cycles: both search and hold (0 s); r1 finds a box, it becomes an instance
    (3 s); the object moves (6 s); r2 leaves to displace, r1 searches (9 s); r2 finishes
    and comes back, handling apart from the object (12 s); r2 grasps and the object moves
    (15 s)."""
    recs = [
        _record(
            0,
            [
                _inst("s0-0", "search"),
                _inst("s0-1", "search"),
                _inst("s0-la", "search", False),
                _inst("h0-0", "handle"),
                _inst("h0-1", "handle"),
            ],
            [_robot("r1", "s0-0", "h0-0", "handle", 0), _robot("r2", "s0-1", "h0-1", "handle", 1)],
            "stop_unsearched",
        ),
        _record(
            1,
            [
                _inst("s1-0", "search"),
                _inst("d-ob1", "displace"),
                _inst("h1-0", "handle"),
                _inst("h1-1", "handle"),
            ],
            [_robot("r1", "s1-0", "h1-0", "handle", 0), _robot("r2", None, "h1-1", "handle", 1)],
            "stop_unsearched",
            ["r1 detected removable obstacle ob1 at (3.00, 2.40)"],
        ),
        _record(
            2,
            [
                _inst("s2-la", "search", False),
                _inst("d-ob1", "displace"),
                _inst("h2-0", "handle"),
                _inst("h2-1", "handle"),
            ],
            [_robot("r1", "s2-la", "h2-0", "handle", 0), _robot("r2", None, "h2-1", "handle", 1)],
            "move",
        ),
        _record(
            3,
            [_inst("s3-0", "search"), _inst("h3-0", "handle")],
            [
                _robot("r1", "s3-0", "h3-0", "handle", 0),
                _robot("r2", "d-ob1", "d-ob1", "displace", None),
            ],
            "stop_waiting",
            ["r2 assigned displace d-ob1", "r2 released the object"],
        ),
        _record(
            4,
            [_inst("s4-0", "search"), _inst("h4-0", "handle"), _inst("h4-1", "handle")],
            [_robot("r1", "s4-0", "h4-0", "handle", 0), _robot("r2", None, "h4-1", "handle", None)],
            "stop_waiting",
            ["r2 finished displace d-ob1"],
        ),
        _record(
            5,
            [_inst("h5-0", "handle"), _inst("h5-1", "handle")],
            [_robot("r1", None, "h5-0", "handle", 0), _robot("r2", None, "h5-1", "handle", 1)],
            "move",
            ["r2 grasped the object at position 1"],
        ),
    ]
    header = {
        "scenario": {
            "name": "synthetic",
            "robots": [{"id": "r1"}, {"id": "r2"}],
            "tasks": ["search", "displace", "handle"],
        }
    }
    return Trace.from_records(header, recs, {"status": "timeout", "time_s": 18.0})


def _row(
    t: float, s: int, so: int, d: int, h: int, roles: tuple[str, str], status: str
) -> fig13.PaperRow:
    return fig13.PaperRow(t, s, so, d, h, roles, status, "", "")


#: A paper table for the synthetic trace: the same as ours at 0 s; S off by 3 at 3 s; D,
#: H, the status and r2's role off at 9 s; no counts at 12 s (like Fig. 13's row 0); a
#: row at 18 s, after our run ended.
PAPER = [
    _row(0, 2, 1, 0, 2, ("S+H", "S+H"), "stop1"),
    _row(3, 4, 0, 1, 2, ("S+H", "H"), "stop1"),
    _row(6, 2, 1, 1, 2, ("S+H", "H"), "move"),
    _row(9, 1, 0, 0, 2, ("S+H", "S+h"), "stop1"),
    fig13.PaperRow(12, None, None, None, None, ("", ""), "", "", ""),
    _row(15, 0, 0, 0, 2, ("H", "H"), "move"),
    _row(18, 0, 2, 0, 2, ("S+H", "S+H"), "move"),
]


def test_our_rows_count_as_fig13_counts() -> None:
    rows = fig13.our_rows(_trace())
    assert [(r.s_required, r.s_optional, r.d, r.h) for r in rows] == [
        (2, 1, 0, 2),
        (1, 0, 1, 2),
        (0, 1, 1, 2),
        (1, 0, 0, 1),
        (1, 0, 0, 2),
        (0, 0, 0, 2),
    ]
    assert [r.roles for r in rows] == [
        ("S+H", "S+H"),
        ("S+H", "H"),
        ("S+H", "H"),
        ("S+H", "D"),
        ("S+H", "h"),
        ("H", "H"),
    ]
    assert [r.status for r in rows] == ["stop1", "stop1", "move", "stop2", "stop2", "move"]


def test_side_by_side_marks_what_differs() -> None:
    pairs = fig13.side_by_side(PAPER, _trace())
    assert [p.differs for p in pairs] == [
        [],  # 0 s: the same
        ["S"],  # 3 s: required S 1 against 4 (more than 2 off); the rest the same
        [],  # 6 s: S 0 against 2 is within 2
        ["H", "status", "rob2"],  # 9 s: D 0 = 0, but H 1 != 2, stop2 != stop1, D != S+h
        [],  # 12 s: the paper gives no counts: not compared
        [],
        ["S", "D", "H", "status", "rob1", "rob2"],  # 18 s: no record of ours
    ]
    assert pairs[6].ours is None and not pairs[4].compared


def test_agreement_fractions() -> None:
    agree = fig13.agreement(fig13.side_by_side(PAPER, _trace()))
    assert agree.cycles == 6
    assert agree.s_required == pytest.approx(4 / 6)  # 3 s and 18 s differ
    # All S within 2: 0 s 3/3, 3 s 1/4 (off), 6 s 1/3, 9 s 1/1, 15 s 0/0, 18 s none.
    assert agree.s_total == pytest.approx(4 / 6)
    assert agree.d == pytest.approx(5 / 6)  # only 18 s (the 9 s D counts are equal)
    assert agree.h == pytest.approx(4 / 6)
    assert agree.status == pytest.approx(4 / 6)
    assert agree.roles == pytest.approx(4 / 6)


def test_event_times_from_the_trace() -> None:
    assert fig13.event_times(_trace()) == {
        "found": 3.0,
        "first_move": 6.0,
        "displace_instance": 3.0,
        "leaves": 9.0,
        "finished": 12.0,
        "grasps_again": 15.0,
        "moves_again": 15.0,
    }


def test_events_that_never_happen_are_none() -> None:
    trace = _trace()
    trace.records = trace.records[:3]  # nobody ever displaces
    times = fig13.event_times(trace)
    assert times["leaves"] is None and times["grasps_again"] is None
    assert times["moves_again"] is None and times["finished"] is None


def test_difference_to_a_time_or_a_range() -> None:
    assert fig13.difference(None, (3.0, 3.0)) is None
    assert fig13.difference(9.0, (3.0, 3.0)) == 6.0
    assert fig13.difference(13.0, (12.0, 15.0)) == 0.0
    assert fig13.difference(6.0, (12.0, 15.0)) == -6.0
    assert fig13.difference(21.0, (12.0, 15.0)) == 6.0


def test_status_names() -> None:
    assert [
        fig13.status_name(s) for s in ("move", "stop_unsearched", "stop_waiting", "stop_displacing")
    ] == ["move", "stop1", "stop2", "stop_displacing"]


def test_section_and_figure() -> None:
    trace = _trace()
    pairs = fig13.side_by_side(PAPER, trace)
    page = fig13.render_section(pairs, fig13.event_times(trace), trace.robot_ids())
    assert page.startswith(fig13.BEGIN) and page.endswith(fig13.END)
    lines = page.splitlines()
    row3 = next(line for line in lines if line.startswith("| 3 |"))
    assert "**1 + 0**" in row3 and "| 4 + 0 |" in row3  # ours bold where S differs
    row9 = next(line for line in lines if line.startswith("| 9 |"))
    assert "**1**" in row9 and "**stop2**" in row9 and "**D**" in row9
    assert "| S required within 2 of Fig. 13's first S column | 67 % |" in page
    # Robot 2 leaves at 9 s, 15 s before the paper's 24 s: beyond 6 s, so in bold.
    assert "| Robot 2 leaves to displace | 24 s |" in page and "**-15 s**" in page
    png = fig13.plot(pairs)
    assert png.startswith(b"\x89PNG") and len(png) > 10_000
