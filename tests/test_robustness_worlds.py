"""Ten generated worlds must each reach the goal.

The worlds are the first ten seeds (0-9) of the fixed `small` family (2-4 robots, 0-3
boxes, 0-2 walls of any shape, 6-9 m): not chosen because they pass. Each is valid and
solvable by construction (cotransport.worldgen), so a run that does not reach the goal is
a failure of the planner or the world, never of the layout.
"""

from __future__ import annotations

import pytest

from cotransport import Simulation
from cotransport.worldgen import generate_world


@pytest.mark.parametrize("seed", range(10))
def test_generated_small_world_reaches_the_goal(seed: int) -> None:
    world = generate_world(seed, family="small")
    result = Simulation(world.scenario()).run()
    assert result.reached, (
        f"{world.command('w.yaml')}: {result.status} ({result.reason}) after "
        f"{result.summary['time_s']:g} s; {world.data['description']}")
    # No run beats the formation's shortest route at handling speed.
    assert result.summary["time_s"] >= world.ideal_time_s - 3 * world.scenario().params["cycle_s"]
