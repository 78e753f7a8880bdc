"""Many objects: the scenario's `objects:`, per-object suppression,
one assignment program for all, and a run that ends when every object is delivered."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import shapely

from cotransport.driver import RobotReport
from cotransport.errors import InputError
from cotransport.geometry import body_to_world
from cotransport.planner.belief import KnownObstacle
from cotransport.planner.core import Planner, PlannerSetup
from cotransport.scenario import load_scenario, scenario_from_dict
from cotransport.simulation import Simulation
from cotransport.trace import Trace, record_objects, without_wall_clock

ROOT = Path(__file__).resolve().parents[1]
TWO = ROOT / "scenarios" / "two-objects.yaml"

WORLD = "world: {size: [14, 9]}\n"
ROBOTS = "robots: {count: 4}\n"
A = "{name: a, pose: [2, 2.5, 0], goal: [11, 2.5]}"
B = "{name: b, pose: [2, 6.5, 0], goal: [11, 6.5]}"


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    return path


# --- validation --------------------------------------------------------------------------

BAD = [
    (
        f"objects: [{A}, {{name: b, pose: [2.5, 2.7, 0], goal: [11, 6.5]}}]\n",
        "objects[1].pose",
        "the object b (1.2 x 0.6 m, parameter object.size) overlaps object a (objects[0])",
    ),
    (
        f"objects: [{A}, {{name: b, pose: [2, 6.5, 0], goal: [11.3, 2.7]}}]\n",
        "objects[1].goal",
        "at the goal overlaps object a at its goal (objects[0].goal)",
    ),
    (
        f"objects: [{A}, {{name: a, pose: [2, 6.5, 0], goal: [11, 6.5]}}]\n",
        "objects[1].name",
        "duplicate name 'a' (also objects[0])",
    ),
    (
        f"objects: [{A}, {B}]\nobstacles:\n  - {{type: wall, pose: [11, 6.5, 0], size: [1, 1]}}\n",
        "objects[1].goal",
        "the object b (1.2 x 0.6 m, parameter object.size) at the goal "
        "overlaps wall wall1 (obstacles[0])",
    ),
    (
        f"object: {{pose: [2, 4, 0], goal: [10, 4]}}\nobjects: [{A}]\n",
        "objects",
        "give object: (one) or objects: (a list), not both",
    ),
    ("objects: []\n", "objects", "is empty"),
    ("", "object", "required key is missing (or objects:, a list)"),
    (
        "object: {name: a, pose: [2, 4, 0], goal: [10, 4]}\n",
        "object.name",
        "only objects: (a list) names its objects",
    ),
    (
        f"objects: [{A}, {{name: b, pose: [2, 6.5, 0], goal: [11, 6.5], "
        "grasp_positions: [[0.3, 0.5]]}]\n",
        "objects[1].grasp_positions",
        "1 grasp positions but 2 holders are needed",
    ),
    (
        f"objects: [{A}, {{name: b, pose: [2, 6.5, 0], goal: [11, 6.5], size: [1, 0]}}]\n",
        "objects[1].size",
        "must be two positive numbers",
    ),
    (
        f"objects: [{A}, {{name: b, pose: [2, 6.5, 0], goal: [11, 6.5], colour: red}}]\n",
        "objects[1].colour",
        "unknown key",
    ),
]


@pytest.mark.parametrize(("text", "key", "fragment"), BAD, ids=[str(i) for i in range(len(BAD))])
def test_bad_objects_are_one_line_naming_file_and_key(
    tmp_path: Path, text: str, key: str, fragment: str
) -> None:
    top = WORLD + text + ROBOTS if "robots:" not in text else WORLD + text
    path = write(tmp_path, top)
    with pytest.raises(InputError) as info:
        load_scenario(path)
    msg = str(info.value)
    assert "\n" not in msg
    assert info.value.key == key, msg
    assert msg.startswith(f"{path}: {key}: "), msg
    assert fragment in msg, msg


def test_a_robot_on_the_second_object_is_refused(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        WORLD + f"objects: [{A}, {B}]\n"
        "robots: [{id: r1, pose: [2.3, 3.0, 0]}, {id: r2, pose: [1.7, 2.0, 0]}, "
        "{id: r3, pose: [2.1, 6.6, 0]}]\n",
    )
    with pytest.raises(InputError, match=r"robots\[2\]: robot r3 .* overlaps the object b"):
        load_scenario(path)


def test_the_cli_exits_2_on_overlapping_objects(tmp_path: Path) -> None:
    path = write(tmp_path, WORLD + BAD[0][0] + ROBOTS)
    res = subprocess.run(
        [sys.executable, "-m", "cotransport", "validate", str(path)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert res.returncode == 2
    assert res.stderr.count("\n") == 1 and "objects[1].pose" in res.stderr
    assert str(path) in res.stderr and "Traceback" not in res.stderr


def test_count_fills_each_objects_holes_in_turn() -> None:
    s = scenario_from_dict(
        {
            "world": {"size": [14, 9]},
            "objects": [
                {"name": "a", "pose": [2, 2.5, 0], "goal": [11, 2.5]},
                {"name": "b", "pose": [2, 6.5, 0], "goal": [11, 6.5], "size": [1.0, 0.5]},
            ],
            "robots": {"count": 5},
        }
    )
    assert [o.name for o in s.objects] == ["a", "b"]
    assert s.objects[1].size == (1.0, 0.5) and s.objects[0].size == (1.2, 0.6)
    a, b = s.objects
    want = [
        body_to_world(o.pose, o.grasp_positions[k])
        for k, o in ((0, a), (0, b), (1, a), (1, b), (2, a))
    ]
    assert [v for r in s.robots for v in r.pose[:2]] == pytest.approx([v for p in want for v in p])
    assert s.to_dict()["objects"][1] == {
        "name": "b",
        "pose": [2, 6.5, 0],
        "goal": [11, 6.5],
        "size": [1.0, 0.5],
    }


def test_one_element_objects_list_is_the_object(tmp_path: Path) -> None:
    """`object:` is a one-element `objects:`: the same run, cycle by cycle."""
    base = (
        "world: {size: [12, 8]}\nrobots: {count: 4}\nduration: 30\nseed: 2\n"
        "obstacles:\n  - {type: box, pose: [4.5, 4.1, 0]}\n"
    )
    one = load_scenario(write(tmp_path, base + "object: {pose: [2, 4, 0], goal: [10, 4]}\n"))
    listed = tmp_path / "listed.yaml"
    listed.write_text(base + "objects: [{pose: [2, 4, 0], goal: [10, 4]}]\n")
    many = load_scenario(listed)
    a = Simulation(one, keep_records=True).run().trace
    b = Simulation(many, keep_records=True).run().trace
    assert len(a.records) == len(b.records) == 10
    for x, y in zip(a.records, b.records, strict=True):
        assert without_wall_clock(x) == without_wall_clock(y)


# --- per-object suppression and one program for all --------------------------------------


def _planner(tasks: tuple[str, ...]) -> tuple[Planner, dict[str, RobotReport]]:
    """Two objects, a (r1, r3 holding it) and b (r2 holding it alone): `count` fills
    a's first hole, b's first, a's second."""
    s = scenario_from_dict(
        {
            "world": {"size": [14, 9]},
            "objects": [
                {"name": "a", "pose": [2, 2.5, 0], "goal": [11, 2.5]},
                {"name": "b", "pose": [2, 6.5, 0], "goal": [11, 6.5]},
            ],
            "robots": {"count": 3},
            "tasks": list(tasks),
        }
    )
    planner = Planner(
        PlannerSetup(
            world_size=s.world_size,
            params=s.params,
            tasks=s.tasks,
            objects=s.objects,
        )
    )
    holds = {"r1": (0, 0), "r2": (0, 1), "r3": (1, 0)}  # robot -> (hole, object)
    reports = {
        r.id: RobotReport(r.id, r.pose, holds[r.id][0], holding=holds[r.id][1]) for r in s.robots
    }
    return planner, reports


def test_an_object_short_of_holders_waits_while_the_other_moves() -> None:
    planner, reports = _planner(("displace", "handle"))
    plan = planner.cycle(reports, 0.0)
    objects = {o.name: o for o in plan.record.objects}
    assert objects["a"].status == "move"
    assert objects["b"].status == "stop_waiting"
    assert "1 of the 2 robots needed hold the object" in objects["b"].why
    assert objects["a"].holders == ["r1", "r3"] and objects["b"].holders == ["r2"]
    assert objects["a"].pose == [2.0, 2.5, 0.0] and objects["b"].pose == [2.0, 6.5, 0.0]
    # The holders of a drive it towards its goal; the lone holder of b stands still.
    for rid in ("r1", "r3"):
        vx, vy = plan.commands[rid].velocity
        assert vx > 0.05 and abs(vy) < 1e-9
        assert plan.commands[rid].grasp_object == 0
    assert plan.commands["r2"].velocity == (0.0, 0.0)
    assert plan.commands["r2"].grasp_object == 1
    # One program: both objects' handling instances, N_min summed (2 + 2).
    assert plan.record.n_min["handle"] == 4
    owners = {i.object for i in plan.record.instances if i.task == "handle"}
    assert owners == {"a", "b"}
    assert plan.status == "move"  # the run's: that of the first object not delivered


def test_a_box_in_one_objects_way_stops_only_that_object() -> None:
    planner, reports = _planner(("displace", "handle"))
    # Two robots hold b now too: only the box can stop anything.
    reports["r4"] = RobotReport(
        "r4", (*body_to_world((2, 6.5, 0), (-0.3, -0.5)), 0.0), 1, holding=1
    )  # b's second hole
    reports["r5"] = RobotReport("r5", (5.0, 4.5, 0.0), None)
    box = shapely.box(2.72, 2.3, 3.12, 2.7)  # just ahead of a's front, in its path
    planner.obstacle_map.add(KnownObstacle("ob1", box, True))
    plan = planner.cycle(reports, 0.0)
    objects = {o.name: o for o in plan.record.objects}
    assert objects["a"].status == "stop_displacing", objects["a"]
    assert objects["b"].status == "move", objects["b"]
    displace = [i for i in plan.record.instances if i.task == "displace"]
    assert [(i.id, i.object) for i in displace] == [("d-ob1", "a")]
    assert plan.record.n_min["displace"] == 1
    assert plan.commands["r2"].velocity[0] > 0.05  # b's holders move
    assert plan.commands["r1"].velocity == (0.0, 0.0)  # a's wait for the box


# --- a run that delivers every object ------------------------------------------------------


def test_two_objects_are_both_delivered(tmp_path: Path) -> None:
    scenario = load_scenario(TWO)
    assert len(scenario.objects) == 2 and len(scenario.robots) >= 4
    out = tmp_path / "trace.jsonl"
    result = Simulation(scenario, trace_path=out).run()
    assert result.status == "reached", result.reason
    objects = result.summary["objects"]
    assert [o["name"] for o in objects] == ["north", "south"]
    assert all(
        o["status"] == "reached" and 0 < o["time_s"] <= result.summary["time_s"] for o in objects
    ), objects
    trace = Trace.load(out)
    assert trace.end is not None and trace.end["objects"] == objects
    last = record_objects(trace.records[-1])
    goals = {o["name"]: o["goal"] for o in trace.objects()}
    tol = float(scenario.params["goal_tolerance"])
    for o in last:
        assert o["status"] == "reached"
        gx, gy = goals[o["name"]]
        assert ((o["pose"][0] - gx) ** 2 + (o["pose"][1] - gy) ** 2) ** 0.5 <= tol + 0.05
    # The ground truth agrees: each truck stands at its goal.
    truth = trace.records[-1].truth.object_poses
    for (gx, gy), pose in zip(goals.values(), truth, strict=True):
        assert ((pose[0] - gx) ** 2 + (pose[1] - gy) ** 2) ** 0.5 <= tol + 0.05
    # The table gives each object's status per cycle.
    row = trace.table()[-1]
    assert row["status_north"] == "reached" and row["status_south"] == "reached"
    assert (
        json.loads(out.read_text().splitlines()[0])["header"]["scenario"]["objects"][0]["name"]
        == "north"
    )
