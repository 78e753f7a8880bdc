"""The "displace movable objects" task: template and motion planner (Table I, Sec. IV-B).

Template: "The detected removable object will be treated as the one which should be
displaced if it is within the circle with a R_c radius around the center of the handling
object" and, Table I(c), until "the obstacle is removed out of the handling path": so an
instance exists for each known removable obstacle inside R_c that lies in the area the
object sweeps along its planned path. N_min = N_max = the number of such obstacles.
The term is indefinite: "the robot that is once assigned this task goes on displacing the
same object until the robot declares the completion of its task."

Motion planner: "A robot first approaches a removable object, and then displaces it
vertically to the path of the handling object. The robot continues trying to displace the
object until the object is no longer in the area that can be swept by the motion of the
handling object ... If there are several removable obstacles, the removing path is
adjusted so that the final destinations do not overlap with each other (Fig. 5)."
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import shapely
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from cotransport.driver import Point
from cotransport.geometry import distance, swept_area
from cotransport.planner.belief import Belief, KnownObstacle, RobotState, beyond_cut
from cotransport.planner.boxes import BoxBook, BoxState
from cotransport.planner.clearing import formation_path, make_way, route, viewpoint
from cotransport.planner.instances import Ability, TaskInstance
from cotransport.planner.pushes import (
    Boxed,
    Lane,
    PushPlan,
    PushSearch,
    back_off_point,
    blocked_now,
    plan_sequence,
    push_clearance,
    push_lane,
    pusher_path,
    sequence_retreat,
)
from cotransport.planner.rearrange import Blocked, Push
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
)

GIVE_UPS = 2  # pushes given up before a box is taken for unremovable
#: Times the formation backs off to give one box's pusher room behind it.
RETREATS = 2
#: Cycles a pusher may stand still (within `STILL_MOVE` m) before its push is given up,
#: sooner than `displace.stall_cycles`, where standing is futile: when the object
#: cannot move without it (a team of two), or it knows no way to the box but through
#: the truck.
STILL_CYCLES = 3
STILL_MOVE = 0.03


@register_task
class DisplaceMovable(Task):
    """Displace movable objects (Table I, Sec. IV-B). What it keeps of each box between
    cycles (its push, the monitor's count, what failed, what it waits for) is one
    `BoxState` per box id, read through `box` and `boxes`."""

    name = "displace"
    ability = Ability.BOTH
    capabilities = Capabilities(letter="D", stops=(("stop_displacing", 30),))
    parameters = (
        *assignment_parameters(),
        TaskParam("R_c", "m", float, (None, 1000.0)),
        TaskParam("stall_cycles", "cycles", int, (1, 10_000)),
        TaskParam("clearance", "m", float, (None, 100.0)),
    )
    shared = True  # one instance per box, whichever objects' paths it is in

    def __init__(self, params: Params) -> None:
        super().__init__(params)
        self._book = BoxBook()  # what the task keeps of each box, by obstacle id
        # boxes in the way -> times the formation has backed off for a sequence (`_retreat`)
        self._seq_retreats: dict[tuple[str, ...], int] = {}
        # No route (`HandlingRoute.blocked`): the push sequence planned for the layout it was
        # planned in (`_sequence`); the step being offered or made is `BoxState.step`.
        self._sequence: tuple[tuple[object, ...], list[PushPlan], list[str]] | None = None

    # --- the state kept per box -----------------------------------------------------------

    @property
    def boxes(self) -> dict[str, BoxState]:
        """What the task keeps of each box it has dealt with, by obstacle id (a copy: the
        task's own state changes only through its planning calls)."""
        return self._book.copies()

    def box(self, oid: str) -> BoxState:
        """What the task keeps of box `oid` (a copy; all defaults for a box it has not
        dealt with)."""
        return self._book.copy(oid)

    # --- the handling path and what it sweeps ------------------------------------------

    def path_area(self, belief: Belief) -> BaseGeometry:
        """The area the object sweeps from where it is along the remaining subgoal list."""
        return belief.path_sweep()

    def next_sweep(self, belief: Belief) -> BaseGeometry:
        """The area the object would sweep in the coming cycle (Sec. IV-C condition 1)."""
        return belief.next_sweep(self.params["robot.speed_handling"] * self.params["cycle_s"])

    def in_the_way(self, belief: Belief, ob: KnownObstacle, area: BaseGeometry) -> bool:
        clearance: float = self.params["displace.clearance"]
        return ob.polygon.distance(area) < clearance

    # --- Step 3: the template ----------------------------------------------------------

    def generate(self, belief: Belief, free: Sequence[RobotState]) -> Generated:
        busy = {r.bound for r in belief.robots.values() if r.bound}
        # No route known: the next push of a sequence planned together, beside the
        # template's own instances (a box's step replaces its own instance).
        blocked = self.route.blocked
        step = [] if blocked is None else self._next_step(belief, blocked, busy)
        busy |= {i.id for i in step}
        area = self.path_area(belief)
        R_c = self.params["displace.R_c"]
        instances = []
        # The removable and maybe removable ones, in order, as the map keeps them (a pass
        # over every rack for each object was quadratic).
        for ob in belief.obstacles.movable():
            iid = f"d-{ob.id}"
            if iid in busy:
                continue
            if distance(ob.centre, belief.object_position) > R_c:
                continue
            if not self.in_the_way(belief, ob, area):
                continue
            instances.append(TaskInstance(
                id=iid, task=self.name, ability=self.ability, priority=self.priority,
                required=True, target=ob.centre, config_task=1.0, term="indefinite",
                data={"obstacle": ob.id},
            ))
        instances += self._clearing(belief, busy | {i.id for i in instances})
        instances = step + instances
        return Generated(instances, len(instances))

    def _next_step(self, belief: Belief, blocked: Blocked, busy: set[str]
                   ) -> list[TaskInstance]:
        """No known route, but one among the walls alone (`HandlingRoute.blocked`): the first
        push of a sequence that leaves the formation a route (`plan_pushes`); while it
        is being made, none (the next is planned from where it leaves the box). Empty
        too when no sequence is found: the boxes are then displaced one by one.

        Where the object and its holders stand is fixed for the search, so a box next to
        them may have no push at all (its pusher would stand inside the formation). When
        no sequence is found from where the formation stands, it is searched again from
        where the formation may back off to (`_retreat`); if one is found from there,
        the formation backs off first (`HandlingRoute.retreat`, moved by the handle task) and
        the sequence is planned again once it is there."""
        if any(f"d-{oid}" in busy for oid, b in self._book.items() if b.step is not None):
            return []
        for _, b in self._book.items():
            b.step = None
        if self.route.retreat is not None:
            if belief.cycle - self.route.retreat.since <= int(self.param("stall_cycles")):
                return []  # backing off: the sequence is planned from where it ends
            to = self.route.retreat.to
            belief.events.append(f"the object did not back off to ({to[0]:.2f}, "
                                 f"{to[1]:.2f}) in time: it stays")
            self.route.end_retreat()
            if to in belief.subgoals[:-1]:
                belief.subgoals.remove(to)
        obs = belief.obstacles
        boxes = {oid: obs.known[oid].polygon for oid in blocked.boxes}
        key: tuple[object, ...] = tuple(
            (oid, round(p.centroid.x / 0.1), round(p.centroid.y / 0.1))
            for oid, p in boxes.items())
        key += tuple(round(v / 0.1) for v in belief.object_position)
        if self._sequence is None or self._sequence[0] != key:
            steps = self._plan_sequence(belief, blocked, boxes)
            retreat = None
            if steps is None:
                retreat, steps = self._retreat(belief, blocked, boxes)
            plans = [PushPlan(p.axis, p.length, p.destination) for p in steps or []]
            order = [p.box for p in steps or []]
            before = self._sequence[2] if self._sequence is not None else []
            self._sequence = (key, plans, order)
            if retreat is not None:
                self.route.request_retreat(retreat, belief.cycle)
                belief.subgoals.insert(0, retreat)
                belief.events.append(
                    f"no push sequence from where the object stands: it backs off to "
                    f"({retreat[0]:.2f}, {retreat[1]:.2f}), from where pushes of "
                    f"{' then '.join(order)} leave a route")
                return []
            if plans and order != before:
                belief.events.append(
                    f"pushes planned together leave a route: {' then '.join(order)}")
        _, plans, order = self._sequence
        if not plans or f"d-{order[0]}" in busy:
            return []
        oid = order[0]
        self._book[oid].step = plans[0]
        ob = obs.known[oid]
        return [TaskInstance(
            id=f"d-{oid}", task=self.name, ability=self.ability, priority=self.priority,
            required=True, target=ob.centre, config_task=1.0, term="indefinite",
            data={"obstacle": oid, "step": len(order)},
        )]

    def _plan_sequence(self, belief: Belief, blocked: Blocked,
                       boxes: dict[str, Polygon]) -> list[Push] | None:
        """`plan_sequence` with the template's clearance and margin."""
        return plan_sequence(belief, blocked, boxes, self._clearance(),
                             float(self.params["robot.radius"]))

    def _retreat(self, belief: Belief, blocked: Blocked, boxes: dict[str, Polygon]
                 ) -> tuple[Point | None, list[Push] | None]:
        """Where the formation may back off to so that a push sequence leaves it a route
        from there, and that sequence (`sequence_retreat`). At most `RETREATS` times for
        the same boxes in the way: (None, None) when there is no such place, or no more
        backing off."""
        if blocked.moved is None:
            return None, None
        clear = self.params["displace.clearance"]
        in_way = tuple(sorted(o for o, p in boxes.items() if p.distance(blocked.area) < clear))
        if not in_way or self._seq_retreats.get(in_way, 0) >= RETREATS:
            return None, None
        found = sequence_retreat(belief, blocked, boxes, in_way, self._clearance(),
                                 float(self.params["robot.radius"]),
                                 float(self.params["goal_tolerance"]))
        if found is None:
            return None, None
        self._seq_retreats[in_way] = self._seq_retreats.get(in_way, 0) + 1
        return found

    def _clearing(self, belief: Belief, taken: set[str]) -> list[TaskInstance]:
        """Fig. 5 adjusts the removing paths of several boxes so that they do not meet; a
        box whose every push other boxes block (`Boxed`) needs them moved first. Each box
        in what its push needs clear is displaced out of that push's way: an instance
        "for" the boxed one, with its own push planned to clear that push, not the path.
        Boxes reclassed unremovable only because no push of theirs cleared the path
        (`ObstacleMap.unpushable`) are still boxes: they may move out of a push's way."""
        obs = belief.obstacles
        out = []
        for aid, s in self._book.waiting():
            boxed = s.wanted
            assert boxed is not None
            if aid not in obs.known or not s.boxed:
                s.wanted = None
                s.no_clear = frozenset()
                continue
            hopeless = s.no_clear
            for ob in obs.known.values():
                iid = f"d-{ob.id}"
                if ob.id == aid or iid in taken or self._book.pushing(ob.id) or ob.id in hopeless:
                    continue
                if not ob.complete or ob.robot is not None or not (
                        ob.removable or ob.id in obs.unpushable):
                    continue
                if not self.in_the_way(belief, ob, boxed.sweep):
                    continue
                taken.add(iid)
                out.append(TaskInstance(
                    id=iid, task=self.name, ability=self.ability, priority=self.priority,
                    required=True, target=ob.centre, config_task=1.0, term="indefinite",
                    data={"obstacle": ob.id, "clears": aid},
                ))
        return out

    def observe(self, belief: Belief) -> None:
        """After Step 2: a box seen again after a push declared done, nearer where it stood
        than where it was to go, did not move with its pusher (something unseen holds it,
        or the pusher slid off it). That counts as a push given up, in that direction."""
        obs = belief.obstacles
        for oid, s in self._book.to_check():
            assert s.verify is not None
            before, push = s.verify
            ob = obs.known.get(oid)
            if ob is None:
                s.verify = None
                continue
            if oid in obs.settling:
                continue  # not seen since
            s.verify = None
            to = push.destination.centroid.coords[0]
            # Believed near its destination already when the push ended (seen on the
            # way): nothing to tell apart.
            if distance(before, to) > 0.1 and distance(ob.centre, before) < distance(ob.centre, to):
                belief.events.append(f"{oid} did not move with its push")
                s.touched = True
                self._give_up(belief, oid, push.n)

    def _give_up(self, belief: Belief, oid: str, axis: Point | None) -> None:
        """A push of `oid` that made no progress. Something unseen stopped it along `axis`:
        that way is not tried again. A box that pushes did not move is not removable
        after all (pinned, or a wall of box size): the second time, it is gone round."""
        s = self._book[oid]
        if axis is not None:
            s.failed_axes += (axis,)
        s.given_up += 1
        if s.touched:
            s.stuck = True
        s.touched = False
        if s.given_up >= GIVE_UPS:
            belief.events.append(belief.obstacles.reclass_unremovable(
                oid, f"{GIVE_UPS} pushes made no progress"))
            # Pinned (no push sequence counts on moving it) only if a pusher stood
            # against it and it did not move: one that never got there says nothing.
            if s.stuck:
                belief.obstacles.pinned.add(oid)

    def finished(self, belief: Belief, instance: TaskInstance, robot: RobotState) -> bool:
        """Completion: the robot declared it, or the obstacle no longer needs displacing."""
        done = self._finished(belief, instance, robot)
        if done and (s := self._book.get(instance.data["obstacle"])) is not None:
            s.room = None
        return done

    def _finished(self, belief: Belief, instance: TaskInstance, robot: RobotState) -> bool:
        oid = instance.data["obstacle"]
        ob = belief.obstacles.known.get(oid)
        clears = instance.data.get("clears")
        area: BaseGeometry | None = None
        if instance.data.get("step"):
            # A step of a push sequence (`_next_step`): done once pushed, or given up.
            if ob is None or self._book[oid].step is None:
                self._book.drop_push(oid)
                return True
        elif clears is not None:
            # Out of the way of another box's push: done once that box no longer waits.
            waits = self._book[clears]
            wanted = waits.wanted
            if ob is None or wanted is None or not waits.boxed or oid in waits.no_clear:
                if ob is not None:
                    self._book.drop_push(oid)
                return True
            area = wanted.sweep
        elif ob is None or not (ob.removable or belief.obstacles.maybe_removable(ob)):
            # Gone, or gone round: its planned push is no more (left, it would keep other
            # boxes' destinations off its own and count it as being pushed).
            s = self._book[oid]
            s.looking = 0
            s.push = s.progress = None
            s.boxed = False
            return True
        else:
            area = self.path_area(belief)
        s = self._book[oid]
        out = area is not None and not self.in_the_way(belief, ob, area)
        if not ob.complete and clears is None and area is not None:
            # Inspecting (see `_look`): bounded like a push by the progress monitor.
            looked = s.looking + 1
            s.looking = looked
            if out:
                s.looking = 0
                return True
            if looked > int(self.param("stall_cycles")):
                s.looking = 0
                belief.events.append(belief.obstacles.reclass_unremovable(
                    ob.id, f"its outline was not seen whole in {looked - 1} cycles"))
                return True
            return False
        s.looking = 0
        if robot.done:
            # The robot pushed the box along the planned line to its destination: that is
            # where the group now believes it stands, until a sensor says otherwise (the
            # sector next to a pushing robot is too narrow to have seen it go).
            push = s.push
            if push is not None:
                # Where it stood when the push began: seen on the way, it may be
                # believed near its destination already.
                self._book.check_later(ob.id, push.origin or ob.centre, push)
                ob.polygon = push.destination
                belief.obstacles.changed()
                belief.obstacles.settling.add(ob.id)
                c = ob.centre
                belief.events.append(f"{robot.id} displaced {ob.id} to ({c[0]:.2f}, {c[1]:.2f})")
                if push.aside:
                    belief.events.append(belief.obstacles.reclass_unremovable(
                        ob.id, "pushed as far aside as there was room; gone round"))
        if robot.done or out:
            s.end_push()
            if clears is not None:
                self._book[clears].progress = None  # the boxed box's wait made progress
            return True
        # The upper-level monitor Sec. VI-B asks for ("to add the upper-level process that
        # monitors the progress of the task execution"): a robot that has come no nearer
        # the end of its push for `displace.stall_cycles` cycles gives the instance up;
        # the template offers the box again if it is still in the way. One that has
        # stood still for `STILL_CYCLES` gives it up sooner where standing is futile
        # (in a team too small to move the object without it, or with no way to its
        # box but through the truck): with a push to make, or with its box waiting for
        # others (`Boxed`) that nobody is pushing.
        push = s.push
        if push is not None or s.boxed:
            left = (distance(robot.position, push.destination.centroid.coords[0])
                    if push is not None else float("inf"))
            best, stalled = s.progress or (float("inf"), 0)
            stalled = 0 if left < best - 0.05 else stalled + 1
            s.progress = (min(best, left), stalled)
            at, still = s.still or (robot.position, -1)
            if distance(at, robot.position) > STILL_MOVE:
                at, still = robot.position, -1
            s.still = (at, still + 1)
            # Standing is futile when the object cannot move without it (nothing it
            # waits for will change), or when it knows no way to the box but through
            # the truck, which is not moving while the box it waits on is in the way.
            futile = s.no_way or not self._can_move_without(belief, robot)
            standing = (still + 1 >= STILL_CYCLES and s.room is None and futile
                        and (push is not None or not self._served(belief, ob)))
            if stalled >= int(self.param("stall_cycles")) or standing:
                how = (f"stood still for {still + 1} cycles" if standing and
                       stalled < int(self.param("stall_cycles"))
                       else f"no progress for {stalled} cycles")
                belief.events.append(f"{robot.id} gave up displacing {ob.id}: {how}")
                s.end_push()
                self._give_up(belief, ob.id, push.n if push is not None else None)
                return True
        return False

    # --- suppression --------------------------------------------------------------------

    def stop_reason(self, belief: Belief, assigned: Sequence[Assigned]) -> str | None:
        """Sec. IV-C condition 1: "when some of the robots are executing the 'displace
        movable objects' task on the path" -- read as: the box being displaced, or the
        robot displacing it, lies in what the object sweeps in the coming cycle."""
        self.stop_why = ""
        if not assigned:
            return None
        sweep = self.next_sweep(belief)
        # A robot that has just let go still stands in the formation: only the ground the
        # formation would newly cover counts for it.
        ahead = sweep.difference(belief.formation_footprint())
        radius = self.params["robot.radius"]
        clearance = self.params["displace.clearance"]
        pushing = {a.instance.data["obstacle"] for a in assigned}
        for oid, b in self._book.items():
            if b.room is not None and oid not in pushing:
                b.room = None
        for a in assigned:
            oid = a.instance.data["obstacle"]
            ob = belief.obstacles.known.get(oid)
            s = self._book.get(oid)
            room = s.room if s is not None else None
            if s is not None and room is not None and room[0] not in belief.subgoals and distance(
                    room[0], belief.object_position) > 2.0 * self.params["goal_tolerance"]:
                s.room = room = None  # the path was planned anew before it got there
            if room is not None and room[0] not in belief.subgoals:
                # Backed off to give the pusher room (`_make_room`): the formation stays
                # there until the box is out of the way, or it would crowd it again.
                self.stop_why = (f"the object backed off to let {a.robot.id} push {oid} "
                                 f"({a.instance.id})")
                return "stop_displacing"
            # Backing off from the box it stands against: only the ground the formation
            # newly covers counts (it is moving away from the box).
            near = ahead if room is not None else sweep
            if ob is not None and ob.polygon.distance(near) < clearance:
                self.stop_why = (f"{oid}, displaced by {a.robot.id} ({a.instance.id}), lies in "
                                 "what the object sweeps next cycle")
                return "stop_displacing"
            if shapely.Point(a.robot.position).distance(ahead) < radius:
                self.stop_why = (f"{a.robot.id}, displacing {oid} ({a.instance.id}), stands "
                                 "where the object goes next cycle")
                return "stop_displacing"
        return None

    # --- Step 5: the motion planner -----------------------------------------------------

    def _push_plan(self, belief: Belief, ob: KnownObstacle, shift: Point = (0.0, 0.0),
                   lane: Lane | None = None) -> PushPlan | Boxed | None:
        """`ob`'s push (`PushSearch.plan`), off the destinations of the pushes being made
        and not the ways its pushes stalled."""
        s = self._book.get(ob.id)
        search = PushSearch(
            belief, clearance=self._clearance(), radius=float(self.params["robot.radius"]),
            planned=self._book.planned(),
            failed=s.failed_axes if s is not None else (),
            hopeless=lambda o, wait: self._hopeless(belief, o, wait))
        return search.plan(ob, shift, lane=lane)

    def _clearance(self) -> float:
        """How far clear of what it must clear a box is pushed (`push_clearance`)."""
        return push_clearance(self.params["displace.clearance"],
                              self.params["sensor.position_noise"])

    def _clear_way(self, belief: Belief, ob: KnownObstacle, boxed_id: str) -> PushPlan | None:
        """A push of `ob` out of the way of the push the boxed box `boxed_id` waits for."""
        wanted = self.box(boxed_id).wanted
        other = belief.obstacles.known.get(boxed_id)
        if wanted is None or other is None:
            return None
        plan = self._push_plan(belief, ob, lane=push_lane(other, wanted,
                                                          float(self.params["robot.radius"])))
        return plan if isinstance(plan, PushPlan) else None

    def _hopeless(self, belief: Belief, ob: KnownObstacle, wait: Boxed) -> bool:
        """Whether every box in the way of `wait`'s push has been found to have no push
        that clears it (`_walled_in`), and none is being pushed: waiting for them is
        waiting for nothing, and the pushes ahead, further and aside are tried instead."""
        no_clear = self.box(ob.id).no_clear
        if not no_clear:
            return False
        obs = belief.obstacles
        for o in obs.known.values():
            if o.id == ob.id or not (o.removable or o.id in obs.unpushable):
                continue
            if self.in_the_way(belief, o, wait.sweep) and (
                    o.id not in no_clear or self._book.pushing(o.id)):
                return False
        return True

    def _walled_in(self, belief: Belief, ob: KnownObstacle, boxed_id: str) -> list[str]:
        """No push of `ob` clears the way for `boxed_id`'s: `ob` is not offered for it
        again while it waits (other boxes moving may still clear the way; the boxed box's
        own progress monitor bounds the wait). The events to report."""
        self._book[boxed_id].no_clear |= {ob.id}
        return [f"no push of {ob.id} clears the way for a push of {boxed_id}"]

    def _backing_off(self, belief: Belief, oid: str) -> Point | None:
        """Where the formation is backing off to for `oid`, if it is on its way there.
        Bounded like a push by the progress monitor: a formation that has not got there
        in `displace.stall_cycles` cycles stops trying (the point leaves the path)."""
        s = self._book.get(oid)
        room = s.room if s is not None else None
        if s is None or room is None or room[0] not in belief.subgoals:
            return None
        if belief.cycle - room[1] > int(self.param("stall_cycles")):
            belief.subgoals.remove(room[0])
            s.room = None
            return None
        return room[0]

    def _served(self, belief: Belief, ob: KnownObstacle) -> bool:
        """Whether a box that waits for others (`Boxed`) is being served: one of the
        boxes in the way of its push is being pushed. With two robots, each waiting for
        the other's box, nobody ever was (cluttered 27: 8 cycles at a time)."""
        wanted = self.box(ob.id).wanted
        if wanted is None:
            return False
        return any(self._book.pushing(o.id) and self.in_the_way(belief, o, wanted.sweep)
                   for o in belief.obstacles.known.values() if o.id != ob.id)

    def _can_move_without(self, belief: Belief, robot: RobotState) -> bool:
        """Whether the team can move the object while `robot` is away: enough robots
        besides it (`handle.n_min`), not counting any with a box of their own, to hold.
        In a team too small for that, the formation waits for `robot`: backing off for
        its push, it would wait for ever, and `robot` for it (cluttered 22, a team of
        two: 9 cycles at a time, twice per box)."""
        others = [r for r in belief.robots.values() if r.id != robot.id and r.bound is None]
        return len(others) >= int(self.params["handle.n_min"])

    def _make_room(self, belief: Belief, ob: KnownObstacle) -> Point | None:
        """Where the formation may back off to so that `ob` can be pushed out of the path
        (or ahead along it), when there is no such push, or only one aside, because the
        formation itself stands where the pusher would (`back_off_point`). None when that
        would not do either, or the formation has backed off for this box `RETREATS`
        times already."""
        if self.box(ob.id).retreats >= RETREATS:
            return None

        def clears_from(shift: Point) -> bool:
            plan = self._push_plan(belief, ob, shift=shift)
            return isinstance(plan, PushPlan) and not plan.aside

        return back_off_point(belief, ob, float(self.params["robot.radius"]),
                              float(self.params["goal_tolerance"]), clears_from)

    def _look(self, belief: Belief, ob: KnownObstacle, robot: RobotState) -> CommandPart:
        """An obstacle seen only in part that may be a box is not pushed (an outline that
        runs into unseen or occluded space is of unknown size): "a robot first
        approaches a removable object" (Sec. IV-B), and on the
        way it looks at the rest of it, from a viewpoint with a clear line of sight past
        where the outline was cut off. Once the whole outline is seen the obstacle is a
        box (pushed) or not (gone round; the instance ends)."""
        target = beyond_cut(ob, self.box(ob.id).looking)
        reach = float(self.params["sensor.range"])
        radius = float(self.params["robot.radius"])
        spot = viewpoint(belief, robot, target, 0.6 * reach, radius, formation_path(belief))
        if spot is None:  # no room off the formation's path: stand on it for a look
            spot = viewpoint(belief, robot, target, 0.6 * reach, radius, shapely.Polygon())
        path: tuple[Point, ...] = ()
        if spot is not None and math.dist(spot, robot.position) > 0.05:
            path = tuple(route(belief, robot, spot, radius))
        return CommandPart(path=path, speed=float(self.params["robot.speed_alone"]),
                           release=True, sensor_target=target)

    def plan(self, belief: Belief, assigned: Sequence[Assigned], moving: bool
             ) -> dict[str, CommandPart]:
        radius = self.params["robot.radius"]
        speed = self.params["robot.speed_alone"]
        parts: dict[str, CommandPart] = {}
        for a in assigned:
            ob = belief.obstacles.known[a.instance.data["obstacle"]]
            robot = a.robot
            if not ob.complete:
                parts[robot.id] = self._look(belief, ob, robot)
                continue
            s = self._book[ob.id]
            push = s.push
            if push is not None and blocked_now(belief, ob, push):
                push = None  # a wall has been seen where the box was to go: plan again
            clears = a.instance.data.get("clears")
            if a.instance.data.get("step"):
                # A step of a push sequence: the push it was planned with (`_next_step`).
                push = s.step if s.step is not None else push
                if push is None:
                    parts[robot.id] = CommandPart(sensor_target=ob.centre)
                    continue
                push = self._keep(ob, push)
            elif clears is not None and (push is None or robot.done):
                # Out of the way of a boxed box's push (`_clearing`).
                way_out = self._clear_way(belief, ob, clears)
                if way_out is None:
                    parts[robot.id] = CommandPart(sensor_target=ob.centre,
                                                  events=self._walled_in(belief, ob, clears))
                    continue
                push = self._keep(ob, way_out)
            elif push is None or robot.done:
                plan = self._push_plan(belief, ob)
                # Only a push aside, or none: better, if backing off makes room for one
                # that clears the path (`_make_room`).
                if plan is None or (isinstance(plan, PushPlan) and plan.aside):
                    room = self._backing_off(belief, ob.id)
                    if room is None and self._can_move_without(belief, robot) \
                            and (room := self._make_room(belief, ob)) is not None:
                        s.room = (room, belief.cycle)
                        s.retreats += 1
                        belief.subgoals.insert(0, room)
                        belief.events.append(
                            f"the object backs off to ({room[0]:.2f}, {room[1]:.2f}): "
                            f"{robot.id} needs room to push {ob.id}")
                    if room is not None:
                        # The push comes once the formation has backed off; meanwhile
                        # the pusher keeps out of the ground it backs into.
                        way = make_way(belief, robot, radius, swept_area(
                            belief.formation_footprint(), belief.object_position, room))
                        parts[robot.id] = CommandPart(path=tuple(way or ()), speed=speed,
                                                      release=True, sensor_target=ob.centre)
                        continue
                if not isinstance(plan, PushPlan):
                    events = []
                    if plan is None:
                        # Walled in: the path goes round it instead (the instance ends
                        # next cycle, as the box is no longer removable).
                        events.append(belief.obstacles.reclass_unremovable(
                            ob.id, "no push into free space clears the path"))
                    else:  # other boxes first; the progress monitor bounds the wait
                        s.push = None
                        s.boxed = True
                        self._book.want(ob.id, plan)
                        events.append(f"{robot.id} waits: other boxes block every push "
                                      f"of {ob.id}")
                    parts[robot.id] = CommandPart(sensor_target=ob.centre, events=events)
                    continue
                push = self._keep(ob, plan)
                s.boxed = False
            parts[robot.id] = self._push_part(belief, robot, ob, push)
        return parts

    def _keep(self, ob: KnownObstacle, push: PushPlan) -> PushPlan:
        """Plan `ob`'s push: kept with where the box stands now, to tell afterwards
        whether it moved (`observe`), unless it is the push already planned."""
        s = self._book[ob.id]
        kept = s.push
        if kept is None or not kept.destination.equals(push.destination):
            kept = s.push = dataclasses.replace(push, origin=ob.centre)
        return kept

    def _push_part(self, belief: Belief, robot: RobotState, ob: KnownObstacle,
                   push: PushPlan) -> CommandPart:
        """The pusher's command: to the contact point behind the box, along the push to
        its end, and a step back."""
        way = pusher_path(belief, robot, ob, push, self.params["robot.radius"])
        s = self._book[ob.id]
        if way.in_contact:
            s.touched = True
        else:
            s.no_way = way.no_way
        return CommandPart(path=tuple(way.path), speed=self.params["robot.speed_alone"],
                           release=True, done_at_end=bool(way.path), sensor_target=ob.centre)

