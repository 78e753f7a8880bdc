"""A trace as DataFrames (`Trace.frame`, `Trace.objects_frame`) and a run's metrics per
team and per robot (`cotransport.metrics`): what the sweep's results and robots tables
hold, checked on real runs (sim1, tests/data/small.yaml) and on records made by hand."""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from cotransport import Simulation
from cotransport.metrics import RunMetrics, ideal_time, instance_key, robot_metrics, run_metrics
from cotransport.record import (
    CycleRecord,
    Motion,
    ObjectEntry,
    RobotEntry,
    SolverInfo,
    TrueObstacle,
    TrueRobot,
    Truth,
)
from cotransport.scenario import load_scenario
from cotransport.trace import Trace
from cotransport.trace_frame import OBJECT_COLUMNS, ROBOT_COLUMNS, MissingPandas

pd = pytest.importorskip("pandas")
DATA = Path(__file__).parent / "data"
SMALL = DATA / "small.yaml"


@pytest.fixture(scope="module")
def sim1() -> Any:
    return Simulation(load_scenario("sim1"), keep_records=True).run()


# --- Trace.frame, Trace.objects_frame --------------------------------------------------


def test_frame_has_one_row_per_robot_per_cycle(sim1: Any) -> None:
    trace = sim1.trace
    df = trace.frame()
    assert list(df.columns) == list(ROBOT_COLUMNS)
    assert len(df) == len(trace.records) * 4
    assert list(df.groupby("cycle").size().unique()) == [4]
    rec = trace.records[20]
    rows = df[df["cycle"] == rec.cycle].set_index("robot")
    lookup = trace.instance_tasks()
    for r in rec.robots:
        row = rows.loc[r.id]
        assert (row["x"], row["y"], row["theta"]) == tuple(r.pose)
        assert row["act"] == r.act and row["act_task"] == r.task
        if r.sense is None:  # pandas' missing value
            assert pd.isna(row["sense"]) and pd.isna(row["sense_task"])
        else:
            assert (row["sense"], row["sense_task"]) == (r.sense, lookup[r.sense])
        assert (None if pd.isna(row["grasping"]) else int(row["grasping"])) == r.grasping
        assert bool(row["heard"]) is True and bool(row["free"]) == r.free
    true = {r.id: r.pose for r in rec.truth.robots}
    assert all(rows.loc[rid, "true_x"] == p[0] for rid, p in true.items())
    # Everyone holds the object at the end of sim1 (Sec. V-B): grasp positions 0-3.
    last = df[df["cycle"] == trace.records[-2].cycle]
    assert sorted(last["grasping"].astype(int)) == [0, 1, 2, 3]
    assert set(last["holding"]) == {"o1"}


def test_distance_so_far_grows_and_ends_at_the_robots_metric(sim1: Any) -> None:
    df = sim1.trace.frame()
    for _, rows in df.groupby("robot"):
        assert rows["distance_m"].iloc[0] == 0
        assert (rows["distance_m"].diff().dropna() >= 0).all()
    last = df.groupby("robot")["distance_m"].last()
    per_robot = {r["robot"]: r for r in sim1.summary["per_robot"]}
    assert set(per_robot) == set(last.index)
    for rid, d in last.items():
        assert d == pytest.approx(per_robot[rid]["distance_m"], abs=1e-3)
        assert d > 5.0  # the object went 8 m; its holders went with it
    # From the true poses: the straight lines between cycle starts.
    r1 = df[df["robot"] == "r1"]
    steps = (r1["true_x"].diff() ** 2 + r1["true_y"].diff() ** 2) ** 0.5
    assert r1["distance_m"].iloc[-1] == pytest.approx(steps.sum(), abs=1e-3)
    assert sim1.summary["metrics"]["robot_distance_m"] == pytest.approx(last.sum(), abs=1e-3)


def test_objects_frame_has_one_row_per_object_per_cycle(sim1: Any) -> None:
    trace = sim1.trace
    df = trace.objects_frame()
    assert list(df.columns) == list(OBJECT_COLUMNS)
    assert len(df) == len(trace.records) and set(df["object"]) == {"o1"}
    assert list(df["status"]) == [r.objects[0].status for r in trace.records]
    for k in (0, 30, len(trace.records) - 1):
        assert df["goal_distance_m"].iloc[k] == pytest.approx(trace.goal_distance(k))
        assert df["n_holders"].iloc[k] == len(trace.records[k].objects[0].holders)
        assert list(df["holders"].iloc[k]) == trace.records[k].objects[0].holders
    assert df["status"].iloc[-1] == "reached"
    assert df["reached_t"].iloc[-1] == sim1.summary["time_s"]
    assert df["reached_t"].iloc[:-1].isna().all()
    assert df["true_goal_distance_m"].iloc[-1] < 0.15 < df["true_goal_distance_m"].iloc[0]


def test_a_light_trace_gives_the_full_traces_frames(tmp_path: Path) -> None:
    scenario = dataclasses.replace(load_scenario(SMALL), duration=60)
    traces = {}
    for detail in ("full", "light"):
        path = tmp_path / f"{detail}.jsonl.gz"
        Simulation(scenario, trace_path=path, trace_detail=detail).run()
        traces[detail] = Trace.load(path)
    assert traces["light"].detail == "light"
    pd.testing.assert_frame_equal(traces["full"].frame(), traces["light"].frame())
    pd.testing.assert_frame_equal(traces["full"].objects_frame(),
                                  traces["light"].objects_frame())


def test_older_formats_give_frames(sim1: Any) -> None:
    for name in ("sim1-format4.jsonl.gz", "sim1-format5-light.jsonl.gz"):
        trace = Trace.load(DATA / name)
        df = trace.frame()
        assert len(df) == sum(len(r.robots) for r in trace.records)
        assert len(trace.objects_frame()) == len(trace.records)
        assert df["act_task"].notna().any() and (df["distance_m"] >= 0).all()


def test_without_pandas_the_error_says_what_to_install(sim1: Any, monkeypatch: Any) -> None:
    monkeypatch.setitem(sys.modules, "pandas", None)  # `import pandas` fails
    for method in (sim1.trace.frame, sim1.trace.objects_frame):
        with pytest.raises(MissingPandas) as info:
            method()
        message = str(info.value)
        assert "\n" not in message and "pip install pandas" in message


def test_importing_cotransport_does_not_import_pandas() -> None:
    code = ("import sys, cotransport, cotransport.trace, cotransport.metrics, "
            "cotransport.trace_frame; print('pandas' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"


# --- the run's metrics -----------------------------------------------------------------


def test_share_idle_is_in_every_row_sim1_included(sim1: Any) -> None:
    # sim1's robots are never idle: the key used to be missing, so the sweep's table,
    # joining rows of scenarios that have it, showed NaN in every sim1 row.
    metrics = sim1.summary["metrics"]
    assert metrics["share_idle"] == 0.0
    assert {"share_search", "share_displace", "share_handle"} <= set(metrics)
    assert not [k for k in metrics if k.startswith("share_r")]  # per robot: per_robot
    assert all(r["share_idle"] == 0.0 for r in sim1.summary["per_robot"])
    # A task of the scenario that never generated an instance still has its column.
    assert run_metrics(sim1.trace.records[:2], tasks=["search", "ghost"])["share_ghost"] == 0


def _rec(cycle: int, robots: list[RobotEntry], *, truth: Truth | None = None,
         relaxed: list[str] | None = None, solver: str = "optimal") -> CycleRecord:
    return CycleRecord(cycle=cycle, t=3.0 * cycle,
                       objects=[ObjectEntry("o1", [0.0, 0.0, 0.0], "move")],
                       robots=robots, relaxed=relaxed or [], solver=SolverInfo(solver),
                       truth=truth)


def test_idle_share_counts_cycles_with_neither_instance() -> None:
    recs = [_rec(k, [RobotEntry("r1", [0.0, 0.0, 0.0], True,
                                act=f"h{k}-g0" if k < 3 else None,
                                task="handle" if k < 3 else None),
                     RobotEntry("r2", [0.0, 0.0, 0.0], True)]) for k in range(4)]
    m = run_metrics(recs)
    assert m["share_handle"] == pytest.approx((3 / 4 + 0) / 2)
    assert m["share_idle"] == pytest.approx((1 / 4 + 1) / 2)
    rows = {r["robot"]: r for r in robot_metrics(recs)}
    assert rows["r1"]["share_idle"] == 0.25 and rows["r2"]["share_idle"] == 1.0


def test_instance_key_drops_the_cycle() -> None:
    assert instance_key("h12-g0", 12) == "h-g0"
    assert instance_key("north:s12-3", 12) == "north:s-3"
    assert instance_key("l7-r3", 7) == "l-r3"
    assert instance_key("d-ob12", 12) == "d-ob12"  # bound across cycles: its own key
    assert instance_key("h12-g0", 1) == "h12-g0"


def test_reassignments_count_changes_of_the_acting_instance() -> None:
    acts = ["h0-g0", "h1-g0", "h2-g1", None, "h4-g1", "d-ob1", "d-ob1", "h7-g0"]
    recs = [_rec(k, [RobotEntry("r1", [0.0, 0.0, 0.0], a is None, act=a)])
            for k, a in enumerate(acts)]
    # g0 -> g1, g1 -> d-ob1, d-ob1 -> g0: a cycle without one is no change.
    assert robot_metrics(recs)[0]["reassignments"] == 3
    assert run_metrics(recs)["reassignments"] == 3


def test_relaxations_and_solver_fallbacks() -> None:
    recs = [_rec(0, [], relaxed=["search"]), _rec(1, []),
            _rec(2, [], relaxed=["search", "handle"], solver="fallback: time limit"),
            _rec(3, [], solver="fallback: infeasible")]
    m = run_metrics(recs)
    assert (m["relaxations"], m["solver_fallbacks"]) == (2, 2)
    assert math.isnan(m["contacts"])  # no ground truth: nothing to tell contacts from


def _truth(poses: dict[str, list[list[float]]], walls: Sequence[list[list[float]]] = ()
           ) -> Truth:
    ids = list(poses)
    return Truth(object_poses=[[0.0, 0.0, 0.0]],
                 robots=[TrueRobot(i, poses[i][0]) for i in ids],
                 obstacles=[TrueObstacle(f"w{k}", "wall", ring) for k, ring in
                            enumerate(walls)],
                 motion=Motion(dt=0.5, robots=[poses[i] for i in ids]))


def test_contacts_are_counted_when_they_begin() -> None:
    apart, touch = 1.0, 0.405  # centre to centre; radius 0.2, so 0.4 + 1 cm touches
    xs = [apart, touch, touch, apart, touch]  # r2's x, r1 at 0: touches twice
    track1 = [[0.0, 0.0, 0.0]] * len(xs)
    track2 = [[x, 0.0, 0.0] for x in xs]
    wall = [[2.0, -1.0], [3.0, -1.0], [3.0, 1.0], [2.0, 1.0]]
    track3 = [[1.7, 3.0, 0.0], [1.795, 0.0, 0.0], [1.9, 0.0, 0.0], [1.7, 3.0, 0.0],
              [2.5, 0.0, 0.0]]  # at the wall (5 mm off), inside it, away, inside
    truth = _truth({"r1": track1, "r2": track2, "r3": track3}, [wall])
    recs = [_rec(0, [RobotEntry(i, [0.0, 0.0, 0.0], True) for i in ("r1", "r2", "r3")],
                 truth=truth)]
    acc = RunMetrics(radius=0.2)
    for rec in recs:
        acc.add(rec)
    m = acc.result()
    assert (m["contacts"], m["wall_contacts"]) == (2, 2)
    rows = {r["robot"]: r for r in acc.robots()}
    assert (rows["r1"]["contacts"], rows["r2"]["contacts"], rows["r3"]["contacts"]) == (2, 2, 0)
    assert (rows["r1"]["wall_contacts"], rows["r3"]["wall_contacts"]) == (0, 2)
    # A contact lasting into the next record is the same contact.
    later = _truth({"r1": [[0.0, 0.0, 0.0]] * 2, "r2": [[touch, 0.0, 0.0]] * 2,
                    "r3": [[2.5, 0.0, 0.0]] * 2}, [wall])
    acc.add(_rec(1, recs[0].robots, truth=later))
    assert (acc.result()["contacts"], acc.result()["wall_contacts"]) == (2, 2)


def test_contacts_on_sim1_are_pairs_that_touched(sim1: Any) -> None:
    # r2 and r4 come within 0.40-0.41 m (two discs of 0.2 m) while displacing (Sec. V-B).
    m = sim1.summary["metrics"]
    assert m["contacts"] >= 1 and m["wall_contacts"] == 0
    rows = {r["robot"]: r for r in sim1.summary["per_robot"]}
    assert sum(r["contacts"] for r in rows.values()) == 2 * m["contacts"]


def test_time_over_ideal_from_a_generated_worlds_ideal_time() -> None:
    assert ideal_time({"generator": {"ideal_time_s": 36.5}}) == 36.5
    assert ideal_time({}) is None and ideal_time({"generator": {}}) is None
    scenario = load_scenario(SMALL)
    ideal = 20.0
    scenario = dataclasses.replace(scenario, extra={"generator": {"ideal_time_s": ideal}})
    result = Simulation(scenario).run()
    m = result.summary["metrics"]
    assert result.status == "reached" and m["ideal_time_s"] == ideal
    assert m["time_over_ideal"] == pytest.approx(result.summary["time_s"] / ideal, abs=1e-4)
    assert m["time_over_ideal"] > 1
    # A scenario that has no ideal time says so (None in summary.json, NaN in the table).
    plain = Simulation(dataclasses.replace(load_scenario(SMALL), duration=6)).run()
    assert plain.summary["metrics"]["ideal_time_s"] is None
    assert plain.summary["metrics"]["time_over_ideal"] is None


# --- the sweep's tables, from run rows (no cluster) ------------------------------------


def test_the_results_table_keeps_share_idle_for_sim1_and_robots_go_long(
        sim1: Any, tmp_path: Path) -> None:
    from cotransport.study import _save_row, _write_table, results_table, robots_table

    idle = Simulation(dataclasses.replace(load_scenario(SMALL), duration=6)).run()
    for run_id, result in (("a-sim1", sim1), ("b-small", idle)):
        row = {"run_id": run_id, "scenario": result.summary["scenario"],
               "status": result.status, **result.summary["metrics"],
               "per_robot": result.summary["per_robot"]}
        _save_row(tmp_path, row)
    _save_row(tmp_path, {"run_id": "c-error", "status": "error", "reason": "boom"})
    ids = ["a-sim1", "b-small", "c-error"]
    df = results_table(tmp_path, ids)
    assert list(df["run_id"]) == ids and "per_robot" not in df.columns
    by = df.set_index("scenario")
    assert by.loc["sim1", "share_idle"] == 0.0  # not NaN: sim1's robots are never idle
    assert not [c for c in df.columns if c.startswith("share_r")]
    robots = robots_table(tmp_path, ids)
    assert list(robots.columns[:2]) == ["run_id", "robot"]
    assert list(robots["run_id"]) == ["a-sim1"] * 4 + ["b-small"] * 2  # the error: none
    assert robots.columns[-1] == "share_idle"
    sim1_rows = robots[robots["run_id"] == "a-sim1"].set_index("robot")
    frame_last = sim1.trace.frame().groupby("robot")["distance_m"].last()
    assert np.allclose(sim1_rows.loc[frame_last.index, "distance_m"], frame_last, atol=1e-3)
    assert sim1_rows["reassignments"].sum() == by.loc["sim1", "reassignments"]
    _write_table(df, tmp_path)
    on_disk = pd.read_parquet(tmp_path / "robots.parquet")
    pd.testing.assert_frame_equal(on_disk, robots, check_dtype=False)
    assert len(pd.read_csv(tmp_path / "robots.csv")) == 6
