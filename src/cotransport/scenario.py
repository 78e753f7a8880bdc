"""Scenario files: YAML in, a validated `cotransport.spec.Scenario` out.

The schema (pydantic models with unknown keys refused) checks structure, types and units;
then the geometry is checked (everything inside the walled workspace, nothing overlapping,
the goal reachable by the object's footprint). Every problem becomes one `ScenarioError`
or `ParamError` line, `<file>: <key path>: <message>`, never a traceback. The file is read
by `scenario_yaml`, checked by the models of `scenario_schema` within the bounds of
`scenario_limits`; this module checks the geometry and builds the `Scenario`, with spare
robots placed by `placement`.

```yaml
name: sim1
seed: 1                       # optional, default 0
duration: 600                 # s, optional
params: {T_old: 12.0}         # overrides of configs/paper.yaml (bare names when unambiguous)
world: {size: [12.0, 8.0]}    # m, rectangle from (0, 0)
object: {pose: [2.0, 4.0, 0.0], goal: [10.0, 4.0]}
robots: {count: 4}            # at the grasp positions; or [{id: r1, pose: [x, y, th]}, ...]
obstacles:
  - {type: box, pose: [6.5, 4.2, 0.0]}                   # movable, size defaults to box.size
  - {type: wall, size: [1.0, 2.0], pose: [6.0, 5.0, 0.0]}
  - {type: wall, polygon: [[7, 1], [8, 1], [7.5, 2]]}
tasks: [search, displace, handle]
faults:                       # optional; see cotransport.faults and docs/decisions.md
  - {kind: breakdown, robot: r3, at: 60}        # stops for good at 60 s, lets go, silent
  - {kind: silent, robot: r2, from: 30, to: 60} # reports and commands lost in [30, 60) s
  - {kind: message_loss, p: 0.2}                # each report, each command lost w.p. 0.2
  - {kind: sensor_miss, p: 0.5, robot: r1}      # each shot lost w.p. 0.5 (robot: optional)
assigner: paper               # or {name: random, p_optional: 0.5}; cotransport.planner.assigners
extra: {}                     # free-form, carried into Scenario.extra
```

`robots: {count: n}` puts the first robots at the grasp positions (object.grasp_positions,
in their listed order), headed like the object. Robots beyond the grasp positions are
spare: they are placed deterministically on rings around the formation (the truck plus a
robot at every grasp position), the first ring one robot radius plus 0.1 m off it, each
next ring one robot diameter plus 0.1 m further, robots 0.1 m apart along a ring, keeping
clear of the workspace edge, the walls and the boxes. When they do not all fit, the error
names robots.count.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from types import MappingProxyType
from typing import Any

import shapely
from pydantic_core import PydanticCustomError
from shapely.geometry import Point as SPoint
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from cotransport import shipped
from cotransport.geometry import body_to_world, rect_polygon, rect_ring
from cotransport.params import (
    COMMAND_LINE,
    check_overrides,
    defaults,
    suggest,
)
from cotransport.placement import SPARE_GAP as SPARE_GAP
from cotransport.placement import spare_positions as spare_positions
from cotransport.planner import tasks as _tasks
from cotransport.scenario_limits import (
    _EPS,
    MAX_CYCLES,
    MAX_EXTRA_BYTES,
    MAX_GRID_CELLS,
    MAX_OBJECTS,
    MAX_OBSTACLES,
    MAX_PHYSICS_STEPS,
    MAX_ROBOTS,
    _fail,
    _fmt,
    _key_path,
    _short,
)

# The limits are public here as before (re-exported).
from cotransport.scenario_limits import MAX_FILE_BYTES as MAX_FILE_BYTES
from cotransport.scenario_limits import MAX_NAME_CHARS as MAX_NAME_CHARS
from cotransport.scenario_limits import MAX_SEED as MAX_SEED
from cotransport.scenario_limits import MAX_TEXT_CHARS as MAX_TEXT_CHARS
from cotransport.scenario_limits import MAX_VERTICES as MAX_VERTICES
from cotransport.scenario_limits import MAX_WORLD_M as MAX_WORLD_M
from cotransport.scenario_limits import MAX_YAML_CHARS as MAX_YAML_CHARS
from cotransport.scenario_limits import MAX_YAML_DEPTH as MAX_YAML_DEPTH
from cotransport.scenario_limits import MAX_YAML_NODES as MAX_YAML_NODES
from cotransport.scenario_schema import (
    _FAULT_KINDS,
    _OBSTACLE_TYPES,
    _assigner,
    _Box,
    _Breakdown,
    _Loss,
    _Robot,
    _RobotCount,
    _ScenarioFile,
    _seed,
    _Silent,
    _validate,
)
from cotransport.scenario_yaml import _read
from cotransport.spec import FaultSpec, ObjectSpec, ObstacleSpec, RobotSpec, Scenario

#: The tasks a scenario may name when the caller gives no list (the paper's three).
DEFAULT_TASKS = _tasks.DEFAULT


# --- building the scenario ----------------------------------------------------------


def _assign_ids(given: list[str | None], prefixes: list[str]) -> list[str]:
    """Fill missing ids with `<prefix>1, 2, ...`, skipping ids given explicitly."""
    taken = {g for g in given if g is not None}
    counters: dict[str, int] = {}
    out = []
    for g, prefix in zip(given, prefixes, strict=True):
        if g is None:
            n = counters.get(prefix, 0) + 1
            while f"{prefix}{n}" in taken:
                n += 1
            counters[prefix] = n
            g = f"{prefix}{n}"
            taken.add(g)
        out.append(g)
    return out


def _check_unique(ids: list[str | None], file: str, where: list[str]) -> None:
    first: dict[str, str] = {}
    for ident, loc in zip(ids, where, strict=True):
        if ident is None:
            continue
        if ident in first:
            _fail(file, f"{loc}.id", f"duplicate id {ident!r} (also {first[ident]})")
        first[ident] = loc


# The cheap predicates first: an overlay of a polygon with thousands of vertices takes
# seconds, `intersects` and `covers` a few milliseconds.


def _overlaps(a: BaseGeometry, b: BaseGeometry) -> bool:
    # Interiors meet (a predicate, no overlay), then the overlap is more than rounding.
    return bool(shapely.relate_pattern(a, b, "T********")) and a.intersection(b).area > _EPS


def _inside(shape: BaseGeometry, world: Polygon) -> bool:
    return bool(world.covers(shape)) or shape.difference(world).area <= _EPS


def _outside(shape: BaseGeometry, world: Polygon) -> bool:
    if world.covers(shape):
        return False
    return not world.intersects(shape) or shape.intersection(world).area <= _EPS


def _obstacles(raw: Any, params: Mapping[str, Any], file: str) -> list[tuple[str, ObstacleSpec]]:
    """(key path, spec) per obstacle, ids assigned, polygons resolved."""
    if not isinstance(raw, list):
        _fail(file, "obstacles", f"must be a list of obstacles, got {_short(raw)}")
    if len(raw) > MAX_OBSTACLES:
        _fail(file, "obstacles", f"at most {MAX_OBSTACLES:,} obstacles (got {len(raw):,})")
    parsed: list[tuple[str, Any]] = []
    for i, item in enumerate(raw):
        loc = ("obstacles", i)
        if not isinstance(item, Mapping):
            _fail(file, loc, f"must be a mapping with a type (box or wall), got {_short(item)}")
        kind = item.get("type")
        if kind is None:
            _fail(file, (*loc, "type"), "required key is missing (box or wall)")
        if not isinstance(kind, str):  # a list or a mapping is not even hashable
            _fail(file, (*loc, "type"), f"must be box or wall, got {_short(kind)}")
        if kind not in _OBSTACLE_TYPES:
            hint = suggest(kind, _OBSTACLE_TYPES)
            tail = f"did you mean {hint[0]}?" if hint else "expected box or wall"
            _fail(file, (*loc, "type"), f"unknown obstacle type {kind!r}; {tail}")
        parsed.append((_key_path(loc), _validate(_OBSTACLE_TYPES[kind], item, file, loc)))
    where = [w for w, _ in parsed]
    given = [m.id for _, m in parsed]
    _check_unique(given, file, where)
    ids = _assign_ids(given, [m.type for _, m in parsed])
    out = []
    for (w, m), ident in zip(parsed, ids, strict=True):
        if isinstance(m, _Box):
            size = m.size or (float(params["box.size"][0]), float(params["box.size"][1]))
            spec = ObstacleSpec(ident, "box", rect_ring(m.pose, size), m.pose, size)
        elif m.polygon is not None:
            spec = ObstacleSpec(ident, "wall", m.polygon)
        else:
            spec = ObstacleSpec(ident, "wall", rect_ring(m.pose, m.size), m.pose, m.size)
        out.append((w, spec))
    return out


class _Placed:
    """The obstacles as placed, with a spatial index: checking thousands of robots and
    boxes against each other stays near-linear, not quadratic."""

    def __init__(self, obstacles: Sequence[tuple[str, ObstacleSpec, Polygon]]) -> None:
        self.items = list(obstacles)
        self.tree = shapely.STRtree([poly for _, _, poly in self.items])

    def candidates(self, shape: BaseGeometry) -> list[int]:
        return sorted(int(k) for k in self.tree.query(shape))  # in file order


def _faults(raw: Any, robot_ids: Sequence[str], file: str) -> tuple[FaultSpec, ...]:
    """The `faults:` list, each robot named checked against the scenario's robots."""
    if not isinstance(raw, list):
        _fail(file, "faults", f"must be a list of faults, got {_short(raw)}")
    if len(raw) > MAX_OBSTACLES:
        _fail(file, "faults", f"at most {MAX_OBSTACLES:,} faults (got {len(raw):,})")
    out: list[FaultSpec] = []
    broken: dict[str, str] = {}
    kinds = ", ".join(_FAULT_KINDS)
    for i, item in enumerate(raw):
        loc = ("faults", i)
        if not isinstance(item, Mapping):
            _fail(file, loc, f"must be a mapping with a kind ({kinds}), got {_short(item)}")
        kind = item.get("kind")
        if kind is None:
            _fail(file, (*loc, "kind"), f"required key is missing ({kinds})")
        if not isinstance(kind, str):  # a list or a mapping is not even hashable
            _fail(file, (*loc, "kind"), f"must be one of {kinds}, got {_short(kind)}")
        if kind not in _FAULT_KINDS:
            hint = suggest(kind, _FAULT_KINDS)
            tail = f"did you mean {hint[0]}?" if hint else f"expected {kinds}"
            _fail(file, (*loc, "kind"), f"unknown fault kind {kind!r}; {tail}")
        m = _validate(_FAULT_KINDS[kind], item, file, loc)
        robot = getattr(m, "robot", None)
        if robot is not None and robot not in robot_ids:
            _fail(file, (*loc, "robot"), f"no robot {robot!r} (robots: {', '.join(robot_ids)})")
        if isinstance(m, _Breakdown):
            if robot in broken:
                _fail(file, (*loc, "robot"), f"robot {robot!r} already breaks down "
                      f"({broken[robot]})")
            broken[m.robot] = _key_path(loc)
            out.append(FaultSpec("breakdown", m.robot, start=m.at))
        elif isinstance(m, _Silent):
            if m.to <= m.from_:
                _fail(file, (*loc, "to"), f"must be after from ({m.from_:g} s), got {m.to:g} s")
            out.append(FaultSpec("silent", m.robot, start=m.from_, end=m.to))
        else:
            assert isinstance(m, _Loss)  # the third model of _FAULT_KINDS
            out.append(FaultSpec(m.kind, robot, p=m.p))
    return tuple(out)


def _check_placement(
    file: str,
    key: str,
    what: str,
    shape: BaseGeometry,
    world: Polygon,
    size_text: str,
    obstacles: _Placed,
    kinds: tuple[str, ...] = ("wall", "box"),
    before: int | None = None,
) -> None:
    """`shape` inside the world and clear of `obstacles` of `kinds` (boxes only among the
    first `before` obstacles, when given)."""
    if not _inside(shape, world):
        _fail(file, key, f"{what} lies (partly) outside the workspace {size_text}")
    for k in obstacles.candidates(shape):
        where, spec, poly = obstacles.items[k]
        if spec.type == "box" and before is not None and k >= before:
            continue
        if spec.type in kinds and _overlaps(shape, poly):
            _fail(file, key, f"{what} overlaps {spec.type} {spec.id} ({where})")


def scenario_from_dict(
    data: Any,
    *,
    file: str = "<scenario>",
    seed: int | None = None,
    overrides: Mapping[str, Any] | None = None,
    known_tasks: Iterable[str] | None = None,
    assigner: Any = None,
) -> Scenario:
    """Validate an already-parsed scenario mapping (as read from YAML); see `load_scenario`."""
    if data is None:
        _fail(file, None, "is empty; expected a mapping with name, world, object, robots")
    if not isinstance(data, Mapping):
        _fail(file, None, f"top level must be a mapping (name:, world:, ...), got {_short(data)}")
    top = _validate(_ScenarioFile, data, file)

    if seed is not None:
        try:
            seed = _seed(seed)
        except PydanticCustomError as exc:
            _fail(COMMAND_LINE, "--seed", exc.message())

    assigner_name, assigner_params = (_assigner(top.assigner, file, "assigner")
                                      if assigner is None
                                      else _assigner(assigner, COMMAND_LINE, "--assigner"))

    # Parameters: defaults <- scenario params <- command-line overrides.
    params = defaults()
    params.update(check_overrides(top.params, file=file, key_prefix="params"))
    if overrides:
        params.update(check_overrides(overrides, file=COMMAND_LINE, key_prefix="--set"))

    # Tasks.
    if known_tasks is None:
        # Built-in tasks and plugins (the planning core loads no physics or plotting).
        from cotransport.planner.tasks.base import registered_tasks

        known_tasks = registered_tasks()
    known = tuple(known_tasks)
    if not top.tasks:
        _fail(file, "tasks", f"names no task; give some of {', '.join(known)}")
    for i, task in enumerate(top.tasks):
        if task not in known:
            hint = suggest(task, known)
            tail = f"did you mean {hint[0]}?" if hint else f"known tasks: {', '.join(known)}"
            _fail(file, ("tasks", i), f"unknown task {task!r}; {tail}")
        if task in top.tasks[:i]:
            _fail(file, ("tasks", i), f"task {task!r} is listed twice")

    # The workspace and the ground truth.
    width, height = top.world.size
    world = shapely.box(0.0, 0.0, width, height)
    size_text = f"{_fmt(width)} x {_fmt(height)} m"
    _check_budget(top, params, file)
    specs = _obstacles(top.obstacles, params, file)
    placed = _Placed([(w, s, Polygon(s.polygon)) for w, s in specs])
    for n, (w, spec, poly) in enumerate(placed.items):
        if spec.type == "box":  # inside, clear of every wall and of the boxes before it
            _check_placement(file, w, f"box {spec.id}", poly, world, size_text, placed,
                             before=n)
        elif _outside(poly, world):
            _fail(file, w, f"wall {spec.id} lies outside the workspace {size_text}")

    # The objects, at their starts and at their goals (a box there is fine: it can be
    # moved); apart from each other at both.
    objects = _objects(top, params, file)
    footprints: list[tuple[Polygon, Polygon]] = []
    for n, (key, ob) in enumerate(objects):
        footprint = rect_polygon(ob.pose, ob.size)
        what = (f"the object{'' if key == 'object' else ' ' + ob.name} ({_fmt(ob.size[0])} x "
                f"{_fmt(ob.size[1])} m{', parameter object.size' if not ob.own_size else ''})")
        _check_placement(file, f"{key}.pose", what, footprint, world, size_text, placed)
        at_goal = rect_polygon((ob.goal[0], ob.goal[1], ob.pose[2]), ob.size)
        _check_placement(file, f"{key}.goal", f"{what} at the goal", at_goal, world,
                         size_text, placed, ("wall",))
        for k, (other_key, other) in enumerate(objects[:n]):
            if _overlaps(footprint, footprints[k][0]):
                _fail(file, f"{key}.pose", f"{what} overlaps object {other.name} ({other_key})")
            if _overlaps(at_goal, footprints[k][1]):
                _fail(file, f"{key}.goal", f"{what} at the goal overlaps object "
                      f"{other.name} at its goal ({other_key}.goal)")
        footprints.append((footprint, at_goal))
    pose = objects[0][1].pose
    goal = objects[0][1].goal

    # The robots.
    robots = _robots(top.robots, params, [o for _, o in objects], file, world, placed.items)
    radius = float(params["robot.radius"])
    centres = shapely.points([r.pose[:2] for _, _, r in robots])
    near = shapely.STRtree(centres)
    bodies = shapely.STRtree([f for f, _ in footprints])
    for n, (key, label, r) in enumerate(robots):
        disc = SPoint(r.pose[0], r.pose[1]).buffer(radius, quad_segs=16)
        what = f"robot {r.id} (radius {_fmt(radius)} m){label}"
        _check_placement(file, key, what, disc, world, size_text, placed)
        for k in sorted(int(k) for k in bodies.query(disc)):
            if _overlaps(disc, footprints[k][0]):
                name = "" if objects[k][0] == "object" else f" {objects[k][1].name}"
                _fail(file, key, f"{what} overlaps the object{name}")
        for k in sorted(int(k) for k in near.query(centres[n], "dwithin", 2 * radius)):
            near_robot = robots[k][2]
            if k < n and math.dist(r.pose[:2], near_robot.pose[:2]) < 2 * radius - _EPS:
                _fail(file, key, f"{what} overlaps robot {near_robot.id}")
    holders = int(params["object.min_holders"])
    if len(robots) < holders:
        _fail(file, "robots", f"{len(robots)} robot{'s' if len(robots) != 1 else ''} but the "
              f"object needs at least {holders} to be carried (object.min_holders)")
    faults = _faults(top.faults, [r.id for _, _, r in robots], file)

    extra = dict(top.extra)
    _check_json(extra, file, "extra")
    return Scenario(
        name=top.name or Path(file).stem,
        world_size=(width, height),
        object_pose=pose,
        goal=goal,
        robots=tuple(r for _, _, r in robots),
        obstacles=tuple(s for _, s in specs),
        params=MappingProxyType(params),
        description=top.description,
        seed=top.seed if seed is None else seed,
        duration=top.duration,
        tasks=tuple(top.tasks),
        source=file,
        extra=MappingProxyType(extra),
        faults=faults,
        assigner=assigner_name,
        assigner_params=MappingProxyType(assigner_params),
        objects=tuple(o for _, o in objects),
    )


def _objects(top: _ScenarioFile, params: Mapping[str, Any], file: str
             ) -> list[tuple[str, ObjectSpec]]:
    """(key path, spec) per handling object: `object:` is a one-element `objects:`."""
    if top.object is not None and top.objects is not None:
        _fail(file, "objects", "give object: (one) or objects: (a list), not both")
    if top.object is None and top.objects is None:
        _fail(file, "object", "required key is missing (or objects:, a list)")
    if top.objects is not None and not top.objects:
        _fail(file, "objects", "is empty; list at least one object")
    if top.objects is not None and len(top.objects) > MAX_OBJECTS:
        _fail(file, "objects", f"at most {MAX_OBJECTS:,} objects (got {len(top.objects):,})")
    listed = [("object", top.object)] if top.object is not None else \
        [(f"objects[{i}]", o) for i, o in enumerate(top.objects or [])]
    if top.object is not None and top.object.name is not None:
        _fail(file, "object.name", "only objects: (a list) names its objects")
    first: dict[str, str] = {}
    for key, o in listed:
        if o.name is not None:
            if o.name in first:
                _fail(file, f"{key}.name", f"duplicate name {o.name!r} (also {first[o.name]})")
            first[o.name] = key
    names = _assign_ids([o.name for _, o in listed], ["o"] * len(listed))
    default_size = (float(params["object.size"][0]), float(params["object.size"][1]))
    default_grasps = tuple((float(g[0]), float(g[1])) for g in params["object.grasp_positions"])
    holders = int(params["object.min_holders"])
    out = []
    for (key, o), name in zip(listed, names, strict=True):
        grasps = o.grasp_positions or default_grasps
        if len(grasps) < holders:
            _fail(file, f"{key}.grasp_positions", f"{len(grasps)} grasp positions but "
                  f"{holders} holders are needed (object.min_holders)")
        out.append((key, ObjectSpec(name, o.pose, o.goal, o.size or default_size, grasps,
                                    own_size=o.size is not None,
                                    own_grasps=o.grasp_positions is not None)))
    return out


def _check_budget(top: _ScenarioFile, params: Mapping[str, Any], file: str) -> None:
    """The limits that join several values: cells of the timer grid, cycles and physics
    steps of a run, grasp positions for the holders needed."""
    width, height = top.world.size
    cell = float(params["grid.cell"])
    cells = math.ceil(width / cell - 1e-9) * math.ceil(height / cell - 1e-9)
    if cells > MAX_GRID_CELLS:
        _fail(file, "world.size", f"{width:g} x {height:g} m on cells of grid.cell = "
              f"{_fmt(cell)} m is {cells:,} timer-grid cells; at most {MAX_GRID_CELLS:,} "
              "(make the world smaller or grid.cell larger)")
    cycle = float(params["cycle_s"])
    cycles = math.ceil(top.duration / cycle - 1e-9)
    if cycles > MAX_CYCLES:
        _fail(file, "duration", f"{top.duration:g} s is {cycles:,} cycles of cycle_s = "
              f"{_fmt(cycle)} s; at most {MAX_CYCLES:,} cycles "
              f"({MAX_CYCLES * cycle:g} s at this cycle)")
    hz = float(params["physics_hz"])
    steps = round(top.duration * hz)
    if steps > MAX_PHYSICS_STEPS:
        _fail(file, "duration", f"{top.duration:g} s at physics_hz = {_fmt(hz)} Hz is "
              f"{steps:,} physics steps; at most {MAX_PHYSICS_STEPS:,} "
              f"({MAX_PHYSICS_STEPS / hz:g} s at this rate)")
    grasps = len(params["object.grasp_positions"])
    holders = int(params["object.min_holders"])
    if holders > grasps:
        _fail(file, "params.object.min_holders", f"{holders} holders needed but the object "
              f"has only {grasps} grasp positions (object.grasp_positions)")


def _check_json(value: Any, file: str, key: str) -> None:
    """`value` can be written as JSON (the trace header embeds it) and is not too big."""
    stack: list[tuple[str, Any]] = [(key, value)]
    while stack:
        where, v = stack.pop()
        if isinstance(v, Mapping):
            for k, item in v.items():
                if not isinstance(k, str):
                    _fail(file, where, f"key {_short(k)} is not a string; JSON keys are "
                          "strings (quote it)")
                stack.append((f"{where}.{k}", item))
        elif isinstance(v, list | tuple):
            stack.extend((f"{where}[{i}]", item) for i, item in enumerate(v))
        elif isinstance(v, float) and not math.isfinite(v):
            _fail(file, where, f"{v!r} cannot be written as JSON; use a finite number")
        elif isinstance(v, int) and abs(v) > 2**63:
            _fail(file, where, "an integer this large cannot be read back by most JSON "
                  "readers; quote it")
        elif not (v is None or isinstance(v, str | int | float | bool)):
            _fail(file, where, f"a {type(v).__name__} ({_short(v)}) cannot be written as "
                  "JSON; quote it, or use a string, number, list or mapping")
    size = len(json.dumps(value, separators=(",", ":")))
    if size > MAX_EXTRA_BYTES:
        _fail(file, key, f"at most {MAX_EXTRA_BYTES // 1024} kB as JSON (got {size // 1024} kB)")


def _robots(
    raw: Any,
    params: Mapping[str, Any],
    objects: Sequence[ObjectSpec],
    file: str,
    world: Polygon,
    placed: Sequence[tuple[str, ObstacleSpec, Polygon]],
) -> list[tuple[str, str, RobotSpec]]:
    """(key path, label for messages, spec) per robot: at grasp positions, or as listed.

    With several objects, `{count: n}` fills their grasp positions in turn (each object's
    first hole, then each one's second, ...), so that each gets its diagonal pair first."""
    if isinstance(raw, Mapping):
        n = _validate(_RobotCount, raw, file, ("robots",)).count
        holes = [(o, h) for h in range(max(len(o.grasp_positions) for o in objects))
                 for o in objects if h < len(o.grasp_positions)]
        out = []
        one = len(objects) == 1
        for k, (o, hole) in enumerate(holes[:n]):
            x, y = body_to_world(o.pose, o.grasp_positions[hole])
            label = (f" at grasp position {hole}{'' if one else ' of object ' + o.name} "
                     f"({x:.2f}, {y:.2f})")
            out.append(("robots.count", label, RobotSpec(f"r{k + 1}", (x, y, o.pose[2]))))
        if n > len(holes):
            first = objects[0]
            others = [rect_polygon(o.pose, o.size) for o in objects[1:]]
            spare = spare_positions(n - len(holes), params, first.pose, world,
                                    [*(p for _, _, p in placed), *others],
                                    size=first.size, grasps=first.grasp_positions)
            if len(spare) < n - len(holes):
                _fail(
                    file,
                    "robots.count",
                    f"{n} robots but only {len(holes) + len(spare)} fit: "
                    f"{len(holes)} at the grasp positions (object.grasp_positions) and "
                    f"{len(spare)} around the object; list the robots with poses instead",
                )
            for k, (x, y) in enumerate(spare, start=len(holes)):
                label = f" (spare, placed at ({x:.2f}, {y:.2f}))"
                out.append(("robots.count", label,
                            RobotSpec(f"r{k + 1}", (x, y, first.pose[2]))))
        return out
    if isinstance(raw, list):
        if not raw:
            _fail(file, "robots", "no robots; give {count: n} or a list of {id, pose}")
        if len(raw) > MAX_ROBOTS:
            _fail(file, "robots", f"at most {MAX_ROBOTS:,} robots (got {len(raw):,})")
        listed = [_validate(_Robot, r, file, ("robots", i)) for i, r in enumerate(raw)]
        where = [f"robots[{i}]" for i in range(len(listed))]
        _check_unique([r.id for r in listed], file, where)
        ids = _assign_ids([r.id for r in listed], ["r"] * len(listed))
        return [
            (w, "", RobotSpec(i, r.pose)) for w, i, r in zip(where, ids, listed, strict=True)
        ]
    if raw is None:
        _fail(file, "robots", "required; give {count: n} or a list of {id, pose}")
    hint = f"; write robots: {{count: {raw}}}" if isinstance(raw, int) else ""
    _fail(file, "robots", f"must be {{count: n}} or a list of {{id, pose}}, got {_short(raw)}"
          + hint)


def load_scenario(
    path: str | Path,
    *,
    seed: int | None = None,
    overrides: Mapping[str, Any] | None = None,
    known_tasks: Iterable[str] | None = None,
    assigner: Any = None,
) -> Scenario:
    """Read and validate a scenario file.

    `seed` replaces the file's seed; `overrides` (e.g. from `params.parse_set`) are applied
    over the file's `params:` and reported as `--set KEY` in errors; `known_tasks` is the
    list of task names a scenario may use (default: search, displace, handle); `assigner`
    (a name or `{name: ..., params}`) replaces the file's `assigner:`, reported as `--assigner`.
    `path` may also name a shipped scenario (`"sim1"`, see `cotransport.shipped`) when no
    file of that name exists. Raises `cotransport.errors.InputError` (one line) on any
    problem.
    """
    path = shipped.resolve(path)
    file = str(path)
    data = _read(path, file)
    return scenario_from_dict(
        data, file=file, seed=seed, overrides=overrides, known_tasks=known_tasks,
        assigner=assigner,
    )


def validate_file(path: str | Path, *, known_tasks: Iterable[str] | None = None) -> Scenario:
    """What `cotransport validate` runs: `load_scenario` with nothing overridden."""
    return load_scenario(path, known_tasks=known_tasks)


def _count_of(ids: Sequence[str], one: str, many: str) -> str:
    text = f"{len(ids)} {one if len(ids) == 1 else many}"
    return f"{text} ({', '.join(ids)})" if ids else text


def _fault_text(f: FaultSpec) -> str:
    who = f.robot or "every robot"
    if f.kind == "breakdown":
        return f"{who} breaks down at {_fmt(f.start)} s"
    if f.kind == "silent":
        return f"{who} silent {_fmt(f.start)}-{_fmt(f.end)} s"
    return f"{f.kind.replace('_', ' ')} p={_fmt(f.p)} ({who})"


def describe(scenario: Scenario) -> str:
    """A few lines summing up a scenario, for `cotransport validate`."""
    s = scenario
    x, y, th = s.object_pose
    dist = math.dist((x, y), s.goal)
    where = (f"object at ({x:.2f}, {y:.2f}, {math.degrees(th):.0f} deg) -> goal "
             f"({s.goal[0]:.2f}, {s.goal[1]:.2f}), {dist:.2f} m away")
    if len(s.objects) > 1:
        where = f"{len(s.objects)} objects: " + ", ".join(
            f"{o.name} ({o.pose[0]:.2f}, {o.pose[1]:.2f}) -> ({o.goal[0]:.2f}, "
            f"{o.goal[1]:.2f})" for o in s.objects)
    boxes = [o.id for o in s.obstacles if o.type == "box"]
    walls = [o.id for o in s.obstacles if o.type == "wall"]
    base = defaults()
    changed = [
        f"{k} = {v!r} (paper: {base[k]!r})" for k, v in s.params.items() if base.get(k) != v
    ]
    lines = [
        f"{s.name}" + (f": {s.description}" if s.description else ""),
        f"  source {s.source or '-'}, seed {s.seed}, time limit {s.duration:g} s",
        f"  world {_fmt(s.world_size[0])} x {_fmt(s.world_size[1])} m; {where}",
        f"  {len(s.robots)} robot{'' if len(s.robots) == 1 else 's'}: "
        + ", ".join(f"{r.id} ({r.pose[0]:.2f}, {r.pose[1]:.2f})" for r in s.robots),
        f"  obstacles: {_count_of(boxes, 'box', 'boxes')}, {_count_of(walls, 'wall', 'walls')}",
        f"  tasks: {', '.join(s.tasks)}; assigner {s.assigner}"
        + "".join(f", {k} = {v!r}" for k, v in s.assigner_params.items()),
        *([f"  faults: {'; '.join(_fault_text(f) for f in s.faults)}"] if s.faults else []),
        "  params as in configs/paper.yaml"
        if not changed
        else "  params changed: " + "; ".join(changed),
    ]
    return "\n".join(lines)
