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
import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import shapely
import shapely.affinity
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from cotransport.driver import Point
from cotransport.geometry import (
    crosses,
    distance,
    geometries_near,
    path_swept_area,
    swept_area,
    translate,
    translated,
)
from cotransport.planner.belief import Belief, KnownObstacle, RobotState, beyond_cut
from cotransport.planner.clearing import formation_path, make_way, route, viewpoint
from cotransport.planner.handling import ROUTE_MARGIN
from cotransport.planner.instances import Ability, TaskInstance
from cotransport.planner.rearrange import (
    GAP,
    SLIDE,
    Blocked,
    Push,
    plan_pushes,
    project,
    push_sweep,
    pusher_start,
)
from cotransport.planner.tasks.base import (
    Assigned,
    Capabilities,
    CommandPart,
    Generated,
    Task,
    TaskParam,
    assignment_parameters,
    register_task,
)
from cotransport.routing import shortest_path

BACK_OFF = 0.3  # m the robot steps back from a box it has pushed into place
PUSH_MARGIN = 0.1  # m a box is pushed beyond the clearance the template asks for
GIVE_UPS = 2  # pushes given up before a box is taken for unremovable
ASIDE_MIN = 0.3  # m: the least a box is pushed aside when no push clears the path
ASIDE_GAIN = 2.0 / 3.0  # ... and what may stay of its overlap with the path, at most
COS_30 = math.cos(math.radians(30.0))
#: How far (m) a box may be pushed along the path, ahead of the formation, to where a
#: push aside clears the path (a box in a corridor between walls).
FORWARD_MAX = 3.0
FORWARD_STEP = 0.3
#: The longest oblique push (m) tried first; pushes up to `FAR_PUSH` only when no shorter
#: push clears the path, not even once other boxes have moved (a box in a pocket whose
#: only way out is a long one, past the goal).
NEAR_PUSH = 2.0
FAR_PUSH = 4.0
#: Times the formation backs off to give one box's pusher room behind it.
RETREATS = 2
#: Cycles a pusher may stand still (within `STILL_MOVE` m) before its push is given up,
#: sooner than `displace.stall_cycles`, where standing is futile: when the object
#: cannot move without it (a team of two), or it knows no way to the box but through
#: the truck.
STILL_CYCLES = 3
STILL_MOVE = 0.03


def _back_off_tries(here: Point, away_from: Point, ahead: Point, radius: float
                    ) -> list[tuple[float, Point]]:
    """Where the formation may back off to, as (distance, unit direction) in the order
    to try: away from `away_from` (the box, or the boxes' centre), back from `ahead`,
    between the two, then to either side of the box (the pusher then finds room beside
    the truck, when a wall or the workspace's edge is behind the formation too); by two
    robot diameters, then three."""
    def unit(v: Point) -> Point | None:
        n = math.hypot(*v)
        return (v[0] / n, v[1] / n) if n > 1e-9 else None
    away = unit((here[0] - away_from[0], here[1] - away_from[1]))
    back = unit((here[0] - ahead[0], here[1] - ahead[1]))
    both = unit((away[0] + back[0], away[1] + back[1])) if away and back else None
    sides = [(-away[1], away[0]), (away[1], -away[0])] if away else []
    return [(dist, u) for group in ((away, both, back), sides)
            for dist in (4.0 * radius, 6.0 * radius) for u in group if u is not None]


@dataclass(frozen=True, slots=True)
class PushPlan:
    """Where one box goes: along the unit normal `n` to the path, by `length` metres."""

    n: Point
    length: float
    destination: Polygon
    #: No push clears the path: the box goes as far aside as there is room, and is then
    #: gone round (reclassed unremovable where it stands).
    aside: bool = False
    #: Along the path to where a push aside will clear it (`DisplaceMovable._forward`):
    #: the box stays in the way and is offered again from there.
    staged: bool = False
    #: Where the box stood when its pusher set out (`DisplaceMovable._keep`).
    origin: Point | None = None


@dataclass(frozen=True, slots=True)
class Boxed:
    """Every push of a box is blocked by other boxes, for now: `push` would do with them
    gone, and `sweep` is what it needs clear (the box's sweep and its pusher's)."""

    push: PushPlan
    sweep: BaseGeometry


@dataclass(frozen=True, slots=True)
class Lane:
    """What a push must clear: the handling path (the formation along the subgoals) or,
    for a box in the way of another box's push, that push (the box and its pusher)."""

    waypoints: tuple[Point, ...]
    footprint: Callable[[Point], BaseGeometry]  # what moves along it, standing at a point
    area: BaseGeometry  # what it sweeps


#: How many push lengths `_clearing_distance` tests at once.
CLEARING_BATCH = 8


def _clearing_distance(box: Polygon, axis: Point, area: BaseGeometry, clearance: float,
                       longest: float = NEAR_PUSH, shortest: float = 0.0) -> float | None:
    """How far `box` must be pushed along `axis` to stand `clearance` clear of `area`
    (to 5 cm), or None if no push longer than `shortest` and up to `longest` metres
    does it.

    The lengths are tried `CLEARING_BATCH` at a time with shapely's vectorised distance
    (`translated`: the push search asks this of a dozen axes for every push plan)."""
    ks = list(range(round(shortest / 0.05) + 1, round(longest / 0.05) + 1))
    for at in range(0, len(ks), CLEARING_BATCH):
        ds = [0.05 * k for k in ks[at:at + CLEARING_BATCH]]
        moved = translated(box, [(axis[0] * d, axis[1] * d) for d in ds])
        far = shapely.distance(moved, area) >= clearance
        if far.any():
            return ds[int(np.argmax(far))]
    return None


#: `_first_push` tries each push this many times, 0.1 m longer each time.
PUSH_STEPS = 12
#: What `_push_reach` adds to its bound, far above any rounding.
REACH_SLACK = 0.5


def _push_reach(box: Polygon, lengths: Sequence[float], radius: float
                ) -> tuple[tuple[float, float, float, float], float]:
    """`box`'s bounds and a pad (`geometries_near`) within which lies all that the push
    search of `DisplaceMovable._push_plan` tests for it: the box moved by up to the
    longest push it may try (`lengths`, the far, staged and aside pushes' bounds, and 0.1
    m for each further step of `_first_push`), and its pusher from behind it (a robot's
    diameter and the gap beyond where the box ends on the axis through its centroid,
    which lies within the box's diagonal of its bounds)."""
    x0, y0, x1, y1 = box.bounds
    longest = max([FAR_PUSH, FORWARD_MAX, ASIDE_MIN, *lengths]) + 0.1 * PUSH_STEPS
    pad = longest + 2.0 * (radius + GAP) + math.hypot(x1 - x0, y1 - y0) + REACH_SLACK
    return (x0, y0, x1, y1), pad


def _oblique(box: Polygon, n: Point, area: BaseGeometry, clearance: float, longest: float,
             shortest: float = 0.0) -> list[tuple[Point, float]]:
    """Pushes at 30, 60 and 90 degrees either way from the normals `n` and -n, each as
    far as it must go to clear `area` (longer than `shortest`, at most `longest`),
    shortest first."""
    out = []
    for sign in (1.0, -1.0):
        for deg in (30.0, 60.0, 90.0):
            t = math.radians(deg) * sign
            for base in (n, (-n[0], -n[1])):
                axis = (base[0] * math.cos(t) - base[1] * math.sin(t),
                        base[0] * math.sin(t) + base[1] * math.cos(t))
                d = _clearing_distance(box, axis, area, clearance, longest, shortest)
                if d is not None:
                    out.append((axis, d))
    out.sort(key=lambda o: o[1])
    return out


@register_task
class DisplaceMovable(Task):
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

    def __init__(self, params) -> None:  # type: ignore[no-untyped-def]
        super().__init__(params)
        self._pushes: dict[str, PushPlan] = {}  # obstacle id -> its planned destination
        self._progress: dict[str, tuple[float, int]] = {}  # id -> (closest yet, stalled)
        self._given_up: dict[str, int] = {}  # id -> pushes given up by the monitor
        self._boxed: set[str] = set()  # ids whose every push other boxes block, for now
        # id of a boxed box -> what its push needs clear: the boxes there are displaced
        # first (instances "for" it, `generate`).
        self._wanted: dict[str, Boxed] = {}
        self._no_clear: dict[str, set[str]] = {}  # boxed id -> blockers with no push for it
        self._failed_axes: dict[str, list[Point]] = {}  # id -> directions pushes stalled
        # id -> (where a box stood, the push declared done): checked when it is seen again.
        self._verify: dict[str, tuple[Point, PushPlan]] = {}
        self._looking: dict[str, int] = {}  # id -> cycles spent looking at its outline
        # id -> where the formation backs off to so its box can be pushed (`_make_room`).
        self._room: dict[str, tuple[Point, int]] = {}  # ... and the cycle it began
        self._retreats: dict[str, int] = {}  # id -> times the formation has backed off
        # boxes in the way -> times the formation has backed off for a sequence (`_retreat`)
        self._seq_retreats: dict[tuple[str, ...], int] = {}
        # No route (`HandlingRoute.blocked`): the push sequence planned for the layout it was
        # planned in (`_sequence`), and the step being offered or made (box id -> push).
        self._sequence: tuple[tuple[object, ...], list[PushPlan], list[str]] | None = None
        self._steps: dict[str, PushPlan] = {}
        # ids of boxes a pusher has stood against, on its push line, since the last push
        # given up: a push that stalls then failed to move the box, not to reach it.
        self._touched: set[str] = set()
        self._stuck: set[str] = set()  # ids with a push given up while the box was touched
        self._still: dict[str, tuple[Point, int]] = {}  # id -> (pusher's place, cycles there)
        self._no_way: set[str] = set()  # ids whose pusher knows no way but through the truck

    # --- the handling path and what it sweeps ------------------------------------------

    def path_area(self, belief: Belief) -> BaseGeometry:
        """The area the object sweeps from where it is along the remaining subgoal list."""
        return belief.path_sweep()

    def next_sweep(self, belief: Belief) -> BaseGeometry:
        """The area the object would sweep in the coming cycle (Sec. IV-C condition 1)."""
        return belief.next_sweep(self.params["robot.speed_handling"] * self.params["cycle_s"])

    def in_the_way(self, belief: Belief, ob: KnownObstacle, area: BaseGeometry) -> bool:
        return ob.polygon.distance(area) < self.params["displace.clearance"]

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
        # over every rack for each object was quadratic; issue 10).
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
        if any(f"d-{oid}" in busy for oid in self._steps):
            return []
        self._steps.clear()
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
        key = tuple((oid, round(p.centroid.x / 0.1), round(p.centroid.y / 0.1))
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
        self._steps[oid] = plans[0]
        ob = obs.known[oid]
        return [TaskInstance(
            id=f"d-{oid}", task=self.name, ability=self.ability, priority=self.priority,
            required=True, target=ob.centre, config_task=1.0, term="indefinite",
            data={"obstacle": oid, "step": len(order)},
        )]

    def _plan_sequence(self, belief: Belief, blocked: Blocked,
                       boxes: dict[str, Polygon]) -> list[Push] | None:
        """`plan_pushes` on `blocked` (the formation where it stands, or where it may back
        off to), with the template's clearance and margin."""
        w, h = belief.world_size
        margin = max(PUSH_MARGIN, 2.0 * float(self.params["sensor.position_noise"]))
        return plan_pushes(boxes, blocked.fixed, Polygon([(0, 0), (w, 0), (w, h), (0, h)]),
                           blocked.area, self.params["displace.clearance"] + margin,
                           float(self.params["robot.radius"]), blocked.routable,
                           longest=FAR_PUSH)

    def _retreat(self, belief: Belief, blocked: Blocked, boxes: dict[str, Polygon]
                 ) -> tuple[Point | None, list[Push] | None]:
        """Where the formation may back off to, through what is known to be free, so that
        a push sequence leaves it a route from there, and that sequence: the places
        `_make_room` tries for one box (`_back_off_tries`), away from the boxes in the
        way and back from the goal. At most
        `RETREATS` times for the same boxes in the way: (None, None) when there is no
        such place, or no more backing off."""
        if blocked.moved is None:
            return None, None
        clear = self.params["displace.clearance"]
        in_way = tuple(sorted(o for o, p in boxes.items() if p.distance(blocked.area) < clear))
        if not in_way or self._seq_retreats.get(in_way, 0) >= RETREATS:
            return None, None
        here = belief.object_position
        c = shapely.MultiPoint([boxes[o].centroid for o in in_way]).centroid
        tries = _back_off_tries(here, (c.x, c.y), belief.goal,
                                float(self.params["robot.radius"]))
        w, h = belief.world_size
        inner = Polygon([(0, 0), (w, 0), (w, h), (0, h)]).buffer(-1e-3)
        formation = belief.formation_footprint()
        solid = shapely.union_all([o.polygon if o.removable else o.extent
                                   for o in belief.obstacles.known.values()
                                   if o.robot is None])
        tol = float(self.params["goal_tolerance"])
        for dist, u in tries:
            # The object stops within goal_tolerance of its subgoal: aim that much
            # further, and plan from where it will stand.
            stand = (here[0] + u[0] * dist, here[1] + u[1] * dist)
            to = (here[0] + u[0] * (dist + tol), here[1] + u[1] * (dist + tol))
            sweep = swept_area(formation, here, to)
            if not inner.contains(sweep):
                continue
            # Only the ground it newly covers: what the formation overlaps where it
            # stands (a box found against a holder) does not stop it backing off.
            if sweep.difference(formation).intersection(solid).area > 1e-4:
                continue
            there = blocked.moved(stand)
            if there is None:
                continue
            steps = self._plan_sequence(belief, there, boxes)
            if steps:
                self._seq_retreats[in_way] = self._seq_retreats.get(in_way, 0) + 1
                return to, steps
        return None, None

    def _clearing(self, belief: Belief, taken: set[str]) -> list[TaskInstance]:
        """Fig. 5 adjusts the removing paths of several boxes so that they do not meet; a
        box whose every push other boxes block (`Boxed`) needs them moved first. Each box
        in what its push needs clear is displaced out of that push's way: an instance
        "for" the boxed one, with its own push planned to clear that push, not the path.
        Boxes reclassed unremovable only because no push of theirs cleared the path
        (`ObstacleMap.unpushable`) are still boxes: they may move out of a push's way."""
        obs = belief.obstacles
        out = []
        for aid, boxed in list(self._wanted.items()):
            if aid not in obs.known or aid not in self._boxed:
                del self._wanted[aid]
                self._no_clear.pop(aid, None)
                continue
            hopeless = self._no_clear.get(aid, set())
            for ob in obs.known.values():
                iid = f"d-{ob.id}"
                if ob.id == aid or iid in taken or ob.id in self._pushes or ob.id in hopeless:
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
        for oid, (before, push) in list(self._verify.items()):
            ob = obs.known.get(oid)
            if ob is None:
                del self._verify[oid]
                continue
            if oid in obs.settling:
                continue  # not seen since
            del self._verify[oid]
            to = push.destination.centroid.coords[0]
            # Believed near its destination already when the push ended (seen on the
            # way): nothing to tell apart.
            if distance(before, to) > 0.1 and distance(ob.centre, before) < distance(ob.centre, to):
                belief.events.append(f"{oid} did not move with its push")
                self._touched.add(oid)
                self._give_up(belief, oid, push.n)

    def _give_up(self, belief: Belief, oid: str, axis: Point | None) -> None:
        """A push of `oid` that made no progress. Something unseen stopped it along `axis`:
        that way is not tried again. A box that pushes did not move is not removable
        after all (pinned, or a wall of box size): the second time, it is gone round."""
        if axis is not None:
            self._failed_axes.setdefault(oid, []).append(axis)
        self._given_up[oid] = self._given_up.get(oid, 0) + 1
        if oid in self._touched:
            self._stuck.add(oid)
        self._touched.discard(oid)
        if self._given_up[oid] >= GIVE_UPS:
            belief.events.append(belief.obstacles.reclass_unremovable(
                oid, f"{GIVE_UPS} pushes made no progress"))
            # Pinned (no push sequence counts on moving it) only if a pusher stood
            # against it and it did not move: one that never got there says nothing.
            if oid in self._stuck:
                belief.obstacles.pinned.add(oid)

    def finished(self, belief: Belief, instance: TaskInstance, robot: RobotState) -> bool:
        """Completion: the robot declared it, or the obstacle no longer needs displacing."""
        done = self._finished(belief, instance, robot)
        if done:
            self._room.pop(instance.data["obstacle"], None)
        return done

    def _finished(self, belief: Belief, instance: TaskInstance, robot: RobotState) -> bool:
        ob = belief.obstacles.known.get(instance.data["obstacle"])
        clears = instance.data.get("clears")
        area: BaseGeometry | None = None
        if instance.data.get("step"):
            # A step of a push sequence (`_next_step`): done once pushed, or given up.
            if ob is None or instance.data["obstacle"] not in self._steps:
                self._pushes.pop(instance.data["obstacle"], None)
                self._progress.pop(instance.data["obstacle"], None)
                return True
        elif clears is not None:
            # Out of the way of another box's push: done once that box no longer waits.
            wanted = self._wanted.get(clears)
            if ob is None or wanted is None or clears not in self._boxed \
                    or ob.id in self._no_clear.get(clears, ()):
                if ob is not None:
                    self._pushes.pop(ob.id, None)
                    self._progress.pop(ob.id, None)
                return True
            area = wanted.sweep
        elif ob is None or not (ob.removable or belief.obstacles.maybe_removable(ob)):
            # Gone, or gone round: its planned push is no more (left, it would keep other
            # boxes' destinations off its own and count it as being pushed).
            oid = instance.data["obstacle"]
            self._looking.pop(oid, None)
            self._pushes.pop(oid, None)
            self._progress.pop(oid, None)
            self._boxed.discard(oid)
            return True
        else:
            area = self.path_area(belief)
        out = area is not None and not self.in_the_way(belief, ob, area)
        if not ob.complete and clears is None and area is not None:
            # Inspecting (see `_look`): bounded like a push by the progress monitor.
            looked = self._looking.get(ob.id, 0) + 1
            self._looking[ob.id] = looked
            if out:
                self._looking.pop(ob.id, None)
                return True
            if looked > int(self.param("stall_cycles")):
                self._looking.pop(ob.id, None)
                belief.events.append(belief.obstacles.reclass_unremovable(
                    ob.id, f"its outline was not seen whole in {looked - 1} cycles"))
                return True
            return False
        self._looking.pop(ob.id, None)
        if robot.done:
            # The robot pushed the box along the planned line to its destination: that is
            # where the group now believes it stands, until a sensor says otherwise (the
            # sector next to a pushing robot is too narrow to have seen it go).
            push = self._pushes.get(ob.id)
            if push is not None:
                # Where it stood when the push began: seen on the way, it may be
                # believed near its destination already.
                self._verify[ob.id] = (push.origin or ob.centre, push)
                ob.polygon = push.destination
                belief.obstacles.changed()
                belief.obstacles.settling.add(ob.id)
                c = ob.centre
                belief.events.append(f"{robot.id} displaced {ob.id} to ({c[0]:.2f}, {c[1]:.2f})")
                if push.aside:
                    belief.events.append(belief.obstacles.reclass_unremovable(
                        ob.id, "pushed as far aside as there was room; gone round"))
        if robot.done or out:
            self._pushes.pop(ob.id, None)
            self._progress.pop(ob.id, None)
            self._still.pop(ob.id, None)
            self._boxed.discard(ob.id)
            self._steps.pop(ob.id, None)
            if clears is not None:
                self._progress.pop(clears, None)  # the boxed box's wait made progress
            return True
        # The upper-level monitor Sec. VI-B asks for ("to add the upper-level process that
        # monitors the progress of the task execution"): a robot that has come no nearer
        # the end of its push for `displace.stall_cycles` cycles gives the instance up;
        # the template offers the box again if it is still in the way. One that has
        # stood still for `STILL_CYCLES` gives it up sooner where standing is futile
        # (in a team too small to move the object without it, or with no way to its
        # box but through the truck): with a push to make, or with its box waiting for
        # others (`Boxed`) that nobody is pushing.
        push = self._pushes.get(ob.id)
        if push is not None or ob.id in self._boxed:
            left = (distance(robot.position, push.destination.centroid.coords[0])
                    if push is not None else float("inf"))
            best, stalled = self._progress.get(ob.id, (float("inf"), 0))
            stalled = 0 if left < best - 0.05 else stalled + 1
            self._progress[ob.id] = (min(best, left), stalled)
            at, still = self._still.get(ob.id, (robot.position, -1))
            if distance(at, robot.position) > STILL_MOVE:
                at, still = robot.position, -1
            self._still[ob.id] = (at, still + 1)
            # Standing is futile when the object cannot move without it (nothing it
            # waits for will change), or when it knows no way to the box but through
            # the truck, which is not moving while the box it waits on is in the way.
            futile = ob.id in self._no_way or not self._can_move_without(belief, robot)
            standing = (still + 1 >= STILL_CYCLES and ob.id not in self._room and futile
                        and (push is not None or not self._served(belief, ob)))
            if stalled >= int(self.param("stall_cycles")) or standing:
                how = (f"stood still for {still + 1} cycles" if standing and
                       stalled < int(self.param("stall_cycles"))
                       else f"no progress for {stalled} cycles")
                belief.events.append(f"{robot.id} gave up displacing {ob.id}: {how}")
                self._still.pop(ob.id, None)
                self._pushes.pop(ob.id, None)
                self._progress.pop(ob.id, None)
                self._boxed.discard(ob.id)
                self._steps.pop(ob.id, None)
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
        for oid in [k for k in self._room if k not in pushing]:
            del self._room[oid]
        for a in assigned:
            oid = a.instance.data["obstacle"]
            ob = belief.obstacles.known.get(oid)
            room = self._room.get(oid)
            if room is not None and room[0] not in belief.subgoals and distance(
                    room[0], belief.object_position) > 2.0 * self.params["goal_tolerance"]:
                del self._room[oid]  # the path was planned anew before it got there
                room = None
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

    def _path_lane(self, belief: Belief) -> Lane:
        """The handling path: the formation along the subgoal list."""
        return Lane((belief.object_position, *belief.subgoals),
                    lambda at: belief.formation_footprint(at=at), self.path_area(belief))

    def _pusher_start(self, ob: KnownObstacle, n: Point) -> Point:
        """Where the pusher stands to push `ob` along `n`: behind it, touching."""
        return pusher_start(ob.polygon, n, float(self.params["robot.radius"]))

    def _push_lane(self, ob: KnownObstacle, wait: Boxed) -> Lane:
        """The push `ob` waits for as a lane: the box and its pusher along it."""
        c = ob.centre
        push = wait.push
        radius = float(self.params["robot.radius"])
        body = shapely.union_all([ob.polygon, shapely.Point(self._pusher_start(ob, push.n))
                                  .buffer(radius, quad_segs=4)])
        def at(p: Point) -> BaseGeometry:
            return translate(body, p[0] - c[0], p[1] - c[1])
        return Lane((c, push.destination.centroid.coords[0]), at, wait.sweep)

    def _push_sweep(self, ob: KnownObstacle, push: PushPlan) -> BaseGeometry:
        """What a push of `ob` sweeps: the box to its destination, and its pusher from
        behind the box to where the push ends (what `_first_push` checks)."""
        return push_sweep(ob.polygon, push.n, push.length, float(self.params["robot.radius"]),
                          to=push.destination.centroid.coords[0])

    def _push_plan(self, belief: Belief, ob: KnownObstacle, shift: Point = (0.0, 0.0),
                   forward: bool = True, lane: Lane | None = None) -> PushPlan | Boxed | None:
        """Push perpendicular to the path leg nearest the box, towards the nearer edge of
        the swept area, far enough to clear it; further if the destination would overlap
        another box's destination or a known obstacle (Fig. 5). The box and its pusher
        must sweep only free space (a box against a wall or another box is pushed the
        other way); `Boxed` when only other boxes are in the way of every push (boxes
        reclassed unremovable for want of a push that clears the path count as boxes
        here), None when walls are. Pushes longer than `NEAR_PUSH` (up to `FAR_PUSH`)
        come only after the staged push ahead (`_forward`), before a push aside. `shift`:
        the push as it would be with the formation (object and holders) moved by that
        much. `lane`: what the push must clear, the handling path by default; for any
        other (the push of a box this one is in the way of) only the passes, no push
        ahead, longer or aside."""
        along_path = lane is None
        lane = lane or self._path_lane(belief)
        waypoints = list(lane.waypoints)
        c = ob.centre
        best_leg, best_d = (waypoints[0], waypoints[-1]), float("inf")
        for a, b in itertools.pairwise(waypoints):
            d = shapely.LineString([a, b]).distance(shapely.Point(c)) if a != b else distance(a, c)
            if d < best_d:
                best_leg, best_d = (a, b), d
        a, b = best_leg
        length = distance(a, b)
        u = ((b[0] - a[0]) / length, (b[1] - a[1]) / length) if length > 1e-9 else (1.0, 0.0)
        n = (-u[1], u[0])
        footprint = lane.footprint(a)
        f_lo, f_hi = project(footprint, a, n)
        b_lo, b_hi = project(ob.polygon, a, n)
        # Aim past the clearance by a margin, so the box is out of the way for certain:
        # at least two standard deviations of the sensor's position noise, so that a
        # noisy sighting of the displaced box does not put it back in the way.
        margin = max(PUSH_MARGIN, 2.0 * float(self.params["sensor.position_noise"]))
        clearance = self.params["displace.clearance"] + margin
        # Distance to push along +n (box's low edge past the footprint's high edge) or -n.
        options = [(n, f_hi + clearance - b_lo), ((-n[0], -n[1]), b_hi - (f_lo - clearance))]
        options.sort(key=lambda o: o[1])
        w, h = belief.world_size
        workspace = Polygon([(0, 0), (w, 0), (w, h), (0, h)])
        taken = [p.destination for k, p in self._pushes.items() if k != ob.id]
        radius = float(self.params["robot.radius"])
        # The paper's push is perpendicular to the path; where walls or the workspace
        # leave no room for it (a box against a wall), oblique pushes, up to along the
        # path, each as far as it must go to clear the path's swept area.
        area = lane.area
        oblique = _oblique(ob.polygon, n, area, clearance, NEAR_PUSH)
        # Only what comes within reach of the box is united below: every push tested here
        # (`_first_push`, `_forward`, `_aside`) moves the box and its pusher within it, so
        # nothing farther can meet them, and the tests are the same (issue 10: these
        # unions took every rack of a warehouse, for each push plan).
        near = _push_reach(ob.polygon, [d for _, d in options + oblique], radius)
        known = [o for o in belief.obstacles.known.values() if o.id != ob.id]
        known = [known[k] for k in geometries_near(
            [o.polygon if o.removable else o.extent for o in known], *near)]
        walls = [o.extent for o in known if not o.removable]
        boxes = [o.polygon for o in known if o.removable]
        # First among everything known. Failing that, a chain push: the box may shove
        # other boxes ahead of it, but its pusher must find room behind it. Failing that,
        # if a push would do with the other boxes gone, wait for them (`Boxed`); if even
        # that fails, only walls and the workspace are in the way: no push will do (None).
        # A box another robot is pushing is not there to be shoved along: fixed too.
        pushed = [o.polygon for o in known if o.id in self._pushes]
        # The holders stay with the formation; a holder bound to another instance (a box
        # of its own to push) lets go this cycle and is no part of it.
        holders = [shapely.Point(r.position[0] + shift[0], r.position[1] + shift[1])
                   .buffer(radius, quad_segs=4)
                   for r in belief.robots.values() if r.grasping is not None and r.bound is None]
        x, y = belief.object_position
        walled = shapely.union_all([*walls, *holders,
                                    belief.object_footprint(at=(x + shift[0], y + shift[1]))])
        fixed = shapely.union_all([walled, *pushed])
        everything = shapely.union_all([fixed, *boxes])
        # Boxes that are unremovable only for want of a push that cleared the path may
        # yet move out of this one's way (`_clearing`): they are no walls to wait on.
        unpushable = belief.obstacles.unpushable
        walls_only = shapely.union_all([
            *[o.extent for o in known if not o.removable and o.id not in unpushable],
            *holders, belief.object_footprint(at=(x + shift[0], y + shift[1]))])
        # Not again the way a push already stalled (within 30 degrees).
        failed = self._failed_axes.get(ob.id, [])
        def fresh(opts: list[tuple[Point, float]]) -> list[tuple[Point, float]]:
            return [o for o in opts if all(o[0][0] * f[0] + o[0][1] * f[1] < COS_30
                                           for f in failed)]
        options, oblique = fresh(options), fresh(oblique)
        # Once a push of this box has stalled (something unseen stopped it), into space
        # the group has seen first, then into any space not known to be taken.
        checks = (self._seen_by(belief), None) if failed else (None,)
        for sweep_solid, pusher_solid, boxed in ((everything, everything, False),
                                                 (fixed, everything, False),
                                                 (walls_only, walls_only, True)):
            # The paper's perpendicular pushes first, then oblique ones.
            for opts in (options, oblique):
                for seen in checks:
                    plan = self._first_push(ob, opts, workspace, taken, sweep_solid,
                                            pusher_solid, radius, seen)
                    if plan is None:
                        continue
                    if not boxed:
                        return plan
                    wait = Boxed(plan, self._push_sweep(ob, plan))
                    if not self._hopeless(belief, ob, wait):
                        return wait
        if not along_path:
            return None
        if forward:
            staged = self._forward(belief, ob, u, shift, workspace, taken, fixed, everything,
                                   radius)
            if staged is not None:
                return staged
            # Walls leave no push up to NEAR_PUSH, nor one ahead: a longer one into free
            # space, if any, before a push aside. (Not for the second push of a staged
            # one: a push ahead is worth it only if a short one then clears the path.)
            far = fresh(_oblique(ob.polygon, n, area, clearance, FAR_PUSH, shortest=NEAR_PUSH))
            for seen in checks:
                plan = self._first_push(ob, far, workspace, taken, everything, everything,
                                        radius, seen)
                if plan is not None:
                    return plan
        return self._aside(ob, [*options, *oblique], workspace, taken, fixed, everything, radius,
                           area)

    def _clear_way(self, belief: Belief, ob: KnownObstacle, boxed_id: str) -> PushPlan | None:
        """A push of `ob` out of the way of the push the boxed box `boxed_id` waits for."""
        wanted = self._wanted.get(boxed_id)
        other = belief.obstacles.known.get(boxed_id)
        if wanted is None or other is None:
            return None
        plan = self._push_plan(belief, ob, lane=self._push_lane(other, wanted))
        return plan if isinstance(plan, PushPlan) else None

    def _hopeless(self, belief: Belief, ob: KnownObstacle, wait: Boxed) -> bool:
        """Whether every box in the way of `wait`'s push has been found to have no push
        that clears it (`_walled_in`), and none is being pushed: waiting for them is
        waiting for nothing, and the pushes ahead, further and aside are tried instead."""
        no_clear = self._no_clear.get(ob.id)
        if not no_clear:
            return False
        obs = belief.obstacles
        for o in obs.known.values():
            if o.id == ob.id or not (o.removable or o.id in obs.unpushable):
                continue
            if self.in_the_way(belief, o, wait.sweep) and (
                    o.id not in no_clear or o.id in self._pushes):
                return False
        return True

    def _walled_in(self, belief: Belief, ob: KnownObstacle, boxed_id: str) -> list[str]:
        """No push of `ob` clears the way for `boxed_id`'s: `ob` is not offered for it
        again while it waits (other boxes moving may still clear the way; the boxed box's
        own progress monitor bounds the wait). The events to report."""
        self._no_clear.setdefault(boxed_id, set()).add(ob.id)
        return [f"no push of {ob.id} clears the way for a push of {boxed_id}"]

    def _forward(self, belief: Belief, ob: KnownObstacle, u: Point, shift: Point,
                 workspace: Polygon, taken: list[Polygon], solid: BaseGeometry,
                 pusher_solid: BaseGeometry, radius: float) -> PushPlan | None:
        """No push aside clears the path where the box stands (walls on both sides, as
        in a corridor): push it ahead along the path leg, the shortest way (in steps of
        `FORWARD_STEP`, up to `FORWARD_MAX`) to where a push aside into free space will
        clear the path. The first push of two: the box is then offered again."""
        for k in range(1, int(FORWARD_MAX / FORWARD_STEP) + 1):
            plan = self._first_push(ob, [(u, FORWARD_STEP * k)], workspace, taken, solid,
                                    pusher_solid, radius, None, steps=1)
            if plan is None:
                return None  # the box's sweep only grows: a longer push meets it too
            moved = dataclasses.replace(ob, polygon=plan.destination, _extent=None)
            then = self._push_plan(belief, moved, shift, forward=False)
            if isinstance(then, PushPlan) and not then.aside:
                return PushPlan(plan.n, plan.length, plan.destination, staged=True)
        return None

    def _backing_off(self, belief: Belief, oid: str) -> Point | None:
        """Where the formation is backing off to for `oid`, if it is on its way there.
        Bounded like a push by the progress monitor: a formation that has not got there
        in `displace.stall_cycles` cycles stops trying (the point leaves the path)."""
        room = self._room.get(oid)
        if room is None or room[0] not in belief.subgoals:
            return None
        if belief.cycle - room[1] > int(self.param("stall_cycles")):
            belief.subgoals.remove(room[0])
            del self._room[oid]
            return None
        return room[0]

    def _served(self, belief: Belief, ob: KnownObstacle) -> bool:
        """Whether a box that waits for others (`Boxed`) is being served: one of the
        boxes in the way of its push is being pushed. With two robots, each waiting for
        the other's box, nobody ever was (cluttered 27: 8 cycles at a time)."""
        wanted = self._wanted.get(ob.id)
        if wanted is None:
            return False
        return any(o.id in self._pushes and self.in_the_way(belief, o, wanted.sweep)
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
        formation itself stands where the pusher would (a box found against the truck,
        its far side a wall or the workspace's edge): away from the box, back along the
        way it came, or to either side of the box, by two robot diameters or three,
        through what is known to be free.
        None when that would not do either, or the formation has backed off for this box
        `RETREATS` times already."""
        if self._retreats.get(ob.id, 0) >= RETREATS:
            return None
        here = belief.object_position
        ahead = belief.subgoals[0] if belief.subgoals else belief.goal
        tries = _back_off_tries(here, ob.centre, ahead, float(self.params["robot.radius"]))
        w, h = belief.world_size
        inner = Polygon([(0, 0), (w, 0), (w, h), (0, h)]).buffer(-1e-3)
        formation = belief.formation_footprint()
        # The object stops within goal_tolerance of a subgoal: aim that much further.
        tol = float(self.params["goal_tolerance"])
        # What is tested below lies in the bounds of the formation backed off by up to
        # the longest try and of the formation at `ahead`: only what comes that near
        # is united (issue 10: the union of every rack on a warehouse's floor).
        x0, y0, x1, y1 = formation.bounds
        back = max((d for d, _ in tries), default=0.0) + tol
        ax, ay = ahead[0] - here[0], ahead[1] - here[1]
        box = (min(x0 - back, x0 + ax), min(y0 - back, y0 + ay),
               max(x1 + back, x1 + ax), max(y1 + back, y1 + ay))
        pad = ROUTE_MARGIN + REACH_SLACK
        known = [o for o in belief.obstacles.known.values() if o.id != ob.id]
        solids = [o.polygon if o.removable else o.extent for o in known]
        solid = shapely.union_all([solids[k] for k in geometries_near(solids, box, pad)])
        shapely.prepare(solid)
        # Nor may the way on from there run into a wall: the handling path would be
        # planned anew (`HandleObject._path_blocked`) and the point lost.
        walls = [o.extent for o in known if not o.removable]
        walls = [walls[k] for k in geometries_near(walls, box, pad)]
        walls_near = shapely.union_all(walls).buffer(ROUTE_MARGIN) if walls else None
        for dist, u in tries:
            to = (here[0] + u[0] * (dist + tol), here[1] + u[1] * (dist + tol))
            sweep = swept_area(formation, here, to)
            if not inner.contains(sweep) or sweep.intersects(solid):
                continue
            if walls_near is not None:
                onward = path_swept_area(belief.formation_footprint(at=to), [to, ahead])
                new = shapely.union_all([sweep, onward]).difference(
                    formation.buffer(-ROUTE_MARGIN))
                if new.intersects(walls_near):
                    continue
            plan = self._push_plan(belief, ob, shift=(u[0] * dist, u[1] * dist))
            if isinstance(plan, PushPlan) and not plan.aside:
                return to
        return None

    def _aside(self, ob: KnownObstacle, opts: list[tuple[Point, float]], workspace: Polygon,
               taken: list[Polygon], solid: BaseGeometry, pusher_solid: BaseGeometry,
               radius: float, area: BaseGeometry) -> PushPlan | None:
        """No push into free space clears the path (a box in a corridor, or hemmed in by
        walls): push it as far aside as there is room, at least `ASIDE_MIN`, along the
        direction that needs the least (shoving other boxes ahead of it if need be), so
        that the route can go round it where it then stands. None when there is no room
        for even that."""
        # Aside means out of the way by much: a third less of it on the path.
        most = ASIDE_GAIN * ob.polygon.intersection(area).area
        for axis, need in sorted(opts, key=lambda o: o[1]):
            dist = max(need, ASIDE_MIN)
            while dist >= ASIDE_MIN - 1e-9:
                plan = self._first_push(ob, [(axis, dist)], workspace, taken, solid,
                                        pusher_solid, radius, None, steps=1)
                if plan is not None and plan.destination.intersection(area).area <= most:
                    return PushPlan(plan.n, plan.length, plan.destination, aside=True)
                dist -= 0.1
        return None

    @staticmethod
    def _seen_by(belief: Belief) -> Callable[[BaseGeometry], bool]:
        """Whether the group has ever seen (most of) the cells under a footprint."""
        timer = belief.timer

        def seen(geom: BaseGeometry) -> bool:
            x0, y0, x1, y1 = geom.bounds
            i0, i1 = max(0, int(x0 / timer.cell)), min(timer.nx, int(x1 / timer.cell) + 1)
            j0, j1 = max(0, int(y0 / timer.cell)), min(timer.ny, int(y1 / timer.cell) + 1)
            if i1 <= i0 or j1 <= j0:
                return False
            inside = shapely.contains_xy(geom, timer.cx[i0:i1, j0:j1], timer.cy[i0:i1, j0:j1])
            if not inside.any():
                return True  # smaller than a cell: nothing to tell
            ages = timer.age[i0:i1, j0:j1][inside]
            return bool(np.isfinite(ages).mean() >= 0.8)

        return seen

    @staticmethod
    def _blocked_now(belief: Belief, ob: KnownObstacle, push: PushPlan) -> bool:
        walls = [o.extent for o in belief.obstacles.known.values()
                 if o.id != ob.id and not o.removable]
        if not walls:
            return False
        sweep = swept_area(ob.polygon, ob.centre, push.destination.centroid.coords[0])
        return any(w.intersects(sweep) for w in walls)

    def _first_push(self, ob: KnownObstacle, options: list[tuple[Point, float]],
                    workspace: Polygon, taken: list[Polygon], solid: BaseGeometry,
                    pusher_solid: BaseGeometry, radius: float,
                    seen: Callable[[BaseGeometry], bool] | None = None,
                    steps: int = PUSH_STEPS) -> PushPlan | None:
        """The first push, in the order of `options` tried `steps` times 0.1 m longer each
        time (all options at each length before the next), whose box stays in the
        workspace off the `taken` destinations (and, with `seen`, in seen space), whose
        pusher has room behind the box and sweeps nothing `solid`, and whose box sweeps
        into nothing `solid` past `SLIDE`.

        The candidates of a length, then of all the longer ones, are tested at once with
        shapely's vectorised calls on the same geometries (the coordinates `translate`
        gives, the buffers the geometry methods make) that a search one candidate at a
        time tests, so the first that passes is the same push (tests/test_handle_displace
        .py compares the two). A push plan in a warehouse tests a hundred thousand
        candidates in some cycles (issue 10)."""
        c = ob.centre
        inner = workspace.buffer(-1e-3)
        for g in (inner, solid, pusher_solid):
            shapely.prepare(g)
        behind_of: dict[Point, np.ndarray] = {}
        crowded: dict[Point, bool] = {}

        def behind(axis: Point) -> np.ndarray:
            if axis not in behind_of:
                behind_of[axis] = np.asarray(pusher_start(ob.polygon, axis, radius))
                crowded[axis] = shapely.Point(behind_of[axis]).buffer(
                    radius, quad_segs=4).intersects(pusher_solid)
            return behind_of[axis]

        for lo, hi in ((0, 1), (1, steps)):
            cand = [(axis, max(dist, 0.0) + 0.1 * extra)
                    for extra in range(lo, hi) for axis, dist in options]
            if not cand:
                continue
            u = np.array([a for a, _ in cand], dtype=float)
            d = np.array([x for _, x in cand], dtype=float)
            dests = translated(ob.polygon, u * d[:, None])
            ok = shapely.contains(workspace, dests)
            for t in taken:
                ok[ok] &= ~shapely.intersects(dests[ok], t)
            idx = np.flatnonzero(ok)
            if seen is not None:
                idx = np.array([i for i in idx if seen(dests[i])], dtype=np.int64)
            if not len(idx):
                continue
            # The pusher from behind the box to where the push ends: room for it, and
            # nothing solid on its way or where it stands.
            b = np.array([behind(cand[i][0]) for i in idx])
            end = b + u[idx] * d[idx, None]
            pushers = shapely.buffer(shapely.linestrings(np.stack([b, end], axis=1)), radius,
                                     quad_segs=4)
            room = shapely.contains(inner, pushers)
            if not room.all():  # what holds the pusher holds its inward buffer
                room[~room] = shapely.contains(
                    inner, shapely.buffer(pushers[~room], -0.02, quad_segs=16))
            free = room & ~np.array([crowded[cand[i][0]] for i in idx], dtype=bool)
            free[free] = ~shapely.intersects(pushers[free], solid)
            idx = idx[free]
            if not len(idx):
                continue
            # A box may slide along what it touches: only a sweep into something, past
            # `SLIDE`, is blocked.
            to = shapely.get_coordinates(shapely.centroid(dests[idx]))
            moved = translated(ob.polygon, np.stack([to[:, 0] - c[0], to[:, 1] - c[1]], axis=1))
            sweeps = shapely.convex_hull(shapely.union(ob.polygon, moved))
            into = shapely.intersects(shapely.buffer(sweeps, -SLIDE, quad_segs=16,
                                                     join_style="mitre"), solid)
            if (~into).any():
                i = int(idx[np.flatnonzero(~into)[0]])
                return PushPlan(cand[i][0], cand[i][1], dests[i])
        return None

    def _look(self, belief: Belief, ob: KnownObstacle, robot: RobotState) -> CommandPart:
        """An obstacle seen only in part that may be a box is not pushed (issue 7: "an
        outline that runs into unseen or occluded space is of unknown size and is not
        pushed"): "a robot first approaches a removable object" (Sec. IV-B), and on the
        way it looks at the rest of it, from a viewpoint with a clear line of sight past
        where the outline was cut off. Once the whole outline is seen the obstacle is a
        box (pushed) or not (gone round; the instance ends)."""
        target = beyond_cut(ob, self._looking.get(ob.id, 0))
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
            push = self._pushes.get(ob.id)
            if push is not None and self._blocked_now(belief, ob, push):
                push = None  # a wall has been seen where the box was to go: plan again
            clears = a.instance.data.get("clears")
            if a.instance.data.get("step"):
                # A step of a push sequence: the push it was planned with (`_next_step`).
                push = self._steps.get(ob.id, push)
                if push is None:
                    parts[robot.id] = CommandPart(sensor_target=ob.centre)
                    continue
                push = self._keep(ob, push)
            elif clears is not None and (push is None or robot.done):
                # Out of the way of a boxed box's push (`_clearing`).
                plan = self._clear_way(belief, ob, clears)
                if plan is None:
                    parts[robot.id] = CommandPart(sensor_target=ob.centre,
                                                  events=self._walled_in(belief, ob, clears))
                    continue
                push = self._keep(ob, plan)
            elif push is None or robot.done:
                plan = self._push_plan(belief, ob)
                # Only a push aside, or none: better, if backing off makes room for one
                # that clears the path (`_make_room`).
                if plan is None or (isinstance(plan, PushPlan) and plan.aside):
                    room = self._backing_off(belief, ob.id)
                    if room is None and self._can_move_without(belief, robot) \
                            and (room := self._make_room(belief, ob)) is not None:
                        self._room[ob.id] = (room, belief.cycle)
                        self._retreats[ob.id] = self._retreats.get(ob.id, 0) + 1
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
                        self._pushes.pop(ob.id, None)
                        self._boxed.add(ob.id)
                        self._wanted[ob.id] = plan
                        events.append(f"{robot.id} waits: other boxes block every push "
                                      f"of {ob.id}")
                    parts[robot.id] = CommandPart(sensor_target=ob.centre, events=events)
                    continue
                push = self._keep(ob, plan)
                self._boxed.discard(ob.id)
            parts[robot.id] = self._push_part(belief, robot, ob, push)
        return parts

    def _keep(self, ob: KnownObstacle, push: PushPlan) -> PushPlan:
        """Plan `ob`'s push: kept with where the box stands now, to tell afterwards
        whether it moved (`observe`), unless it is the push already planned."""
        kept = self._pushes.get(ob.id)
        if kept is None or not kept.destination.equals(push.destination):
            kept = dataclasses.replace(push, origin=ob.centre)
            self._pushes[ob.id] = kept
        return kept

    def _push_part(self, belief: Belief, robot: RobotState, ob: KnownObstacle,
                   push: PushPlan) -> CommandPart:
        """The pusher's command: to the contact point behind the box, along the push to
        its end, and a step back."""
        radius = self.params["robot.radius"]
        w, h = belief.world_size
        n = push.n
        c = ob.centre
        b_lo, _ = project(ob.polygon, c, n)
        # Contact point behind the box, on the line through its centre along n.
        behind = pusher_start(ob.polygon, n, radius)
        d_cd = distance(push.destination.centroid.coords[0], c)
        remaining = max(0.0, d_cd)
        end = (behind[0] + n[0] * remaining, behind[1] + n[1] * remaining)
        # Step back after the push, so the last shot of the cycle sees the whole face
        # of the box where it now stands (the sector is narrow next to the sensor).
        back = (end[0] - n[0] * BACK_OFF, end[1] - n[1] * BACK_OFF)
        rel = (robot.position[0] - c[0], robot.position[1] - c[1])
        along_n = rel[0] * n[0] + rel[1] * n[1]
        lateral = abs(rel[0] * -n[1] + rel[1] * n[0])
        # On the push line at or past the contact point: keep pushing. (Past it is
        # normal: the box ahead has moved since it was last seen.)
        in_contact = (lateral < 0.12
                      and along_n >= b_lo - radius - 0.03 - 0.1
                      and along_n < b_lo - radius - 0.03 + remaining)
        if in_contact:
            self._touched.add(ob.id)
            path: list[Point] = [end, back]
        else:
            robots = belief.robot_discs(radius, 2, but=robot.id, near=robot.position)
            obstacles = [belief.object_footprint(), *belief.obstacles.polygons(), *robots]
            route = shortest_path(robot.position, behind, obstacles,
                                  clearance=radius + 0.03, bounds=(0.0, 0.0, w, h),
                                  cache=belief.cache.geometry)
            path = [*route[1:], end, back]
            # No way to the box but through the truck: wait where it stands (the
            # progress monitor bounds the wait); it would shove the truck along.
            if crosses([robot.position, *path], belief.object_footprint()):
                path = []
                self._no_way.add(ob.id)
            else:
                self._no_way.discard(ob.id)
        return CommandPart(path=tuple(path), speed=self.params["robot.speed_alone"],
                           release=True, done_at_end=bool(path), sensor_target=c)

