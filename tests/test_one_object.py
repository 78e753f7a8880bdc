"""One object is the case N = 1 of several: `object:` and a one-element `objects:` make
the same run, a trace lists its objects whatever their number (format 6), and traces of
the formats before (4, and the light 5) still load, render and view."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from cotransport import Simulation
from cotransport.driver import Fleet
from cotransport.metrics import run_metrics
from cotransport.scenario import load_scenario, scenario_from_dict
from cotransport.trace import TRACE_FORMAT, Trace, without_wall_clock
from cotransport.trace_light import LIGHT_FORMAT
from cotransport.world.fleet import SimFleet

DATA = Path(__file__).resolve().parent / "data"
#: sim1 as a8ac692 wrote it (trace format 4): the header, cycles 0-2, the last cycle (the
#: object reached its goal) and the end line.
FORMAT_4 = DATA / "sim1-format4.jsonl.gz"
#: sim1's first four cycles as a light trace of a8ac692 (format 5), with its end line.
FORMAT_5_LIGHT = DATA / "sim1-format5-light.jsonl.gz"

SCENARIO: dict[str, Any] = {
    "name": "one", "seed": 2, "duration": 60.0, "world": {"size": [6.0, 4.0]},
    "robots": {"count": 3},
    "obstacles": [{"type": "box", "pose": [2.9, 2.5, 0.0]}],
}
OBJECT: dict[str, Any] = {"pose": [1.5, 2.0, 0.0], "goal": [4.5, 2.0]}
CYCLES = 12


def _run(tmp_path: Path, name: str, data: dict[str, Any]) -> Trace:
    sim = Simulation(scenario_from_dict(data, file=name), trace_path=tmp_path / f"{name}.jsonl")
    while not sim.done and sim.cycle < CYCLES:
        sim.step()
    sim.finish(None if sim.done else "stopped", "")
    return Trace.load(tmp_path / f"{name}.jsonl")


def _lines(trace: Trace) -> list[dict[str, Any]]:
    header = {k: v for k, v in trace.header.items() if k != "wall"}
    header["scenario"] = {k: v for k, v in header["scenario"].items() if k != "source"}
    return [without_wall_clock(x) for x in (header, *trace.records)] + [trace.end or {}]


@pytest.mark.parametrize("own", [{}, {"size": [1.0, 0.5]}], ids=["paper-size", "own-size"])
def test_object_and_one_element_objects_make_the_same_trace(tmp_path: Path,
                                                            own: dict[str, Any]) -> None:
    one = _run(tmp_path, "object", {**SCENARIO, "object": {**OBJECT, **own}})
    listed = _run(tmp_path, "objects", {**SCENARIO, "objects": [{**OBJECT, **own}]})
    assert _lines(one) == _lines(listed)
    assert one.header["format"] == TRACE_FORMAT == 8
    assert one.scenario["objects"] == [{"name": "o1", **OBJECT, **own}]
    assert "object" not in one.scenario
    # The object's own size is its (the parameter stays the paper's) and the truck's.
    size = own.get("size", [1.2, 0.6])
    assert one.objects()[0]["size"] == size and one.params["object.size"] == [1.2, 0.6]
    for rec in (r.to_dict() for r in one.records):  # the trace's lines
        assert "object" not in rec and [o["name"] for o in rec["objects"]] == ["o1"]
        assert all(i["object"] == "o1" for i in rec["instances"])
        assert all(r.get("holding") == ("o1" if r["grasping"] is not None else None)
                   for r in rec["robots"])
        assert len(rec["truth"]["object_poses"]) == 1
    assert one.end is not None and [o["name"] for o in one.end["objects"]] == ["o1"]


def test_a_format_4_trace_reads_as_format_6(tmp_path: Path) -> None:
    """The old single `object` becomes the one-element `objects`; the first cycles are
    those a run of today writes, field by field."""
    old = Trace.load(FORMAT_4)
    assert old.header["format"] == 4 and len(old.records) == 4
    assert "object" not in old.scenario
    assert old.scenario["objects"] == [{"name": "o1", "pose": [2.0, 4.0, 0.0],
                                        "goal": [10.0, 4.0]}]
    last = old.records[-1].objects[0]
    assert last.status == "reached" and last.reached_t == old.records[-1].t
    assert old.end is not None
    assert old.end["objects"] == [{"name": "o1", "status": "reached",
                                   "time_s": old.end["time_s"]}]
    assert all("object" not in r and "object_pose" not in r["truth"]
               and "object" not in r["truth"].get("motion", {})
               for r in (r.to_dict() for r in old.records))

    sim = Simulation(load_scenario("sim1"), keep_records=True)
    for _ in range(3):
        sim.step()
    new = [json.loads(json.dumps(without_wall_clock(r))) for r in sim.records]
    for rec in new:  # format 8's additions: the weights' terms, the obstacles' truth_id
        assert set(rec.pop("terms")) == set(rec["weights"])
        for ob in rec["known_obstacles"]:
            ob.pop("truth_id", None)
    assert [without_wall_clock(r) for r in old.records[:3]] == new


def test_old_traces_render_and_view(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    from cotransport import viz
    from cotransport.viz.viewer import view_html

    for path in (FORMAT_4, FORMAT_5_LIGHT):
        trace = Trace.load(path)
        table = trace.table()
        assert [row["status"] for row in table] == \
            [r.objects[0].status for r in trace.records]
        assert trace.goal == (10.0, 4.0) and trace.goal_distance(0) == pytest.approx(8.0)
        metrics = run_metrics(trace.records)
        assert metrics["cycles"] == len(trace.records)
        out = tmp_path / path.name.split(".")[0]
        written = viz.write_figures(trace, out)
        assert all(p.stat().st_size > 0 for p in written)
        page = view_html(trace)
        assert f'"format":{trace.header["format"]}' in page.replace(" ", "")
    light = Trace.load(FORMAT_5_LIGHT)
    assert light.detail == "light" and light.header["format"] == 5 < LIGHT_FORMAT


class _Bare(Fleet):
    """A fleet that tells nothing beyond its reports: no faults, no truth, no motion."""

    def __init__(self, inner: SimFleet) -> None:
        self.inner = inner
        self.drivers = inner.drivers  # type: ignore[assignment]

    def advance(self, duration: float) -> None:
        self.inner.advance(duration)


def test_a_fleet_without_the_optional_capabilities_runs() -> None:
    scenario = scenario_from_dict({**SCENARIO, "object": OBJECT}, file="bare")
    sim = Simulation(scenario, fleet=_Bare(SimFleet(scenario)), keep_records=True)
    for _ in range(3):
        sim.step()
    assert all(r.truth is None and r.faults == [] for r in sim.records)
    assert sim.summary()["object_path_m"] == 0.0
