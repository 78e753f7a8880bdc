"""A goal that what is known proves unreachable ends the run `unreachable` within a few
cycles, naming the walls (`cotransport.planner.reach`); a goal the formation just fits is
not called unreachable, and one it misses by less than the proof's margin is left to wait.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import shapely
from shapely.geometry import Polygon

from cotransport.geometry import formation_hull
from cotransport.params import defaults
from cotransport.planner.obstacles import KnownObstacle
from cotransport.planner.reach import (
    CONFIRM_CYCLES,
    proof_margin,
    proof_walls,
    prove_unreachable,
)
from cotransport.planner.route import FormationPlanner
from cotransport.scenario import load_scenario
from cotransport.simulation import Simulation
from tests.helpers.cli import cli

PARAMS = defaults()
SIZE = (1.2, 0.6)
GRASPS = [(0.3, 0.5), (-0.3, -0.5), (-0.3, 0.5), (0.3, -0.5)]


def _pocket(half: float, back_half: float) -> str:
    """A pocket round the goal (6, 2.5), open towards the object: walls above and below,
    `half` from the goal's line to their inner faces, and one behind. The formation
    (the truck and a robot at each hole) is 0.7 m from its centre line to its edge."""
    return (
        "name: pocket\nseed: 1\nduration: 600\nworld: {size: [9.0, 5.0]}\n"
        "object: {pose: [2.0, 2.5, 0.0], goal: [6.0, 2.5]}\nrobots: {count: 4}\n"
        "obstacles:\n"
        f"  - {{type: wall, id: top, size: [1.8, 0.3], pose: [6.1, {2.5 + half + 0.15}, 0.0]}}\n"
        f"  - {{type: wall, id: bottom, size: [1.8, 0.3], pose: [6.1, {2.5 - half - 0.15}, 0.0]}}\n"
        f"  - {{type: wall, id: back, size: [0.3, {2 * back_half}], pose: [7.15, 2.5, 0.0]}}\n")


GOAL_BY_WALL = (
    "name: goal-by-wall\nseed: 1\nduration: 600\nworld: {size: [8.0, 5.0]}\n"
    "object: {pose: [2.0, 2.5, 0.0], goal: [5.0, 2.5]}\nrobots: {count: 4}\n"
    "obstacles:\n  - {type: wall, id: slab, size: [2.0, 0.5], pose: [5.0, 1.9, 0.0]}\n")


def _run(tmp_path: Path, text: str) -> tuple[Simulation, object]:
    path = tmp_path / "w.yaml"
    path.write_text(text)
    sim = Simulation(load_scenario(path), keep_records=True)
    return sim, sim.run()


def test_a_goal_in_a_pocket_too_narrow_ends_unreachable_within_a_few_cycles(
        tmp_path: Path) -> None:
    # Inner faces 0.5 m from the goal's line: the formation (0.7 m) misses by 0.2 m a side.
    sim, result = _run(tmp_path, _pocket(0.5, 0.8))
    assert result.status == "unreachable"  # type: ignore[attr-defined]
    statuses = [r.objects[0].status for r in sim.records]
    first = statuses.index("stop_no_route")
    # Proven on the cycle the walls are seen, confirmed over CONFIRM_CYCLES cycles; long
    # before the deadlock's 40 cycles of no change (it was deadlock at cycle 63).
    assert len(statuses) - 1 - first <= CONFIRM_CYCLES
    assert statuses[-1] == "unreachable"
    reason = result.reason  # type: ignore[attr-defined]
    assert "cannot stand at the goal" in reason
    assert "the scenario's top" in reason and "the scenario's bottom" in reason
    assert "back" not in reason  # the back wall does not keep it out
    end = result.summary  # type: ignore[attr-defined]
    assert end["status"] == "unreachable" and end["objects"][0]["status"] == "not reached"


def test_a_goal_the_formation_just_fits_is_reached(tmp_path: Path) -> None:
    # 0.2 m to spare a side: a near miss that the formation makes.
    sim, result = _run(tmp_path, _pocket(0.9, 1.1))
    assert result.status == "reached"  # type: ignore[attr-defined]
    assert "unreachable" not in {r.objects[0].status for r in sim.records}


def test_goal_overlapping_a_wall_cli_exit_1_and_validate_warns(tmp_path: Path) -> None:
    path = tmp_path / "w.yaml"
    path.write_text(GOAL_BY_WALL)
    val = cli("validate", str(path))
    assert val.returncode == 0
    warned = [ln for ln in val.stderr.splitlines() if "warning" in ln]
    assert len(warned) == 1 and "overlaps wall slab" in warned[0]
    assert "the run will end unreachable" in warned[0]
    out = tmp_path / "run"
    res = cli("run", str(path), "--out", str(out), "--quiet", "--no-plots")
    assert res.returncode == 1, res.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "unreachable"
    assert "(the scenario's slab)" in summary["reason"]
    assert summary["cycles"] < 30  # was deadlock after 55 cycles
    end = json.loads((out / "trace.jsonl").read_text().splitlines()[-1])["end"]
    assert end["status"] == "unreachable"


def test_validate_says_nothing_of_a_goal_clear_of_the_walls(tmp_path: Path) -> None:
    path = tmp_path / "w.yaml"
    path.write_text(_pocket(0.9, 1.1))
    val = cli("validate", str(path))
    assert val.returncode == 0 and "warning" not in val.stderr


# --- the proof itself, on known outlines ------------------------------------------------

def _formation(at: tuple[float, float]) -> Polygon:
    return formation_hull((*at, 0.0), SIZE, GRASPS,  # type: ignore[return-value]
                          lambda c: shapely.Point(c).buffer(0.2, 8))


def _walls(half: float) -> list[KnownObstacle]:
    """Two 1.8 x 0.3 walls with inner faces `half` above and below y = 2.5, x 5.2-7.0."""
    return [KnownObstacle("ob1", shapely.box(5.2, 2.5 + half, 7.0, 2.8 + half), False),
            KnownObstacle("ob2", shapely.box(5.2, 2.2 - half, 7.0, 2.5 - half), False)]


@pytest.mark.parametrize(("half", "proven"), [(0.5, True), (0.66, False), (0.75, False)])
def test_the_formation_must_miss_by_more_than_the_margin(half: float, proven: bool) -> None:
    """Missed by 0.2 m a side: proven. By 0.04 m (a wall measured that far off would
    be enough): not proven, the object waits as before. Clear: not proven."""
    router = FormationPlanner((9.0, 5.0))
    start = (2.0, 2.5)
    margin = proof_margin(PARAMS, 0.92, 0.05)
    assert 0.05 < margin < 0.2
    verdict = prove_unreachable(router, start, (6.0, 2.5), 0.15, _walls(half),
                                _formation(start), margin)
    assert (verdict is not None) == proven
    if verdict is not None:
        assert verdict.kind == "goal" and verdict.walls == ("ob1", "ob2")
        assert not verdict.border
        assert "ob1, ob2" in verdict.text() and "ob1 (w7)" in verdict.text({"ob1": "w7"})


def test_walls_shutting_the_goal_off_are_a_route_proof() -> None:
    """A wall across the world, with gaps narrower than the formation at either end."""
    router = FormationPlanner((10.0, 6.0))
    start = (2.0, 3.0)
    walls = [KnownObstacle("ob1", shapely.box(5.2, 1.0, 5.5, 5.0), False)]
    verdict = prove_unreachable(router, start, (7.0, 3.0), 0.15, walls, _formation(start),
                                proof_margin(PARAMS, 0.92, 0.05))
    assert verdict is not None and verdict.kind == "route"
    assert verdict.walls == ("ob1",) and verdict.border
    # Gaps of 1.3 m: the formation (1.4 m) misses by less than twice the margin.
    walls = [KnownObstacle("ob1", shapely.box(5.2, 1.3, 5.5, 4.7), False)]
    assert prove_unreachable(router, start, (7.0, 3.0), 0.15, walls, _formation(start),
                             proof_margin(PARAMS, 0.92, 0.05)) is None


def test_only_walls_count() -> None:
    wall = KnownObstacle("w", shapely.box(0, 0, 2, 0.3), False)
    box = KnownObstacle("b", shapely.box(3, 0, 3.6, 0.4), True)
    box_sized_wall = KnownObstacle("p", shapely.box(4, 0, 4.6, 0.4), False)  # reclassed box
    robot = KnownObstacle("r1-unheard", shapely.Point(5, 5).buffer(0.2), False, robot="r1")
    truck = KnownObstacle("o2-object", shapely.box(6, 0, 7.2, 0.6), False)
    partial = KnownObstacle("q", shapely.box(8, 0, 10, 0.3), False, complete=False)
    kept = proof_walls([wall, box, box_sized_wall, robot, truck, partial], (0.6, 0.4), 0.1,
                       0.0, {"o2-object"})
    assert [ob.id for ob in kept] == ["w", "q"]


def test_the_margin_grows_with_what_can_put_a_wall_off() -> None:
    base = proof_margin(PARAMS, 1.0, 0.05)
    noisy = proof_margin({**PARAMS, "sensor.position_noise": 0.05}, 1.0, 0.15)
    drift = proof_margin({**PARAMS, "odometry.drift": 0.01}, 1.0, 0.05)
    pieces = proof_margin({**PARAMS, "sensor.partial_outlines": True}, 1.0, 0.05)
    assert noisy == pytest.approx(base + 0.2)
    assert drift == pytest.approx(base + PARAMS["odometry.max_correction"])
    assert pieces == pytest.approx(base + 0.1)
