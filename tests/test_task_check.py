"""The conformance check of task plugins (`cotransport.tasks.check`): every built-in task
passes it, and a task with a fault fails it with a message naming the fault."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import pytest

from cotransport import tasks
from cotransport.planner.tasks import BUILTIN
from cotransport.tasks import (
    Ability,
    Assigned,
    Belief,
    Capabilities,
    CommandPart,
    Generated,
    RobotState,
    Task,
    TaskCheckError,
    TaskInstance,
    TaskParam,
    assignment_parameters,
    register_task,
    registered_tasks,
)


@pytest.mark.parametrize("name", BUILTIN)
def test_every_built_in_task_passes_the_check(name: str) -> None:
    tasks.check(registered_tasks()[name])


class _Look(Task):
    """A sound little sensing task: one optional instance a cycle, at the goal."""

    ability = Ability.SENSE
    parameters = tuple(dataclasses.replace(q, default=d) for q, d in
                       zip(assignment_parameters(), (1, 1.0, 1.0), strict=True))

    def generate(self, belief: Belief, free: Sequence[RobotState]) -> Generated:
        return Generated([TaskInstance(id=f"{self.name}{belief.cycle}", task=self.name,
                                       ability=self.ability, priority=self.priority,
                                       required=False, target=belief.goal)], 0)

    def plan(self, belief: Belief, assigned: Sequence[Assigned], moving: bool
             ) -> dict[str, CommandPart]:
        return {a.robot.id: CommandPart(sensor_target=belief.goal) for a in assigned}


@register_task
class Sound(_Look):
    name = "check_sound"


@register_task
class StopsUndeclared(_Look):
    name = "check_stops"

    def stop_reason(self, belief: Belief, assigned: Sequence[Assigned]) -> str | None:
        return "stop_looking"


@register_task
class WrongTaskName(_Look):
    name = "check_instances"

    def generate(self, belief: Belief, free: Sequence[RobotState]) -> Generated:
        out = super().generate(belief, free)
        return Generated([dataclasses.replace(i, task="search") for i in out.instances], 0)


@register_task
class CommandsOthers(_Look):
    name = "check_plan"

    def plan(self, belief: Belief, assigned: Sequence[Assigned], moving: bool
             ) -> dict[str, CommandPart]:
        return {rid: CommandPart() for rid in belief.robots}


@register_task
class NoDefault(_Look):
    name = "check_default"
    parameters = (*_Look.parameters, TaskParam("reach", "m"))


@register_task
class MovesWithoutActing(_Look):
    name = "check_moves"
    capabilities = Capabilities(moves_object=True)


@register_task
class Crashes(_Look):
    name = "check_crash"

    def generate(self, belief: Belief, free: Sequence[RobotState]) -> Generated:
        raise RuntimeError("boom")


class Unregistered(_Look):
    name = "check_unregistered"


def test_a_sound_plugin_passes() -> None:
    tasks.check(Sound)


@pytest.mark.parametrize(("cls", "message"), [
    (StopsUndeclared, "StopsUndeclared: stop_reason returned 'stop_looking', which "
                      "capabilities.stops does not declare"),
    (WrongTaskName, "WrongTaskName: instance 'check_instances0' names the task 'search'"),
    (CommandsOthers, "CommandsOthers: plan commands robot"),
    (NoDefault, "NoDefault: check_default.reach: configs/paper.yaml has no "
                "check_default.reach: give it a default"),
    (MovesWithoutActing, "MovesWithoutActing: declares that it moves or holds the object, "
                         "but its ability does not act"),
    (Crashes, "Crashes: cycle 0 raised RuntimeError: boom"),
    (Unregistered, "Unregistered: is not registered as 'check_unregistered'"),
    (int, "int: is not a subclass of cotransport.tasks.Task"),
])
def test_a_fault_is_named(cls: type, message: str) -> None:
    with pytest.raises(TaskCheckError) as err:
        tasks.check(cls)
    assert str(err.value).startswith(message)


def test_a_built_in_parameter_must_agree_with_the_table(monkeypatch: pytest.MonkeyPatch
                                                        ) -> None:
    """A declaration whose unit disagrees with configs/paper.yaml fails."""
    search = registered_tasks()["search"]
    other = tuple(dataclasses.replace(q, unit="cm") if q.name == "R_s" else q
                  for q in search.parameters)
    monkeypatch.setattr(search, "parameters", other)
    with pytest.raises(TaskCheckError, match=r"search.R_s: declared in 'cm', "
                                             r"configs/paper.yaml says 'm'"):
        tasks.check(search)
