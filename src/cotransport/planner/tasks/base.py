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
from cotransport.planner.handling import HandlingRoute
from cotransport.planner.instances import Ability, TaskInstance
from cotransport.planner.reach import Unreachable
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
class TaskParam:
    """One parameter of a task, `<task>.<name>` in the parameter table.

    A built-in task's default, unit and source are configs/paper.yaml's (the one table of
    values and sources; `unit` and `type` must agree with it, which `cotransport.tasks.check`
    verifies). A plugin's parameter that the table does not hold takes `default`. The
    validator (`cotransport.params`) holds an override within `limits`, in `unit`, and to
    the sign `sign` ("" for the rule by unit: positive for a physical unit, else zero or
    positive; ">0", ">=0", "(0,1]", or None for any sign)."""

    name: str
    unit: str = ""
    type: type = float
    limits: tuple[float | None, float | None] = (None, 1e6)
    sign: str | None = ""
    default: Any = None


def assignment_parameters(least_priority: int = 1) -> tuple[TaskParam, ...]:
    """The parameters every task has for Step 4: its priority level P (Table I(d)) and
    C_surp, C_lack of its C_num (Table I(e)). `least_priority`: 0 for a level above the
    paper's three (`localize`)."""
    return (TaskParam("priority", "", int, (least_priority, 1000),
                      ">0" if least_priority > 0 else ">=0"),
            TaskParam("C_surp", "", float, (None, 1e6)),
            TaskParam("C_lack", "", float, (None, 1e6)))


@dataclass(frozen=True, slots=True)
class Capabilities:
    """What a task is to the planner, the trace and the advice, declared by the task
    (`Task.capabilities`) so that none of them tests a task's name."""

    #: Its command parts' `velocity` is the object's (Sec. IV-C: the handling robots move
    #: the object): a holder with no acting instance of its own moves with it.
    moves_object: bool = False
    #: Its robots act by holding the object: one assigned it while not holding (on its
    #: way to a hole) is shown in lower case in the task table (Fig. 13's "h").
    holds_object: bool = False
    #: The object-motion statuses `stop_reason` may return, as (status, rank): when
    #: several tasks keep the object still, the status of the lowest rank names the
    #: cycle's, and one no task declares ranks after all that are (ties by name). The
    #: built-in ranks: reached 0 (the goal, which ends an object's run), unreachable 5
    #: (a proof that it never will, which ends the run: `cotransport.planner.reach`),
    #: stop_no_route 10, stop_waiting 20 (handle), stop_displacing 30 (displace), stop_unsearched 40
    #: (search).
    stops: tuple[tuple[str, int], ...] = ()
    #: Fig. 13's letter in the task table; "" for the name's first letter, upper case.
    letter: str = ""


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
    #: Its parameters (`TaskParam`), read as `param(name)`: Step 4's three
    #: (`assignment_parameters`) and its own.
    parameters: ClassVar[tuple[TaskParam, ...]] = assignment_parameters()
    #: A plugin's own parameters (without the `<name>.` prefix), used where the run's
    #: parameter table has none: `{"priority": 2, "C_surp": 1.0, "C_lack": 8.0}`. The
    #: `default`s of `parameters` come first, these after.
    defaults: ClassVar[dict[str, Any]] = {}
    #: With several objects each object has its own template of every task.
    #: A task whose instances name a thing of the world rather than of the object (a
    #: box to displace, a robot to localise) is `shared`: the same instance id from two
    #: objects' templates is one instance (the first object's), counted once in N_min.
    #: The instance ids of other tasks are prefixed with the object's name.
    shared: ClassVar[bool] = False
    #: What the planner, the trace and the advice need to know of it (`Capabilities`).
    capabilities: ClassVar[Capabilities] = Capabilities()

    def __init__(self, params: Params) -> None:
        #: Why this task stopped the object this cycle (set by `stop_reason`); "" if not.
        self.stop_why = ""
        #: The proof that the object cannot reach its goal when `stop_reason` says
        #: "unreachable" (`cotransport.planner.reach`): the simulation ends the run on it
        #: and names the walls; None otherwise.
        self.verdict: Unreachable | None = None
        #: The object's handling route as its tasks share it (`HandlingRoute`): the
        #: planner gives every task of one object the same; a task made alone has its own.
        self.route = HandlingRoute()
        own = {f"{self.name}.{q.name}": q.default for q in self.parameters
               if q.default is not None}
        own.update({f"{self.name}.{k}": v for k, v in self.defaults.items()})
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

    @classmethod
    def warnings(cls, params: Params, robots: int) -> list[str]:
        """Warnings about a valid scenario with these parameters and this many robots
        that this task is unlikely to work with as meant (`cotransport.advice`)."""
        return []


TASKS: Registry[Task] = Registry("task", "cotransport.planner.tasks", "cotransport.tasks")


def register_task(cls: type[Task]) -> type[Task]:
    """Class decorator: make a task available by its `name`. Duplicate names are refused."""
    return TASKS.register(cls)


def registered_tasks() -> dict[str, type[Task]]:
    """Built-in tasks plus those registered by plugins (entry point group `cotransport.tasks`)."""
    return TASKS.load()
