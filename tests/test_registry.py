"""Tasks and assigners share one plugin registry: a name taken is refused, an unknown name
gets the closest known one."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import ClassVar

import numpy as np
import pytest

from cotransport.planner.assigners import Assigner, make_assigner, register_assigner
from cotransport.planner.assignment import Assignment
from cotransport.planner.instances import TaskInstance
from cotransport.planner.tasks.base import TASKS, register_task, registered_tasks


class _Nobody(Assigner):
    name = "greedy"  # taken by the built-in
    defaults: ClassVar[dict[str, object]] = {}

    def assign(self, instances: Sequence[TaskInstance], robot_ids: Sequence[str],
               weights: np.ndarray, n_min: Mapping[str, int], *, time_limit: float = 1.0,
               priorities: Mapping[str, int] | None = None) -> Assignment:
        return Assignment({}, {}, {}, 0.0, (), "nobody", 0.0)


def test_a_second_class_under_a_taken_name_is_refused() -> None:
    make_assigner("greedy")  # the built-ins are registered
    with pytest.raises(ValueError, match="an assigner named 'greedy' is already registered"):
        register_assigner(_Nobody)
    search = registered_tasks()["search"]
    impostor = type("Search", (search,), {})
    with pytest.raises(ValueError, match="a task named 'search' is already registered"):
        register_task(impostor)
    assert register_task(search) is search  # the same class again changes nothing
    assert registered_tasks()["search"] is search


def test_an_unknown_name_gets_the_closest_known_one() -> None:
    with pytest.raises(ValueError, match=r"unknown assigner 'hungarain'; did you mean hungarian\?"):
        make_assigner("hungarain")
    with pytest.raises(ValueError, match=r"^unknown assigner 'xyz'; known: (\w+, )*greedy, "):
        make_assigner("xyz")  # (other tests register plugins: the list may be longer)


def test_the_task_registry_words_its_errors_by_its_kind() -> None:
    assert {"search", "displace", "handle", "localize"} <= set(registered_tasks())
    assert TASKS.unknown("serch") == "unknown task 'serch'; did you mean search?"
    with pytest.raises(ValueError, match="did you mean handle"):
        TASKS.get("handel")
    assert TASKS.get("handle") is registered_tasks()["handle"]
