"""The robots as the planner knows them after Step 2 (Sec. II-A), and one object's view of
a robot when there are several objects."""

from __future__ import annotations

import operator
from dataclasses import dataclass
from typing import Any

from cotransport.driver import Point, Pose


@dataclass
class RobotState:
    """A robot as the planner knows it after Step 2."""

    id: str
    pose: Pose
    grasping: int | None = None
    bound: str | None = None  # id of the unfinished indefinite instance it is bound to
    done: bool = False  # declared completion during the last cycle
    landmark_fixes: int = 0  # odometry corrections from a landmark so far
    unheard: int = 0  # consecutive cycles without a report (0: it reported this cycle)
    holding: int = 0  # which object (index) `grasping` is a hole of, when grasping
    #: This cycle, a required sensing instance of a higher priority level that only this
    #: robot can take needs its sensor (the landmark fix of `localize`): templates that
    #: count what free robots can sense at once leave it out (core, Step 3).
    sensor_claimed: bool = False

    @property
    def position(self) -> Point:
        return (self.pose[0], self.pose[1])

    @property
    def heard(self) -> bool:
        return self.unheard == 0

    @property
    def base_free(self) -> bool:
        """Not holding any object: its base may walk (with several objects, a robot that
        holds another object is not a holder of this one, yet cannot walk)."""
        return self.grasping is None

    @property
    def free(self) -> bool:
        """Sec. III-B: free robots "have finished the instances already assigned to them";
        a robot not heard from this cycle is not free (Sec. II-A: "regarded as not
        existing")."""
        return self.bound is None and self.unheard == 0


class RobotView:
    """A robot as the planners of one object see it, when there are several objects:
    a robot holding another object is not holding this one. Everything else
    is the robot's state itself (read through; only the planner core writes it)."""

    __slots__ = ("_object", "state")

    def __init__(self, state: RobotState, obj: int) -> None:
        self.state = state
        self._object = obj

    def __getattr__(self, name: str) -> Any:
        return getattr(self.state, name)

    # What the planners read most, read through without `__getattr__`'s failed lookup
    # first (millions of reads a cycle in a warehouse).
    id = property(operator.attrgetter("state.id"))
    pose = property(operator.attrgetter("state.pose"))
    position = property(operator.attrgetter("state.position"))
    free = property(operator.attrgetter("state.free"))
    base_free = property(operator.attrgetter("state.base_free"))
    bound = property(operator.attrgetter("state.bound"))
    unheard = property(operator.attrgetter("state.unheard"))
    holding = property(operator.attrgetter("state.holding"))

    @property
    def grasping(self) -> int | None:
        g = self.state.grasping
        return g if g is not None and self.state.holding == self._object else None

    def __repr__(self) -> str:
        return f"RobotView({self.state!r}, object {self._object})"
