"""The "search around" task (Sec. IV-A, Fig. 4, Table I first column).

"If the working environment changes, newer information about a certain area is credible
and preferable. [...] a work area is divided into small cells and a timer is set to each
cell. [...] From the limited area around the transport object, we take out cells whose
timer shows time exceeding a threshold [gray cells in Fig. 4(c)]. The cells are divided
into several groups that can be searched by one robot in one cycle and one task instance
will be generated for each group."

The template, step by step (numpy on the `TimerGrid` arrays, once per cycle):

1. The limited area: cells whose centres lie in the disc of radius `search.R_s` around the
   object centre and inside the workspace, minus those under the object's footprint,
   inside a known obstacle, or under a robot's body. (A robot stands on those last cells:
   no sensor sees them, and left in, the cells under the holders would stay gray for as
   long as they hold and stop the object for ever.)
2. Gray cells: timer > `search.T_old` ("When the information is older than T_old").
   `gray_cells` returns these (the trace's `gray_cells`).
3. Fig. 4(a), (b): "we divide the limited area around the transport object in a radial
   pattern and generate the histogram by counting the number of the included gray cells.
   [...] the histogram is converted into a sequence of 1 or 0, and the contraction and
   extraction operation is executed": bins of `search.bin_deg` of bearing from the object
   centre, a closing (dilate, then erode) on the *circular* sequence that bridges gaps of
   up to `search.closing_bins` empty bins (across 0/360 deg too). Each run of ones is a
   group; a fully gray ring is one 360-deg group.
4. Fig. 4(c), "Adjusted to robots' searchable area": each group is divided into parts
   that "can be searched by one robot in one cycle":
   a. who sees what. A gray cell counts only if a free robot can see it from where it
      stands: within `sensor.range`, and no edge of the object, of a known obstacle or of
      another robot's body crosses the line of sight. A cell no free robot can see can
      be searched only by moving, not by stopping: demanding it would stop the object
      for ever (e.g. the far side of the truck when both holders stand on one side).
   b. one shot per part. A part is a window of `sensor.angle_deg` of one robot's view
      (`best_window`), each cell atan(c / d) inside its edges, c = `robot.compliance`:
      a holder's place is known only to the hands' stroke, so a cell right next to a
      robot is left to a farther viewer. The parts are a greedy cover
      (`shot_cover`): the window that holds the most cells not yet in a part, over
      every robot, until no cell is left, so that as few parts as the robots' places
      allow stop the object. (0.1.0 cut each group by the nearest viewer, then into
      equal angular parts; two or three of them often fitted one shot, and robots were
      sent to parts they could not see: 24 worlds in 200 ran out of time searching.)
   One required instance per part: target = the centroid of its cells (d_ij is
   measured to it, Table I(f)); C_config-task = the "average timer count" of its cells
   (in cycles when `search.unit_cycles`). A part is offered only to the robots that can
   search it from where they stand (`TaskInstance.takers`: its viewer and any robot
   whose own best window holds more than half of it; a look-ahead also to robots whose
   base is free, which walk to a viewpoint): a holder sent to a part it cannot aim at
   left it unsearched and stopped the object for nothing. N_min = the most parts the
   free robots can take at once (`most_at_once`, a matching), so that the search row
   can be met and search comes before displacing; parts left over stop the object. The
   part's viewer is in `data["viewer"]`, its cells (i, j) in `data["cells"]`; the
   motion planner turns each robot's sensor to the middle of its own best window over
   the part (`_aim`).
5. Look-ahead (Table I(b), N_max = N_min + N_freerob), when `search.lookahead`: up to
   N_freerob optional instances over cells that have not expired and were not seen in
   the last cycle, the oldest first, preferring the direction of travel (ahead weighs
   three times behind), cut the same way. Their area is the disc and the disc where the
   object will be after three moves along its path (`sight.AHEAD_CYCLES`): the strip that a
   move brings into the limited area is searched before it gets there, so the next move
   finds it fresh instead of stopping for it. They keep idle sensors useful and never
   count toward N_min. Their C_config-task is the average timer count in units of
   T_old, at most 1, so that a filler never outbids a displacing instance (C0 C_num
   1.0) for a robot's sensor: in cycles, with T_old = 90 s, it would reach 30 and keep
   the robots of Sim 2 from ever leaving the object to displace.

Never-seen cells (timer +inf) count as `max(t, T_old + cycle_s)` seconds old: a cell not
seen since the start is at least as old as the run, so never-seen cells rank at least as
high as any cell seen before ("searching an area that was previously checked by someone
else is different from observing an area that has never been observed", Sec. I-A.1); and
it is gray, so at least one cycle past T_old: weights are positive and finite from t = 0.

Suppressing motion (Sec. IV-C, condition 2): the object stays still in the next cycle "if
any part of the area that should be searched remains unsearched in a 'search around' task
executed in the previous cycle". `observe`, called after the next cycle's reports are
integrated, decides it: a previous required instance was left unsearched when it was not
assigned, or when more than half of its still observable cells (not now inside a known
obstacle, under the object or a robot) were not seen during the last cycle. Half, not
all: a shot that saw most of its part searched it, and the few cells it missed are gray
again next cycle as a smaller part; "all" would let a single cell nobody can see stop the
object for ever. Cells that a shot was turned to and did not see are remembered with the
robot and its position; that robot is not their viewer again until it has moved (half a
cell) or someone sees them: the line of sight is blocked by something not yet on the map,
and the same shot would fail again, so such cells stop the object for one cycle, not for
ever. Before the first cycle nothing has been searched: the first cycle is
"stop_unsearched" (Fig. 13 shows stop1 from the start).

The search budget (what the team can refresh a cycle against what expires) is
`cotransport.planner.shots.search_budget`; `warnings` turns it into the advice that
T_old is too short for the team.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import maximum_bipartite_matching

from cotransport.driver import Point
from cotransport.geometry import geometries_near
from cotransport.planner.belief import Belief, RobotState, beyond_cut
from cotransport.planner.clearing import formation_path, route, viewpoint
from cotransport.planner.instances import Ability, TaskInstance
from cotransport.planner.shots import (
    best_window,
    group_labels,
    group_members,
    mean_of,
    search_budget,
    search_warning,
    shot_cover,
)
from cotransport.planner.sight import (
    EDGE_TOL,
    Area,
    ObstacleUnion,
    ahead_centre,
    limited_area,
    under_object,
    who_sees,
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

STOP_UNSEARCHED = "stop_unsearched"

# A cell reset during the last cycle has age <= cycle_s; the tolerance absorbs the float
# sum of many physics sub-step ticks.
_SEEN_TOL = 1e-6

# How much more urgent a required part straight ahead is than one to the side (`_urgency`).
_URGENT = 0.2

# --- per-cycle state --------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Piece:
    """One part of the search (Fig. 4(c)): cells one robot can search in one cycle."""

    cells: np.ndarray  # indices into the `Area` arrays
    target: Point
    mean_age_s: float
    bearing_deg: float
    viewer: str
    takers: tuple[str, ...]  # the free robots that can search it this cycle


#: Shots turned to the cut-off outline of one partly seen obstacle, at most.
_MAX_LOOKS = 4


def _unsearched_why(ids: Sequence[str], how: Mapping[str, str], most: int = 6) -> str:
    """`stop_why` of stop1, e.g. "the last cycle's required search left unsearched: 4
    unassigned (s12-0, s12-4, s12-6, s12-7); s12-2 (2 of 2 cells not seen)"."""
    idle = [i for i in ids if how.get(i) == "unassigned"]
    parts = []
    if idle:
        shown = ", ".join(idle[:most]) + (", ..." if len(idle) > most else "")
        parts.append(f"{len(idle)} unassigned ({shown})")
    parts += [f"{i} ({how.get(i, '?')})" for i in ids if how.get(i) != "unassigned"]
    return "the last cycle's required search left unsearched: " + "; ".join(parts)


def most_at_once(pieces: Sequence[Piece], free: Sequence[RobotState]) -> int:
    """N_min: the most required parts the free robots can search in one cycle, one part a
    robot and each by one of its takers (a maximum bipartite matching).

    Table I: N_min is the number of instances "that should be done at least". A row no
    assignment can meet relaxes the whole priority level (Sec. III-C), and nothing then
    sends the robots that can search to the parts they can: with takers, a part per
    group no longer fits every robot. Capped at what can be done, the row holds, the
    robots search first and displace after (Sec. VI-B: "after finishing the search of the
    urgent area, robot 2 left the object"); a part left over still stops the object
    (`observe`: it was not assigned). A robot whose sensor a higher level claims this
    cycle (`RobotState.sensor_claimed`) can search nothing at once."""
    if not pieces:
        return 0
    free = [r for r in free if not r.sensor_claimed]
    index = {r.id: k for k, r in enumerate(free)}
    rows, cols = [], []
    for i, piece in enumerate(pieces):
        for rid in piece.takers:
            if rid in index:
                rows.append(i)
                cols.append(index[rid])
    graph = csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(len(pieces), len(free)))
    return int((maximum_bipartite_matching(graph, perm_type="column") >= 0).sum())


def _heading(belief: Belief) -> float | None:
    """The direction of travel (degrees): towards the first subgoal; None when none."""
    if not belief.subgoals:
        return None
    (ox, oy), (gx, gy) = belief.object_position, belief.subgoals[0]
    if (gx, gy) == (ox, oy):
        return None
    return math.degrees(math.atan2(gy - oy, gx - ox))


def _urgency(bearing_deg: float, heading: float | None) -> float:
    """The factor on a required part's C_config-task: 1 + `_URGENT` cos(bearing - heading),
    1 without a heading. Sec. VI-B calls the required search "the urgent area"; both
    first sightings the paper reports (the experiment's box and Sim. 3's wall, at 3 s)
    lie ahead of the object. Among parts of equal age (the whole disc at the start) it
    decides which are searched first; the distance term alone would pick the parts next
    to the holders, wherever the object goes."""
    if heading is None:
        return 1.0
    return 1.0 + _URGENT * math.cos(math.radians(bearing_deg - heading))


@register_task
class SearchAround(Task):
    """Search around: sensing only, one cycle, priority `search.priority` (Table I)."""

    name = "search"
    ability = Ability.SENSE
    capabilities = Capabilities(letter="S", stops=((STOP_UNSEARCHED, 40),))
    parameters = (
        *assignment_parameters(),
        TaskParam("T_old", "s", float, (None, 1e6)),
        TaskParam("R_s", "m", float, (None, 1000.0)),
        # At least a degree: 360 bins at most in the radial histogram.
        TaskParam("bin_deg", "deg", float, (1.0, 360.0)),
        TaskParam("closing_bins", "bins", int, (None, 360), ">=0"),
        TaskParam("lookahead", "", bool),
        TaskParam("unit_cycles", "", bool),
    )

    def __init__(self, params: Mapping[str, Any]) -> None:
        super().__init__(params)
        self._area: Area | None = None
        self._required: list[tuple[str, np.ndarray]] = []  # last cycle's (id, flat cells)
        self._assigned: dict[str, tuple[str, Point]] = {}  # id -> (robot, its position)
        # Cells a shot was turned to and did not see: flat index -> (robot, position).
        #: cell -> {robot id: where it stood} for shots turned to the cell that did not
        #: see it: every robot that failed, not only the last (two holders would
        #: otherwise take turns at a cell that neither can see, for ever).
        self._tried: dict[int, dict[str, Point]] = {}
        self._tried_version = 0
        self._object_tol = max(EDGE_TOL, float(params["robot.compliance"]))
        # How well a robot's sensor apex is known when it aims a shot: a holder's place
        # on the truck to the hands' compliance stroke (+-25 mm, Sec. VI-A).
        self._aim_tol = float(params["robot.compliance"])
        self._union = ObstacleUnion()
        self._generated = False
        self._unsearched = True  # nothing has been searched before the first cycle
        self.unsearched_ids: list[str] = []  # why the object stops (readable)
        self._looks: dict[str, int] = {}  # obstacle id -> shots turned to its cut outline
        self._looked: set[str] = set()  # outline instances counted in _looks
        self.unsearched_how: dict[str, str] = {}  # ... and how each was left unsearched

    @property
    def cycle_s(self) -> float:
        return float(self.params["cycle_s"])

    @property
    def t_old(self) -> float:
        """T_old in seconds (Table I, "Condition to generate")."""
        return float(self.param("T_old"))

    # --- Step 3: the template ---

    def area(self, belief: Belief) -> Area:
        """This cycle's limited area: steps 1-2 of the module docstring (`limited_area`),
        made once a cycle (the trace asks again)."""
        key = (id(belief.timer), belief.cycle, belief.t, tuple(belief.object_pose),
               tuple(belief.subgoals))
        if self._area is not None and self._area.key == key:
            return self._area
        self._area = limited_area(
            belief, key, r_s=float(self.param("R_s")), radius=float(self.params["robot.radius"]),
            reach=float(self.params["sensor.range"]), t_old=self.t_old,
            object_tol=self._object_tol, union=self._union,
            ahead=ahead_centre(belief, float(self.params["robot.speed_handling"]), self.cycle_s))
        return self._area

    def gray_cells(self, belief: Belief) -> list[Point]:
        """Centres of the gray cells of the limited area (the trace's `gray_cells`):
        "cells whose timer shows time exceeding a threshold [gray cells in Fig. 4(c)]"."""
        a = self.area(belief)
        return list(zip(a.x[a.gray].tolist(), a.y[a.gray].tolist(), strict=True))

    def trace_fields(self, belief: Belief) -> dict[str, Any]:
        """The trace's `gray_cells`: [[x, y], ...], from this cycle's cached area."""
        return {"gray_cells": [[round(x, 3), round(y, 3)] for x, y in self.gray_cells(belief)]}

    def _sight(self, belief: Belief, a: Area, free: Sequence[RobotState]) -> np.ndarray:
        """Which free robot sees which cell of the area (`who_sees`), but not the cells a
        shot of its, from where it stands, turned to and did not see."""
        return who_sees(belief.cache, a, free, reach=float(self.params["sensor.range"]),
                        radius=float(self.params["robot.radius"]),
                        cell=float(self.params["grid.cell"]), tried=self._tried,
                        tried_version=self._tried_version)

    def _pieces(self, belief: Belief, a: Area, select: np.ndarray,
                free: Sequence[RobotState], walk: bool = False) -> list[Piece]:
        """Fig. 4: group the selected cells by bearing (the radial histogram and its
        closing), then divide each group into as few parts "that can be searched by one
        robot in one cycle" as a greedy cover by sensor shots finds (`shot_cover`).
        `walk`: robots whose base is free may take any part (they walk to a viewpoint)."""
        sight = self._sight(belief, a, free)[:, select]
        sel = np.flatnonzero(select)
        seen = sight.any(axis=0)  # nobody can see the others now (4a)
        sight, sel = sight[:, seen], sel[seen]
        if sel.size == 0:
            return []
        # Only the robots that see a cell of it can search it: the rest of the team is
        # left out (in order, so the cover's ties fall as before; over the whole team,
        # every object's parts cost the team's size, quadratic in it).
        team, viewers = free, np.flatnonzero(sight.any(axis=1))
        sight, free = sight[viewers], [free[k] for k in viewers.tolist()]
        group = group_labels(a.bearing[sel], float(self.param("bin_deg")),
                             int(self.param("closing_bins")))
        robot_xy = np.array([r.position for r in free], dtype=float)
        dx = a.x[sel][None, :] - robot_xy[:, 0:1]
        dy = a.y[sel][None, :] - robot_xy[:, 1:2]
        seen_at = np.degrees(np.arctan2(dy, dx))
        dist = np.hypot(dx, dy)
        width = float(self.params["sensor.angle_deg"])
        cap = max(belief.t, self.t_old + self.cycle_s)  # never seen: as old as the run
        ox, oy = belief.object_position
        walkers = [r.id for r in team if r.base_free] if walk else []
        # the parts' centres and mean ages as np.mean gives them (`mean_of`), from lists
        xs, ys = a.x[sel].tolist(), a.y[sel].tolist()
        ages = np.minimum(a.age[sel], cap).tolist()
        out: list[Piece] = []
        for members in group_members(group):
            for k, part in shot_cover(sight[:, members], seen_at[:, members],
                                      dist[:, members], width, self._aim_tol):
                cells = members[part]
                # Who else could search it where it stands: a shot that holds more than
                # half of it passes `observe`. A required part is not given to a robot
                # that would have to walk first: one coming back to the object has its
                # handling to do (and the landmark to read); a look-ahead may be.
                takers = {free[k].id, *walkers}
                for j in np.flatnonzero(sight[:, cells].any(axis=1)).tolist():
                    if free[j].id in takers:
                        continue
                    mine = cells[sight[j, cells]]
                    if 2 * mine.size <= cells.size:
                        continue  # it sees half of it at most: no window holds more
                    inner, _ = best_window(seen_at[j, mine], dist[j, mine], width, self._aim_tol)
                    if 2 * int(inner.sum()) > cells.size:
                        takers.add(free[j].id)
                order = cells.tolist()
                cx, cy, age = mean_of(xs, order), mean_of(ys, order), mean_of(ages, order)
                where = math.degrees(math.atan2(cy - oy, cx - ox)) % 360.0
                out.append(Piece(sel[cells], (cx, cy), age, where, free[k].id,
                                  tuple(sorted(takers))))
        out.sort(key=lambda p: p.bearing_deg)  # readable ids: anticlockwise from +x
        return out

    def _instance(self, iid: str, piece: Piece, required: bool, a: Area,
                  belief: Belief) -> TaskInstance:
        unit = self.cycle_s if self.param("unit_cycles") else 1.0
        if not required:
            # A look-ahead is filler for idle sensors: counted in units of T_old (<= 1) its
            # weight stays under C0 C_num, so it never outbids a displacing instance
            # (C0 C_num 1.0) for a robot's sensor; in cycles it would, with T_old >> 7.
            unit = self.t_old
        ii, jj = np.divmod(a.flat[piece.cells], belief.timer.ny)
        # Table I(f): "Average timer count"; a look-ahead's at most 1 T_old (above). A
        # required part ahead of the object is more urgent than one behind it.
        config = piece.mean_age_s / unit
        config = config * _urgency(piece.bearing_deg, _heading(belief)) if required \
            else min(1.0, config)
        return TaskInstance(
            id=iid, task=self.name, ability=self.ability, priority=self.priority,
            required=required, target=piece.target, config_task=config,
            term="cycle", takers=frozenset(piece.takers),
            data={"cells": tuple(zip(ii.tolist(), jj.tolist(), strict=True)),
                  "bearing_deg": piece.bearing_deg, "viewer": piece.viewer},
        )

    def generate(self, belief: Belief, free: Sequence[RobotState]) -> Generated:
        """Table I, "Search around": one required instance per group of gray cells that one
        robot can search in one cycle (N_min of them), plus up to N_freerob look-ahead."""
        a = self.area(belief)
        pieces = self._pieces(belief, a, a.gray, free) if free else []
        instances = [self._instance(f"s{belief.cycle}-{k}", p, True, a, belief)
                     for k, p in enumerate(pieces)]
        self._required = [(inst.id, a.flat[p.cells])
                          for inst, p in zip(instances, pieces, strict=True)]
        self._assigned = {}
        self._generated = True
        if free:
            instances += self._outlines(belief, free)
        if self.param("lookahead") and free:
            instances += self._lookahead(belief, a, free)
        return Generated(instances=instances, n_min=most_at_once(pieces, free))

    def _outlines(self, belief: Belief, free: Sequence[RobotState]) -> list[TaskInstance]:
        """Look at the rest of an obstacle seen only in part (an outline that runs into
        unseen or occluded space is of unknown size, and is not pushed).

        Sec. V-A: "Robots estimate whether the observed obstacle is removable or not by its
        size", and a size is known only once the whole outline has been measured. For each
        partly seen obstacle that matters (within R_s of the object, or near the
        formation's path), one optional instance turns a sensor to just beyond where its
        outline was cut off. Weighted as a never-seen part of the area: it is the most
        urgent thing to look at that does not stop the object. Offered `_MAX_LOOKS` times
        per obstacle at most; an outline that stays cut off is gone round.
        """
        ox, oy = belief.object_position
        r_s = float(self.param("R_s"))
        margin = float(self.params["robot.radius"]) * 2.0
        sweep = None
        unit = self.cycle_s if self.param("unit_cycles") else 1.0
        cap = max(belief.t, self.t_old + self.cycle_s)  # as old as a never-seen cell
        here = shapely.Point(ox, oy)
        out: list[TaskInstance] = []
        for ob in belief.obstacles.known.values():
            if ob.complete or ob.robot is not None or ob.cuts is None or ob.cuts.is_empty:
                continue
            if self._looks.get(ob.id, 0) >= _MAX_LOOKS:
                continue
            if ob.polygon.distance(here) > r_s:
                if sweep is None:
                    sweep = belief.path_sweep()
                if sweep.is_empty or ob.polygon.distance(sweep) > margin:
                    continue
            target = beyond_cut(ob)
            viewer = min(free, key=lambda r: math.dist(r.position, target))
            out.append(TaskInstance(
                id=f"s{belief.cycle}-{ob.id}", task=self.name, ability=self.ability,
                priority=self.priority, required=False, target=target,
                config_task=cap / unit, term="cycle",
                data={"cells": (), "outline": ob.id, "viewer": viewer.id}))
        return out

    def _lookahead(self, belief: Belief, a: Area,
                   free: Sequence[RobotState]) -> list[TaskInstance]:
        """Table I(b)'s N_freerob extra instances: the oldest cells that have not expired
        yet and were not seen in the last cycle, preferring the direction of travel.

        Only the best-scoring cells that N_freerob shots could cover are grouped and cut,
        which keeps this cheap; ahead weighs three times behind at equal age (preferred,
        never exclusive)."""
        waiting = ~a.gray & (a.age > self.cycle_s * (1 + _SEEN_TOL))
        waiting &= self._sight(belief, a, free).any(axis=0)
        if not waiting.any():
            return []
        heading = _heading(belief)

        def ahead(bearing_deg: Any) -> Any:
            return 1.0 if heading is None else 2.0 + np.cos(np.radians(bearing_deg - heading))

        idx = np.flatnonzero(waiting)
        budget = math.ceil(len(free) * self.budget()["shot_cells"])
        if idx.size > budget:
            cap = max(belief.t, self.t_old + self.cycle_s)  # never seen: as old as the run
            score = np.minimum(a.age[idx], cap) * ahead(a.bearing[idx])
            idx = idx[np.argpartition(-score, budget - 1)[:budget]]
        chosen = np.zeros_like(waiting)
        chosen[idx] = True
        pieces = self._pieces(belief, a, chosen, free, walk=True)
        best = sorted(pieces, key=lambda p: p.mean_age_s * ahead(p.bearing_deg),
                      reverse=True)[: len(free)]
        best.sort(key=lambda p: p.bearing_deg)
        return [self._instance(f"s{belief.cycle}-la{k}", p, False, a, belief)
                for k, p in enumerate(best)]

    # --- Step 5: the motion planner (the sensing half only) ---

    def _remember(self, assigned: Sequence[Assigned]) -> None:
        for x in assigned:
            if x.instance.task == self.name and "outline" in x.instance.data \
                    and x.instance.id not in self._looked:
                self._looked.add(x.instance.id)
                oid = str(x.instance.data["outline"])
                self._looks[oid] = self._looks.get(oid, 0) + 1
            if x.instance.task == self.name and x.instance.required:
                self._assigned[x.instance.id] = (x.robot.id, x.robot.position)

    def plan(self, belief: Belief, assigned: Sequence[Assigned],
             moving: bool) -> dict[str, CommandPart]:
        """Turn each assigned robot's sensor to its instance's target ("the time to turn
        its head to the target position", Sec. VI-A); the acting half is another task's."""
        self._remember(assigned)
        parts: dict[str, CommandPart] = {}
        reach = float(self.params["sensor.range"])
        radius = float(self.params["robot.radius"])
        keep_out = None
        for x in assigned:
            if x.instance.task != self.name:
                continue
            robot, target = x.robot, x.instance.target
            part = CommandPart(sensor_target=self._aim(belief, robot, x.instance))
            # Table I gives the search task a motion planner: a robot whose base is free
            # (not holding; the core uses this path only if no acting instance moves it)
            # and that cannot see its part from where it stands goes to a viewpoint
            # within range, out of the formation's way.
            far = math.dist(robot.position, target) > 0.9 * reach
            if robot.base_free and (far or x.instance.data.get("viewer") != robot.id):
                if keep_out is None:
                    keep_out = formation_path(belief)
                spot = viewpoint(belief, robot, target, 0.8 * reach, radius, keep_out)
                if spot is not None and math.dist(spot, robot.position) > 0.05:
                    part.path = tuple(route(belief, robot, spot, radius))
                    part.speed = float(self.params["robot.speed_alone"])
                    part.sensor_target = target
            parts[robot.id] = part
        return parts

    def _aim(self, belief: Belief, robot: RobotState, instance: TaskInstance) -> Point:
        """Where a robot that stays where it is turns its sensor: the middle of the shot
        that holds the most of its part's cells (`best_window`), at their mean range;
        the part's centre when it has no cells (an outline to look at)."""
        cells = instance.data.get("cells") or ()
        if not cells:
            return instance.target
        xy = np.array([belief.timer.centre(i, j) for i, j in cells], dtype=float)
        rx, ry = robot.position
        d = np.hypot(xy[:, 0] - rx, xy[:, 1] - ry)
        seen_at = np.degrees(np.arctan2(xy[:, 1] - ry, xy[:, 0] - rx))
        inner, mid = best_window(seen_at, d, float(self.params["sensor.angle_deg"]), self._aim_tol)
        if not inner.any():
            return instance.target
        r = float(d[inner].mean())
        return (rx + r * math.cos(math.radians(mid)), ry + r * math.sin(math.radians(mid)))

    # --- suppressing motion (Sec. IV-C, condition 2) ---

    def observe(self, belief: Belief) -> None:
        """After Step 2: did the previous cycle's search leave a required area unsearched?

        Yes when one of its required instances was not assigned, or when more than half
        of one's still observable cells were not seen during the last cycle.
        """
        timer = belief.timer
        age = timer.age.ravel()
        limit = self.cycle_s * (1 + _SEEN_TOL)
        stale = [f for f in self._tried if age[f] <= limit]  # seen at last: forget
        for f in stale:
            del self._tried[f]
        if not self._required:
            # Before the first cycle nothing is searched yet; later, nothing was required.
            self._unsearched = not self._generated
            self.unsearched_ids = ["start"] if self._unsearched else []
            self._tried_version += bool(stale)
            return
        xs, ys = timer.cx.ravel(), timer.cy.ravel()
        # Only the obstacles near the required cells can cover one (as in `limited_area`).
        every = belief.obstacles.polygons()
        flat = np.concatenate([c for _, c in self._required])
        near = [every[k] for k in geometries_near(every, (xs[flat].min(), ys[flat].min(),
                                                xs[flat].max(), ys[flat].max()), 1e-9)] \
            if every and flat.size else []
        union = self._union(near) if near else None
        rr2 = float(self.params["robot.radius"]) ** 2
        robots = belief.cache.positions(belief.robots.values())
        left: list[str] = []
        tried = sum(len(w) for w in self._tried.values())
        how: dict[str, str] = {}
        for iid, cells in self._required:
            if iid not in self._assigned:
                left.append(iid)
                how[iid] = "unassigned"
                continue
            px, py = xs[cells], ys[cells]
            # Cells now known to lie under something no sensor sees through do not count.
            keep = ~under_object(belief, px, py, self._object_tol)
            if union is not None:
                keep &= ~shapely.intersects_xy(union, px, py)
            # Only a robot within its radius of a cell hides it: those near the cells.
            xy = robots.reshape(-1, 2)
            if len(px):
                r = rr2 ** 0.5 * (1.0 + 1e-9) + 1e-9
                xy = xy[(xy[:, 0] >= px.min() - r) & (xy[:, 0] <= px.max() + r)
                        & (xy[:, 1] >= py.min() - r) & (xy[:, 1] <= py.max() + r)]
            for rx, ry in xy:
                keep &= (px - rx) ** 2 + (py - ry) ** 2 > rr2
            unseen = keep & (age[cells] > limit)
            if 2 * int(unseen.sum()) > int(keep.sum()):
                left.append(iid)
                how[iid] = f"{int(unseen.sum())} of {int(keep.sum())} cells not seen"
                rid, where = self._assigned[iid]
                for f in cells[unseen].tolist():
                    self._tried.setdefault(f, {})[rid] = where
        self._tried_version += bool(stale) or sum(len(w) for w in self._tried.values()) != tried
        self.unsearched_ids = left
        self.unsearched_how = how
        self._unsearched = bool(left)

    def stop_reason(self, belief: Belief, assigned: Sequence[Assigned]) -> str | None:
        """The paper's stop1, "stop to sense remaining unsearched area" (Fig. 13), when the
        previous cycle left a required area unsearched; None lets the object move."""
        self._remember(assigned)
        self.stop_why = ""
        if self._unsearched:
            if self.unsearched_ids == ["start"]:
                self.stop_why = "nothing is searched yet"
            else:
                self.stop_why = _unsearched_why(self.unsearched_ids, self.unsearched_how)
        return STOP_UNSEARCHED if self._unsearched else None

    # --- the numbers of the module docstring ---

    def budget(self) -> dict[str, float]:
        """The search budget of these parameters (`cotransport.planner.shots.search_budget`)."""
        return search_budget(self.params)

    @classmethod
    def warnings(cls, params: Mapping[str, Any], robots: int) -> list[str]:
        """search.T_old too short for the team (`cotransport.planner.shots.search_warning`)."""
        warning = search_warning(params, robots)
        return [warning] if warning else []
