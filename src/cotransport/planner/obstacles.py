"""The merged obstacle map: what the robots have seen of the obstacles, merged across robots
and cycles, each known obstacle classed removable or not by its size (Sec. V-A: "Robots
estimate whether the observed obstacle is removable or not by its size"; Sec. VI-B: an
area around an already detected object against duplicates), and one object's view of it."""

from __future__ import annotations

import math
import operator
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, cast

import numpy as np
import shapely
import shapely.affinity
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from cotransport.driver import Point, Ring
from cotransport.geometry import (
    geometries_near,
    line_segments,
)


@dataclass
class KnownObstacle:
    """An obstacle in the merged map: its latest measured footprint and how it is classed."""

    id: str
    polygon: Polygon
    removable: bool
    detections: int = 1
    first_seen: float = 0.0
    last_seen: float = 0.0
    robot: str | None = None  # a robot not heard from, standing where it was last seen
    #: Whether its whole outline has been measured. A footprint seen only in part (cut
    #: off by the sensor's field or another body) is of unknown size: never removable.
    complete: bool = True
    #: Where the outline measured so far still runs into unseen space (lines).
    cuts: BaseGeometry | None = None
    _extent: tuple[Polygon, BaseGeometry | None, Polygon] | None = field(
        default=None, repr=False, compare=False)
    _core: tuple[Polygon, Polygon] | None = field(default=None, repr=False, compare=False)

    @property
    def core(self) -> Polygon:
        """The footprint shrunk by 5 cm (`ObstacleMap.clear_unseen`'s test), kept while the
        footprint is the same object."""
        if self._core is None or self._core[0] is not self.polygon:
            self._core = (self.polygon, self.polygon.buffer(-0.05))
        return self._core[1]

    @property
    def extent(self) -> Polygon:
        """What paths must go round: the measured footprint, and for one seen only in
        part also `EXTENT` beyond where its outline was cut off (its size is unknown:
        paths drawn along a sliver of a wall ran into the rest of it)."""
        if self.complete or self.cuts is None or self.cuts.is_empty:
            return self.polygon
        # Kept while the footprint and the cuts are the same objects (held here, so that
        # their identities are not reused).
        kept = self._extent
        if kept is None or kept[0] is not self.polygon or kept[1] is not self.cuts:
            grown = self.polygon.union(self.cuts.buffer(EXTENT, quad_segs=2))
            parts = [g for g in shapely.get_parts(grown) if isinstance(g, Polygon)]
            grown = max(parts, key=lambda g: g.area) if len(parts) > 1 else grown
            kept = self._extent = (self.polygon, self.cuts,
                                   grown if isinstance(grown, Polygon) else self.polygon)
        return kept[2]

    @property
    def centre(self) -> Point:
        c = self.polygon.centroid
        return (float(c.x), float(c.y))


#: A whole outline is a box's only if it fills this much of its minimum rotated rectangle:
#: boxes are rectangles (a scenario's `box` has a pose and a size), and measured outlines
#: of them fill theirs (1.0 in every run of the robustness benchmark, noise included).
RECTANGULAR = 0.9


def fits_box(poly: Polygon, box_size: tuple[float, float], tol: float) -> bool:
    """Whether `poly`'s minimum rotated rectangle fits the box size plus `tol`."""
    # (A polygon for an outline with an area, as the box size's test takes it.)
    rect = cast(Polygon, poly.minimum_rotated_rectangle)
    xs, ys = rect.exterior.coords.xy
    e1 = math.hypot(xs[1] - xs[0], ys[1] - ys[0])
    e2 = math.hypot(xs[2] - xs[1], ys[2] - ys[1])
    lo, hi = sorted((e1, e2))
    blo, bhi = sorted(box_size)
    return hi <= bhi + tol and lo <= blo + tol


def classify_removable(poly: Polygon, box_size: tuple[float, float], tol: float) -> bool:
    """Sec. V-A: "Robots estimate whether the observed obstacle is removable or not by its
    size"; Sec. IV, "robots can detect the attributes of a nearby obstacle (distance to
    obstacles, obstacles' shape) [...] judge whether the detected object is removable or
    not based on the attributes". A whole outline is removable when it fits the box size
    plus `tol` (`fits_box`) and is a rectangle (`RECTANGULAR`): a star, a blob or an L of
    box size is a wall, and pushing it only wastes the pusher's cycles (walled 24: 27
    cycles on a 23-vertex blob). A rectangular wall of box size still passes: nothing
    seen tells it from a box, and the pushes that do not move it reclass it."""
    rect = poly.minimum_rotated_rectangle
    if rect.area <= 0.0 or poly.area < RECTANGULAR * rect.area:
        return False
    return fits_box(poly, box_size, tol)


#: How far (m) an obstacle seen only in part may go on past where its outline was cut
#: off, for the paths round it: a robot's diameter and a half.
EXTENT = 0.3

#: Grid (m) that joined pieces and their cuts are snapped to.
PRECISION = 1e-3


def _snapped(poly: Polygon) -> Polygon:
    """`poly` on the PRECISION grid, one polygon (the largest part if snapping split it)."""
    g = shapely.set_precision(poly, PRECISION)
    parts = [q for q in shapely.get_parts(g) if isinstance(q, Polygon) and not q.is_empty]
    return max(parts, key=lambda q: q.area) if parts else poly


def _join(a: Polygon, b: Polygon, gap: float) -> Polygon:
    """Two measured pieces of one outline as one polygon; pieces that measurement error
    left apart (by at most `gap`) are bridged, and failing that their hull is taken."""
    u = a.union(b)
    if isinstance(u, Polygon):
        return u
    u = u.buffer(gap, join_style="mitre").buffer(-gap, join_style="mitre")
    # (The hull of two pieces with an area is a polygon.)
    return u if isinstance(u, Polygon) and not u.is_empty \
        else cast(Polygon, a.union(b).convex_hull)


def beyond_cut(ob: KnownObstacle, turn: int = 0) -> Point:
    """A point 0.15 m past the middle of a cut of a measured outline, on the side away
    from what was measured: where the rest of the obstacle would be. `turn` picks among
    the cut segments, longest first, so that looks that found nothing go elsewhere."""
    poly = ob.polygon
    # Asked of outlines that were cut off only (with no cut there is no segment to take,
    # and the choice below would divide by zero).
    assert ob.cuts is not None
    segs = sorted(line_segments(ob.cuts), key=lambda ab: -math.dist(*ab))
    a, b = (np.asarray(v, dtype=float) for v in segs[turn % len(segs)])
    mid = (a + b) / 2.0
    d = b - a
    n = np.array([-d[1], d[0]]) / max(float(np.hypot(*d)), 1e-12)
    inside = poly.buffer(1e-6).contains(shapely.Point(*(mid + 0.01 * n)))
    p = mid - 0.15 * n if inside else mid + 0.15 * n
    return (float(p[0]), float(p[1]))


#: Chances an obstacle reclassed unremovable gets again when the object's only route runs
#: through it: bounded, so that nothing is offered for ever.
RESTORES = 3


class _KeptLists:
    """What `ObstacleMap` and `ObstacleView` keep of their known obstacles while nothing
    known changes (their `version`): the polygons, their bounds, the fixed and the
    movable ones. Every robot's path, room and viewpoint and every object's walls and
    displace template read them; each was a pass over every rack."""

    if TYPE_CHECKING:  # a plain attribute of the map, a property of the view
        @property
        def known(self) -> Mapping[str, KnownObstacle]: ...
    unpushable: dict[str, str]
    _polygons: dict[bool | str | None, tuple[Any, Any]]
    maybe_removable: Callable[[KnownObstacle], bool]
    version: Any

    def polygons(self, removable: bool | None = None) -> list[Polygon]:
        """What paths and lines of sight must go round (`KnownObstacle.extent`). Kept
        while no known obstacle has changed: every robot's path and viewpoint asked
        for it, a pass over every rack each in a warehouse."""
        hit = self._polygons.get(removable)
        if hit is None or hit[0] != self.version:
            hit = (self.version, [o.extent for o in self.known.values()
                                  if removable is None or o.removable == removable])
            self._polygons[removable] = hit
        return list(hit[1])

    def fixed(self) -> tuple[list[KnownObstacle], list[Polygon], bool]:
        """The known obstacles that will not be displaced: neither removable nor maybe
        removable (`maybe_removable`), in order, their extents, and whether one stands
        for a robot; kept while no known obstacle and no reclassing (`unpushable`) has
        changed."""
        return self._classed()[:3]

    def movable(self) -> list[KnownObstacle]:
        """The known obstacles that are removable or maybe removable, in order (the
        others: `fixed`), kept as `fixed` is."""
        return list(self._classed()[3])

    def _classed(self) -> tuple[list[KnownObstacle], list[Polygon], bool, list[KnownObstacle]]:
        key = (self.version, tuple(self.unpushable))
        hit = self._polygons.get("classed")
        if hit is None or hit[0] != key:
            fixed: list[KnownObstacle] = []
            movable: list[KnownObstacle] = []
            for o in self.known.values():
                (movable if o.removable or self.maybe_removable(o) else fixed).append(o)
            hit = (key, (fixed, [o.extent for o in fixed],
                         any(o.robot is not None for o in fixed), movable))
            self._polygons["classed"] = hit
        return hit[1]

    def polygon_bounds(self) -> np.ndarray:
        """`shapely.bounds` of `polygons()` ((n, 4), in its order), kept as it is."""
        hit = self._polygons.get("bounds")
        if hit is None or hit[0] != self.version:
            polys = self.polygons()
            hit = (self.version, shapely.bounds(np.asarray(polys, dtype=object))
                   .reshape(-1, 4))
            self._polygons["bounds"] = hit
        return hit[1]


class ObstacleMap(_KeptLists):
    """Merged detections (Sec. VI-B): "we set an area around the already detected object
    and checked the possibility of duplication". A detection that falls in that area
    updates the known obstacle instead of adding one; the event names the merge and the
    offset between the two measurements.

    `known` is read-only: obstacles are added and dropped by the map's methods (`add`,
    `integrate`, ...), which count each change in `version`; the kept lists
    (`polygons`, `fixed`, ...) are rebuilt when it moves. Whoever changes a known
    obstacle in place (a push moves a box's believed footprint) says so: `changed`."""

    def __init__(self, box_size: tuple[float, float], tol: float, merge_radius: float,
                 noise: float = 0.0) -> None:
        self.box_size = box_size
        self.tol = tol
        self.merge_radius = merge_radius
        #: The sensor's position error (std): pieces measured with independent errors
        #: are up to about twice that apart.
        self.noise = noise
        #: A piece within this of a partly seen obstacle may continue it.
        self.gap = 0.05 + 2.0 * noise
        self._known: dict[str, KnownObstacle] = {}
        self.known: Mapping[str, KnownObstacle] = MappingProxyType(self._known)
        #: How many times the known obstacles have changed (`changed`).
        self.version = 0
        self._polygons = {}
        self.moving: set[str] = set()  # ids of obstacles being displaced
        self.settling: set[str] = set()  # displaced, not yet seen where they now stand
        self.moving_gate = 0.0  # how far one of those may be from where it is believed
        #: Removable by size, but found not to be: no push can clear it, or pushes did
        #: not move it. Reclassed unremovable for good, so it is gone round, never
        #: offered again.
        self.unpushable: dict[str, str] = {}
        #: Of those, the ones pushes did not move (pinned, or walls of box size): no
        #: sequence of pushes counts on moving them (`cotransport.planner.rearrange`).
        self.pinned: set[str] = set()
        self.restored: dict[str, int] = {}  # id -> chances given again (<= RESTORES)
        self._next = 1

    def integrate(self, ring: Ring, t: float, robot_id: str,
                  cut: tuple[tuple[Point, Point], ...] = ()) -> str | None:
        """Add or merge one detection; return a readable event when the map changed.

        Two boxes cannot stand closer than their depth, so a detection whose centre is
        within `merge_radius` of a known obstacle's centre is that obstacle. An obstacle
        in `moving` (being displaced) or `settling` (displaced, believed at its planned
        destination, not seen there yet) may be up to `moving_gate` further off.

        A detection with a `cut` measured only part of the footprint (see `_piece`); one
        without measured all of it, and takes in the pieces of it seen before.
        """
        poly = Polygon(ring)
        if not poly.is_valid or poly.area <= 0.0:
            return None
        if cut:
            return self._piece(poly, shapely.multilinestrings([list(seg) for seg in cut]),
                               t, robot_id)
        self.changed()  # a whole outline updates a known obstacle or adds one
        c = poly.centroid
        best = self._nearest(poly)
        partial = [o for o in self.known.values() if not o.complete and o is not best]
        if partial:
            grown = poly.buffer(self.gap, quad_segs=2)
            for ob in partial:
                if ob.polygon.within(grown):  # a piece of what is now seen whole
                    del self._known[ob.id]
                    best = best or ob
        if best is not None:
            if best.id not in self._known:
                self._known[best.id] = best
            offset = best.polygon.centroid.distance(c)
            partly = not best.complete
            best.complete, best.cuts = True, None
            if best.id in self.settling:  # seen again after its push: back to the plain gate
                self.settling.discard(best.id)
                best.detections += 1
                best.last_seen = t
                best.polygon = poly
                return f"{robot_id} found displaced {best.id} at ({c.x:.2f}, {c.y:.2f})"
            best.detections += 1
            best.last_seen = t
            was = best.removable
            best.polygon = poly
            best.removable = (classify_removable(poly, self.box_size, self.tol)
                              and best.id not in self.unpushable)
            kind = "removable" if best.removable else "unremovable"
            if partly:
                return f"{best.id} outline seen whole: {kind}"
            if offset > 0.05 and best.id not in self.moving:
                return (f"{robot_id} detected {best.id} again {offset:.2f} m from its known "
                        f"position: merged duplicate detection")
            if was != best.removable:
                return f"{best.id} reclassed {kind}"
            return None
        oid = self._new_id()
        removable = classify_removable(poly, self.box_size, self.tol)
        self._known[oid] = KnownObstacle(oid, poly, removable, 1, t, t)
        kind = "removable" if removable else "unremovable"
        return f"{robot_id} detected {kind} obstacle {oid} at ({c.x:.2f}, {c.y:.2f})"

    def _new_id(self) -> str:
        """The next detection's id, `ob<n>`, past any taken (a map's obstacle may hold one)."""
        while f"ob{self._next}" in self._known:
            self._next += 1
        oid = f"ob{self._next}"
        self._next += 1
        return oid

    def _nearest(self, poly: Polygon) -> KnownObstacle | None:
        """The wholly seen obstacle a whole detection is of, by the centre gate (see
        `integrate`)."""
        c = poly.centroid
        best, best_d = None, math.inf
        for ob in self.known.values():
            if ob.robot is not None or not ob.complete:  # sensors do not report robots
                continue
            d = ob.polygon.centroid.distance(c)
            moved = ob.id in self.moving or ob.id in self.settling
            gate = self.merge_radius + (self.moving_gate if moved else 0.0)
            # The nearest within its gate: a box being pushed (wide gate) must not take
            # the detection of a box that stands exactly where it was seen.
            if d <= gate and d < best_d:
                best, best_d = ob, d
        return best

    def _piece(self, poly: Polygon, cut: BaseGeometry, t: float, robot_id: str) -> str | None:
        """Merge a piece of a footprint, cut off where the sensor could not see (the rule:
        "an obstacle is removable only when its whole outline has been seen to fit the
        box size; an outline that runs into unseen or occluded space is of unknown size").

        Only unmarked obstacles come in pieces (a box's mark gives its whole footprint).
        A piece inside a wholly seen obstacle confirms it. A piece continues a partly
        seen obstacle when they overlap or when the one's cut meets the other (within
        `gap`): the pieces are joined, and a cut that another piece reaches across is
        closed; the edges of a bridge between pieces were not measured, so they are cut.
        When no cut is left the outline is whole and the obstacle is classed by its size
        (with twice the sensor error more tolerance: the pieces were measured with
        independent errors). Once the part seen no longer fits a box it is known to be
        unremovable, whatever the rest.
        """
        c = poly.centroid
        for ob in self.known.values():
            if ob.complete and ob.robot is None and poly.within(
                    ob.polygon.buffer(self.gap, quad_segs=2)):
                ob.detections += 1
                ob.last_seen = t
                return None
        best = self._continued(poly, cut)
        self.changed()  # the piece continues a known obstacle or is a new one
        if best is None:
            oid = self._new_id()
            self._known[oid] = KnownObstacle(oid, poly, False, 1, t, t, complete=False,
                                             cuts=cut)
            if not self._fits(poly):  # what was seen is already more than a box
                return (f"{robot_id} detected unremovable obstacle {oid} at "
                        f"({c.x:.2f}, {c.y:.2f}), partly seen: larger than a box")
            return (f"{robot_id} detected obstacle {oid} at ({c.x:.2f}, {c.y:.2f}), "
                    f"partly seen: size unknown")
        best.detections += 1
        best.last_seen = t
        joined = _join(best.polygon, poly, self.gap)
        # Where the pieces had to be bridged, the bridge's edges were not measured: cut.
        bridge = joined.boundary.difference(
            shapely.union_all([best.polygon.boundary, poly.boundary]).buffer(1e-6, quad_segs=1))
        cuts = shapely.union_all([g for g in (best.cuts, cut, bridge) if g is not None])
        still = cuts.difference(joined.buffer(-1e-4, quad_segs=1))
        # On a 1 mm grid: pieces measured again and again must not grow the outline's
        # vertex count (and every plan's geometry) without bound.
        joined = _snapped(joined)
        still = shapely.set_precision(still, PRECISION)
        grew = self._fits(best.polygon) and not self._fits(joined)
        best.polygon = joined
        best.cuts = still
        if still.length >= 0.01:
            return f"{best.id} seen larger than a box: unremovable" if grew else None
        best.complete, best.cuts = True, None
        best.removable = self._fits(joined) and best.id not in self.unpushable
        kind = "removable" if best.removable else "unremovable"
        return f"{best.id} outline seen whole: {kind}"

    def _continued(self, poly: Polygon, cut: BaseGeometry) -> KnownObstacle | None:
        """A partly seen obstacle that this piece continues (see `_piece`), if any."""
        best, best_d = None, math.inf
        for ob in self.known.values():
            if ob.robot is not None or ob.complete:
                continue
            d = ob.polygon.distance(poly)
            if d > self.gap:
                continue
            overlap = ob.polygon.intersection(poly).area > 0.2 * min(ob.polygon.area, poly.area)
            meets = (ob.cuts is not None and ob.cuts.distance(poly) <= self.gap) or \
                cut.distance(ob.polygon) <= self.gap
            if (overlap or meets) and d < best_d:
                best, best_d = ob, d
        return best

    def reclass_unremovable(self, oid: str, why: str) -> str:
        """Mark a known obstacle as not removable after all; returns the event."""
        self.unpushable[oid] = why
        ob = self.known.get(oid)
        if ob is not None:
            ob.removable = False
            self.changed()
        return f"{oid} reclassed unremovable: {why}"

    def restore(self, oid: str) -> str | None:
        """Give an obstacle reclassed unremovable another chance (`RESTORES` times at
        most): the only route for the object runs through it. Pushes that failed may do
        once the others round it have moved, from another side (the displace planner
        does not try a failed direction again). Returns the event, or None if not
        allowed."""
        if oid not in self.unpushable or self.restored.get(oid, 0) >= RESTORES:
            return None
        del self.unpushable[oid]
        self.pinned.discard(oid)
        self.restored[oid] = self.restored.get(oid, 0) + 1
        ob = self.known.get(oid)
        if ob is not None:
            ob.removable = ob.complete and classify_removable(ob.polygon, self.box_size,
                                                              self.tol)
            self.changed()
        return f"{oid} offered for displacing again: the object's only route runs through it"

    def clear_unseen(self, visible: BaseGeometry, t: float) -> list[str]:
        """Drop known obstacles that a shot saw through: an obstacle occludes its own
        interior, so a visible region covering much of a known footprint means nothing is
        there any more (a box that was pushed away, or a noisy ghost). Returns events."""
        events: list[str] = []
        if not self.known or visible.is_empty:
            return events
        # Only a footprint within the shot's bounds can be seen through (one vectorised
        # test: a loop over the whole map for every shot was quadratic in a warehouse).
        items = list(self.known.items())
        for k in geometries_near([ob.polygon for _, ob in items], visible.bounds):
            oid, ob = items[k]
            if ob.last_seen >= t or ob.robot is not None:
                continue  # detected in this very integration step; or a robot
            core = ob.core
            if core.is_empty or not visible.intersects(core):
                continue
            if visible.intersection(core).area > 0.3 * core.area:
                self.remove(oid)
                c = ob.centre
                events.append(f"{oid} not seen at ({c[0]:.2f}, {c[1]:.2f}): removed from the map")
        return events

    def clear_occupied(self, bodies: Mapping[str, BaseGeometry]) -> list[str]:
        """Drop boxes believed where a robot or the object stands: two bodies cannot
        overlap, so a box believed at its push's destination (or a noisy ghost) that
        a robot's reported position, or the object, lies deep inside is not there (the
        sensors next to it, pointed elsewhere, might never say so). Returns events."""
        events: list[str] = []
        if not bodies:
            return events
        names, shapes = list(bodies), list(bodies.values())
        tree = shapely.STRtree(shapes)  # every cycle, every robot: near ones only
        for oid, ob in list(self.known.items()):
            if not ob.removable or ob.robot is not None or oid in self.moving:
                continue  # (a box being pushed is believed where it was last seen)
            core = ob.polygon.buffer(-0.05)
            if core.is_empty:
                continue
            for k in sorted(tree.query(core).tolist()):
                who, body = names[k], shapes[k]
                if body.intersection(core).area > 0.5 * min(body.area, core.area):
                    self.remove(oid)
                    self.settling.discard(oid)
                    c = ob.centre
                    events.append(f"{oid} cannot be at ({c[0]:.2f}, {c[1]:.2f}): {who} "
                                  "stands there; removed from the map")
                    break
        return events

    def add_robot(self, robot_id: str, position: Point, radius: float, t: float) -> str:
        """An unremovable obstacle of robot size where an unheard robot was last seen."""
        oid = f"{robot_id}-unheard"
        poly = shapely.Point(position).buffer(radius, quad_segs=4)
        self.add(KnownObstacle(oid, poly, False, 0, t, t, robot=robot_id))
        return oid

    def remove_robot(self, robot_id: str) -> None:
        if f"{robot_id}-unheard" in self._known:
            self.remove(f"{robot_id}-unheard")

    def add(self, ob: KnownObstacle) -> None:
        """Know `ob` (under its id, in place of any known obstacle of that id)."""
        self._known[ob.id] = ob
        self.changed()

    def remove(self, oid: str) -> None:
        """Forget known obstacle `oid`."""
        del self._known[oid]
        self.changed()

    def changed(self) -> None:
        """A known obstacle has changed (in place, or one came or went): the kept lists
        are rebuilt on their next use."""
        self.version += 1

    def _fits(self, poly: Polygon) -> bool:
        """Whether measured pieces fit the box size (their errors were independent)."""
        return fits_box(poly, self.box_size, self.tol + 2.0 * self.noise)

    def maybe_removable(self, ob: KnownObstacle) -> bool:
        """Seen only in part, and what was seen fits the box size: it may be a box, and
        looking at the rest of it (from near) says whether it is."""
        return (not ob.complete and ob.robot is None and ob.id not in self.unpushable
                and self._fits(ob.polygon))




class ObstacleView(_KeptLists):
    """The shared obstacle map as the planners of one object see it: every other
    object's truck (`extra`) is an unremovable known obstacle named `<name>-object`, so
    that routes, pushes, paths, lines of sight and the searched area go round it. Reads
    and writes of everything else go to the shared map; with no other truck (one object)
    the view is the map, its kept lists the map's own."""

    # (Set in `__init__`, past `__setattr__`.)
    _base: ObstacleMap
    extra: dict[str, KnownObstacle]
    _extra_sets: int

    def __init__(self, base: ObstacleMap) -> None:
        object.__setattr__(self, "_base", base)
        object.__setattr__(self, "extra", {})
        object.__setattr__(self, "_extra_sets", 0)
        object.__setattr__(self, "_polygons", {})

    def __getattr__(self, name: str) -> Any:
        return getattr(self._base, name)

    def __setattr__(self, name: str, value: Any) -> None:
        if name == "extra":  # the other objects' trucks: a change of what is known here
            if value or self.extra:  # no truck before or after: nothing known changed
                object.__setattr__(self, "_extra_sets", self._extra_sets + 1)
            object.__setattr__(self, name, value)
        else:
            setattr(self._base, name, value)

    @property
    def version(self) -> tuple[int, int]:
        """The shared map's version and how many times `extra` has been set."""
        return (self._base.version, self._extra_sets)

    @property
    def known(self) -> Mapping[str, KnownObstacle]:
        # The map's own dict unpacked (a read-only proxy unpacks an order slower).
        return {**self._base._known, **self.extra} if self.extra else self._base.known

    # What the planners read most, read through without `__getattr__`'s failed lookup
    # first, and the kept lists shared with the map while the view adds nothing to it.
    moving = property(operator.attrgetter("_base.moving"))
    settling = property(operator.attrgetter("_base.settling"))
    unpushable = property(operator.attrgetter("_base.unpushable"))
    pinned = property(operator.attrgetter("_base.pinned"))

    def polygons(self, removable: bool | None = None) -> list[Polygon]:
        return super().polygons(removable) if self.extra else self._base.polygons(removable)

    def polygon_bounds(self) -> np.ndarray:
        return super().polygon_bounds() if self.extra else self._base.polygon_bounds()

    def _classed(self) -> tuple[list[KnownObstacle], list[Polygon], bool, list[KnownObstacle]]:
        return super()._classed() if self.extra else self._base._classed()
