"""The handling route as the tasks of one object share it (Sec. IV-B, IV-C).

The motion planner of "handle an object" keeps the subgoal list and plans the route
round the unremovable obstacles (Sec. IV-C); "displace movable objects" clears the
removable ones out of it (Sec. IV-B). Two things pass between them, through this object
rather than through the belief: what blocks the route when what is known leaves the
formation none (`blocked`, written by the route's planner each cycle, read by whoever
can clear it), and a requested retreat (`retreat`: where the formation backs off to so
that a push sequence can be made from there; requested by the task that plans the
pushes, ended by either). The planner (`cotransport.planner.core.Planner`) makes one per
object and gives it to every task of that object (`Task.route`).
"""

from __future__ import annotations

from typing import NamedTuple

from cotransport.driver import Point
from cotransport.planner.rearrange import Blocked

#: An unremovable obstacle closer than this (m) to the formation's swept path blocks it.
ROUTE_MARGIN = 0.05


class Retreat(NamedTuple):
    """Where the formation backs off to, and the cycle the retreat was requested."""

    to: Point
    since: int


class HandlingRoute:
    """What blocks one object's handling route, and a requested retreat.

    Written only through its methods, so that who may change what stays declared:
    `block` belongs to the route's planner, `request_retreat` to the task that plans the
    pushes, `end_retreat` to either."""

    __slots__ = ("_blocked", "_retreat")

    def __init__(self) -> None:
        self._blocked: Blocked | None = None
        self._retreat: Retreat | None = None

    @property
    def blocked(self) -> Blocked | None:
        """No route among what is known, but one among the walls alone: what a sequence
        of pushes may clear (None while a route is known, or none could be)."""
        return self._blocked

    def block(self, blocked: Blocked | None) -> None:
        """Set what blocks the route this cycle (None: nothing a push could clear)."""
        self._blocked = blocked

    @property
    def retreat(self) -> Retreat | None:
        """The retreat requested and not yet ended."""
        return self._retreat

    def request_retreat(self, to: Point, cycle: int) -> None:
        """Ask the formation to back off to `to` (requested in `cycle`)."""
        self._retreat = Retreat(to, cycle)

    def end_retreat(self) -> None:
        """The retreat is over (the formation got there, a route is known again, or it
        did not get there in time)."""
        self._retreat = None
