"""Faults as scenario input: the schema, the fault link, the broken
robot, the lost shot, the planner that only sees who reported, and sim1 with each fault."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import shapely
import yaml

from cotransport import Simulation, load_scenario
from cotransport.driver import RobotCommand, RobotReport
from cotransport.errors import InputError
from cotransport.faults import FaultLink, loss_probability
from cotransport.geometry import rect_ring
from cotransport.planner.belief import KnownObstacle
from cotransport.planner.instances import Ability, TaskInstance
from cotransport.record import CycleRecord, TrueRobot
from cotransport.scenario import scenario_from_dict
from cotransport.spec import STREAMS, FaultSpec, Streams, streams
from cotransport.world.fleet import SimFleet

ROOT = Path(__file__).resolve().parents[1]
SIM1 = ROOT / "scenarios" / "sim1.yaml"
SMALL = Path(__file__).parent / "data" / "small.yaml"


def with_faults(path: Path, faults: list[dict[str, Any]], **top: Any) -> Any:
    data = yaml.safe_load(path.read_text())
    data["faults"] = faults
    data.update(top)
    return scenario_from_dict(data, file=str(path))


def report(rid: str) -> RobotReport:
    return RobotReport(rid, (0.0, 0.0, 0.0), None)


# --- the schema ---------------------------------------------------------------------


def test_faults_are_read_and_written_back() -> None:
    s = with_faults(SMALL, [
        {"kind": "breakdown", "robot": "r2", "at": 60},
        {"kind": "silent", "robot": "r1", "from": 30, "to": "1 min"},
        {"kind": "message_loss", "p": 0.2},
        {"kind": "sensor_miss", "p": 0.5, "robot": "r1"},
    ])
    assert s.faults == (
        FaultSpec("breakdown", "r2", start=60.0),
        FaultSpec("silent", "r1", start=30.0, end=60.0),
        FaultSpec("message_loss", None, p=0.2),
        FaultSpec("sensor_miss", "r1", p=0.5),
    )
    assert s.to_dict()["faults"][1] == {"kind": "silent", "robot": "r1", "from": 30.0,
                                        "to": 60.0}
    assert with_faults(SMALL, []).faults == ()


@pytest.mark.parametrize(("fault", "message"), [
    ({"kind": "breakdown", "robot": "r9", "at": 60},
     "faults[0].robot: no robot 'r9' (robots: r1, r2)"),
    ({"kind": "breakdown", "robot": "r1"}, "faults[0].at: required key is missing"),
    ({"kind": "breakdown", "robot": "r1", "at": -1}, "faults[0].at: must be zero or positive"),
    ({"kind": "silent", "robot": "r1", "from": 30, "to": 20}, "faults[0].to: must be after"),
    ({"kind": "silent", "robot": "r1", "frm": 3, "to": 5},
     "faults[0].frm: unknown key; did you mean from?"),
    ({"kind": "message_loss", "p": 1.5}, "faults[0].p: must be a probability between 0 and 1"),
    ({"kind": "message_loss", "p": 0.1, "robot": "r7"}, "faults[0].robot: no robot 'r7'"),
    ({"kind": "sensormiss", "p": 0.5}, "faults[0].kind: unknown fault kind 'sensormiss'; "
                                       "did you mean sensor_miss?"),
    ({"p": 0.5}, "faults[0].kind: required key is missing"),
])
def test_bad_faults_are_one_line_naming_the_key(fault: dict[str, Any], message: str) -> None:
    with pytest.raises(InputError) as err:
        with_faults(SMALL, [fault])
    text = str(err.value)
    assert message in text and "\n" not in text and text.startswith(str(SMALL))


def test_a_robot_breaks_down_only_once() -> None:
    with pytest.raises(InputError, match=r"faults\[1\]\.robot: robot 'r1' already breaks down"):
        with_faults(SMALL, [{"kind": "breakdown", "robot": "r1", "at": 5},
                            {"kind": "breakdown", "robot": "r1", "at": 9}])


def test_new_streams_leave_the_old_ones_alone() -> None:
    assert STREAMS[:3] == ("sensing", "odometry", "scenario")
    old = np.random.SeedSequence(7).spawn(3)
    now = streams(7)
    for name, seq in zip(STREAMS[:3], old, strict=True):
        assert now[name].random() == np.random.default_rng(seq).random()


# --- the fault link -----------------------------------------------------------------


def loss_stream(seed: int) -> np.random.Generator:
    """The message_loss stream a run of `seed` hands its fault link."""
    return Streams(seed).take("message_loss")


def test_silent_window_loses_reports_and_commands_and_says_so() -> None:
    link = FaultLink([FaultSpec("silent", "r2", start=30.0, end=60.0)], ["r1", "r2"],
                     loss_stream(0))
    sent = {"r1": report("r1"), "r2": report("r2")}
    cmds = {rid: RobotCommand(rid) for rid in ("r1", "r2")}
    assert set(link.reports(sent, 27.0)) == {"r1", "r2"}
    assert set(link.reports(sent, 30.0)) == {"r1"}
    assert set(link.commands(cmds, 30.0)) == {"r1"}
    assert link.drain() == ["r2 silent: reports and commands lost until 60 s"]
    assert set(link.reports(sent, 57.0)) == {"r1"} and link.drain() == []
    assert set(link.reports(sent, 60.0)) == {"r1", "r2"}
    assert set(link.commands(cmds, 60.0)) == {"r1", "r2"}
    assert link.drain() == ["r2 no longer silent"]


def test_a_robot_that_sends_nothing_is_not_heard() -> None:
    link = FaultLink([], ["r1", "r2"], loss_stream(0))
    assert set(link.reports({"r1": report("r1"), "r2": None}, 0.0)) == {"r1"}


def test_message_loss_is_seeded_per_robot_and_at_the_rate_asked() -> None:
    faults = [FaultSpec("message_loss", None, p=0.2), FaultSpec("message_loss", "r1", p=0.5)]
    assert loss_probability(faults, "message_loss", "r1") == pytest.approx(0.6)
    assert loss_probability(faults, "message_loss", "r2") == pytest.approx(0.2)

    def run(seed: int) -> list[list[str]]:
        link = FaultLink(faults, ["r1", "r2"], loss_stream(seed))
        heard = []
        for k in range(2000):
            heard.append(sorted(link.reports({"r1": report("r1"), "r2": report("r2")}, 3.0 * k)))
            link.commands({"r1": RobotCommand("r1"), "r2": RobotCommand("r2")}, 3.0 * k)
        return heard

    a = run(4)
    assert a == run(4) and a != run(5)
    lost = {rid: sum(rid not in h for h in a) / len(a) for rid in ("r1", "r2")}
    assert lost["r1"] == pytest.approx(0.6, abs=0.04)
    assert lost["r2"] == pytest.approx(0.2, abs=0.03)


def test_no_loss_no_draws_no_events() -> None:
    link = FaultLink([FaultSpec("message_loss", "r1", p=0.0)], ["r1"], loss_stream(0))
    for k in range(50):
        assert set(link.reports({"r1": report("r1")}, k)) == {"r1"}
        assert set(link.commands({"r1": RobotCommand("r1")}, k)) == {"r1"}
    assert link.drain() == []


# --- the simulated robot ------------------------------------------------------------


def test_a_broken_robot_lets_go_stops_and_stays_a_body() -> None:
    s = with_faults(SMALL, [{"kind": "breakdown", "robot": "r2", "at": 4.5}])
    fleet = SimFleet(s)
    world = fleet.world
    for rid, d in fleet.drivers.items():  # both grasp their holes (they start on them)
        d.send(RobotCommand(rid, grasp=0 if rid == "r1" else 1))
    fleet.advance(3.0)
    assert world.grasping("r1") == 0 and world.grasping("r2") == 1
    assert fleet.drain_faults() == []
    for rid, d in fleet.drivers.items():
        d.send(RobotCommand(rid, velocity=(0.1, 0.0), grasp=0 if rid == "r1" else 1))
    fleet.advance(3.0)
    assert fleet.drain_faults() == ["r2 broke down and let go of the object"]
    r2 = fleet.drivers["r2"]
    assert r2.broken and world.grasping("r2") is None and r2.report() is None
    where = r2.true_pose()
    r2.send(RobotCommand("r2", path=((where[0] + 1.0, where[1]),)))  # nobody listens
    x0 = world.truck_pose()[0]
    for _ in range(3):
        fleet.drivers["r1"].send(RobotCommand("r1", velocity=(0.1, 0.0), grasp=0))
        fleet.advance(3.0)
    # The truck goes on without it (one holder can move it: rolling resistance 20 N).
    assert world.truck_pose()[0] - x0 > 0.5
    assert np.hypot(r2.true_pose()[0] - where[0], r2.true_pose()[1] - where[1]) < 0.02
    assert "r2" in world.robots  # still in the physics world
    assert fleet.ground_truth().robots[1] == TrueRobot("r2", list(r2.true_pose()), broken=True)


def test_a_breakdown_at_zero_means_never_heard() -> None:
    fleet = SimFleet(with_faults(SMALL, [{"kind": "breakdown", "robot": "r1", "at": 0}]))
    assert fleet.drivers["r1"].report() is None
    assert fleet.drain_faults() == ["r1 broke down"]


@pytest.mark.parametrize(("p", "shots"), [(0.0, 5), (1.0, 0)])
def test_a_missed_shot_is_lost_whole(p: float, shots: int) -> None:
    s = with_faults(SMALL, [{"kind": "sensor_miss", "p": p, "robot": "r1"}])
    fleet = SimFleet(s)
    got = {"r1": 0, "r2": 0}
    for _ in range(5):
        for rid, d in fleet.drivers.items():
            d.send(RobotCommand(rid, sensor_target=(3.0, 3.0)))
        fleet.advance(3.0)
        for rid, d in fleet.drivers.items():
            got[rid] += len(d.report().shots)  # type: ignore[union-attr]
    assert got == {"r1": shots, "r2": 5}


def test_a_velocity_lasts_one_cycle_a_path_to_its_end() -> None:
    """A lost command: the robot finishes what it was doing, then stands still."""
    fleet = SimFleet(load_scenario(SMALL))
    r1, r2 = fleet.drivers["r1"], fleet.drivers["r2"]
    r1.send(RobotCommand("r1", grasp=0))
    r2.send(RobotCommand("r2", path=((r2.true_pose()[0] - 1.0, r2.true_pose()[1]),)))
    fleet.advance(3.0)
    r1.send(RobotCommand("r1", velocity=(0.1, 0.0), grasp=0))
    fleet.advance(3.0)
    x1 = r1.true_pose()[0]
    fleet.advance(3.0)  # no new orders
    assert abs(r1.true_pose()[0] - x1) < 0.03 and fleet.world.grasping("r1") == 0
    assert r2.true_pose()[0] == pytest.approx(load_scenario(SMALL).robots[1].pose[0] - 1.0,
                                              abs=0.05)


# --- the planner: only who reported -------------------------------------------------


def test_an_unheard_holder_is_no_holder_an_obstacle_and_comes_back() -> None:
    sim = Simulation(load_scenario(SMALL))
    for _ in range(3):
        sim.step()
    planner = sim.planner
    b = planner.belief
    assert b.robots["r2"].grasping is not None
    reports = {rid: d.report() for rid, d in sim.fleet.drivers.items()}
    last = b.robots["r2"].position
    subgoals = list(b.subgoals)
    plan = planner.cycle({"r1": reports["r1"]}, sim.t)
    r2 = next(r for r in plan.record.robots if r.id == "r2")
    assert r2.heard is False and r2.free is False and r2.grasping is None
    assert "r2" not in plan.record.objects[0].holders and "r2" not in plan.commands
    ob = next(o for o in plan.record.known_obstacles if o.robot == "r2")
    assert ob.removable is False
    assert any(e.startswith("r2 not heard") for e in plan.record.events)
    assert b.obstacles.known[ob.id].polygon.centroid.distance(shapely.Point(last)) < 1e-6
    b.subgoals.insert(0, (9.0, 9.0))  # as if a detour had been made round it
    sim.fleet.advance(3.0)
    reports = {rid: d.report() for rid, d in sim.fleet.drivers.items()}
    plan = planner.cycle(reports, sim.t + 3.0)
    assert not any(o.robot for o in plan.record.known_obstacles)
    assert "r2" in plan.record.objects[0].holders and "r2" in plan.commands
    assert "r2 heard again after 1 cycle" in plan.record.events
    assert b.subgoals == subgoals  # the detour made while it was unheard is taken back


def test_a_silent_robot_gives_up_its_box_after_two_cycles(tmp_path: Path) -> None:
    # A real box where the belief's ob9 is: the sensors look ahead of the object and a
    # shot that sees through a belief-only box removes it from the map.
    data = yaml.safe_load(SMALL.read_text())
    data["obstacles"].append({"type": "box", "size": [0.6, 0.4], "pose": [2.8, 2.0, 0.0]})
    path = tmp_path / "small-box.yaml"
    path.write_text(yaml.safe_dump(data))
    sim = Simulation(load_scenario(path))
    sim.step()
    planner = sim.planner
    inst = TaskInstance(id="d-ob9", task="displace", ability=Ability.BOTH, priority=3,
                        required=True, target=(3.0, 3.0), term="indefinite",
                        data={"obstacle": "ob9"})
    # A box in the object's way, being displaced by r2.
    planner.belief.obstacles.add(KnownObstacle(
        "ob9", shapely.Polygon(rect_ring((2.8, 2.0, 0.0), (0.6, 0.4))), True))
    planner.bound["r2"] = inst
    planner.belief.robots["r2"].bound = inst.id
    t = sim.t
    events = []
    for k in range(2):
        reports = {"r1": sim.fleet.drivers["r1"].report()}
        plan = planner.cycle(reports, t + 3.0 * k)  # type: ignore[arg-type]
        events += plan.record.events
        assert ("r2" in planner.bound) == (k == 0), events
        assert not any(i.assigned == "r2" for i in plan.record.instances)
    assert "r2 released from displace d-ob9: not heard for 2 cycles" in events


# --- sim1 with each fault (the required results) ------------------------------


def _run(faults: list[dict[str, Any]], **top: Any) -> tuple[str, list[CycleRecord]]:
    sim = Simulation(with_faults(SIM1, faults, **top), keep_records=True)
    result = sim.run()
    return result.status, result.trace.records


def test_sim1_with_a_robot_broken_down_at_60_s_reaches_the_goal() -> None:
    status, records = _run([{"kind": "breakdown", "robot": "r3", "at": 60}])
    assert status == "reached"
    broke = [r.t for r in records if "r3 broke down" in " ".join(r.faults)]
    assert broke == [60.0]
    for r in records:
        r3 = next(x for x in r.robots if x.id == "r3")
        truth = next(x for x in r.truth.robots if x.id == "r3")
        assert truth.broken == (r.t >= 60.0)
        if r.t >= 60.0:  # never heard, never a holder, never free again
            assert not r3.heard and r3.grasping is None and not r3.free
            assert "r3" not in r.objects[0].holders
    # The others handled the object to the goal without it: at least two held it.
    assert len(records[-1].objects[0].holders) >= 2


# Lost shots and lost messages slow the search (the object waits until every required
# part has been seen, Sec. IV-C condition 2), so these runs get twice sim1's time limit;
# without faults sim1 reaches the goal in 225 s.
FAULTY_LIMIT_S = 1200


def test_sim1_with_half_the_sensor_shots_missed_reaches_the_goal() -> None:
    status, _ = _run([{"kind": "sensor_miss", "p": 0.5}], duration=FAULTY_LIMIT_S)
    assert status == "reached"


def test_sim1_with_a_fifth_of_the_messages_lost_reaches_the_goal() -> None:
    status, records = _run([{"kind": "message_loss", "p": 0.2}], duration=FAULTY_LIMIT_S)
    assert any("report of" in f for r in records for f in r.faults)
    assert status == "reached"
