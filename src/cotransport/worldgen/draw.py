"""Drawing one world of a single-object family: workspace, object and goal, walls, robots,
boxes, imperfections; and the first keys every generated scenario starts with.

Everything is drawn from one numpy Generator seeded with the generator's seed, in a fixed
order, so the same seed and arguments give the same file. The imperfections are drawn
last, so `--noise` on or off leaves the layout unchanged. A draw that cannot be completed
raises `_Redraw`, and `worldgen.world` draws the whole world again from the same
Generator.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
import shapely.affinity
from shapely.geometry import LineString, Polygon
from shapely.geometry import Point as SPoint
from shapely.geometry.base import BaseGeometry
from shapely.geometry.polygon import orient

from cotransport.geometry import body_to_world, rect_polygon, rect_ring
from cotransport.params import defaults
from cotransport.planner.tasks import DEFAULT as DEFAULT_TASKS
from cotransport.worldgen import shapes
from cotransport.worldgen.cspace import (
    Route,
    blocked_by,
    component_of,
    disc_polygon,
    formation,
    formation_region,
    free_space,
    shortest_route,
)
from cotransport.worldgen.families import Family, _num, count_text

_GAP = 1e-3  # m: "against" means this close (touching survives millimetre rounding)


class _Redraw(Exception):
    """This draw cannot be completed; draw the whole world again."""


def _r3(v: float) -> float:
    return round(float(v), 3)


def _r1(v: float) -> float:
    return round(float(v), 1)


def _int_in(rng: np.random.Generator, r: tuple[float, float]) -> int:
    return int(rng.integers(int(r[0]), int(r[1]) + 1))


@dataclass
class _Draw:
    rng: np.random.Generator
    params: dict[str, Any]
    family: Family
    ranges: dict[str, tuple[float, float]]
    size: tuple[float, float] = (0.0, 0.0)
    start: tuple[float, float, float] = (0.0, 0.0, 0.0)
    goal: tuple[float, float] = (0.0, 0.0)
    hull: Polygon = field(default_factory=Polygon)  # the formation at the start
    walls: list[Polygon] = field(default_factory=list)
    wall_items: list[dict[str, Any]] = field(default_factory=list)
    wall_kinds: list[str] = field(default_factory=list)
    route: Route | None = None
    robots: list[tuple[float, float, float]] = field(default_factory=list)
    robot_mode: str = ""
    robots_item: Any = None
    boxes: list[tuple[float, float, float]] = field(default_factory=list)
    box_modes: list[str] = field(default_factory=list)

    # -- the workspace, the object and its goal --

    def workspace(self) -> None:
        lo, hi = self.ranges["size"]
        long = _r1(self.rng.uniform(lo, hi)) if hi > lo else float(lo)
        aspect = self.rng.uniform(1.0, 2.0)
        short = _r1(max(min(long, 4.0), long / aspect))
        self.size = (long, short) if self.rng.random() < 0.5 else (short, long)

    def object_and_goal(self) -> None:
        heading = _r3(self.rng.uniform(-math.pi, math.pi))
        shape = formation(self.params, heading)
        x0, y0, x1, y1 = shape.bounds
        w, h = self.size
        m = 0.05  # keep the formation a little off the workspace edge
        xs, ys = (-x0 + m, w - x1 - m), (-y0 + m, h - y1 - m)
        if xs[0] >= xs[1] or ys[0] >= ys[1]:
            raise _Redraw("the formation does not fit the workspace")
        sx, sy = _r3(self.rng.uniform(*xs)), _r3(self.rng.uniform(*ys))
        for _ in range(100):
            gx, gy = _r3(self.rng.uniform(*xs)), _r3(self.rng.uniform(*ys))
            if math.dist((sx, sy), (gx, gy)) >= 2.0:
                break
        else:
            raise _Redraw("no goal 2 m from the start")
        self.start, self.goal = (sx, sy, heading), (gx, gy)
        self.hull = shapely.affinity.translate(shape, sx, sy)

    # -- walls --

    def walls_(self) -> None:
        n = _int_in(self.rng, self.ranges["walls"])
        kinds = list(self.family.wall_shapes)
        weights = np.array([self.family.wall_shapes[k] for k in kinds], dtype=float)
        weights /= weights.sum()
        shape = formation(self.params, self.start[2])
        blocked: list[BaseGeometry] = []  # each wall's C-obstacle, computed once
        for _ in range(n):
            for _try in range(40):
                kind = str(self.rng.choice(kinds, p=weights))
                poly, item = self._wall(kind)
                if poly is None:
                    continue
                more = [*blocked, blocked_by(poly, shape)]
                if formation_region(self.size, (), self.params, self.start, self.goal,
                                    more) is not None:
                    blocked = more
                    self.walls.append(poly)
                    self.wall_items.append(item)
                    self.wall_kinds.append(kind)
                    break
            else:
                raise _Redraw("no more walls fit without cutting the route")
        region = formation_region(self.size, (), self.params, self.start, self.goal, blocked)
        if region is None:
            raise _Redraw("no route in the empty workspace")
        self.route = Route(tuple(shortest_route(region, self.start[:2], self.goal)))

    def _wall(self, kind: str) -> tuple[Polygon | None, dict[str, Any]]:
        rng = self.rng
        w, h = self.size
        r = rng.uniform(0.3, max(0.5, 0.2 * min(w, h)))
        if rng.random() < 0.5:  # in the way: near the beeline from start to goal
            t = rng.uniform(0.2, 0.8)
            cx = self.start[0] + t * (self.goal[0] - self.start[0]) + rng.normal(0, 1.0)
            cy = self.start[1] + t * (self.goal[1] - self.start[1]) + rng.normal(0, 1.0)
        else:
            cx, cy = rng.uniform(0, w), rng.uniform(0, h)
        angle = rng.uniform(-math.pi, math.pi)
        if kind == "rect":
            size = (_r3(rng.uniform(0.2, 3.0 * r)), _r3(rng.uniform(0.15, max(0.2, 1.2 * r))))
            pose = (_r3(cx), _r3(cy), _r3(angle))
            poly = Polygon(rect_ring(pose, size))
            item: dict[str, Any] = {"type": "wall", "pose": list(pose), "size": list(size)}
        else:
            shape = shapes.draw(kind, rng, r)
            shape = shapely.affinity.rotate(shape, angle, origin="centroid", use_radians=True)
            c = shape.centroid
            shape = shapely.affinity.translate(shape, cx - c.x, cy - c.y)
            coords = [[_r3(x), _r3(y)] for x, y in list(shape.exterior.coords)[:-1]]
            if kind in ("convex", "star", "blob") and rng.random() < 0.15:
                k = int(rng.integers(len(coords)))  # a repeated vertex, as people write them
                coords.insert(k, list(coords[k]))
            poly = Polygon(coords)
            item = {"type": "wall", "polygon": coords}
        if not poly.is_valid or poly.area <= 1e-6:
            return None, item
        if poly.intersection(shapely.box(0, 0, w, h)).area <= 1e-6:
            return None, item
        return poly, item

    # -- robots --

    def robots_(self) -> None:
        rng = self.rng
        n = _int_in(rng, self.ranges["robots"])
        grasps = self.params["object.grasp_positions"]
        g = len(grasps)
        radius = float(self.params["robot.radius"])
        mode = str(rng.choice(["beside", "scattered", "both"], p=[0.4, 0.25, 0.35]))
        if mode == "beside":
            chosen = list(range(min(n, g)))
        elif mode == "scattered":
            chosen = []
        else:
            k = int(rng.integers(1, min(n, g) + 1))
            chosen = sorted(int(i) for i in rng.choice(g, size=k, replace=False))
        heading = self.start[2]
        for i in chosen:
            x, y = body_to_world(self.start, grasps[i])
            self.robots.append((round(x, 6), round(y, 6), heading))
        # Robots not at a grasp position: near the formation, or anywhere they can reach it.
        space = free_space(self.size, self.walls, disc_polygon((0.0, 0.0), radius))
        reach = component_of(space, body_to_world(self.start, grasps[0]))
        if reach is None:
            raise _Redraw("the robots cannot reach the object")
        walls = shapely.union_all(self.walls) if self.walls else None
        w, h = self.size
        for _ in range(n - len(chosen)):
            near = mode == "beside" or (mode == "both" and rng.random() < 0.5)
            for _try in range(200):
                if near:
                    ring = self.hull.buffer(rng.uniform(radius + 0.05, 2.5)).exterior
                    p = ring.interpolate(rng.uniform(0, ring.length))
                    x, y = _r3(p.x), _r3(p.y)
                else:
                    x = _r3(rng.uniform(radius, w - radius))
                    y = _r3(rng.uniform(radius, h - radius))
                th = _r3(rng.uniform(-math.pi, math.pi))
                if self._robot_fits(x, y, radius, walls, reach):
                    self.robots.append((x, y, th))
                    break
            else:
                raise _Redraw("no room for the robots")
        self.robot_mode = mode
        if mode == "beside" and n <= g:
            self.robots_item = {"count": n}
        else:
            self.robots_item = [{"id": f"r{k + 1}", "pose": list(p)}
                                for k, p in enumerate(self.robots)]

    def _robot_fits(self, x: float, y: float, radius: float, walls: BaseGeometry | None,
                    reach: BaseGeometry) -> bool:
        w, h = self.size
        m = radius + _GAP
        if not (m <= x <= w - m and m <= y <= h - m):
            return False
        p = SPoint(x, y)
        if self.hull.distance(p) < radius + 0.02:
            return False
        if walls is not None and walls.distance(p) < radius + 0.02:
            return False
        if reach.distance(p) > 1e-7:
            return False
        return all(math.dist((x, y), q[:2]) >= 2 * radius + 0.02 for q in self.robots)

    # -- boxes --

    def boxes_(self) -> None:
        rng = self.rng
        n = _int_in(rng, self.ranges["boxes"])
        modes = ["path", "beside", "cluster", "wall", "random"]
        weights = [0.35, 0.2, 0.2, 0.15, 0.1]
        walls = shapely.union_all(self.walls) if self.walls else None
        line = LineString(self.route.points) if self.route else None
        for _ in range(n):
            for _try in range(80):
                mode = str(rng.choice(modes, p=weights))
                pose = self._box_pose(mode, line)
                if pose is not None and self._box_fits(pose, walls):
                    self.boxes.append(pose)
                    self.box_modes.append(mode)
                    break
            else:
                raise _Redraw("no room for the boxes")

    def _box_pose(self, mode: str, line: LineString | None) -> tuple[float, float, float] | None:
        rng = self.rng
        w, h = self.size
        length, width = (float(v) for v in self.params["box.size"])
        if mode in ("path", "beside") and line is not None:
            s = rng.uniform(0.15, 0.95) * line.length
            p, q = line.interpolate(s), line.interpolate(min(line.length, s + 0.05))
            d = math.atan2(q.y - p.y, q.x - p.x)
            off = rng.normal(0, 0.35) if mode == "path" else (
                rng.choice([-1.0, 1.0]) * rng.uniform(0.9, 2.2))
            x, y = p.x - off * math.sin(d), p.y + off * math.cos(d)
            th = d + rng.normal(0, 0.5) if rng.random() < 0.6 else rng.uniform(-math.pi, math.pi)
        elif mode == "cluster" and self.boxes:
            bx, by, bth = self.boxes[int(rng.integers(len(self.boxes)))]
            if rng.random() < 0.7:  # side by side, aligned, a few millimetres apart
                gap = rng.uniform(_GAP, 0.03)
                side = rng.choice([-1.0, 1.0])
                if rng.random() < 0.5:
                    along, across = side * (length + gap), rng.uniform(-0.5, 0.5) * width
                else:
                    along, across = rng.uniform(-0.5, 0.5) * length, side * (width + gap)
                x, y = body_to_world((bx, by, bth), (along, across))
                th = bth
            else:
                a, d = rng.uniform(0, 2 * math.pi), rng.uniform(0.5, 0.9)
                x, y = bx + d * math.cos(a), by + d * math.sin(a)
                th = rng.uniform(-math.pi, math.pi)
        elif mode == "wall":
            x, y, th = self._against_wall(length, width)
        else:
            x, y, th = rng.uniform(0, w), rng.uniform(0, h), rng.uniform(-math.pi, math.pi)
        th = math.remainder(th, 2 * math.pi)
        return (_r3(x), _r3(y), _r3(th))

    def _against_wall(self, length: float, width: float) -> tuple[float, float, float]:
        """A box lying along an edge of a wall or of the workspace, a hair off it."""
        rng = self.rng
        w, h = self.size
        if self.walls and rng.random() < 0.7:
            wall = self.walls[int(rng.integers(len(self.walls)))]
            ring = np.asarray(orient(wall).exterior.coords)
            outward = 1.0  # counter-clockwise: the outside is on the right
        else:
            ring = np.asarray(shapely.box(0, 0, w, h).exterior.coords)
            outward = -1.0  # the workspace's inside is on the left
        edges = np.diff(ring, axis=0)
        lengths = np.hypot(edges[:, 0], edges[:, 1])
        k = int(rng.choice(len(edges), p=lengths / lengths.sum()))
        t = rng.uniform(0, 1)
        px, py = ring[k] + t * edges[k]
        dx, dy = edges[k] / lengths[k]
        nx, ny = outward * dy, -outward * dx
        th = math.atan2(dy, dx)
        half = width / 2.0
        if rng.random() < 0.3:  # end on
            th, half = th + math.pi / 2.0, length / 2.0
        off = half + rng.uniform(2 * _GAP, 0.01)
        return px + off * nx, py + off * ny, th

    def _box_fits(self, pose: tuple[float, float, float], walls: BaseGeometry | None) -> bool:
        w, h = self.size
        box = rect_polygon(pose, self.params["box.size"])
        x0, y0, x1, y1 = box.bounds
        if x0 < _GAP / 2 or y0 < _GAP / 2 or x1 > w - _GAP / 2 or y1 > h - _GAP / 2:
            return False
        if walls is not None and walls.distance(box) < _GAP / 2:
            return False
        if self.hull.distance(box) < 0.005:
            return False
        radius = float(self.params["robot.radius"])
        if any(box.distance(SPoint(r[:2])) < radius + _GAP for r in self.robots):
            return False
        return all(box.distance(rect_polygon(b, self.params["box.size"])) >= _GAP / 2
                   for b in self.boxes)

    # -- imperfections --

    def noise(self, on: bool | None) -> tuple[dict[str, Any], list[str]]:
        rng = self.rng
        chance = rng.random()
        position = _r3(rng.uniform(0.02, 0.1))
        drift = 0.0 if rng.random() < 0.25 else _r3(rng.uniform(0.005, 0.03))
        if on is None:
            on = chance < self.family.noise
        tasks = list(DEFAULT_TASKS)
        if not on:
            return {}, tasks
        params: dict[str, Any] = {"sensor.position_noise": position}
        if drift > 0:
            # As in the experiment (scenarios/experiment.yaml): dead reckoning corrected by
            # the landmark on the object, and the paper's task (2) that measures it.
            params.update({"odometry.drift": drift, "odometry.landmark_correction": True})
            tasks.append("localize")
        return params, tasks


def time_limit(ideal_s: float, boxes: int) -> int:
    """A generated scenario's duration (s): three times the ideal time, 300 s to start
    and 20 s a box, rounded up to whole 100 s, at least 600 s."""
    return max(600, 100 * math.ceil((3 * ideal_s + 300 + 20 * boxes) / 100))


def scenario_head(name: str, description: str, seed: int, duration: int,
                  params: Mapping[str, Any] | None) -> dict[str, Any]:
    """The first keys of a generated scenario, in the order they are written."""
    data: dict[str, Any] = {"name": name, "description": description, "seed": seed,
                            "duration": duration}
    if params:
        data["params"] = params
    return data


def _draw_once(seed: int, rng: np.random.Generator, fam: Family,
               ranges: dict[str, tuple[float, float]], noise: bool | None,
               draws: int) -> tuple[dict[str, Any], Route]:
    d = _Draw(rng, defaults(), fam, ranges)
    d.workspace()
    d.object_and_goal()
    d.walls_()
    d.robots_()
    d.boxes_()
    params, tasks = d.noise(noise)
    assert d.route is not None
    ideal = d.route.length / float(d.params["robot.speed_handling"])
    # Generous: three times the ideal plus five minutes (searching, displacing, waiting).
    duration = time_limit(ideal, len(d.boxes))
    obstacles = [*d.wall_items,
                 *({"type": "box", "pose": list(b)} for b in d.boxes)]
    kinds = ", ".join(d.wall_kinds)
    desc = (f"generated ({fam.name}, seed {seed}): {_num(d.size[0])} x {_num(d.size[1])} m, "
            f"{count_text(len(d.robots), 'robot')} ({d.robot_mode}), "
            f"{count_text(len(d.boxes), 'box', 'boxes')}, "
            f"{count_text(len(d.walls), 'wall')}" + (f" ({kinds})" if kinds else "")
            + (", noise and drift" if params else ""))
    data = scenario_head(f"gen-{fam.name}-{seed}", desc, seed, duration, params)
    data.update({
        "world": {"size": list(d.size)},
        "object": {"pose": list(d.start), "goal": list(d.goal)},
        "robots": d.robots_item,
        "obstacles": obstacles,
        "tasks": tasks,
        "extra": {"generator": {
            "seed": seed, "family": fam.name, "robots": d.robot_mode,
            "boxes": d.box_modes, "walls": d.wall_kinds, "draws": draws,
            "route": [[_r3(x), _r3(y)] for x, y in d.route.points],
            "route_length_m": _r3(d.route.length), "ideal_time_s": _r3(ideal),
        }},
    })
    return data, d.route
