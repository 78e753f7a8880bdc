"""Trace format 8's additions: each considered weight's `terms` (the summands of w_ij,
eq. (1)) and each known obstacle's `truth_id` (the scenario's name of what it is), written
by a full trace, dropped (terms) by a light one, absent from older traces."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from shapely.geometry import box

from cotransport import naming
from cotransport.record import CycleRecord, parse_record
from cotransport.scenario import load_scenario
from cotransport.simulation import Simulation
from cotransport.trace import TRACE_FORMAT, Trace, TraceWriter
from cotransport.trace_light import LIGHT_FORMAT

DATA = Path(__file__).parent / "data"
CYCLES = 22  # sim1: both boxes found (about 36 s) and one being displaced


@pytest.fixture(scope="module")
def sim1() -> tuple[Simulation, list[CycleRecord]]:
    sim = Simulation(load_scenario("sim1"), keep_records=True)
    for _ in range(CYCLES):
        sim.step()
    return sim, list(sim.records)


def test_the_terms_add_up_to_each_weight(sim1: tuple[Simulation, list[CycleRecord]]) -> None:
    sim, records = sim1
    C1, alpha_occ = sim.params["C1"], sim.params["alpha_occluded"]
    seen_alpha: set[float] = set()
    for rec in records:
        assert rec.weights is not None and rec.terms is not None
        assert {i: set(row) for i, row in rec.terms.items()} == \
            {i: set(row) for i, row in rec.weights.items()}
        insts = {i.id: i for i in rec.instances}
        poses = {r.id: r.pose for r in rec.robots}
        for iid, row in rec.terms.items():
            assert len({t["config_task"] for t in row.values()}) == 1  # the instance's part
            for rid, t in row.items():
                assert set(t) == {"config_task", "config_rob"}
                assert t["config_task"] + t["config_rob"] == pytest.approx(
                    rec.weights[iid][rid], abs=1e-9)
                # config_rob = -C1 alpha d, d from the recorded pose to the target
                d = math.dist(poses[rid][:2], insts[iid].target)
                if d > 0.05:
                    alpha = -t["config_rob"] / (C1 * d)
                    near = min((1.0, alpha_occ), key=lambda a: abs(a - alpha))
                    assert t["config_rob"] == pytest.approx(-C1 * near * d, abs=2e-3)
                    seen_alpha.add(near)
    assert seen_alpha == {1.0, alpha_occ}  # sim1 has occluded pairs and clear ones


def test_known_obstacles_carry_the_scenarios_ids(
        sim1: tuple[Simulation, list[CycleRecord]]) -> None:
    _, records = sim1
    last = records[-1]
    assert last.truth is not None
    true_ids = {o.id for o in last.truth.obstacles}
    known = [o for o in last.known_obstacles if o.robot is None]
    assert len(known) == 2 and {o.truth_id for o in known} == true_ids  # the two boxes
    for o in known:  # the known polygon overlaps the true one it names
        poly = naming._polygon(o.polygon)
        true = next(t for t in last.truth.obstacles if t.id == o.truth_id)
        assert poly is not None and poly.intersects(naming._polygon(true.polygon))
    line = last.to_dict()
    assert all("truth_id" in o for o in line["known_obstacles"])
    assert parse_record(line).to_dict() == line  # the record reads back as written


def test_full_light_and_old_traces(sim1: tuple[Simulation, list[CycleRecord]],
                                   tmp_path: Path) -> None:
    sim, records = sim1
    header = sim.header
    for detail in ("full", "light"):
        path = tmp_path / f"{detail}.jsonl"
        w = TraceWriter(path, detail=detail)
        w.header(header)
        for rec in records:
            w.record(rec)
        w.close()
        back = Trace.load(path)
        assert back.header["format"] == (TRACE_FORMAT if detail == "full" else LIGHT_FORMAT)
        for a, b in zip(records, back.records, strict=True):
            if detail == "full":
                assert b.terms == a.terms
            else:
                assert b.terms is None and b.weights is None  # light: no per-pair detail
            assert [o.truth_id for o in b.known_obstacles] == \
                [o.truth_id for o in a.known_obstacles]
    assert (TRACE_FORMAT, LIGHT_FORMAT) == (8, 9)
    # Older traces read as they are: no terms, no truth_id.
    for name in ("sim1-format4.jsonl.gz", "sim1-format5-light.jsonl.gz"):
        old = Trace.load(DATA / name)
        assert old.records and all(r.terms is None for r in old.records)
        assert all(o.truth_id is None for r in old.records for o in r.known_obstacles)


def test_terms_are_checked_when_read(sim1: tuple[Simulation, list[CycleRecord]]) -> None:
    line = sim1[1][3].to_dict()
    iid = next(iter(line["terms"]))
    rid = next(iter(line["terms"][iid]))
    line["terms"][iid][rid]["config_rob"] = "far"
    with pytest.raises(ValueError, match=f"`terms.{iid}.{rid}.config_rob` is not a number"):
        parse_record(line)


def test_the_table_and_the_labels_name_the_scenarios_obstacles(
        sim1: tuple[Simulation, list[CycleRecord]]) -> None:
    sim, records = sim1
    trace = Trace.from_records(sim.header, records)
    events = " ".join(row["events"] for row in trace.table())
    names = {o.id: o.truth_id for o in records[-1].known_obstacles if o.truth_id}
    for kid, tid in names.items():
        assert f"{kid} [{tid}]" in events
    from cotransport.viz import layout

    labels = layout.obstacle_names(trace)[-1]
    assert {labels[kid].split(" (")[0] for kid in names} == set(names.values())
    assert all(f"({kid}" in labels[kid] for kid in names)


def test_match_and_text_rules() -> None:
    truth = {"A": box(0, 0, 1, 1), "B": box(2, 0, 3, 1), "C": box(0, 5, 1, 6)}
    known = [box(0.5, 0, 2.2, 1),  # overlaps A most
             box(3.2, 0, 3.4, 1),  # overlaps none: B is 0.2 m away
             box(10, 10, 11, 11),  # nothing within NEAR_M
             None]
    assert naming.match_ids(known, truth) == ["A", "B", None, None]
    assert naming.match_ids(known, {}) == [None] * 4
    names = {"ob1": "A", "ob12": "L", "ob3": "ob3"}
    assert naming.in_text("r3, displacing ob1 (d-ob1); ob12 seen; ob3", names) == \
        "r3, displacing ob1 [A] (d-ob1); ob12 [L] seen; ob3"
    assert naming.in_text("north:d-ob12 done", names) == "north:d-ob12 [L] done"
    assert naming.in_text("rob1 lob1 ob1x", names) == "rob1 lob1 ob1x"  # whole ids only
    assert naming.label("ob4", "L") == "L (ob4)" and naming.label("ob4", None) == "ob4"
