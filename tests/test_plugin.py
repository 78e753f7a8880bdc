"""Tasks are plugins: a new task is one module, with no edit to the cycle or the assigner.

The plugin here is the paper's own example of a sensing task it did not implement,
"recognizing own position by measuring known landmarks" (Sec. III-A, task (2)): one
optional instance per free robot, looking at the goal, a known landmark.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any, ClassVar

from cotransport import Simulation, load_scenario
from cotransport.planner.belief import Belief, RobotState
from cotransport.planner.instances import Ability, TaskInstance
from cotransport.planner.tasks.base import (
    Assigned,
    CommandPart,
    Generated,
    Task,
    register_task,
    registered_tasks,
)

SMALL = Path(__file__).parent / "data" / "small.yaml"


@register_task
class MeasureLandmark(Task):
    name = "landmark"
    ability = Ability.SENSE
    defaults: ClassVar[dict[str, Any]] = {"priority": 1, "C_surp": 1.0, "C_lack": 1.0}

    def generate(self, belief: Belief, free: Sequence[RobotState]) -> Generated:
        return Generated([
            TaskInstance(id=f"l{belief.cycle}-{r.id}", task=self.name, ability=self.ability,
                         priority=self.priority, required=False, target=belief.goal,
                         config_task=0.5)
            for r in free
        ], n_min=0)

    def plan(self, belief: Belief, assigned: Sequence[Assigned], moving: bool
             ) -> dict[str, CommandPart]:
        return {a.robot.id: CommandPart(sensor_target=a.instance.target) for a in assigned}


def test_a_plugin_task_runs_through_the_unchanged_cycle(tmp_path: Path) -> None:
    assert "landmark" in registered_tasks()
    text = SMALL.read_text() + "tasks: [search, displace, handle, landmark]\n"
    path = tmp_path / "with_plugin.yaml"
    path.write_text(text)
    sim = Simulation(load_scenario(path))
    records = [sim.step() for _ in range(15)]
    tasks = {i.task for r in records for i in r.instances}
    assert "landmark" in tasks
    assert all("landmark" in r.n_min for r in records)
    # Its instances get weights and, when a sensor is idle, robots (the trace's weights are
    # sparse: an instance the program considered with no robot is absent).
    assert any(i.assigned for r in records for i in r.instances if i.task == "landmark")
    assert any((r.weights or {}).get(i.id) for r in records for i in r.instances
               if i.task == "landmark")


def test_a_scenario_naming_an_unknown_task_is_refused(tmp_path: Path) -> None:
    import pytest

    from cotransport.errors import InputError

    path = tmp_path / "bad.yaml"
    path.write_text(SMALL.read_text() + "tasks: [search, handel]\n")
    with pytest.raises(InputError, match="did you mean handle"):
        load_scenario(path)
