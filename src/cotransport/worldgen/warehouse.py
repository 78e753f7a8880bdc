"""The warehouse family: racks, docks, goals, a fleet over the floor.

    cotransport generate --family warehouse --robots 32 --objects 8 --seed 1 -o w.yaml

The floor, x along the racks (every object at heading 0, its length along x):

    lane 0 | rack block 0 | lane 1 | rack block 1 | ... | rack block m-1 | lane m

A *rack block* holds rows of racks (walls, `RACK_D` deep) with aisles (`AISLE` wide)
between them and along the floor's two long edges; a cross-aisle (`CROSS` wide, placed at
random in the block's middle third) splits every row in two racks. A *lane* (`LANE_W`
wide) runs across the floor between blocks: its right column holds *docks*, where
objects wait, its left column *goals*, where objects from the lane to its left go; the
passage between the columns is free. Dock and goal slots are `SLOT` apart along the lane,
in front of each aisle and of each rack row's end.

The objects take K dock slots drawn at random from every lane but the last; each goes to
a goal slot of the next lane, drawn among the free ones within `GOAL_REACH` slots of its
own (so most turn through a cross-aisle or the lane: a route round the racks). Robots
stand on a jittered 0.5 m lattice over the free floor (aisles, cross-aisles, lanes; not
on a rack, a box or an object's formation), K x 4 of them by default, drawn uniformly.
Boxes (one per object by default) are dropped in the aisles of the rack blocks at any
heading.

The floor grows with the team: about `FLOOR_PER_ROBOT` m^2 a robot (sim1 has 24), as
square as whole blocks and aisles allow, and larger when the objects need more slots.

Solvable per object, with the generator's own check (`cspace`): every object has the same
formation at the same heading, so the formation's C_free (workspace eroded, minus each
rack's Minkowski sum) is built once; each object's route is the shortest path inside the
part of it within a window round its dock and goal (two rack pitches and 3 m beyond
either), or, if the window holds none, in the whole floor. A route inside the window is a
route in the floor, so solvable is proven; the route is the shortest one unless a shorter
one leaves the window, which the layout does not allow (the window spans every aisle
between dock and goal, and the lanes at both ends).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import shapely
import shapely.affinity
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from cotransport.geometry import body_to_world, rect_polygon
from cotransport.scenario_limits import MAX_GRID_CELLS
from cotransport.worldgen.cspace import (
    Route,
    blocked_by,
    component_of,
    disc_polygon,
    formation,
    free_space,
    shortest_route,
)
from cotransport.worldgen.draw import scenario_head, time_limit
from cotransport.worldgen.families import count_text

AISLE = 2.6  # m, between rack rows: the formation (1.4 m deep) and a robot pass each other
RACK_D = 1.0  # m, a rack's depth (a double-sided rack)
RACK_PITCH = AISLE + RACK_D
CROSS = 2.4  # m, a cross-aisle: the formation is 1.2 m long
RACK_BLOCK = 14.4  # m, a rack block's length along x (two racks and the cross-aisle)
LANE_W = 5.2  # m: goal column (1.2 m), a 2 m passage, dock column (1.2 m), 0.4 m margins
MODULE_W = LANE_W + RACK_BLOCK
SLOT = RACK_PITCH / 2  # m between dock (goal) slots: one per aisle, one per rack row's end
COLUMN = 1.0  # m from a lane's edge to a dock's (goal's) centre
GOAL_REACH = 3  # slots: how far (along the lane) a goal may lie from its dock
FLOOR_PER_ROBOT = 20.0  # m^2
LATTICE = 0.5  # m between robot places (a robot is 0.4 m across)
JITTER = 0.04  # m: keeps lattice neighbours 0.42 m apart at least
WINDOW_Y = 2 * RACK_PITCH  # m beyond dock and goal, along the lane, for the route's window
WINDOW_X = 3.0  # m beyond either, across


class Redraw(Exception):
    """This warehouse cannot be completed (no room left): draw it again."""


def layout(robots: int, objects: int) -> tuple[int, int]:
    """(rack blocks m, aisles per block n): about FLOOR_PER_ROBOT m^2 a robot, as square
    as whole blocks and aisles allow, with at least `objects` dock slots."""
    side = math.sqrt(FLOOR_PER_ROBOT * robots)
    n = max(2, round((side + RACK_D) / RACK_PITCH))
    m = max(1, round((side - LANE_W) / MODULE_W))
    while m * (2 * n - 1) < objects:
        w, h = floor_size(m, n)
        if w < h:
            m += 1
        else:
            n += 1
    return m, n


def floor_size(m: int, n: int) -> tuple[float, float]:
    return (round(m * MODULE_W + LANE_W, 3), round(n * AISLE + (n - 1) * RACK_D, 3))


def grid_cells(size: tuple[float, float], cell: float) -> int:
    return math.ceil(size[0] / cell - 1e-9) * math.ceil(size[1] / cell - 1e-9)


def floor_of(robots: int, objects: int, params: dict[str, Any]) -> str | None:
    """Why this team's floor is too large for a scenario (its timer grid), or None."""
    size = floor_size(*layout(robots, objects))
    cells = grid_cells(size, float(params["grid.cell"]))
    if cells <= MAX_GRID_CELLS:
        return None
    return (f"{robots} robots and {objects} objects need a floor of {size[0]:g} x "
            f"{size[1]:g} m: {cells:,} timer-grid cells, more than a scenario allows "
            f"({MAX_GRID_CELLS:,})")


def _r3(v: float) -> float:
    return round(float(v), 3)


class Warehouse:
    """One drawn warehouse: the layout, then objects, boxes, robots, from one Generator."""

    def __init__(self, rng: np.random.Generator, params: dict[str, Any], robots: int,
                 objects: int, boxes: int) -> None:
        self.rng = rng
        self.params = params
        self.n_robots, self.n_objects, self.n_boxes = robots, objects, boxes
        self.m, self.n = layout(robots, objects)
        self.size = floor_size(self.m, self.n)
        self.racks: list[Polygon] = []
        self.rack_items: list[dict[str, Any]] = []
        self.crosses: list[float] = []  # each block's cross-aisle centre (x)
        self.starts: list[tuple[float, float, float]] = []
        self.goals: list[tuple[float, float]] = []
        self.routes: list[Route] = []
        self.boxes: list[tuple[float, float, float]] = []
        self.robots: list[tuple[float, float, float]] = []

    # -- the layout --

    def slot_y(self, k: int) -> float:
        return AISLE / 2 + k * SLOT

    @property
    def slots(self) -> int:
        return 2 * self.n - 1

    def block_x(self, i: int) -> float:
        return i * MODULE_W + LANE_W

    def racks_(self) -> None:
        rack = (RACK_BLOCK - CROSS) / 2
        for i in range(self.m):
            x0 = self.block_x(i)
            # The cross-aisle anywhere in the block's middle third, to the decimetre.
            split = round(float(self.rng.uniform(rack * 2 / 3, rack * 4 / 3)), 1)
            self.crosses.append(x0 + split + CROSS / 2)
            lengths = ((x0, split), (x0 + split + CROSS, RACK_BLOCK - split - CROSS))
            for j in range(self.n - 1):
                y = AISLE + j * RACK_PITCH + RACK_D / 2
                for x, length in lengths:
                    pose = (_r3(x + length / 2), _r3(y), 0.0)
                    size = (_r3(length), RACK_D)
                    self.racks.append(rect_polygon(pose, size))
                    self.rack_items.append({"type": "wall", "pose": list(pose),
                                            "size": list(size)})

    # -- the objects: docks, goals, routes --

    def objects_(self) -> None:
        rng = self.rng
        docks = [(i, k) for i in range(self.m) for k in range(self.slots)]
        chosen = sorted(int(c) for c in rng.choice(len(docks), size=self.n_objects,
                                                   replace=False))
        taken: set[tuple[int, int]] = set()
        for c in chosen:
            i, k = docks[c]
            near = [q for q in range(max(0, k - GOAL_REACH), min(self.slots, k + GOAL_REACH + 1))
                    if (i + 1, q) not in taken]
            if near:
                q = int(near[int(rng.integers(len(near)))])
            else:  # every slot within reach is taken: the nearest free one
                q = min((abs(q - k), q) for q in range(self.slots) if (i + 1, q) not in taken)[1]
            taken.add((i + 1, q))
            self.starts.append((_r3(i * MODULE_W + LANE_W - COLUMN), _r3(self.slot_y(k)), 0.0))
            self.goals.append((_r3((i + 1) * MODULE_W + COLUMN), _r3(self.slot_y(q))))

    def routes_(self) -> None:
        shape = formation(self.params, 0.0)
        blocked = [blocked_by(r, shape) for r in self.racks]
        space = free_space(self.size, self.racks, shape, blocked)
        for start, goal in zip(self.starts, self.goals, strict=True):
            route = self._route(space, start[:2], goal)
            if route is None:
                raise Redraw(f"no route for the object at {start[:2]} to {goal}")
            self.routes.append(route)

    def _route(self, space: BaseGeometry, a: tuple[float, float],
               b: tuple[float, float]) -> Route | None:
        window = shapely.box(min(a[0], b[0]) - WINDOW_X, min(a[1], b[1]) - WINDOW_Y,
                             max(a[0], b[0]) + WINDOW_X, max(a[1], b[1]) + WINDOW_Y)
        for region_of in (lambda: space.intersection(window), lambda: space):
            region = component_of(region_of(), a)
            if region is not None and region.distance(shapely.Point(b)) <= 1e-7:
                return Route(tuple(shortest_route(region, a, b)))
        return None

    # -- boxes, dropped in the aisles of the rack blocks --

    def boxes_(self) -> None:
        rng = self.rng
        size = tuple(float(v) for v in self.params["box.size"])
        tree = shapely.STRtree(self.racks)
        placed: list[Polygon] = []
        w, h = self.size
        for _ in range(self.n_boxes):
            for _try in range(200):
                i = int(rng.integers(self.m))
                a = int(rng.integers(self.n))
                x = rng.uniform(self.block_x(i) + 0.5, self.block_x(i) + RACK_BLOCK - 0.5)
                y = a * RACK_PITCH + AISLE / 2 + rng.normal(0.0, 0.45)
                pose = (_r3(x), _r3(y), _r3(rng.uniform(-math.pi, math.pi)))
                box = rect_polygon(pose, size)
                x0, y0, x1, y1 = box.bounds
                if x0 < 0.01 or y0 < 0.01 or x1 > w - 0.01 or y1 > h - 0.01:
                    continue
                if len(tree.query(box, "dwithin", 0.01)):
                    continue
                if any(box.distance(p) < 0.01 for p in placed):
                    continue
                placed.append(box)
                self.boxes.append(pose)
                break
            else:
                raise Redraw("no room for the boxes in the aisles")
        self.box_polys = placed

    # -- robots, spread over the floor --

    def robots_(self) -> None:
        rng = self.rng
        radius = float(self.params["robot.radius"])
        w, h = self.size
        xs = np.arange(radius + JITTER + 0.01, w - radius - JITTER - 0.01, LATTICE)
        ys = np.arange(radius + JITTER + 0.01, h - radius - JITTER - 0.01, LATTICE)
        gx, gy = np.meshgrid(xs, ys)
        pts = np.column_stack([gx.ravel(), gy.ravel()])
        pts = pts + rng.uniform(-JITTER, JITTER, pts.shape)
        points = shapely.points(pts)
        hulls = [shapely.affinity.translate(formation(self.params, 0.0), x, y)
                 for x, y, _ in self.starts]
        keep = np.ones(len(pts), dtype=bool)
        for things, gap in ((self.racks, radius + 0.02), (hulls, radius + 0.02),
                            (self.box_polys, radius + 0.01)):
            if things:
                near = shapely.STRtree(things).query(points, "dwithin", gap)[0]
                keep[near] = False
        # Every robot must reach every object: one component of a robot disc's C_free.
        space = free_space(self.size, self.racks, disc_polygon((0.0, 0.0), radius))
        grasp = self.params["object.grasp_positions"][0]
        reach = component_of(space, body_to_world(self.starts[0], grasp))
        if reach is None:
            raise Redraw("the robots cannot reach the first object")
        for start in self.starts[1:]:
            if reach.distance(shapely.Point(body_to_world(start, grasp))) > 1e-7:
                raise Redraw("the floor is split: not every object can be reached")
        shapely.prepare(reach)
        keep &= shapely.covers(reach, points)
        free = np.flatnonzero(keep)
        if len(free) < self.n_robots:
            raise Redraw(f"room for {len(free)} robots only")
        pick = np.sort(rng.choice(free, size=self.n_robots, replace=False))
        for k in pick:
            self.robots.append((_r3(pts[k, 0]), _r3(pts[k, 1]),
                                _r3(rng.uniform(-math.pi, math.pi))))

    def draw(self) -> None:
        self.racks_()
        self.objects_()
        self.routes_()
        self.boxes_()
        self.robots_()


def draw_warehouse(seed: int, rng: np.random.Generator, params: dict[str, Any], robots: int,
                   objects: int, boxes: int, noise_params: dict[str, Any], tasks: list[str],
                   draws: int) -> tuple[dict[str, Any], list[Route]]:
    """The scenario mapping of one warehouse, and each object's route."""
    wh = Warehouse(rng, params, robots, objects, boxes)
    wh.draw()
    longest = max(r.length for r in wh.routes)
    ideal = longest / float(params["robot.speed_handling"])
    per_object = math.ceil(len(wh.boxes) / max(1, objects))
    duration = time_limit(ideal, per_object)
    w, h = wh.size
    desc = (f"generated (warehouse, seed {seed}): {w:g} x {h:g} m, "
            f"{count_text(wh.m, 'rack block')} of {count_text(wh.n - 1, 'row')}, "
            f"{count_text(robots, 'robot')}, {count_text(objects, 'object')}, "
            f"{count_text(len(wh.boxes), 'box', 'boxes')}"
            + (", noise and drift" if noise_params else ""))
    data = scenario_head(f"gen-warehouse-{robots}-{seed}", desc, seed, duration, noise_params)
    data.update({
        "world": {"size": [w, h]},
        "objects": [{"pose": list(s), "goal": list(g)}
                    for s, g in zip(wh.starts, wh.goals, strict=True)],
        "robots": [{"id": f"r{k + 1}", "pose": list(p)} for k, p in enumerate(wh.robots)],
        "obstacles": [*wh.rack_items, *({"type": "box", "pose": list(b)} for b in wh.boxes)],
        "tasks": tasks,
        "extra": {"generator": {
            "seed": seed, "family": "warehouse", "draws": draws,
            "layout": {"rack_blocks": wh.m, "aisles": wh.n, "rack_rows": wh.n - 1,
                       "racks": len(wh.racks), "lanes": wh.m + 1,
                       "cross_aisles_x": [_r3(x) for x in wh.crosses]},
            "route_length_m": [_r3(r.length) for r in wh.routes],
            "ideal_time_s": _r3(ideal),
        }},
    })
    return data, wh.routes
