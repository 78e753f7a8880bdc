"""Scenario files: the schema, the geometry checks and the one-line errors."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from shapely.geometry import Polygon

from cotransport.errors import InputError
from cotransport.params import defaults
from cotransport.scenario import describe, load_scenario, scenario_from_dict, validate_file
from cotransport.spec import Scenario

GOOD = """\
name: sim1
description: Simulation 1 of the paper, robot group A
seed: 1
duration: 600
params: {T_old: 12.0}
world: {size: [12.0, 8.0]}
object: {pose: [2.0, 4.0, 0.0], goal: [10.0, 4.0]}
robots: {count: 4}
obstacles:
  - {type: box, pose: [6.5, 4.2, 0.0]}
  - {type: wall, size: [1.0, 2.0], pose: [6.0, 6.0, 0.0]}
  - {type: wall, polygon: [[7, 1], [7.5, 2], [8, 1]]}
tasks: [search, displace, handle]
"""

# The minimum around which the bad cases are built.
WORLD = "world: {size: [12, 8]}\n"
OBJECT = "object: {pose: [2, 4, 0], goal: [10, 4]}\n"
ROBOTS = "robots: {count: 2}\n"
BASE = WORLD + OBJECT + ROBOTS


def write(tmp_path: Path, text: str, name: str = "scen.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_good_scenario_resolves(tmp_path: Path) -> None:
    path = write(tmp_path, GOOD)
    s = load_scenario(path)
    assert isinstance(s, Scenario)
    assert (s.name, s.seed, s.duration, s.source) == ("sim1", 1, 600.0, str(path))
    assert s.description.startswith("Simulation 1")
    assert s.world_size == (12.0, 8.0)
    assert s.object_pose == (2.0, 4.0, 0.0) and s.goal == (10.0, 4.0)
    # Robots at the first four grasp positions, headed like the object.
    grasps = defaults()["object.grasp_positions"]
    assert [r.id for r in s.robots] == ["r1", "r2", "r3", "r4"]
    for r, (gx, gy) in zip(s.robots, grasps, strict=True):
        assert r.pose == pytest.approx((2.0 + gx, 4.0 + gy, 0.0))
    # Obstacles: ids, counter-clockwise polygons, box size from box.size.
    box, wall, tri = s.obstacles
    assert (box.id, box.type, wall.id, tri.id) == ("box1", "box", "wall1", "wall2")
    assert box.size == (0.6, 0.4) and box.pose == (6.5, 4.2, 0.0)
    assert Polygon(box.polygon).bounds == pytest.approx((6.2, 4.0, 6.8, 4.4))
    assert Polygon(wall.polygon).bounds == pytest.approx((5.5, 5.0, 6.5, 7.0))
    assert tri.pose is None and tri.size is None and len(tri.polygon) == 3
    for o in s.obstacles:
        assert Polygon(o.polygon).exterior.is_ccw
    # Parameters: defaults <- the file's bare T_old.
    assert s.params["search.T_old"] == 12.0
    assert s.params["cycle_s"] == 3.0
    assert set(s.params) == set(defaults())
    assert s.tasks == ("search", "displace", "handle")
    assert validate_file(path) == s
    s.to_dict()  # JSON-ready


def test_describe(tmp_path: Path) -> None:
    text = describe(load_scenario(write(tmp_path, GOOD)))
    assert text.splitlines()[0] == "sim1: Simulation 1 of the paper, robot group A"
    assert "4 robots" in text and "1 box (box1)" in text and "2 walls" in text
    assert f"search.T_old = 12.0 (paper: {defaults()['search.T_old']})" in text
    assert 3 <= len(text.splitlines()) <= 10


def test_seed_and_overrides(tmp_path: Path) -> None:
    path = write(tmp_path, GOOD)
    s = load_scenario(path, seed=7, overrides={"T_old": 9, "search.R_s": "180 cm"})
    assert s.seed == 7
    assert s.params["search.T_old"] == 9.0  # --set wins over the file's params
    assert s.params["search.R_s"] == pytest.approx(1.8)
    with pytest.raises(InputError, match=r"^command line: --set T_ol: unknown parameter"):
        load_scenario(path, overrides={"T_ol": 3})
    with pytest.raises(InputError, match=r"^command line: --seed: must be an integer"):
        load_scenario(path, seed=1.5)  # type: ignore[arg-type]


def test_defaults_and_units(tmp_path: Path) -> None:
    text = (
        "world: {size: [1200 cm, 8 m]}\n"
        "object: {pose: [2, 4, 90 deg], goal: [10, 4]}\n"
        "robots: {count: 2}\n"
        "duration: 10 min\n"
        "params: {search: {T_old: 12 s}, sensor.position_noise: 1e-3}\n"
        "description:\n"
        "obstacles:\n"
    )
    s = load_scenario(write(tmp_path, text, "plain.yaml"))
    assert s.name == "plain" and s.seed == 0 and s.duration == 600.0
    assert s.world_size == (12.0, 8.0)
    assert s.object_pose[2] == pytest.approx(math.pi / 2)
    # Turned by 90 degrees, grasp position (0.3, 0.5) lies at (-0.5, 0.3) from the centre.
    assert s.robots[0].pose == pytest.approx((1.5, 4.3, math.pi / 2))
    assert s.params["search.T_old"] == 12.0 and s.params["sensor.position_noise"] == 0.001
    assert s.obstacles == () and s.description == ""


def test_listed_robots_and_ids(tmp_path: Path) -> None:
    text = WORLD + OBJECT + (
        "robots: [{pose: [5, 1, 0]}, {id: r1, pose: [5, 2, 0]}, {pose: [5, 3, 1.0]}]\n"
        "obstacles:\n"
        "  - {type: wall, id: pillar, size: [0.5, 0.5], pose: [9, 7, 0]}\n"
        "  - {type: box, pose: [9, 1, 0]}\n"
        "  - {type: wall, size: [0.5, 0.5], pose: [11, 7, 0]}\n"
        "  - {type: box, id: box1, size: [0.4, 0.4], pose: [11, 1, 0]}\n"
        "tasks: [handle]\n"
    )
    s = load_scenario(write(tmp_path, text))
    assert [r.id for r in s.robots] == ["r2", "r1", "r3"]  # automatic ids skip given ones
    assert s.robots[2].pose == (5.0, 3.0, 1.0)
    assert [o.id for o in s.obstacles] == ["pillar", "box2", "wall1", "box1"]
    assert s.obstacles[3].size == (0.4, 0.4)
    assert s.tasks == ("handle",)


def test_box_at_goal_is_fine_and_known_tasks(tmp_path: Path) -> None:
    text = BASE + "obstacles: [{type: box, pose: [10, 4, 0]}]\ntasks: [search, sweeping]\n"
    path = write(tmp_path, text)
    with pytest.raises(InputError, match=r"tasks\[1\]: unknown task 'sweeping'"):
        load_scenario(path)
    s = load_scenario(path, known_tasks=["search", "displace", "handle", "sweeping"])
    assert s.tasks == ("search", "sweeping")


def test_scenario_from_dict() -> None:
    data = {"world": {"size": [12, 8]}, "object": {"pose": [2, 4, 0], "goal": [10, 4]},
            "robots": {"count": 2}}
    assert len(scenario_from_dict(data, file="gen").robots) == 2
    with pytest.raises(InputError, match=r"^gen: robots.count: must be at least 1"):
        scenario_from_dict({**data, "robots": {"count": 0}}, file="gen")


# (YAML text, key in the message or None, fragment of the message)
BAD = [
    # keys, with suggestions at every level
    ("robts: {count: 4}\n" + WORLD + OBJECT, "robts", "unknown key; did you mean robots?"),
    (BASE + "params: {T_ol: 3}\n", "params.T_ol", "did you mean search.T_old?"),
    (BASE + "colour: red\n", "colour", "unknown key"),
    (WORLD + OBJECT + "robots: {cont: 2}\n", "robots.cont", "did you mean count?"),
    (WORLD + "object: {pose: [2, 4, 0], gaol: [10, 4]}\n" + ROBOTS, "object.gaol",
     "did you mean goal?"),
    ("world: {sise: [12, 8]}\n" + OBJECT + ROBOTS, "world.sise", "did you mean size?"),
    (WORLD + OBJECT + "robots: [{id: a, poze: [5, 1, 0]}]\n", "robots[0].poze",
     "did you mean pose?"),
    (BASE + "obstacles: [{type: box, pose: [6, 2, 0], polygon: [[0, 0], [1, 0], [1, 1]]}]\n",
     "obstacles[0].polygon", "unknown key"),
    (BASE + "obstacles: [{type: bx, pose: [6, 2, 0]}]\n", "obstacles[0].type",
     "did you mean box?"),
    (BASE + "obstacles: [{pose: [6, 2, 0]}]\n", "obstacles[0].type", "missing"),
    (BASE + "tasks: [serch]\n", "tasks[0]", "unknown task 'serch'; did you mean search?"),
    (BASE + "tasks: [search, search]\n", "tasks[1]", "twice"),
    (BASE + "tasks: []\n", "tasks", "names no task"),
    (WORLD + OBJECT, "robots", "missing"),
    (OBJECT + ROBOTS, "world", "missing"),
    (WORLD + "object: {pose: [2, 4, 0]}\n" + ROBOTS, "object.goal", "missing"),
    # parameters
    (BASE + "params: {C_surp: 3}\n", "params.C_surp", "ambiguous"),
    (BASE + "params: {T_old: 3 m}\n", "params.T_old", "expected a time in s, got '3 m'"),
    (BASE + "params: {T_old: -3}\n", "params.T_old", "must be positive"),
    (BASE + "params: {search.lookahead: 1}\n", "params.search.lookahead", "true or false"),
    (BASE + "params: {box.size: [0.6]}\n", "params.box.size", "expected 2 values"),
    (BASE + "params: [T_old]\n", "params", "must be a mapping"),
    # types, units, signs
    ("name: 5\n" + BASE, "name", "must be a string"),
    ("description: [a]\n" + BASE, "description", "must be a string"),
    ("seed: 1.5\n" + BASE, "seed", "must be an integer"),
    ("seed: '1'\n" + BASE, "seed", "must be an integer"),
    ("seed: true\n" + BASE, "seed", "must be an integer"),
    ("seed: -1\n" + BASE, "seed", "zero or positive"),
    ("duration: 0\n" + BASE, "duration", "must be positive"),
    ("duration: -5\n" + BASE, "duration", "must be positive"),
    ("duration: 3 m\n" + BASE, "duration", "expected a time in s, got '3 m' (a length)"),
    ("world: [12, 8]\n" + OBJECT + ROBOTS, "world", "must be a mapping"),
    ("world: {size: [12, -8]}\n" + OBJECT + ROBOTS, "world.size", "two positive numbers"),
    ("world: {size: [12]}\n" + OBJECT + ROBOTS, "world.size", "two positive numbers"),
    ("world: {size: [12, 8 s]}\n" + OBJECT + ROBOTS, "world.size", "expected a length in m"),
    (WORLD + "object: {pose: [2, 4], goal: [10, 4]}\n" + ROBOTS, "object.pose",
     "[x, y, heading]"),
    (WORLD + "object: {pose: [2 s, 4, 0], goal: [10, 4]}\n" + ROBOTS, "object.pose",
     "expected a length in m, got '2 s' (a time)"),
    (WORLD + "object: {pose: [2, 4, 3 m], goal: [10, 4]}\n" + ROBOTS, "object.pose",
     "expected an angle in rad"),
    (WORLD + "object: {pose: [2, 4, 0], goal: [10, true]}\n" + ROBOTS, "object.goal",
     "[x, y]"),
    (BASE + "obstacles: {type: box, pose: [6, 2, 0]}\n", "obstacles", "must be a list"),
    (BASE + "obstacles: [box]\n", "obstacles[0]", "must be a mapping"),
    (BASE + "obstacles:\n  - {type: box, pose: [6, 2, 0]}\n  - {type: box, pose: [8, 2, 0]}\n"
     "  - {type: wall, size: [1.0, -2.0], pose: [6, 6, 0]}\n", "obstacles[2].size",
     "must be two positive numbers"),
    # robots
    (WORLD + OBJECT + "robots: {count: 500}\n", "robots.count",
     "500 robots but only 4 fit: 4 at the grasp positions (object.grasp_positions) and 0 "
     "around the object; list the robots with poses instead"),
    (WORLD + OBJECT + "robots: {count: 0}\n", "robots.count", "at least 1"),
    (WORLD + OBJECT + "robots: {count: two}\n", "robots.count", "must be an integer"),
    (WORLD + OBJECT + "robots: []\n", "robots", "no robots"),
    (WORLD + OBJECT + "robots: 4\n", "robots", "robots: {count: 4}"),
    (WORLD + OBJECT + "robots:\n", "robots", "required"),
    (WORLD + OBJECT + "robots: [{id: 1, pose: [5, 1, 0]}]\n", "robots[0].id", "must be a string"),
    (WORLD + OBJECT + "robots: [{id: a, pose: [5, 1, 0]}, {id: a, pose: [5, 2, 0]}]\n",
     "robots[1].id", "duplicate id 'a'"),
    (WORLD + OBJECT + "robots: [{pose: [5, 1, 0]}, {pose: [5.3, 1, 0]}]\n", "robots[1]",
     "overlaps robot r1"),
    (WORLD + OBJECT + "robots: [{pose: [0.1, 1, 0]}]\n", "robots[0]", "outside the workspace"),
    (WORLD + OBJECT + "robots: [{pose: [2.5, 4.1, 0]}]\n", "robots[0]", "overlaps the object"),
    (WORLD + OBJECT + "robots: [{pose: [6, 6, 0]}]\n"
     "obstacles: [{type: wall, size: [1, 1], pose: [6, 6.5, 0]}]\n", "robots[0]",
     "overlaps wall wall1 (obstacles[0])"),
    (WORLD + OBJECT + "robots: [{pose: [6, 6, 0]}]\n"
     "obstacles: [{type: box, pose: [6, 6.3, 0]}]\n", "robots[0]", "overlaps box box1"),
    (BASE + "obstacles: [{type: wall, size: [1, 1], pose: [2.3, 5.0, 0]}]\n", "robots.count",
     "robot r1 (radius 0.2 m) at grasp position 0 (2.30, 4.50) overlaps wall wall1"),
    # the object and its goal
    (WORLD + "object: {pose: [0.3, 4, 0], goal: [10, 4]}\n" + ROBOTS, "object.pose",
     "outside the workspace 12 x 8 m"),
    (BASE + "obstacles: [{type: wall, size: [1, 1], pose: [2, 3.5, 0]}]\n", "object.pose",
     "overlaps wall wall1"),
    (BASE + "obstacles: [{type: box, pose: [2.5, 4, 0]}]\n", "object.pose", "overlaps box box1"),
    (WORLD + "object: {pose: [2, 4, 0], goal: [11.8, 4]}\n" + ROBOTS, "object.goal",
     "at the goal lies (partly) outside"),
    (WORLD + "object: {pose: [2, 4, 1.5708], goal: [10, 7.5]}\n" + ROBOTS, "object.goal",
     "outside"),  # turned upright the truck no longer fits there
    (BASE + "obstacles: [{type: wall, polygon: [[9, 3], [11, 3], [10, 5]]}]\n", "object.goal",
     "overlaps wall wall1"),
    # obstacles
    (BASE + "obstacles: [{type: wall, polygon: [[6, 1], [7, 2], [7, 1], [6, 2]]}]\n",
     "obstacles[0].polygon", "invalid polygon: self-intersection at (6.5, 1.5)"),
    (BASE + "obstacles: [{type: wall, polygon: [[6, 1], [7, 2]]}]\n", "obstacles[0].polygon",
     "at least three"),
    (BASE + "obstacles: [{type: wall, polygon: [[6, 1], [7, 1], [8, 1]]}]\n",
     "obstacles[0].polygon", "no area (its points are collinear)"),
    (BASE + "obstacles: [{type: wall, polygn: [[6, 1], [7, 1], [8, 2]]}]\n",
     "obstacles[0].polygn", "did you mean polygon?"),
    (BASE + "object: 5\n", None, "duplicate key 'object'"),
    (WORLD + ROBOTS + "object: 5\n", "object", "must be a mapping"),
    (BASE + "params: {1: 2}\n", "params.1", "parameter names must be"),
    (BASE + "extra: 3\n", "extra", "must be a mapping"),
    (BASE + "obstacles: [{type: wall, polygon: [[6, 1], [7, 1], [x, 1]]}]\n",
     "obstacles[0].polygon", "point 2"),
    (BASE + "obstacles: [{type: wall, size: [1, 1], pose: [6, 6, 0], polygon: "
     "[[6, 1], [7, 1], [7, 2]]}]\n", "obstacles[0]", "not both"),
    (BASE + "obstacles: [{type: wall, size: [1, 1]}]\n", "obstacles[0]", "needs pose and size"),
    (BASE + "obstacles: [{type: box, size: [1, 0], pose: [6, 2, 0]}]\n", "obstacles[0].size",
     "two positive numbers"),
    (BASE + "obstacles: [{type: box, pose: [11.9, 2, 0]}]\n", "obstacles[0]",
     "box box1 lies (partly) outside"),
    (BASE + "obstacles: [{type: wall, size: [1, 1], pose: [20, 2, 0]}]\n", "obstacles[0]",
     "wall wall1 lies outside"),
    (BASE + "obstacles:\n  - {type: box, pose: [6, 2, 0]}\n"
     "  - {type: wall, size: [1, 1], pose: [6, 2.5, 0]}\n", "obstacles[0]",
     "box box1 overlaps wall wall1 (obstacles[1])"),
    (BASE + "obstacles:\n  - {type: box, pose: [6, 2, 0]}\n  - {type: box, pose: [6.3, 2.1, 0]}\n",
     "obstacles[1]", "box box2 overlaps box box1 (obstacles[0])"),
    (BASE + "obstacles:\n  - {type: box, id: b, pose: [6, 2, 0]}\n"
     "  - {type: wall, id: b, size: [1, 1], pose: [8, 2, 0]}\n", "obstacles[1].id",
     "duplicate id 'b' (also obstacles[0])"),
    # file-level problems (no key)
    ("", None, "is empty"),
    ("- a\n- b\n", None, "top level must be a mapping"),
    ("name: x\nworld: {size: [12, 8]\n", None, "invalid YAML at line 3"),
    ("name: x\nname: y\n" + BASE, None, "duplicate key 'name'"),
    ("name: !!python/object:os.system x\n" + BASE, None, "invalid YAML at line 1"),
]


@pytest.mark.parametrize(("text", "key", "fragment"), BAD, ids=[str(i) for i in range(len(BAD))])
def test_bad_input_is_one_line(tmp_path: Path, text: str, key: str | None, fragment: str) -> None:
    path = write(tmp_path, text, "bad.yaml")
    with pytest.raises(InputError) as info:
        load_scenario(path)
    err = info.value
    msg = str(err)
    assert "\n" not in msg
    assert err.file == str(path) and err.key == key
    head = f"{path}: {key}: " if key else f"{path}: "
    assert msg.startswith(head), msg
    assert fragment in msg, msg


def test_missing_file_and_directory(tmp_path: Path) -> None:
    missing = tmp_path / "nope.yaml"
    with pytest.raises(InputError) as info:
        load_scenario(missing)
    assert str(info.value) == f"{missing}: no such file"
    with pytest.raises(InputError) as info:
        load_scenario(tmp_path)
    assert str(info.value) == f"{tmp_path}: is a directory, not a scenario file"


def test_not_utf8(tmp_path: Path) -> None:
    path = tmp_path / "latin.yaml"
    path.write_bytes(b"name: caf\xe9\n")
    with pytest.raises(InputError, match="not UTF-8"):
        load_scenario(path)


def test_count_above_the_grasp_positions_places_spare_robots(tmp_path: Path) -> None:
    text = GOOD.replace("robots: {count: 4}", "robots: {count: 12}")
    s = load_scenario(write(tmp_path, text))
    params = s.params
    radius = params["robot.radius"]
    assert [r.id for r in s.robots] == [f"r{k}" for k in range(1, 13)]
    grasps = params["object.grasp_positions"]
    for r, (gx, gy) in zip(s.robots[:4], grasps, strict=True):
        assert r.pose == pytest.approx((2.0 + gx, 4.0 + gy, 0.0))
    # The spare ones: clear of the formation's start footprint, the obstacles and each other.
    from shapely.geometry import Point
    from shapely.ops import unary_union

    truck = Polygon([(1.4, 3.7), (2.6, 3.7), (2.6, 4.3), (1.4, 4.3)])
    formation = unary_union([truck] + [Point(2.0 + gx, 4.0 + gy).buffer(radius)
                                       for gx, gy in grasps]).convex_hull
    for r in s.robots[4:]:
        disc = Point(r.pose[:2]).buffer(radius)
        assert not disc.intersects(formation)
        assert all(not disc.intersects(Polygon(o.polygon)) for o in s.obstacles)
    for a in s.robots:
        for b in s.robots:
            if a is not b:
                assert math.dist(a.pose[:2], b.pose[:2]) >= 2 * radius
    assert load_scenario(write(tmp_path, text)).robots == s.robots  # deterministic


# --- limits: what cannot run in bounded time and memory is refused ----

LAUGHS = "".join(
    f"l{k}: &l{k} [{', '.join([f'*l{k - 1}'] * 9)}]\n" for k in range(1, 10)
)
HOSTILE = [
    # (text, key or None, fragment of the message naming the limit)
    ("world: {size: [10000, 10000]}\n" + OBJECT + ROBOTS, "world.size",
     "2,500,000,000 timer-grid cells; at most 1,000,000"),
    ("world: {size: [20000, 8]}\n" + OBJECT + ROBOTS, "world.size", "at most 10000 m a side"),
    (BASE + "params: {sensor.angle_deg: 1.0e-9}\n", "params.sensor.angle_deg",
     "at least 1 deg (got 1e-09)"),
    (BASE + "params: {physics_hz: 1000000000}\n", "params.physics_hz",
     "at most 1000 Hz (got 1e+09)"),
    (BASE + "params: {cycle_s: 1000000}\n", "params.cycle_s", "at most 60 s"),
    (BASE + "params: {bin_deg: 1.0e-6}\n", "params.bin_deg", "at least 1 deg"),
    (BASE + "params: {C0: 1.0e+308}\n", "params.C0", "at most 1e+06 (got 1e+308)"),
    (BASE + "params: {C1: 1.0e+308}\n", "params.C1", "at most 1e+06"),
    (BASE + "params: {handle.C_surp: 1.0e+300}\n", "params.handle.C_surp", "at most"),
    ("duration: 1000000\n" + BASE, "duration", "333,334 cycles of cycle_s = 3 s; at most 10,000"),
    ("duration: 20000\n" + BASE + "params: {physics_hz: 1000}\n", "duration",
     "20,000,000 physics steps; at most 10,000,000"),
    ("seed: " + "9" * 30 + "\n" + BASE, "seed", "at most 2**63 - 1"),
    (WORLD + OBJECT + "robots: {count: 10001}\n", "robots.count", "at most 10,000 robots"),
    (WORLD + OBJECT + "robots: [{pose: [6, 6, 0]}]\n", "robots",
     "1 robot but the object needs at least 2 to be carried (object.min_holders)"),
    (BASE + "params: {min_holders: 5}\n", "params.object.min_holders",
     "only 4 grasp positions"),
    ("name: " + "n" * 201 + "\n" + BASE, "name", "at most 200 characters"),
    ("description: " + "d" * 100_001 + "\n" + BASE, "description", "at most 100,000 characters"),
    (BASE + "extra: {when: 2024-01-01}\n", "extra.when", "a date"),
    (BASE + "extra: {x: [1, .nan]}\n", "extra.x[1]", "cannot be written as JSON"),
    (BASE + "extra: {x: !!binary aGVsbG8=}\n", "extra.x", "a bytes"),
    (BASE + "extra: {x: !!set {a, b}}\n", "extra.x", "a set"),
    (BASE + "extra: {1: 2}\n", "extra", "not a string"),
    (BASE + "extra: {x: " + "1" * 5000 + "}\n", None, "invalid YAML: Exceeds the limit"),
    (BASE + "extra: {x: '" + "x" * 1_100_000 + "'}\n", "extra", "at most 1024 kB as JSON"),
    (BASE + "l0: &l0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]\n" + LAUGHS, None,
     "expands (anchors and aliases included) to more than 1,000,000 YAML nodes"),
    (BASE + "extra: &r {x: *r}\n", None, "recursive anchor"),
    (BASE + "extra: " + "[" * 80 + "]" * 80 + "\n", None, "nested deeper than 64 levels"),
]


@pytest.mark.parametrize(("text", "key", "fragment"), HOSTILE,
                         ids=[str(i) for i in range(len(HOSTILE))])
def test_hostile_values_are_refused_naming_the_limit(tmp_path: Path, text: str,
                                                     key: str | None, fragment: str) -> None:
    path = write(tmp_path, text, "bad.yaml")
    with pytest.raises(InputError) as info:
        load_scenario(path)
    err = info.value
    assert "\n" not in str(err)
    assert (err.file, err.key) == (str(path), key)
    assert fragment in err.message, err.message


def test_a_huge_file_is_refused_before_it_is_parsed(tmp_path: Path) -> None:
    """A 60 MB description: the size cap answers before YAML reads a byte of it."""
    path = tmp_path / "big.yaml"
    with path.open("w") as fh:
        fh.write(BASE + "description: ")
        fh.write("d" * 60_000_000)
    with pytest.raises(InputError, match="larger than 4 MB"):
        load_scenario(path)


def _ring(n: int, cx: float, cy: float, r_in: float, r_out: float) -> list[list[float]]:
    """A star (concave) of `n` vertices, alternating between two radii."""
    return [[round(cx + (r_out if k % 2 else r_in) * math.cos(2 * math.pi * k / n), 6),
             round(cy + (r_out if k % 2 else r_in) * math.sin(2 * math.pi * k / n), 6)]
            for k in range(n)]


def test_a_wall_of_10000_vertices_is_accepted_and_runs(tmp_path: Path) -> None:
    from cotransport import Simulation

    wall = {"type": "wall", "polygon": _ring(10_000, 8.0, 4.0, 0.5, 0.8)}
    data = {"world": {"size": [12, 8]}, "object": {"pose": [2, 4, 0], "goal": [5, 4]},
            "robots": {"count": 2}, "obstacles": [wall]}
    path = tmp_path / "star.yaml"
    path.write_text(__import__("json").dumps(data))  # JSON is YAML
    s = load_scenario(path)
    assert len(s.obstacles[0].polygon) == 10_000
    sim = Simulation(s, keep_records=True)
    for _ in range(2):
        sim.step()
    assert sim.finish("timeout", "test").trace.records
    wall["polygon"] = _ring(20_002, 8.0, 4.0, 0.5, 0.8)
    with pytest.raises(InputError, match=r"obstacles\[0\].polygon: at most 20,000 vertices"):
        scenario_from_dict(data)


def test_the_robot_cap_validates() -> None:
    """10,000 robots (the cap) are placed and checked with spatial indexes, not pairwise."""
    data = {"world": {"size": [120, 120]}, "object": {"pose": [60, 60, 0], "goal": [62, 60]},
            "robots": {"count": 10_000}}
    s = scenario_from_dict(data)
    assert len(s.robots) == 10_000 and len({r.pose[:2] for r in s.robots}) == 10_000
