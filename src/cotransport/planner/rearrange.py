"""A sequence of pushes that clears the way: boxes that block one another's pushes.

Sec. IV-B pushes each box "vertically to the path of the handling object" and adjusts
the removing paths of several boxes "so that the final destinations do not overlap with
each other (Fig. 5)": one push per box, planned box by box. Where boxes stand close
(against each other near the goal, or in a corridor), no push of any one of them is
free: each is in the way of the others' pushes, the planner classes them all
unremovable, and what is known leaves the formation no route (boxes against boxes or
walls). Planned together they may still clear it: one box pushed out of the way of
another's push (even a push that clears nothing by itself), then the other
pushed out of the path, then the first.

`plan_pushes` searches those sequences: best-first over the boxes' places, each step
one push of one box into free space (its sweep and its pusher's, from behind the box
to where the push ends, meet nothing: no chain pushes), until every box stands
`clearance` clear of the area the formation must sweep. Pure geometry: no physics, no
belief; the displace task (`cotransport.planner.tasks.displace`) turns the first push
into a task instance and plans the rest again once it is done.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import cast

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from cotransport.driver import Point
from cotransport.geometry import swept_area

#: Push directions tried for each box (evenly spaced, the first along +x).
DIRECTIONS = 16
#: Short pushes (m) that only make room for another box's push.
MAKE_ROOM = (0.3, 0.6)
#: How far a box's sweep may graze what it touches (m): measured outlines are noisy.
SLIDE = 0.02
#: Gap (m) between the pusher and the box it stands behind.
GAP = 0.03


@dataclass(frozen=True, slots=True)
class Blocked:
    """No route among what is known, but one among the walls alone: `area` is what the
    formation sweeps along that one, `boxes` the boxes a sequence may move (box-sized,
    wholly seen, not pinned), `fixed` what it may not (walls, pinned boxes, the object
    and its holders), and `routable` whether a layout of those boxes leaves the
    formation a route. `moved(to)`: the same, were the formation to stand at `to`
    instead (None if the walls alone leave it no route from there)."""

    area: BaseGeometry
    boxes: tuple[str, ...]
    fixed: BaseGeometry
    routable: Callable[[Mapping[str, Polygon]], bool]
    moved: Callable[[Point], Blocked | None] | None = None


@dataclass(frozen=True, slots=True)
class Push:
    """One step: box `box` pushed along the unit vector `axis` by `length` metres."""

    box: str
    axis: Point
    length: float
    destination: Polygon


def project(poly: BaseGeometry, origin: Point, axis: Point) -> tuple[float, float]:
    """The extent of `poly` along `axis`, measured from `origin`."""
    coords = shapely.get_coordinates(poly)
    vals = (coords[:, 0] - origin[0]) * axis[0] + (coords[:, 1] - origin[1]) * axis[1]
    return float(vals.min()), float(vals.max())


def pusher_start(box: Polygon, axis: Point, radius: float) -> Point:
    """Where the pusher stands to push `box` along `axis`: behind it, touching."""
    c = cast(Point, box.centroid.coords[0])  # (a 2-D point: its x, y)
    lo, _ = project(box, c, axis)
    return (c[0] + axis[0] * (lo - radius - GAP), c[1] + axis[1] * (lo - radius - GAP))


def push_sweep(box: Polygon, axis: Point, length: float, radius: float,
               to: Point | None = None) -> BaseGeometry:
    """What a push sweeps: the box to its destination (`to`, its centre; by default
    `length` along `axis`), and the pusher from behind the box to where the push ends."""
    c = cast(Point, box.centroid.coords[0])  # (a 2-D point: its x, y)
    behind = pusher_start(box, axis, radius)
    end = (behind[0] + axis[0] * length, behind[1] + axis[1] * length)
    pusher = shapely.LineString([behind, end]).buffer(radius, quad_segs=4)
    dest = to if to is not None else (c[0] + axis[0] * length, c[1] + axis[1] * length)
    return shapely.union_all([swept_area(box, c, dest), pusher])


def _clear_length(box: Polygon, axis: Point, grown: BaseGeometry, longest: float
                  ) -> float | None:
    """The shortest push along `axis` (to 5 cm, at most `longest`) after which `box`
    no longer meets `grown` (the area grown by the clearance, prepared); None if there
    is none."""
    steps = 0.05 * np.arange(1, round(longest / 0.05) + 1)
    xy = shapely.get_coordinates(box)
    moved = xy[None, :, :] + steps[:, None, None] * np.asarray(axis)[None, None, :]
    free = ~shapely.intersects(grown, shapely.polygons(moved))
    return float(steps[int(np.argmax(free))]) if free.any() else None


def _free_pushes(box: Polygon, pushes: list[tuple[Point, float]],
                 solids: BaseGeometry | list[BaseGeometry], inner: Polygon, radius: float,
                 core: Polygon | None = None) -> list[Polygon | None]:
    """For each push (axis, length) of `box`, its destination if the push goes into
    free space, else None: the box's sweep, the pusher's start and its sweep meet none
    of `solids` (prepare the big ones, for speed) and stay inside the rectangle
    `inner`. The box may slide along what it touches: its sweep is that of `core`, the
    box shrunk by `SLIDE` (computed here if not given). Vectorized over the pushes: the
    search tries thousands."""
    if not pushes:
        return []
    if core is None:
        core = box.buffer(-SLIDE, join_style="mitre")
    axes = np.array([a for a, _ in pushes])  # (k, 2)
    shift = axes * np.array([d for _, d in pushes])[:, None]
    xy = shapely.get_coordinates(box)
    x0, y0, x1, y1 = inner.bounds
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    inside = ((lo + shift >= (x0, y0)) & (hi + shift <= (x1, y1))).all(axis=1)
    # Behind the box along each axis, touching (`pusher_start`, for all at once).
    c = np.asarray(box.centroid.coords[0])
    back = ((xy - c) @ axes.T).min(axis=0) - radius - GAP  # (k,)
    behind = c + axes * back[:, None]
    end = behind + shift
    r = radius - SLIDE  # the pusher's disc may graze the workspace's edge
    for p in (behind, end):
        inside &= ((p - r >= (x0, y0)) & (p + r <= (x1, y1))).all(axis=1)
    out: list[Polygon | None] = [None] * len(pushes)
    idx = np.flatnonzero(inside)
    if idx.size == 0:
        return out
    cxy = shapely.get_coordinates(core)
    both = np.concatenate([np.broadcast_to(cxy, (idx.size, *cxy.shape)),
                           cxy[None, :, :] + shift[idx, None, :]], axis=1)
    sweeps = shapely.convex_hull(shapely.multipoints(both))
    lines = shapely.linestrings(np.stack([behind[idx], end[idx]], axis=1))
    free = np.ones(idx.size, dtype=bool)
    for solid in (solids if isinstance(solids, list) else [solids]):
        free &= ~shapely.intersects(solid, sweeps) & ~shapely.dwithin(solid, lines, radius)
    for k in idx[free]:
        out[int(k)] = shapely.polygons(xy + shift[k])
    return out


def _solids(boxes: Mapping[str, Polygon], fixed: BaseGeometry, bid: str
            ) -> list[BaseGeometry]:
    """What a push of box `bid` must not meet: `fixed` and the other boxes. Believed
    outlines of boxes that stand against each other may overlap (the outlines are
    measured): what another box overlaps where this one stands is not in the way of
    moving this one off it."""
    poly = boxes[bid]
    return [fixed, *[p.difference(poly) if p.intersects(poly) else p
                     for o, p in boxes.items() if o != bid]]


def plan_pushes(boxes: Mapping[str, Polygon], fixed: BaseGeometry, workspace: Polygon,
                area: BaseGeometry, clearance: float, radius: float,
                routable: Callable[[Mapping[str, Polygon]], bool] | None = None,
                longest: float = 4.0, reach: float = 1.5, max_pushes: int = 4,
                max_states: int = 30) -> list[Push] | None:
    """The fewest pushes (then the shortest) found that leave every box of `boxes`
    `clearance` clear of `area`, or a layout that `routable` accepts (a route round the
    boxes that stay); None if none is found within `max_pushes` pushes and `max_states`
    expanded states (a bound on work, not on time: the same search everywhere). An
    empty list: nothing is in the way.

    `workspace`: the world's rectangle. `fixed`: what no push may meet (walls, the
    object and its holders). Boxes more than
    `reach` from `area` are not moved (they are solid all the same). Each box may be
    pushed along `DIRECTIONS` directions: by `MAKE_ROOM` lengths, or as far as clears
    `area` (at most `longest`). Best-first on pushes made plus the boxes still in the
    way; ties broken by the order of `boxes` and of the directions (deterministic)."""
    inner = workspace.buffer(-1e-3)
    shapely.prepare(inner)
    ids = sorted(boxes)
    axes = [(math.cos(2 * math.pi * k / DIRECTIONS), math.sin(2 * math.pi * k / DIRECTIONS))
            for k in range(DIRECTIONS)]
    grown = area.buffer(clearance, quad_segs=4)
    near = area.buffer(reach, quad_segs=2)
    for g in (fixed, grown, near):
        shapely.prepare(g)
    # Per box place (a box that has not moved has the same pushes).
    lengths: dict[bytes, list[tuple[Point, list[float], float | None]]] = {}
    cores: dict[bytes, Polygon] = {}

    def options(poly: Polygon) -> list[tuple[Point, list[float], float | None]]:
        """Per direction: the lengths to try, and the one that clears the area (if any)."""
        k = shapely.to_wkb(poly)
        if k not in lengths:
            out = []
            for axis in axes:
                need = (_clear_length(poly, axis, grown, longest)
                        if grown.intersects(poly) else None)
                clear = None if need is None else round(need + 0.05, 2)
                ls = sorted({*MAKE_ROOM, *([clear] if clear is not None else [])})
                out.append((axis, ls, clear))
            lengths[k] = out
        return lengths[k]

    # What each box's clearing pushes sweep, were the other boxes gone (against the
    # walls alone: the same wherever the others stand).
    wanted_at: dict[bytes, list[BaseGeometry]] = {}

    def wanted(poly: Polygon) -> list[BaseGeometry]:
        k = shapely.to_wkb(poly)
        if k not in wanted_at:
            out = []
            clearing = [(axis, clear) for axis, _, clear in options(poly) if clear is not None]
            for (axis, clear), dest in zip(
                    clearing, _free_pushes(poly, clearing, fixed, inner, radius), strict=True):
                if dest is not None:
                    sweep = push_sweep(poly, axis, clear, radius)
                    shapely.prepare(sweep)
                    out.append(sweep)
            wanted_at[k] = out
        return wanted_at[k]

    def h(state: Mapping[str, Polygon]) -> int:
        return sum(bool(grown.intersects(p)) for p in state.values())

    def key(state: Mapping[str, Polygon]) -> tuple[tuple[int, int], ...]:
        return tuple((round(state[i].centroid.x / 0.05), round(state[i].centroid.y / 0.05))
                     for i in ids)

    start = dict(boxes)
    if h(start) == 0:
        return []
    counter = 0
    frontier: list[tuple[float, int, dict[str, Polygon], list[Push]]] = [
        (float(h(start)), counter, start, [])]
    seen = {key(start)}
    expanded = 0
    while frontier and expanded < max_states:
        _, _, state, steps = heapq.heappop(frontier)
        expanded += 1
        if steps and routable is not None and routable(state):
            return steps
        if len(steps) >= max_pushes:
            continue
        now = h(state)
        # Pushes that clear nothing are tried only to make room: a box standing where
        # another's clearing push would sweep, pushed to where it is in the way of fewer.
        sweeps = [(o, w) for o in ids if grown.intersects(state[o])
                  for w in wanted(state[o])]
        for bid in ids:
            poly = state[bid]
            if not near.intersects(poly):
                continue  # far off the path: no help, and a push too many to try
            was = bool(grown.intersects(poly))
            theirs = [w for o, w in sweeps if o != bid]
            blocking = sum(bool(w.intersects(poly)) for w in theirs)
            solids = _solids(state, fixed, bid)
            wkb = shapely.to_wkb(poly)
            if wkb not in cores:
                cores[wkb] = poly.buffer(-SLIDE, join_style="mitre")
            tries = [(axis, length) for axis, ls, _ in options(poly) for length in ls]
            for (axis, length), dest in zip(
                    tries, _free_pushes(poly, tries, solids, inner, radius, cores[wkb]),
                    strict=True):
                if dest is None:
                    continue
                left = now - was + bool(grown.intersects(dest))
                if left >= now and (not blocking or sum(
                        bool(w.intersects(dest)) for w in theirs) >= blocking):
                    continue
                nxt = {**state, bid: dest}
                k = key(nxt)
                if k in seen:
                    continue
                seen.add(k)
                plan = [*steps, Push(bid, axis, length, dest)]
                # Done: nothing left in the way; or fewer in the way, and a route
                # round the rest (tried only then: a route costs more than a push).
                if left == 0 or (left < now and routable is not None and routable(nxt)):
                    return plan
                cost = len(plan) + left + 0.01 * sum(p.length for p in plan)
                counter += 1
                heapq.heappush(frontier, (cost, counter, nxt, plan))
    return None
