"""Light traces (format 7, `cotransport.trace_light`): what they keep reads back exactly."""

from __future__ import annotations

import gzip
import json
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cotransport import Simulation
from cotransport.study import Run, run_one
from cotransport.trace import TRACE_FORMAT, Trace, TraceError
from cotransport.trace_light import (
    LIGHT_FORMAT,
    apply_delta,
    check_detail,
    list_delta,
    reduce_record,
)
from cotransport.worldgen import generate_world

CYCLES = 8


def _run(path: Path, detail: str) -> Any:
    """Eight cycles of a 16-robot warehouse (four objects, racks, boxes), records kept."""
    scenario = generate_world(1, family="warehouse", robots=16, objects=4).scenario()
    sim = Simulation(scenario, trace_path=path, keep_records=True, trace_detail=detail)
    for _ in range(CYCLES):
        sim.step()
    return sim.finish("stopped", "test: eight cycles")


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    tmp = tmp_path_factory.mktemp("light")
    return {name: (_run(tmp / name, detail), tmp / name)
            for name, detail in (("full.jsonl", "full"), ("light.jsonl", "light"),
                                 ("light.jsonl.gz", "light"))}


@pytest.mark.parametrize("name", ["light.jsonl", "light.jsonl.gz"])
def test_a_light_trace_reads_back_what_it_keeps(runs: dict[str, Any], name: str) -> None:
    result, path = runs[name]
    trace = Trace.load(path)
    assert trace.header["format"] == LIGHT_FORMAT and trace.detail == "light"
    assert trace.warnings == [] and trace.complete
    full = [json.loads(json.dumps(reduce_record(r))) for r in result.trace.records]
    assert len(trace.records) == len(full) == CYCLES
    for mine, theirs in zip(trace.records, full, strict=True):
        assert mine.to_dict() == theirs
    # Dropped, as docs/trace.md says; and the lists restored from their changes.
    rec = trace.records[-1]
    assert rec.weights is None and "gray_cells" not in rec.task_fields
    assert rec.task_field("gray_cell_count") is not None
    assert rec.truth is not None and rec.truth.motion is None and rec.truth.obstacles
    assert all(r.sensor is None or r.sensor.visible is None for r in rec.robots)
    assert rec.known_obstacles == result.trace.records[-1].known_obstacles


def test_the_light_lists_are_written_as_changes(runs: dict[str, Any]) -> None:
    """The test above could pass with no change ever written: here they are, and the
    light trace is much smaller than the full one of the same run."""
    _, path = runs["light.jsonl"]
    lines = [json.loads(line) for line in path.read_text().splitlines()[1:-1]]
    assert "known_obstacles_delta" in lines[-1] and "known_obstacles" not in lines[-1]
    assert sum("obstacles_delta" in rec["truth"] for rec in lines) >= CYCLES - 1
    full = runs["full.jsonl"][1].stat().st_size
    assert path.stat().st_size < full / 2


def test_the_same_run_gives_the_same_table_and_the_same_record(
        runs: dict[str, Any]) -> None:
    full, light = Trace.load(runs["full.jsonl"][1]), Trace.load(runs["light.jsonl"][1])
    assert light.table() == full.table()
    assert light.task_names() == full.task_names()
    for a, b in zip(full.records, light.records, strict=True):  # the detail is not a run
        assert a.robots[0].pose == b.robots[0].pose
        assert a.objective == b.objective


def test_a_light_change_without_its_list_is_refused(runs: dict[str, Any],
                                                   tmp_path: Path) -> None:
    lines = runs["light.jsonl"][1].read_text().splitlines()
    cut = tmp_path / "cut.jsonl"
    cut.write_text("\n".join([lines[0], *lines[2:]]) + "\n")  # the first record dropped
    with pytest.raises(TraceError, match=r"cut.jsonl:2: a light record that cannot be read"):
        Trace.load(cut)


def test_the_full_trace_is_as_before(runs: dict[str, Any]) -> None:
    """`detail="full"` writes format 6, each record whole (what the run returned)."""
    result, path = runs["full.jsonl"]
    trace = Trace.load(path)
    assert trace.header["format"] == TRACE_FORMAT == 8 and trace.detail == "full"
    assert trace.records == result.trace.records
    assert [r.to_dict() for r in trace.records] == \
        json.loads(json.dumps([r.to_dict() for r in result.trace.records]))


def test_an_unknown_detail_is_refused() -> None:
    assert check_detail("light") == "light"
    with pytest.raises(ValueError, match="trace detail 'heavy': expected one of full, light"):
        check_detail("heavy")


def test_a_sweep_run_keeps_a_light_trace(tmp_path: Path) -> None:
    run = Run(run_id="light", scenario="generate:warehouse(objects=2;robots=8)", seed=1,
              assigner="paper", robots=None, params={}, duration=9.0)
    row = run_one(run, str(tmp_path), compress=True, detail="light")
    assert row["status"] == "timeout", row
    (path,) = tmp_path.glob("*.jsonl.gz")
    with gzip.open(path) as f:
        header = json.loads(f.readline())["header"]
    assert header["detail"] == "light" and Trace.load(path).detail == "light"


ENTRY = st.fixed_dictionaries({"id": st.integers(0, 12).map(lambda i: f"o{i}"),
                               "v": st.integers(0, 3)})


@settings(max_examples=300, deadline=None)
@given(prev=st.lists(ENTRY, max_size=10, unique_by=lambda e: e["id"]),
       cur=st.lists(ENTRY, max_size=10, unique_by=lambda e: e["id"]))
def test_a_change_gives_its_list_back_or_is_none(prev: list[dict[str, Any]],
                                                 cur: list[dict[str, Any]]) -> None:
    delta = list_delta(prev, cur)
    if delta is not None:
        assert apply_delta(prev, delta) == cur


@settings(max_examples=300, deadline=None)
@given(prev=st.lists(ENTRY, max_size=10, unique_by=lambda e: e["id"]), data=st.data())
def test_an_edit_in_place_is_a_change(prev: list[dict[str, Any]], data: st.DataObject) -> None:
    """Entries dropped, changed in place or added at the end: always a change, and only
    the entries changed are in it."""
    keep = data.draw(st.lists(st.booleans(), min_size=len(prev), max_size=len(prev)))
    bump = data.draw(st.lists(st.booleans(), min_size=len(prev), max_size=len(prev)))
    cur = [{**e, "v": e["v"] + 1} if b else e
           for e, k, b in zip(prev, keep, bump, strict=True) if k]
    cur += [{"id": f"new{i}", "v": 0} for i in range(data.draw(st.integers(0, 3)))]
    delta = list_delta(prev, cur)
    assert delta is not None and apply_delta(prev, delta) == cur
    assert len(delta["changed"]) == sum(k and b for k, b in zip(keep, bump, strict=True)) \
        + sum(e["id"].startswith("new") for e in cur)
    assert sorted(delta["gone"]) == sorted(e["id"] for e, k in zip(prev, keep, strict=True)
                                           if not k)


def test_a_light_record_is_the_full_one_less_what_docs_say(runs: dict[str, Any]) -> None:
    """Against the full records directly (not through `reduce_record`): only the listed
    parts are gone, and every instance a robot names or that is assigned is kept."""
    result, path = runs["light.jsonl"]
    full_records = json.loads(json.dumps([r.to_dict() for r in result.trace.records]))
    for full, record in zip(full_records, Trace.load(path).records, strict=True):
        light = record.to_dict()
        assert set(light) == (set(full) - {"weights", "terms", "gray_cells"}) \
            | {"gray_cell_count", "instance_counts"}
        for key in set(light) - {"robots", "instances", "truth", "gray_cell_count",
                                 "instance_counts"}:
            assert light[key] == full[key], key
        for a, b in zip(full["robots"], light["robots"], strict=True):
            if a["sensor"] is not None:
                a["sensor"].pop("visible")
            assert a == b
        assert light["truth"] == {k: v for k, v in full["truth"].items() if k != "motion"}
        assert light["gray_cell_count"] == len(full["gray_cells"])
        named = {r[k] for r in full["robots"] for k in ("sense", "act")} - {None}
        kept = [i for i in full["instances"] if i["id"] in named or i["assigned"]]
        assert light["instances"] == kept and len(kept) < len(full["instances"])
