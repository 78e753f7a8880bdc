"""The "recognize own position" task (Sec. III-A, task (2); planner/tasks/localize.py)."""

from __future__ import annotations

import math
from typing import Any

import pytest

from cotransport.params import defaults
from cotransport.planner.assignment import assign
from cotransport.planner.belief import Belief, ObstacleMap, RobotState, TimerGrid
from cotransport.planner.instances import Ability, TaskInstance
from cotransport.planner.tasks.base import Assigned, registered_tasks
from cotransport.planner.tasks.localize import Localize
from cotransport.planner.weights import c_num, weight_matrix


def _belief(p: dict[str, Any], robots: list[RobotState]) -> Belief:
    return Belief(
        t=0.0, cycle=5, world_size=(8.0, 6.0), object_pose=(2.0, 3.0, 0.0),
        object_size=tuple(p["object.size"]), goal=(6.0, 3.0),
        robots={r.id: r for r in robots}, timer=TimerGrid((8.0, 6.0), p["grid.cell"]),
        obstacles=ObstacleMap(tuple(p["box.size"]), p["removable_tolerance"],
                              p["merge_radius"]),
    )


def test_a_robot_that_walked_back_to_the_object_asks_for_a_fix() -> None:
    p = defaults() | {"sensor.range": 2.0}
    task = Localize(p)
    assert registered_tasks()["localize"] is Localize
    assert task.priority == 0 and task.ability is Ability.SENSE
    holder = RobotState("r1", (1.4, 3.0, 0.0), grasping=0)
    walker = RobotState("r2", (5.0, 1.0, 0.0))
    b = _belief(p, [holder, walker])
    task.observe(b)
    assert task.travelled("r2") == 0.0
    # Far from the object: walked, but the landmark is out of range.
    walker.pose = (4.0, 1.0, 0.0)
    task.observe(b)
    assert task.travelled("r2") == 1.0
    assert task.generate(b, [holder, walker]).n_min == 0
    # Back within sensor range of the object: one required instance at its own position.
    walker.pose = (3.0, 2.0, 0.0)
    holder.pose = (1.4, 3.05, 0.0)  # the holder moves with the object but grasps
    task.observe(b)
    gen = task.generate(b, [holder, walker])
    assert gen.n_min == 1 and len(gen.instances) == 1
    inst = gen.instances[0]
    assert inst.required and inst.target == walker.position and inst.data["robot"] == "r2"
    # The motion planner turns the sensor to the object, where the landmark is.
    parts = task.plan(b, [Assigned(inst, walker)], moving=False)
    assert parts["r2"].sensor_target == b.object_position and parts["r2"].path is None
    # A fix (counted by the planner's Step 2) resets the walk: no more instance.
    walker.landmark_fixes += 1
    task.observe(b)
    assert task.travelled("r2") == 0.0
    assert task.generate(b, [holder, walker]).instances == []
    # Grasping robots are never asked.
    holder.pose = (1.4, 5.0, 0.0)
    task.observe(b)
    assert task.generate(b, [holder, walker]).instances == []


def test_the_fix_wins_the_sensor_over_search_when_search_is_relaxed() -> None:
    """Level 0 is relaxed last: with more required search parts than sensors (level 1
    relaxed), the returning robot still gets its own localize instance, not gray cells."""
    p = defaults() | {"sensor.range": 2.0}
    task = Localize(p)
    holder = RobotState("r1", (1.4, 3.0, 0.0), grasping=0)
    walker = RobotState("r2", (3.0, 2.0, 0.0))
    b = _belief(p, [holder, walker])
    task.observe(b)
    walker.pose = (3.0, 2.0 + 1.5, 0.0)
    task.observe(b)
    free = [holder, walker]
    gen = task.generate(b, free)
    searches = [TaskInstance(id=f"s{k}", task="search", ability=Ability.SENSE, priority=1,
                             required=True, target=xy, config_task=31.0)
                for k, xy in enumerate([(0.5, 4.0), (0.3, 4.3), (0.5, 1.0)])]
    instances = [*gen.instances, *searches]
    n_min = {"localize": gen.n_min, "search": len(searches)}
    c_nums = {"localize": c_num(task.C_surp, task.C_lack, 2, gen.n_min),
              "search": c_num(1.0, 8.0, 2, len(searches))}
    w = weight_matrix(instances, free, c_nums, [b.object_footprint()], C0=p["C0"],
                      C1=p["C1"], alpha_occluded=p["alpha_occluded"],
                      robot_radius=p["robot.radius"])
    result = assign(instances, ["r1", "r2"], w, n_min)
    assert "search" in result.relaxed and "localize" not in result.relaxed
    assert result.sense["r2"] == gen.instances[0].id
    assert result.sense["r1"].startswith("s")


def test_a_far_fix_is_taken_once_the_next_reading_confirms_it() -> None:
    """A landmark fix past `odometry.max_correction` is a misreading once, drift when it
    repeats (core, `CONFIRM_FIX`): the first is ignored, the second that agrees is taken,
    and one that disagrees starts over."""
    from cotransport.driver import RobotReport, SensorShot
    from cotransport.planner.core import CONFIRM_FIX, Planner, PlannerSetup
    from cotransport.scenario import load_scenario

    s = load_scenario("sim1")
    planner = Planner(PlannerSetup(world_size=s.world_size, objects=s.objects,
                                   params=s.params, tasks=s.tasks))
    planner.cycle({r.id: RobotReport(r.id, r.pose, None) for r in s.robots}, 0.0)
    rid = s.robots[0].id
    ox, oy, oh = planner.belief.object_pose
    far = 2.0 * float(s.params["odometry.max_correction"])

    def read(dx: float) -> list[str]:
        shot = SensorShot(apex=(0.0, 0.0, 0.0), visible=(), landmark=(ox - dx, oy, oh))
        planner.belief.events.clear()
        planner._correct_odometry({rid: RobotReport(rid, s.robots[0].pose, None,
                                                    shots=(shot,))})
        return list(planner.belief.events)

    assert any("ignored" in e for e in read(far))
    assert planner.correction.get(rid, (0.0, 0.0)) == (0.0, 0.0)
    assert any("ignored" in e for e in read(far + 3.0 * CONFIRM_FIX))  # disagrees
    assert any("took a landmark fix" in e for e in read(far + 3.5 * CONFIRM_FIX))
    assert planner.correction[rid] == (far + 3.5 * CONFIRM_FIX, 0.0)


def test_the_holders_heading_fit_is_taken_less_its_bias_at_the_last_reading() -> None:
    """Holders whose dead reckoning puts them 5 degrees off the truck's true heading: a
    landmark reading sets the heading, and the cycles after it, with no reading, keep
    it (the fit less the bias the reading measured) instead of turning the believed
    truck to the holders' 5 degrees and back at every reading (noisy 16). A real turn
    still shows."""
    from cotransport.driver import RobotReport, SensorShot
    from cotransport.geometry import body_to_world
    from cotransport.planner.core import Planner, PlannerSetup
    from cotransport.scenario import load_scenario

    s = load_scenario("sim1")
    planner = Planner(PlannerSetup(world_size=s.world_size, objects=s.objects,
                                   params=s.params, tasks=s.tasks))
    grasps = s.params["object.grasp_positions"]
    ox, oy, _ = planner.belief.object_pose
    holders = [r.id for r in s.robots[:2]]

    def report(skew_deg: float, reading: float | None) -> dict[str, RobotReport]:
        """The holders where a truck turned by `skew_deg` would put them."""
        out = {}
        for k, rid in enumerate(holders):
            x, y = body_to_world((ox, oy, math.radians(skew_deg)), grasps[k])
            shots = () if reading is None or k else (SensorShot(
                apex=(x, y, 0.0), visible=(), landmark=(ox, oy, math.radians(reading))),)
            out[rid] = RobotReport(rid, (x, y, 0.0), k, shots=shots)
            planner.robots[rid] = RobotState(rid, (x, y, 0.0), grasping=k)
        return out

    planner._estimate_object(report(5.0, 0.0))
    assert planner.belief.object_pose[2] == pytest.approx(0.0)
    for _ in range(3):
        planner._estimate_object(report(5.0, None))
        assert abs(math.degrees(planner.belief.object_pose[2])) < 0.5
    planner._estimate_object(report(15.0, None))  # the truck turned by 10 degrees
    assert math.degrees(planner.belief.object_pose[2]) == pytest.approx(10.0, abs=0.5)
