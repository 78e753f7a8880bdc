"""Sweeps on Dask: rows and columns, resuming, failing runs, the CLI, the file.

Kept small: tests/data/small.yaml cut to a few cycles, and one local cluster shared by
the tests (two single-threaded worker processes, as `cotransport sweep` makes by default
on this machine's two cores).
"""

from __future__ import annotations

import json
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from cotransport.cli import main
from cotransport.errors import InputError
from cotransport.planner.assigners import Assigner, register_assigner
from cotransport.planner.assignment import Assignment
from cotransport.planner.instances import TaskInstance
from cotransport.study import SweepError, load_sweep, run_sweep, sweep, sweep_from_dict
from cotransport.trace import Trace

pytest.importorskip("dask.distributed")
SMALL = Path(__file__).parent / "data" / "small.yaml"


@pytest.fixture(scope="module")
def client() -> Iterator[Any]:
    from dask.distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=":0") as cluster, Client(cluster) as c:
        yield c


def spec(**extra: Any) -> dict[str, Any]:
    return {"name": "t", "scenarios": [str(SMALL)], "seeds": [1, 2], "duration": 12,
            **extra}


def test_a_small_sweep_gives_one_row_per_run_with_its_inputs_and_metrics(
        tmp_path: Path, client: Any) -> None:
    s = spec(assigner=["paper", "greedy"], params={"T_old": [45, 90]})
    df = sweep(s, tmp_path / "out", client=client)
    assert len(df) == 2 * 2 * 2 and df.attrs["ran"] == 8
    for col in ("scenario", "seed", "assigner", "param.search.T_old", "robots", "status",
                "reason", "completion_time_s", "object_path_m", "displacements",
                "cycles_stop_unsearched", "share_search", "share_handle", "share_displace",
                "share_idle", "robot_distance_m", "reassignments", "relaxations",
                "solver_fallbacks", "contacts", "wall_contacts", "ideal_time_s",
                "time_over_ideal", "planning_time_median_s", "planning_time_max_s",
                "solver_time_median_s", "solver_time_max_s", "wall_s"):
        assert col in df.columns, col
    # Per robot: long form beside it, not a column per robot.
    assert not [c for c in df.columns if c.startswith("share_r")]
    assert "per_robot" not in df.columns
    assert df["share_idle"].notna().all()
    assert sorted(set(zip(df["seed"], df["assigner"], df["param.search.T_old"],
                          strict=True))) == sorted(
        (seed, a, t) for seed in (1, 2) for a in ("greedy", "paper") for t in (45.0, 90.0))
    assert set(df["status"]) == {"timeout"} and (df["time_s"] == 12).all()
    assert (df["robots"] == 2).all() and (df["cycles"] == 4).all()
    import pandas as pd

    on_disk = pd.read_parquet(tmp_path / "out" / "results.parquet")
    assert list(on_disk.columns) == list(df.columns) and len(on_disk) == 8
    assert len(pd.read_csv(tmp_path / "out" / "results.csv")) == 8
    robots = pd.read_parquet(tmp_path / "out" / "robots.parquet")
    assert len(robots) == 8 * 2 and len(pd.read_csv(tmp_path / "out" / "robots.csv")) == 16
    assert list(robots.columns[:2]) == ["run_id", "robot"]
    for col in ("distance_m", "reassignments", "contacts", "wall_contacts", "cycles_unheard",
                "share_search", "share_handle", "share_displace", "share_idle"):
        assert col in robots.columns, col
    assert set(robots["run_id"]) == set(df["run_id"]) and set(robots["robot"]) == {"r1", "r2"}
    # The team's figures are the robots' (their sum, their mean).
    team = robots.groupby("run_id").agg(d=("distance_m", "sum"), r=("reassignments", "sum"),
                                        s=("share_search", "mean"))
    joined = df.set_index("run_id").join(team)
    assert np.allclose(joined["robot_distance_m"], joined["d"], atol=1e-3)
    assert (joined["reassignments"] == joined["r"]).all()
    assert np.allclose(joined["share_search"], joined["s"], atol=1e-3)


def test_per_robot_returns_the_robots_table_beside_the_runs(client: Any) -> None:
    runs, robots = sweep(spec(seeds=[1]), client=client, per_robot=True)
    assert len(runs) == 1 and list(robots["robot"]) == ["r1", "r2"]
    assert (robots["run_id"] == runs["run_id"].iloc[0]).all()
    assert (robots["distance_m"] >= 0).all() and (robots["share_handle"] == 1).all()


def test_a_resumed_sweep_runs_nothing_twice(tmp_path: Path, client: Any) -> None:
    out = tmp_path / "out"
    s = spec(assigner=["paper", "hungarian"])
    first = sweep(s, out, client=client)
    stamps = {p.name: p.stat().st_mtime_ns for p in (out / "runs").iterdir()}
    again = sweep(s, out, client=client)
    assert (first.attrs["ran"], again.attrs["ran"], again.attrs["skipped"]) == (4, 0, 4)
    assert {p.name: p.stat().st_mtime_ns for p in (out / "runs").iterdir()} == stamps
    # One run lost (a sweep stopped midway): only that one runs; a grown grid: only the new.
    lost = sorted(stamps)[0]
    (out / "runs" / lost).unlink()
    assert sweep(s, out, client=client).attrs["ran"] == 1
    grown = sweep(spec(assigner=["paper", "hungarian", "auction"]), out, client=client)
    assert (grown.attrs["ran"], len(grown)) == (2, 6)
    assert {p.name for p in (out / "runs").iterdir()} >= set(stamps)
    # A row cut off mid-write (its hidden temporary name) is neither a finished run nor
    # a row of the table.
    (out / "runs" / f".{lost[:-5]}.123.ab.tmp.json").write_text('{"run_id": ', encoding="utf-8")
    assert len(sweep(s, out, client=client)) == 4


@register_assigner
class Broken(Assigner):
    """Fails on the second cycle: a bug in an assigner under study."""

    name = "broken_for_tests"

    def assign(self, instances: Sequence[TaskInstance], robot_ids: Sequence[str],
               weights: np.ndarray, n_min: Mapping[str, int], *, time_limit: float = 1.0,
               priorities: Mapping[str, int] | None = None) -> Assignment:
        self.calls = getattr(self, "calls", 0) + 1
        if self.calls == 2:
            raise RuntimeError("the assigner under study has a bug")
        return Assignment({}, {}, {}, 0.0, tuple(n_min), "broken", 0.0)


def test_a_failing_run_becomes_a_row_with_its_error(tmp_path: Path) -> None:
    # The plugin lives in this process: a cluster of threads here runs it.
    from dask.distributed import Client, LocalCluster

    s = spec(assigner=["paper", "broken_for_tests"], seeds=[1])
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                      dashboard_address=":0") as cluster, Client(cluster) as c:
        df = sweep(s, tmp_path / "out", client=c)
        again = sweep(s, tmp_path / "out", client=c)
    by = df.set_index("assigner")
    assert by.loc["paper", "status"] == "timeout" and by.loc["paper", "error"] == ""
    assert by.loc["broken_for_tests", "status"] == "error"
    assert by.loc["broken_for_tests", "reason"] == \
        "RuntimeError: the assigner under study has a bug"
    assert "Traceback" in by.loc["broken_for_tests", "error"]
    # A failed run is finished: resuming does not retry it.
    assert again.attrs["ran"] == 0 and list(again["status"]) == list(df["status"])
    rows = [json.loads(p.read_text()) for p in (tmp_path / "out" / "runs").glob("*.json")]
    assert sorted(r["status"] for r in rows) == ["error", "timeout"]


def test_the_sweep_command_writes_the_table_and_the_picture(tmp_path: Path, capsys: Any,
                                                           monkeypatch: Any) -> None:
    from cotransport import randomness

    monkeypatch.setattr(randomness, "_warned", set())  # "once" is once per process
    path = tmp_path / "s.yaml"
    path.write_text(f"scenarios: [{SMALL}]\nseeds: [1, 2]\nduration: 9\n"
                    "assigner: [paper, random]\n")
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--workers", "2",
                 "--keep-traces", "--compress", "--trace-detail", "light"]) == 0
    io = capsys.readouterr()
    assert "4 runs (4 run now, 0 found done): 4 timeout" in io.out
    # paper on small.yaml is deterministic: two seeds of it draw the warning, once.
    assert io.err.count("has no randomness") == 1
    for name in ("results.parquet", "results.csv", "sweep.png", "sweep.yaml"):
        assert (out / name).is_file(), name
    traces = sorted((out / "traces").glob("*.jsonl.gz"))
    assert len(traces) == 4 and not list((out / "traces").glob("*.jsonl"))
    assert all(Trace.load(t).complete and Trace.load(t).detail == "light" for t in traces)


def test_bad_sweep_files_are_one_line_errors(tmp_path: Path, capsys: Any) -> None:
    cases = [
        ({"scenarios": [str(SMALL)], "seed": [1]}, "seed", "did you mean seeds?"),
        ({"scenarios": ["nope.yaml"]}, "scenarios[0]", "no such scenario file"),
        ({"scenarios": [str(SMALL)], "params": {"T_odl": [1]}}, "params.T_odl",
         "unknown parameter"),
        ({"scenarios": [str(SMALL)], "assigner": ["paper", "gredy"]}, "assigner[1]",
         "unknown assigner"),
        ({"scenarios": [str(SMALL)], "robots": [2, 3], "params": {"T_old": [1, 2, 3]},
          "combine": "zip"}, "combine", "zip needs axes of one length"),
        ({"scenarios": [str(SMALL)], "seeds": {"from": 1}}, "seeds", "count"),
    ]
    for data, key, msg in cases:
        with pytest.raises(InputError) as err:
            sweep_from_dict(data, file="s.yaml")
        assert err.value.key == key and msg in err.value.message, (data, str(err.value))
    bad = tmp_path / "bad.yaml"
    bad.write_text("scenarios: [missing.yaml]\n")
    assert main(["sweep", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "scenarios[0]" in err
    with pytest.raises(SweepError):
        load_sweep(tmp_path / "absent.yaml")


def test_zip_and_robots_axes_expand_as_written() -> None:
    s = sweep_from_dict({"scenarios": [str(SMALL)], "seeds": {"from": 5, "count": 2},
                         "robots": [1, 2], "params": {"C0": [50.0, 200.0]},
                         "combine": "zip"}, file="s.yaml")
    got = [(r.seed, r.robots, r.params["C0"]) for r in s.runs]
    assert got == [(5, 1, 50.0), (5, 2, 200.0), (6, 1, 50.0), (6, 2, 200.0)]
    assert len({r.run_id for r in s.runs}) == 4
    product = sweep_from_dict({"scenarios": [str(SMALL)], "robots": [1, 2],
                               "params": {"C0": [50.0, 200.0]}}, file="s.yaml")
    assert len(product.runs) == 4 and product.runs[0].seed == 0


def test_run_sweep_refuses_a_file_as_out(tmp_path: Path) -> None:
    f = tmp_path / "f"
    f.write_text("x")
    with pytest.raises(InputError):
        run_sweep(sweep_from_dict(spec(), file="s.yaml"), f)


def test_a_generated_family_is_a_scenario_of_the_sweep() -> None:
    """`{generate: FAMILY}` entries use the world generator (cotransport.worldgen); the
    sweep's robots and params axes patch the generated world like a file's."""
    from cotransport.study import Run, build_scenario
    from cotransport.worldgen import generate_world

    run = Run(run_id="x", scenario="generate:small", seed=4, assigner="greedy", robots=2,
              params={"search.T_old": 45.0}, duration=120.0)
    scenario = build_scenario(run)
    world = generate_world(4, family="small").scenario()
    assert scenario.world_size == world.world_size
    assert scenario.object_pose == world.object_pose
    assert len(scenario.robots) == 2 and scenario.assigner == "greedy"
    assert scenario.params["search.T_old"] == 45.0 and scenario.duration == 120.0


def test_a_generated_entry_passes_its_ranges_to_the_generator() -> None:
    """`{generate: warehouse, robots: 8, objects: 2}` draws the world the generator draws
    for those ranges (a warehouse sized for the team), and the ranges are part of the
    run's id; a bad option is one line naming the key."""
    from cotransport.study import build_scenario
    from cotransport.worldgen import generate_world

    spec = sweep_from_dict({"scenarios": [{"generate": "warehouse", "robots": 8, "objects": 2},
                                          {"generate": "warehouse", "robots": 4}],
                            "seeds": [3]}, file="s.yaml")
    eight, four = spec.runs
    assert eight.run_id != four.run_id
    assert eight.inputs()["scenario"] == "generate:warehouse(objects=2;robots=8)"
    scenario = build_scenario(eight)
    world = generate_world(3, family="warehouse", robots=8, objects=2).scenario()
    assert scenario.world_size == world.world_size
    assert len(scenario.robots) == 8 and len(scenario.objects) == 2
    assert len(build_scenario(four).robots) == 4
    with pytest.raises(InputError, match=r"scenarios\[0\]\.robot\b"):
        sweep_from_dict({"scenarios": [{"generate": "warehouse", "robot": 8}]}, file="s.yaml")
    with pytest.raises(InputError, match=r"scenarios\[0\]\.robots"):
        sweep_from_dict({"scenarios": [{"generate": "warehouse", "robots": "many"}]},
                        file="s.yaml")
    with pytest.raises(InputError, match=r"scenarios\[0\]\.robots: must lie within"):
        sweep_from_dict({"scenarios": [{"generate": "warehouse", "robots": 0}]},
                        file="s.yaml")
    with pytest.raises(InputError, match=r"scenarios\[0\]\.walls: does not apply"):
        sweep_from_dict({"scenarios": [{"generate": "warehouse", "walls": 2}]},
                        file="s.yaml")
    assert sweep_from_dict({"scenarios": [{"generate": "small", "size": [6.5, 8]}]},
                           file="s.yaml").runs[0].scenario == "generate:small(size=[6.5,8])"
