"""The task plugin API: what a third-party task template imports, and its conformance check.

A task is a task template plus a motion planner (Sec. II-A, Fig. 2; the paper's are in
Sec. III-IV). A plugin subclasses `Task`, declares its `Capabilities` and parameters,
registers itself with `@register_task`, and is found through the entry point group
`cotransport.tasks` (docs/plugins.md). `check(MyTask)` runs it against a small scenario,
in the spirit of Gymnasium's `check_env`, and raises `TaskCheckError` naming what is wrong.
"""

from __future__ import annotations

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
    register_task,
    registered_tasks,
)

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
    "TaskInstance",
    "capabilities_of",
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
