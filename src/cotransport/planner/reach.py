"""Whether what is known proves that the handling object can never reach its goal.

Sec. IV-C's motion planner moves the object only along routes of the formation (the
object with robots at its grasp positions, translating without turning) among the known
unremovable obstacles (`cotransport.planner.route`). When no such route exists the object
waits (`stop_no_route`) for what the robots find next: a box pushed away, a wall seen to
end. But some worlds leave nothing to wait for: the formation cannot stand at the goal
(its footprint overlaps a wall at every pose within the goal tolerance), or walls shut
the goal off from where the object stands. This module tells those apart, as a proof:

- Only walls count: known obstacles that are neither removable nor of box size (a box,
  or a wall of box size, can be pushed or may turn out to be a box), that stand for no
  robot and no other object (both move), and, of one seen only in part, what was
  measured (`KnownObstacle.polygon`, not the extent guessed beyond its cuts).
- Unknown space is free. An obstacle not yet seen can only take free plane away.
- The formation is shrunk by a margin (`proof_margin`) before its configuration space is
  built: a known wall measured up to that much too close (sensor noise, the observer's
  dead-reckoning error, pieces of an outline bridged), or the formation turned a few
  degrees off its heading, still leaves the proof sound. A formation that misses the
  goal by less than the margin is not proven unable: it waits as before.

Then no route for the shrunk formation among the walls (`FormationPlanner.unreachable`:
no part of its free plane comes near both the start and the goal) is no route for the
true formation among the true obstacles, whatever is found later.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon

from cotransport.driver import Point
from cotransport.planner.obstacles import KnownObstacle, fits_box
from cotransport.planner.route import FormationPlanner
from cotransport.routing import free_plane

#: The least margin (m) by which the formation must miss: what the routing's own
#: simplifications and the physics' contact slop may hide.
BASE_MARGIN = 0.05
#: How many standard deviations of the sensor's position error a known wall may be off.
NOISE_SIGMAS = 4.0
#: How far (deg) the object may turn off its heading (the holders' compliance, the
#: heading controller's dead band and lag: `handle.HEADING_DEAD_BAND_DEG` is 2).
HEADING_SLACK_DEG = 5.0
#: Consecutive cycles the proof must hold before the run is called unreachable: a wall
#: measured once with an outlier error is measured again before anything is concluded.
CONFIRM_CYCLES = 3


def proof_margin(params: Mapping[str, object], reach: float, gap: float) -> float:
    """How far (m) inwards the formation is shrunk for the proof.

    `reach`: the formation's largest distance from its reference point (a turn of
    `HEADING_SLACK_DEG` moves its outline by at most reach x sin of it). `gap`: how far
    the obstacle map bridges pieces of one outline (`ObstacleMap.gap`), counted when
    the sensor measures outlines in pieces (`sensor.partial_outlines`). The sensor's
    error (`sensor.position_noise`, `NOISE_SIGMAS` of it) and, with dead reckoning that
    drifts, the largest landmark correction (`odometry.max_correction`: a robot's
    estimate, and what it measures from there, may be that far off)."""
    noise = float(params.get("sensor.position_noise", 0.0))  # type: ignore[arg-type]
    margin = BASE_MARGIN + NOISE_SIGMAS * noise
    margin += reach * math.sin(math.radians(HEADING_SLACK_DEG))
    if float(params.get("odometry.drift", 0.0)) > 0.0:  # type: ignore[arg-type]
        margin += float(params.get("odometry.max_correction", 0.3))  # type: ignore[arg-type]
    if params.get("sensor.partial_outlines"):
        margin += 2.0 * gap
    return margin


def proof_walls(known: Sequence[KnownObstacle], box_size: tuple[float, float], tol: float,
                noise: float, exclude: set[str] | frozenset[str] = frozenset()
                ) -> list[KnownObstacle]:
    """The known obstacles the proof may count on: not removable, not of box size (with
    the tolerance `ObstacleMap._fits` gives pieces), no robot, not in `exclude` (other
    objects' trucks)."""
    out = []
    for ob in known:
        if ob.removable or ob.robot is not None or ob.id in exclude:
            continue
        if fits_box(ob.polygon, box_size, tol + 2.0 * noise):
            continue  # a box, or what may be one: a push could clear it
        out.append(ob)
    return out


@dataclass(frozen=True, slots=True)
class Unreachable:
    """A proof that the object cannot reach its goal: `kind` "goal" (the formation cannot
    stand anywhere within the goal tolerance) or "route" (it could, but walls shut that
    place off from where the object is); the planner's ids of the walls that do it
    (`walls`), with their outlines (`outlines`, for whoever knows the world to name them),
    whether the workspace's border takes part (`border`), and the margin the formation
    missed by at least (m)."""

    kind: str
    goal: Point
    walls: tuple[str, ...]
    outlines: tuple[Polygon, ...]
    border: bool
    margin: float

    def text(self, names: Mapping[str, str] | None = None) -> str:
        """Readable: what makes the goal unreachable. `names`: a planner id -> a name
        to add to it (the scenario's id)."""
        names = names or {}
        what = [f"{w} ({names[w]})" if w in names else w for w in self.walls]
        if self.border:
            what.append("the workspace's border")
        by = ", ".join(what) or "nothing known"
        gx, gy = self.goal
        if self.kind == "goal":
            return (f"the formation cannot stand at the goal ({gx:.2f}, {gy:.2f}): at every "
                    f"pose within the goal tolerance its footprint overlaps {by} (by more "
                    f"than {self.margin:.2f} m)")
        return (f"no route to the goal ({gx:.2f}, {gy:.2f}) even through unknown space: "
                f"{by} shut it off from the object (with {self.margin:.2f} m to spare)")


def standing_blockers(router: FormationPlanner, goal: Point, tolerance: float,
                      outlines: Sequence[Polygon], verts: np.ndarray
                      ) -> tuple[list[int], bool] | None:
    """Whether the footprint `verts` (relative to its reference point) can stand at no
    point within `tolerance` of `goal` among `outlines`: then the outlines whose
    forbidden regions cover part of the goal region, and whether the workspace's border
    does; None when it can stand somewhere there."""
    x0, y0, x1, y1 = router.allowed_box(verts)
    box = shapely.box(x0, y0, x1, y1) if x0 <= x1 and y0 <= y1 else Polygon()
    disc = shapely.Point(goal).buffer(tolerance + 1e-6, quad_segs=16)
    if not box.is_empty and not free_plane(box, router.forbidden(outlines, verts)
                                           ).intersection(disc).is_empty:
        return None
    hit = [k for k, p in enumerate(outlines) if router.forbidden([p], verts).intersects(disc)]
    return hit, not box.covers(disc)


def prove_unreachable(router: FormationPlanner, start: Point, goal: Point,
                      tolerance: float, walls: Sequence[KnownObstacle], footprint: Polygon,
                      margin: float) -> Unreachable | None:
    """The proof (module docstring), or None when what is known leaves a way.

    `footprint`: the formation where it stands (reference point `start`); shrunk by
    `margin`. The goal region is the disc of `tolerance` round `goal` (`reached`)."""
    shrunk = footprint.convex_hull.buffer(-margin, join_style="mitre")
    if shrunk.is_empty or not isinstance(shrunk, Polygon):
        return None  # nothing left to prove with
    verts = np.asarray(shrunk.exterior.coords[:-1], dtype=float) - np.asarray(start, float)
    outlines = [ob.polygon for ob in walls]
    if not router.unreachable(start, goal, outlines, verts, goal_slack=tolerance):
        return None
    standing = standing_blockers(router, goal, tolerance, outlines, verts)
    if standing is not None:
        # The goal region is forbidden all over: the walls whose forbidden regions
        # cover part of it, and the border if the allowed box leaves part of it out.
        (hit, border), kind = standing, "goal"
    else:
        # Free plane near the goal, none of it joined to the start: the walls that
        # bound those parts of the free plane.
        x0, y0, x1, y1 = router.allowed_box(verts)
        box = shapely.box(x0, y0, x1, y1)
        free = free_plane(box, router.forbidden(outlines, verts))
        parts = [p for p in shapely.get_parts(free) if p.distance(shapely.Point(goal))
                 <= tolerance + 1e-6]
        rim = shapely.union_all([p.boundary for p in parts])
        hit = [k for k, p in enumerate(outlines)
               if router.forbidden([p], verts).distance(rim) < 1e-3]
        border = not box.buffer(-1e-3).covers(rim)
        kind = "route"
    return Unreachable(kind, (float(goal[0]), float(goal[1])),
                       tuple(walls[k].id for k in hit), tuple(outlines[k] for k in hit),
                       border, margin)
