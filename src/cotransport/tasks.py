"""The task plugin API: what a third-party task template imports, and its conformance check.

A task is a task template plus a motion planner (Sec. II-A, Fig. 2; the paper's are in
Sec. III-IV). A plugin subclasses `Task`, declares its `Capabilities` and parameters,
registers itself with `@register_task`, and is found through the entry point group
`cotransport.tasks` (docs/plugins.md). `check(MyTask)` runs it against a small scenario,
in the spirit of Gymnasium's `check_env`, and raises `TaskCheckError` naming what is wrong.
"""

from __future__ import annotations

import functools
import inspect
import json
import math
import re
from collections.abc import Callable, Mapping, Sequence
from typing import Any, NoReturn

from cotransport.planner.belief import Belief, RobotState
from cotransport.planner.handling import ROUTE_MARGIN, HandlingRoute, Retreat
from cotransport.planner.instances import Ability, TaskInstance
from cotransport.planner.tasks.base import (
    Assigned,
    Capabilities,
    CommandPart,
    Generated,
    Params,
    Task,
    TaskParam,
    assignment_parameters,
    register_task,
    registered_tasks,
)
from cotransport.record import RESERVED_FIELDS

__all__ = [
    "ROUTE_MARGIN",
    "Ability",
    "Assigned",
    "Belief",
    "Capabilities",
    "CommandPart",
    "Generated",
    "HandlingRoute",
    "Params",
    "Retreat",
    "RobotState",
    "Task",
    "TaskCheckError",
    "TaskInstance",
    "TaskParam",
    "assignment_parameters",
    "capabilities_of",
    "check",
    "register_task",
    "registered_tasks",
]

_CAPABILITIES: dict[str, Capabilities | None] = {}


def capabilities_of(name: str) -> Capabilities | None:
    """The capabilities the task `name` declares (None: no such task is installed).

    Looked up in the registry once per name (a trace reader asks for every robot of
    every record); a plugin registered after its name was first asked for is not seen."""
    if name not in _CAPABILITIES:
        cls = registered_tasks().get(name)
        _CAPABILITIES[name] = cls.capabilities if cls is not None else None
    return _CAPABILITIES[name]


# --- the conformance check --------------------------------------------------------------


class TaskCheckError(Exception):
    """What `check` found wrong with a task; the message names the task and the fault."""


#: The small world `check` runs a task in: three robots, a box on the way, a wall aside.
CHECK_SCENARIO: dict[str, Any] = {
    "name": "check", "seed": 3, "duration": 60,
    "world": {"size": [6.0, 4.0]},
    "object": {"pose": [1.5, 2.0, 0.0], "goal": [4.5, 2.0]},
    "robots": {"count": 3},
    "obstacles": [{"type": "box", "pose": [3.0, 2.0, 0.0]},
                  {"type": "wall", "size": [0.4, 0.4], "pose": [4.5, 3.3, 0.0]}],
}
#: The keys of a cycle's trace record that the record itself has (`CycleRecord`): no
#: task may add them.
RECORD_FIELDS = RESERVED_FIELDS
_NAME = re.compile(r"[a-z][a-z0-9_]*")
_SIGNS = ("", None, ">0", ">=0", "(0,1]")


def check(cls: type[Task], *, cycles: int = 4) -> None:
    """Check a task plugin the way the planner will use it; raise `TaskCheckError`
    naming the first fault found (in the spirit of Gymnasium's `check_env`).

    Checked: the class (a registered, concrete `Task` with a lower-case `name` and an
    `Ability`), its `Capabilities` (statuses and ranks, a one-letter upper-case letter,
    an acting ability if it moves or holds the object), its `parameters` (Step 4's three
    among them; a type, unit and sign rule the validator knows; a default from
    configs/paper.yaml, or its own if the table has none, of its type and within its
    limits); then, in a small scenario (`CHECK_SCENARIO`, with the built-in tasks beside
    it) for `cycles` cycles: that every instance it generates is well-formed (its task,
    its priority, a finite target and C_config-task, a term, unique ids), that N_min is
    a count, that `stop_reason` returns None or a status it declares, that `plan` and
    `finished` answer for the robots they were given, that `trace_fields` are JSON and
    none of the planner's own, and that the cycles run."""
    who = getattr(cls, "__name__", repr(cls))

    def fail(what: str) -> NoReturn:
        raise TaskCheckError(f"{who}: {what}")

    if not (isinstance(cls, type) and issubclass(cls, Task)):
        fail("is not a subclass of cotransport.tasks.Task")
    if inspect.isabstract(cls):
        fail(f"does not implement {', '.join(sorted(cls.__abstractmethods__))}")
    name = getattr(cls, "name", None)
    if not isinstance(name, str) or not _NAME.fullmatch(name):
        fail(f"`name` must be a lower-case identifier (it prefixes its parameters), "
             f"got {name!r}")
    if registered_tasks().get(name) is not cls:
        fail(f"is not registered as {name!r}: decorate it with @register_task, and name "
             "its module under the entry point group cotransport.tasks")
    if not isinstance(getattr(cls, "ability", None), Ability):
        fail(f"`ability` must be an Ability (SENSE, ACT or BOTH), got "
             f"{getattr(cls, 'ability', None)!r}")
    _check_capabilities(cls, fail)
    values = _check_parameters(cls, fail)
    _check_in_a_run(cls, values, cycles, fail)


def _check_capabilities(cls: type[Task], fail: Callable[[str], NoReturn]) -> None:
    caps = cls.capabilities
    if not isinstance(caps, Capabilities):
        fail(f"`capabilities` must be a Capabilities, got {caps!r}")
    if (caps.moves_object or caps.holds_object) and not cls.ability.acts:
        fail("declares that it moves or holds the object, but its ability does not act")
    seen: set[str] = set()
    for entry in caps.stops:
        if not (isinstance(entry, tuple) and len(entry) == 2):
            fail(f"`capabilities.stops` holds (status, rank) pairs, got {entry!r}")
        status, rank = entry
        if not isinstance(status, str) or not status or status == "move":
            fail(f"a stop status must be a non-empty string other than 'move', got "
                 f"{status!r}")
        if isinstance(rank, bool) or not isinstance(rank, int):
            fail(f"the rank of {status!r} must be an integer, got {rank!r}")
        if status in seen:
            fail(f"declares the stop status {status!r} twice")
        seen.add(status)
    if caps.letter and not (len(caps.letter) == 1 and caps.letter.isupper()):
        fail(f"`capabilities.letter` must be one upper-case letter or '', got "
             f"{caps.letter!r}")


def _check_parameters(cls: type[Task], fail: Callable[[str], NoReturn]) -> dict[str, Any]:
    """Each declared parameter against the table; its value, by full name."""
    from cotransport.params import param_table

    table = param_table()
    names = [getattr(q, "name", None) for q in cls.parameters]
    for q in cls.parameters:
        if not isinstance(q, TaskParam):
            fail(f"`parameters` holds TaskParam entries, got {q!r}")
    missing = [k for k in ("priority", "C_surp", "C_lack") if k not in names]
    if missing:
        fail(f"declares no {', '.join(missing)} (Step 4's parameters: start `parameters` "
             "with *assignment_parameters())")
    twice = sorted({k for k in names if k is not None and names.count(k) > 1})
    if twice:
        fail(f"declares {', '.join(map(str, twice))} twice")
    values: dict[str, Any] = {}
    for q in cls.parameters:
        full = f"{cls.name}.{q.name}"
        if q.type not in (int, float, bool):
            fail(f"{full}: type must be int, float or bool, got {q.type!r}")
        if q.sign not in _SIGNS:
            fail(f"{full}: sign must be one of {_SIGNS}, got {q.sign!r}")
        entry = table.get(full)
        if entry is not None:
            if q.default is not None:
                fail(f"{full}: configs/paper.yaml holds its default; declare none")
            if str(entry["unit"]) != q.unit:
                fail(f"{full}: declared in {q.unit!r}, configs/paper.yaml says "
                     f"{entry['unit']!r}")
            value = entry["value"]
        elif q.default is None:
            fail(f"{full}: configs/paper.yaml has no {full}: give it a default")
        else:
            value = q.default
        if type(value) is not q.type and not (q.type is float and type(value) is int):
            fail(f"{full}: the default {value!r} is not of its type {q.type.__name__}")
        if q.type is not bool:
            lo, hi = q.limits
            if (lo is not None and value < lo) or (hi is not None and value > hi):
                fail(f"{full}: the default {value!r} lies outside its limits {q.limits}")
        values[full] = value
    return values


def _check_in_a_run(cls: type[Task], values: Mapping[str, Any], cycles: int,
                    fail: Callable[[str], NoReturn]) -> None:
    from cotransport.scenario import DEFAULT_TASKS, scenario_from_dict
    from cotransport.simulation import Simulation

    tasks = [*DEFAULT_TASKS, *([cls.name] if cls.name not in DEFAULT_TASKS else [])]
    scenario = scenario_from_dict({**CHECK_SCENARIO, "tasks": tasks}, file="check")
    try:
        sim = Simulation(scenario)
    except TaskCheckError:
        raise
    except Exception as exc:
        fail(f"could not be set up in a planner: {type(exc).__name__}: {exc}")
    mine = [t for ts in sim.planner.task_sets for t in ts if t.name == cls.name]
    if not mine or not all(type(t) is cls for t in mine):
        fail("the planner did not make it from its name")
    for task in mine:
        for key, value in values.items():
            if key not in task.params:
                fail(f"reads no {key} (a Task subclass must call Task.__init__)")
            if task.params[key] != value and key not in scenario.params:
                fail(f"{key} is {task.params[key]!r}, its default {value!r}")
        _watch(task, fail)
    for k in range(cycles):
        try:
            sim.step()
        except TaskCheckError:
            raise
        except Exception as exc:
            fail(f"cycle {k} raised {type(exc).__name__}: {exc}")


def _watch(task: Task, fail: Callable[[str], NoReturn]) -> None:
    """Wrap the planner's calls into `task` (instance attributes shadow its methods) with
    the checks of their answers."""
    declared = {s for s, _ in task.capabilities.stops}
    generate, stop_reason, plan = task.generate, task.stop_reason, task.plan
    finished, trace_fields = task.finished, task.trace_fields

    @functools.wraps(generate)
    def checked_generate(belief: Belief, free: Sequence[RobotState]) -> Generated:
        out = generate(belief, free)
        if not isinstance(out, Generated):
            fail(f"generate returned {type(out).__name__}, not a Generated")
        if isinstance(out.n_min, bool) or not isinstance(out.n_min, int) or out.n_min < 0:
            fail(f"generate's n_min must be a count (an int >= 0), got {out.n_min!r}")
        ids: set[str] = set()
        for inst in out.instances:
            _check_instance(task, inst, fail)
            if inst.id in ids:
                fail(f"generate made two instances with the id {inst.id!r}")
            ids.add(inst.id)
        return out

    @functools.wraps(stop_reason)
    def checked_stop(belief: Belief, assigned: Sequence[Assigned]) -> str | None:
        status = stop_reason(belief, assigned)
        if status is not None and status not in declared:
            fail(f"stop_reason returned {status!r}, which capabilities.stops does not "
                 f"declare (declared: {sorted(declared) or 'none'})")
        if not isinstance(task.stop_why, str):
            fail(f"stop_why must be a string, got {task.stop_why!r}")
        return status

    @functools.wraps(plan)
    def checked_plan(belief: Belief, assigned: Sequence[Assigned], moving: bool
                     ) -> dict[str, CommandPart]:
        parts = plan(belief, assigned, moving)
        if not isinstance(parts, dict):
            fail(f"plan returned {type(parts).__name__}, not a dict of robot id to "
                 "CommandPart")
        given = {a.robot.id for a in assigned}
        for rid, part in parts.items():
            if rid not in given:
                fail(f"plan commands robot {rid!r}, which was not assigned to it")
            if not isinstance(part, CommandPart):
                fail(f"plan's part for {rid} is {type(part).__name__}, not a CommandPart")
        return parts

    @functools.wraps(finished)
    def checked_finished(belief: Belief, instance: TaskInstance, robot: RobotState) -> bool:
        done = finished(belief, instance, robot)
        if not isinstance(done, bool):
            fail(f"finished must answer True or False, got {done!r}")
        return done

    @functools.wraps(trace_fields)
    def checked_fields(belief: Belief) -> dict[str, Any]:
        fields = trace_fields(belief)
        if not isinstance(fields, dict):
            fail(f"trace_fields returned {type(fields).__name__}, not a dict")
        clash = sorted(RECORD_FIELDS & set(fields))
        if clash:
            fail(f"trace_fields would overwrite the planner's {', '.join(clash)}")
        try:
            json.dumps(fields)
        except (TypeError, ValueError) as exc:
            fail(f"trace_fields are not JSON: {exc}")
        return fields

    task.generate = checked_generate  # type: ignore[method-assign]
    task.stop_reason = checked_stop  # type: ignore[method-assign]
    task.plan = checked_plan  # type: ignore[method-assign]
    task.finished = checked_finished  # type: ignore[method-assign]
    task.trace_fields = checked_fields  # type: ignore[method-assign]


def _check_instance(task: Task, inst: Any, fail: Callable[[str], NoReturn]) -> None:
    if not isinstance(inst, TaskInstance):
        fail(f"generate's instances must be TaskInstance, got {type(inst).__name__}")
    what = f"instance {inst.id!r}"
    if not isinstance(inst.id, str) or not inst.id:
        fail(f"an instance id must be a non-empty string, got {inst.id!r}")
    if inst.task != task.name:
        fail(f"{what} names the task {inst.task!r}, not {task.name!r}")
    if not isinstance(inst.ability, Ability) or (
            inst.ability is not task.ability and task.ability is not Ability.BOTH):
        fail(f"{what} needs {inst.ability!r}; the task's ability is {task.ability!r}")
    if inst.priority != task.priority:
        fail(f"{what} has priority {inst.priority!r}, the task's is {task.priority}")
    target = inst.target
    if not (isinstance(target, tuple | list) and len(target) == 2
            and all(isinstance(v, int | float) and math.isfinite(v) for v in target)):
        fail(f"{what}: its target must be two finite numbers (x, y), got {target!r}")
    if not (isinstance(inst.config_task, int | float) and math.isfinite(inst.config_task)):
        fail(f"{what}: C_config-task must be a finite number, got {inst.config_task!r}")
    if inst.term not in ("cycle", "indefinite"):
        fail(f"{what}: term must be 'cycle' or 'indefinite', got {inst.term!r}")
    if inst.takers is not None and not (isinstance(inst.takers, frozenset)
                                        and all(isinstance(r, str) for r in inst.takers)):
        fail(f"{what}: takers must be None or a frozenset of robot ids, got "
             f"{inst.takers!r}")
    if not isinstance(inst.data, dict):
        fail(f"{what}: data must be a dict, got {type(inst.data).__name__}")
