"""What every task is: a task template plus a motion planner (Sec. II-A, Fig. 2).

"The designer should prepare a 'task template' and a 'motion planner' independently for
each task." A task is one module that subclasses `Task` and registers itself with
`@register_task`; the cycle and the assigner know tasks only through this interface.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

from cotransport.driver import Point
from cotransport.planner.belief import Belief, RobotState
from cotransport.planner.instances import Ability, TaskInstance
from cotransport.planner.registry import Registry

Params = Mapping[str, Any]


@dataclass(frozen=True, slots=True)
class Generated:
    """A template's output for one cycle (Table I(b)): the instances and N_min.

    The assigner demands that at least `n_min` of the `required` instances are assigned,
    unless this task's priority level is relaxed.
    """

    instances: list[TaskInstance]
    n_min: int


@dataclass(slots=True)
class CommandPart:
    """One task's share of a robot's command: the acting half, the sensing half, or both."""

    path: tuple[Point, ...] | None = None
    speed: float | None = None
    velocity: Point | None = None
    sensor_target: Point | None = None
    grasp: int | None = None
    release: bool = False
    done_at_end: bool = False
    #: The act needs this part's sensor target (a landmark to read before grasping):
    #: it takes the sensor from an optional sensing instance, never from a required one.
    needs_sensor: bool = False
    events: list[str] = field(default_factory=list)


@dataclass(frozen=True, slots=True)
class Assigned:
    """An instance and the robot that will execute it in the coming cycle."""

    instance: TaskInstance
    robot: RobotState


class Task(ABC):
    """Base class of a task plugin. Subclasses set `name` and `ability` and implement
    `generate` (the template, Step 3) and `plan` (the motion planner, Step 5).

    Parameters are read from the flat parameter table under the task's own prefix:
    `<name>.priority`, `<name>.C_surp`, `<name>.C_lack` (Table I(d), (e)).
    """

    name: ClassVar[str]
    ability: ClassVar[Ability]
    #: A plugin's own parameters (without the `<name>.` prefix), used where the run's
    #: parameter table has none: `{"priority": 2, "C_surp": 1.0, "C_lack": 8.0}`.
    defaults: ClassVar[dict[str, Any]] = {}
    #: With several objects each object has its own template of every task (issue 10).
    #: A task whose instances name a thing of the world rather than of the object (a
    #: box to displace, a robot to localise) is `shared`: the same instance id from two
    #: objects' templates is one instance (the first object's), counted once in N_min.
    #: The instance ids of other tasks are prefixed with the object's name.
    shared: ClassVar[bool] = False

    def __init__(self, params: Params) -> None:
        #: Why this task stopped the object this cycle (set by `stop_reason`); "" if not.
        self.stop_why = ""
        own = {f"{self.name}.{k}": v for k, v in self.defaults.items()}
        self.params: Params = {**own, **params} if own else params

    def param(self, key: str) -> Any:
        return self.params[f"{self.name}.{key}"]

    @property
    def priority(self) -> int:
        return int(self.param("priority"))

    @property
    def C_surp(self) -> float:
        return float(self.param("C_surp"))

    @property
    def C_lack(self) -> float:
        return float(self.param("C_lack"))

    @abstractmethod
    def generate(self, belief: Belief, free: Sequence[RobotState]) -> Generated:
        """Step 3: the task template. Instances for the coming cycle from the belief."""

    @abstractmethod
    def plan(self, belief: Belief, assigned: Sequence[Assigned], moving: bool
             ) -> dict[str, CommandPart]:
        """Step 5: the motion planner for this task's assigned instances, keyed by robot id.

        `moving` says whether the object translates in the coming cycle (the suppression
        mechanism between the motion planners, Sec. IV-C, has already been applied).
        Indefinite instances still bound to a robot are passed again every cycle.
        """

    def stop_reason(self, belief: Belief, assigned: Sequence[Assigned]) -> str | None:
        """The object-motion status this task imposes, if it must keep the object still
        (e.g. "stop_displacing"); None lets it move. Called before `plan`. An override
        that stops the object sets `stop_why` to say why, readably (the trace's
        `object.why`)."""
        self.stop_why = ""
        return None

    def finished(self, belief: Belief, instance: TaskInstance, robot: RobotState) -> bool:
        """For indefinite instances: whether the bound robot's instance is complete."""
        return True

    def observe(self, belief: Belief) -> None:
        """Hook after Step 2 (integration), for state a task keeps across cycles."""

    def trace_fields(self, belief: Belief) -> dict[str, Any]:
        """Extra top-level fields this task adds to the cycle's trace record."""
        return {}


TASKS: Registry[Task] = Registry("task", "cotransport.planner.tasks", "cotransport.tasks")


def register_task(cls: type[Task]) -> type[Task]:
    """Class decorator: make a task available by its `name`. Duplicate names are refused."""
    return TASKS.register(cls)


def registered_tasks() -> dict[str, type[Task]]:
    """Built-in tasks plus those registered by plugins (entry point group `cotransport.tasks`)."""
    return TASKS.load()
