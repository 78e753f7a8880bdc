"""The trace reader, the Fig. 13 table and the progress display (no drawing here)."""

from __future__ import annotations

import csv
import gzip
import io
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from cotransport.progress import Progress, summary_lines
from cotransport.record import parse_record
from cotransport.trace import TRACE_NAME, TRACE_NAME_GZ, Trace, TraceError, TraceWriter, task_letter
from tests.helpers.tracegen import make_trace, write_trace


@pytest.fixture(scope="module")
def run() -> tuple[dict, list[dict], dict]:
    return make_trace()


def test_a_format_2_trace_reads_as_the_format_6_one(tmp_path: Path,
                                                    run: tuple[dict, list[dict], dict]) -> None:
    """One `object` (header, records, truth) is read as the one-element `objects`: the
    records and the end line as format 6 writes them, field for field and in order."""
    header, records, end = json.loads(json.dumps(run))
    old = Trace.load(write_trace(tmp_path / "old", format_2=True))
    assert old.header == {**header, "format": 2}
    assert [r.to_dict() for r in old.records] == records and old.end == end
    assert [list(r.to_dict()) for r in old.records] == [list(r) for r in records]
    assert old.records[-1].objects[0].reached_t == old.records[-1].t


def test_load_complete(tmp_path: Path, run: tuple[dict, list[dict], dict]) -> None:
    header, records, end = run
    trace = Trace.load(write_trace(tmp_path / "run"))
    assert trace.header == json.loads(json.dumps(header))
    assert len(trace.records) == len(records) == end["cycles"]
    assert trace.end == end and trace.complete
    assert trace.warnings == []
    assert Trace.load(tmp_path / "run").records == trace.records  # a run directory works too


def test_load_interrupted(tmp_path: Path, run: tuple[dict, list[dict], dict]) -> None:
    trace = Trace.load(write_trace(tmp_path / "run", end=False))
    assert trace.end is None and not trace.complete
    assert len(trace.records) == len(run[1])
    assert any("no end line" in w for w in trace.warnings)


def test_load_torn_last_line(tmp_path: Path, run: tuple[dict, list[dict], dict]) -> None:
    path = write_trace(tmp_path / "run", end=False, torn=True)
    assert not path.read_text().endswith("\n")
    trace = Trace.load(path)
    assert trace.end is None
    assert len(trace.records) == len(run[1]) - 1
    assert any("torn last line" in w for w in trace.warnings)
    assert [r.cycle for r in trace.records] == list(range(len(run[1]) - 1))


def test_corrupt_or_headless_traces_are_refused(tmp_path: Path) -> None:
    path = write_trace(tmp_path / "run")
    lines = path.read_text().splitlines()
    bad = tmp_path / "bad.jsonl"
    bad.write_text("\n".join([*lines[:3], lines[3][:40], *lines[4:]]) + "\n")
    with pytest.raises(TraceError, match=r"bad.jsonl:4: corrupt line"):
        Trace.load(bad)
    bad.write_text("\n".join(lines[1:]) + "\n")
    with pytest.raises(TraceError, match="no header"):
        Trace.load(bad)
    bad.write_text(lines[0][:50])
    with pytest.raises(TraceError, match="no header"):
        Trace.load(bad)
    with pytest.raises(TraceError, match="no such trace"):
        Trace.load(tmp_path / "missing.jsonl")


def test_writer_round_trip(tmp_path: Path, run: tuple[dict, list[dict], dict]) -> None:
    header, records, end = run
    writer = TraceWriter(tmp_path / "trace.jsonl")
    writer.header(header)
    for rec in records[:5]:
        writer.record(parse_record(rec))
    # Read while the run is still going: a valid trace without an end line.
    assert len(Trace.load(tmp_path).records) == 5
    writer.end(end)
    writer.close()
    trace = Trace.load(tmp_path / "trace.jsonl")
    assert trace.end == end and len(trace.records) == 5


def test_from_records_and_time_lookup(run: tuple[dict, list[dict], dict]) -> None:
    header, records, end = run
    trace = Trace.from_records(header, records, end)
    assert trace.path is None and len(trace) == len(records)
    ts = trace.times()
    assert ts == [3.0 * k for k in range(len(records))]
    assert trace.at(0.0) is trace.records[0]
    assert trace.at(0.0).to_dict() == records[0]  # the records given, read as records
    assert trace.at(48.0).t == 48.0
    assert trace.at(49.5).t == 48.0  # the record in force: the last one before
    assert trace.at(47.9999999).t == 48.0  # float noise in the stamps is tolerated
    assert trace.at(-5.0) is trace.records[0]
    assert trace.at(1e6) is trace.records[-1]
    assert trace.cycle_s == 3.0
    assert trace.goal == tuple(header["scenario"]["objects"][0]["goal"])
    assert trace.param("grid.cell") == 0.2
    with pytest.raises(LookupError):
        Trace.from_records(header, []).at(0.0)


def test_params_unwrap_config_style_values(run: tuple[dict, list[dict], dict]) -> None:
    header = dict(run[0], params={"grid.cell": {"value": 0.25, "unit": "m"}})
    assert Trace.from_records(header, []).param("grid.cell") == 0.25


def test_table_counts_match_instances(run: tuple[dict, list[dict], dict]) -> None:
    header, records, end = run
    trace = Trace.from_records(header, records, end)
    rows = trace.table()
    assert len(rows) == len(records)
    tasks = trace.task_names()
    assert tasks == ["search", "displace", "handle"]
    for row, rec in zip(rows, trace.records, strict=True):
        assert row["time"] == rec.t and row["cycle"] == rec.cycle
        assert sum(row[t] for t in tasks) == len(rec.instances)
        for t in tasks:
            mine = [i for i in rec.instances if i.task == t]
            assert row[t] == len(mine)
            assert row[f"{t}_required"] == sum(i.required for i in mine)
        assert row["status"] == rec.objects[0].status
        assert row["events"] == "; ".join(rec.events)


def test_table_roles_follow_fig13_legend(run: tuple[dict, list[dict], dict]) -> None:
    trace = Trace.from_records(*run)
    rows = {row["cycle"]: row for row in trace.table()}
    assert rows[0]["role_r1"] == "S+H"  # searching while holding
    assert rows[3]["role_r1"] == "H"  # no search instance that cycle
    assert rows[8]["role_r2"] == "D"  # a sensing+acting instance: one letter
    assert rows[14]["role_r2"] == "S+h"  # handling assigned, apart from the object
    assert rows[17]["role_r2"] == "S+H"  # grasped again
    assert rows[max(rows)]["role_r1"] == "-"  # reached: nothing to do
    assert task_letter("inspect") == "I"


def test_plugin_task_in_table() -> None:
    trace = Trace.from_records(*make_trace(extra_task="inspect"))
    assert trace.task_names()[-1] == "inspect"
    rows = trace.table()
    assert sum(r["inspect"] for r in rows) > 0
    assert "I (O)" in trace.table_markdown()


def test_write_table(tmp_path: Path, run: tuple[dict, list[dict], dict]) -> None:
    trace = Trace.from_records(*run)
    old = os.umask(0o022)
    try:
        paths = trace.write_table(tmp_path / "out")
    finally:
        os.umask(old)
    assert [p.name for p in paths] == ["tasks.csv", "tasks.md"]
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["tasks.csv", "tasks.md"]
    assert all(p.stat().st_mode & 0o777 == 0o644 for p in paths)  # the umask, not 0600
    with paths[0].open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == len(run[1])
    assert rows[8]["role_r2"] == "D" and rows[8]["displace_required"] == "1"
    md = paths[1].read_text()
    assert "| t [s] | S | S (O) | D | D (O) | H | H (O) | r1 | r2 | r3 | r4 |" in md
    assert md.count("\n| ") == len(run[1]) + 1
    assert "End: reached" in md


def test_table_of_interrupted_run_says_so(run: tuple[dict, list[dict], dict]) -> None:
    trace = Trace.from_records(run[0], run[1][:5], None)
    assert "no end line" in trace.table_markdown()


def test_light_imports() -> None:
    """The trace and progress modules (and the viz package itself) leave matplotlib alone."""
    code = ("import sys, cotransport, cotransport.trace, cotransport.progress, cotransport.viz\n"
            "bad = sorted(m for m in sys.modules if m.split('.')[0] == 'matplotlib')\n"
            "assert not bad, bad\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr


def test_progress_disabled_prints_nothing(run: tuple[dict, list[dict], dict]) -> None:
    buf = io.StringIO()
    with Progress(150.0, enabled=False, header=run[0], file=buf) as progress:
        for rec in run[1]:
            progress.update(parse_record(rec))
    assert buf.getvalue() == ""
    # The default follows isatty(): a StringIO is no terminal.
    assert not Progress(150.0, file=io.StringIO()).enabled


def test_progress_shows_time_cycle_status_goal(run: tuple[dict, list[dict], dict]) -> None:
    buf = io.StringIO()
    progress = Progress(150.0, enabled=True, header=run[0], file=buf)
    for rec in run[1][:10]:
        progress.update(parse_record(rec))
    progress.write("a warning")
    progress.close(final_time=30.0)
    progress.close()  # twice is fine
    text = buf.getvalue()
    assert "cycle 9" in text and "stop_displacing" in text and "goal 3.9" in text
    assert "/150 s" in text and "a warning" in text


def test_summary_lines(tmp_path: Path) -> None:
    (tmp_path / "trace.jsonl").write_text("")
    (tmp_path / "summary.json").write_text("{}")
    summary = {"scenario": "sim1", "seed": 1, "status": "reached",
               "reason": "the object is within 0.15 m of the goal", "time_s": 123.0,
               "cycles": 41, "object_path_m": 5.2, "robots": ["r1", "r2", "r3", "r4"],
               "planning_time_s": {"median": 0.0123, "max": 0.0456}, "version": "0.1.0"}
    lines = summary_lines(summary, tmp_path)
    text = "\n".join(lines)
    assert lines[0].startswith("sim1 (seed 1, 4 robots): reached")
    assert "simulated 123.0 s in 41 cycles" in text and "5.20 m" in text
    assert "median 0.0123 s, max 0.0456 s" in text
    assert f"outputs in {tmp_path}: summary.json, trace.jsonl" in text
    assert summary_lines({"status": "interrupted"}, None)[0].startswith("? (seed ?): interrupted")


def test_format_1_traces_are_read_as_format_2(tmp_path: Path,
                                              run: tuple[dict, list[dict], dict]) -> None:
    """0.1.0 wrote the wall-clock fields at top level; `Trace.load` moves them under "wall"."""
    header, records, end = (json.loads(json.dumps(x)) for x in run)
    old_header = {k: v for k, v in header.items() if k not in ("format", "wall")}
    old_header["started"] = header["wall"]["started"]
    lines = [{"header": old_header}]
    for rec in records:
        old = {k: v for k, v in rec.items() if k != "wall"}
        old["solver"] = {**rec["solver"], "time_s": rec["wall"]["solver_time_s"]}
        old["planning_time_s"] = rec["wall"]["planning_time_s"]
        lines.append(old)
    lines.append({"end": end})
    path = tmp_path / "trace.jsonl"
    path.write_text("".join(json.dumps(x) + "\n" for x in lines))
    trace = Trace.load(path)
    assert trace.header == {**header, "format": 2}
    assert [r.to_dict() for r in trace.records] == records and trace.end == end
    # A newer format than this reader knows is refused, not misread.
    path.write_text(json.dumps({"header": {**header, "format": 99}}) + "\n")
    with pytest.raises(TraceError, match="trace format 99"):
        Trace.load(path)


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ('{"header": 5}\n', "no header"),
        ('{"header": {}}\n{"cycle": 0}\n', r"trace.jsonl:2: not a cycle record \(`t` is missing"),
        ('{"header": {}}\n{"cycle": 0, "t": 0, "object": {}}\n{"end": {}}\n',
         r"`objects\[0\]\.pose` is missing"),
        ('{"header": {}}\n{"cycle": 0, "t": 0, "objects": [{}]}\n{"end": {}}\n',
         r"`objects\[0\]\.pose` is missing"),
        ('{"header": {}}\n{"cycle": 0, "t": 0, "objects": [{"name": "o1", "pose": [0, 0], '
         '"status": "move"}]}\n', r"`objects\[0\]\.pose` has 2 items, fewer than 3"),
        ('{"header": {}}\n{"cycle": "a", "t": 0}\n', "`cycle` is not an integer"),
        ('{"header": {}}\n{"cycle": true, "t": 0}\n', "`cycle` is not an integer"),
        ('{"header": {}}\n{"cycle": 0, "t": 0, "objects": [{"name": "o1", "pose": [0, 0, 0], '
         '"status": "move"}], "robots": {}}\n', "`robots` is not a list"),
    ],
)
def test_foreign_lines_are_refused(tmp_path: Path, text: str, fragment: str) -> None:
    path = tmp_path / "trace.jsonl"
    path.write_text(text)
    with pytest.raises(TraceError, match=fragment):
        Trace.load(path)


# --- compressed traces (trace.jsonl.gz) ---------------------------------------------------


def _write(path: Path, header: dict, records: list[dict], end: dict | None) -> Path:
    writer = TraceWriter(path)
    writer.header(header)
    for rec in records:
        writer.record(parse_record(rec))
    if end is not None:
        writer.end(end)
    writer.close()
    return path


def test_compressed_round_trip(tmp_path: Path, run: tuple[dict, list[dict], dict]) -> None:
    records = run[1]
    (tmp_path / "a").mkdir()
    plain = Trace.load(_write(tmp_path / "a" / TRACE_NAME, *run))
    gz_dir = tmp_path / "b"
    gz_dir.mkdir()
    path = _write(gz_dir / TRACE_NAME_GZ, *run)
    assert path.read_bytes()[:2] == b"\x1f\x8b"
    assert gzip.decompress(path.read_bytes()).decode().count("\n") == len(records) + 2
    for source in (path, gz_dir):  # the file, or the run directory holding it
        trace = Trace.load(source)
        assert trace.warnings == [] and trace.complete
        assert (trace.header, trace.records, trace.end) == \
            (plain.header, plain.records, plain.end)
    # Told by content, whatever the name; one seed, one file (no name, no time inside).
    (tmp_path / "renamed.jsonl").write_bytes(path.read_bytes())
    assert Trace.load(tmp_path / "renamed.jsonl").records == plain.records
    assert _write(tmp_path / "again.jsonl.gz", *run).read_bytes() == path.read_bytes()
    assert len(path.read_bytes()) < len((tmp_path / "a" / "trace.jsonl").read_bytes()) / 4


def test_a_compressed_trace_is_readable_while_it_is_written(
        tmp_path: Path, run: tuple[dict, list[dict], dict]) -> None:
    header, records, end = run
    path = tmp_path / "trace.jsonl.gz"
    writer = TraceWriter(path)
    writer.header(header)
    for rec in records[:5]:
        writer.record(parse_record(rec))
    # Every line is flushed: a reader (or a crash now) sees five whole records, and is
    # told that the stream has no end yet.
    trace = Trace.load(path)
    assert len(trace.records) == 5 and trace.end is None
    assert any("compressed stream ends early" in w for w in trace.warnings)
    assert any("no end line" in w for w in trace.warnings)
    writer.end(end)
    writer.close()
    assert Trace.load(path).warnings == []


def test_a_truncated_compressed_trace_is_torn_not_a_traceback(
        tmp_path: Path, run: tuple[dict, list[dict], dict]) -> None:
    _, records, end = run
    data = _write(tmp_path / "whole.jsonl.gz", *run).read_bytes()
    cut = tmp_path / "cut.jsonl.gz"
    seen = set()
    for size in range(len(data) // 3, len(data) - 1, max(1, len(data) // 40)):
        cut.write_bytes(data[:size])
        trace = Trace.load(cut)
        assert any("compressed stream ends early" in w for w in trace.warnings), size
        assert trace.end is None or size > len(data) - 9  # only the trailer may be missing
        assert [r.to_dict() for r in trace.records] == records[:len(trace.records)]
        seen.add(len(trace.records))
    assert len(seen) > 5  # the cuts fell in many different records
    cut.write_bytes(data[:-4])  # the trailer's last bytes: every line, yet torn
    trace = Trace.load(cut)
    assert trace.end == end and any("ends early" in w for w in trace.warnings)
    # Cut inside the header: nothing to read, one line.
    cut.write_bytes(data[:12])
    with pytest.raises(TraceError, match="no header"):
        Trace.load(cut)
    # Corrupt (not cut) compressed data is refused, one line.
    bad = bytearray(data)
    bad[len(bad) // 2: len(bad) // 2 + 64] = bytes(64)
    cut.write_bytes(bytes(bad))
    with pytest.raises(TraceError, match="corrupt compressed data"):
        Trace.load(cut)


def test_a_run_directory_with_both_traces_is_ambiguous(
        tmp_path: Path, run: tuple[dict, list[dict], dict]) -> None:
    _write(tmp_path / TRACE_NAME, *run)
    _write(tmp_path / TRACE_NAME_GZ, *run)
    with pytest.raises(TraceError, match="holds both"):
        Trace.load(tmp_path)
    assert Trace.load(tmp_path / TRACE_NAME_GZ).complete
