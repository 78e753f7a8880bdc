"""What the displace task keeps of each box between cycles (Sec. IV-B, VI-B).

"The robot that is once assigned this task goes on displacing the same object until the
robot declares the completion of its task" (Sec. IV-B), and the upper-level process
Sec. VI-B asks for "monitors the progress of the task execution": what a box's push is,
how it is going, what was tried and failed, and what it waits for outlive the cycle.
`BoxState` is that record for one box; `BoxBook` holds one per box id, made when the
task first needs it.

Two walks over the book decide the order of what the task makes (the instances for the
boxes in the way of a waiting push, the events of pushes seen not to have moved their
box), and so the runs: they visit boxes in the order their `wanted` and `verify` entries
were set from nothing (`BoxBook.want`, `BoxBook.check_later`), not in the book's order.
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Iterator
from dataclasses import dataclass

from shapely.geometry import Polygon

from cotransport.driver import Point
from cotransport.planner.pushes import Boxed, PushPlan


@dataclass(slots=True)
class BoxState:
    """What the displace task keeps of one box (`DisplaceMovable.box`). Its values are
    immutable (tuples, frozensets, frozen plans), so a copy is a snapshot."""

    #: Its planned push, while a pusher is on it (kept with where the box stood).
    push: PushPlan | None = None
    #: The progress monitor's (closest the pusher has come to the push's end, cycles
    #: since it came closer), while it is pushed or waits.
    progress: tuple[float, int] | None = None
    #: Pushes of it given up (by the monitor, or seen not to have moved it) ...
    given_up: int = 0
    #: ... and the directions in which they stalled: not tried again.
    failed_axes: tuple[Point, ...] = ()
    #: Its pusher has stood against it on its push line since the last push given up (a
    #: push that stalls then failed to move the box, not to reach it) ...
    touched: bool = False
    #: ... and a push was given up while it was touched (pinned at the second).
    stuck: bool = False
    #: Every push of it is blocked by other boxes, for now ...
    boxed: bool = False
    #: ... and what its push needs clear: the boxes there are displaced first.
    wanted: Boxed | None = None
    #: Boxes found to have no push that clears the way for its push.
    no_clear: frozenset[str] = frozenset()
    #: A push declared done, checked when the box is seen again: where the box stood,
    #: and the push.
    verify: tuple[Point, PushPlan] | None = None
    #: Cycles spent looking at its outline (seen only in part).
    looking: int = 0
    #: Where the formation backs off to so it can be pushed, and the cycle it began;
    #: and how many times it has backed off for it.
    room: tuple[Point, int] | None = None
    retreats: int = 0
    #: Its pusher's place and the cycles it has stood there.
    still: tuple[Point, int] | None = None
    #: Its pusher knows no way to it but through the truck.
    no_way: bool = False
    #: The step of a push sequence being offered or made for it.
    step: PushPlan | None = None
    #: When `wanted` and `verify` were last set from nothing (the walks' order).
    wanted_order: int = 0
    verify_order: int = 0

    def end_push(self) -> None:
        """Its push is over, made or given up: nothing of it is kept but what failed."""
        self.push = self.progress = self.still = self.step = None
        self.boxed = False


class BoxBook:
    """One `BoxState` per box id, made when first needed."""

    def __init__(self) -> None:
        self._boxes: dict[str, BoxState] = {}
        self._order = itertools.count()

    def __getitem__(self, oid: str) -> BoxState:
        """Box `oid`'s state, to read and write (made when first needed)."""
        s = self._boxes.get(oid)
        if s is None:
            s = self._boxes[oid] = BoxState()
        return s

    def get(self, oid: str) -> BoxState | None:
        """Box `oid`'s state, if the task has dealt with it."""
        return self._boxes.get(oid)

    def items(self) -> Iterator[tuple[str, BoxState]]:
        return iter(self._boxes.items())

    def copy(self, oid: str) -> BoxState:
        """A snapshot of box `oid`'s state (all defaults for a box not dealt with)."""
        s = self._boxes.get(oid)
        return BoxState() if s is None else dataclasses.replace(s)

    def copies(self) -> dict[str, BoxState]:
        """A snapshot of every box's state, by id."""
        return {oid: dataclasses.replace(s) for oid, s in self._boxes.items()}

    def pushing(self, oid: str) -> bool:
        """Whether a push of `oid` is planned (a pusher is on it)."""
        s = self._boxes.get(oid)
        return s is not None and s.push is not None

    def planned(self) -> dict[str, Polygon]:
        """The destinations of the pushes planned, by box id."""
        return {oid: s.push.destination for oid, s in self._boxes.items() if s.push is not None}

    def drop_push(self, oid: str) -> None:
        """`oid`'s push is no more: its plan and its progress are forgotten."""
        s = self._boxes.get(oid)
        if s is not None:
            s.push = s.progress = None

    def want(self, oid: str, wait: Boxed) -> None:
        """Box `oid` waits for the boxes in the way of `wait`'s push."""
        s = self[oid]
        if s.wanted is None:
            s.wanted_order = next(self._order)
        s.wanted = wait

    def check_later(self, oid: str, before: Point, push: PushPlan) -> None:
        """Box `oid` was pushed from `before`: check where it is seen next."""
        s = self[oid]
        if s.verify is None:
            s.verify_order = next(self._order)
        s.verify = (before, push)

    def waiting(self) -> list[tuple[str, BoxState]]:
        """The boxes that wait for others, in the order they began to."""
        return sorted(((oid, s) for oid, s in self._boxes.items() if s.wanted is not None),
                      key=lambda w: w[1].wanted_order)

    def to_check(self) -> list[tuple[str, BoxState]]:
        """The boxes whose push is to be checked, in the order they were pushed."""
        return sorted(((oid, s) for oid, s in self._boxes.items() if s.verify is not None),
                      key=lambda c: c[1].verify_order)
