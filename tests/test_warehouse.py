"""The warehouse family: valid, solvable, sized by the team; the
committed warehouse scenarios; warehouse-32 runs."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import shapely
from shapely.geometry import LineString, Point, Polygon

import cotransport
from cotransport import Simulation, load_scenario
from cotransport.params import defaults
from cotransport.scenario import MAX_GRID_CELLS
from cotransport.worldgen import GenerateError, generate, generate_world
from cotransport.worldgen.cspace import formation_route
from cotransport.worldgen.warehouse import FLOOR_PER_ROBOT, floor_size, grid_cells, layout

ROOT = Path(__file__).resolve().parents[1]
SEEDS = [(0, 16, None), (1, 24, 6), (2, 32, 8)]  # seed, robots, objects (None: a quarter)


@pytest.fixture(scope="module")
def worlds() -> list[cotransport.worldgen.GeneratedWorld]:
    return [generate_world(seed, family="warehouse", robots=n, objects=k)
            for seed, n, k in SEEDS]


def swept_formation_is_free(scenario: cotransport.Scenario, start: tuple[float, float],
                            points: tuple[tuple[float, float], ...]) -> bool:
    """The true formation (truck, round discs at every hole) swept along the route stays
    inside the floor and off every rack: independent of the C-space."""
    p = scenario.params
    hl, hw = p["object.size"][0] / 2, p["object.size"][1] / 2
    template = shapely.union_all([shapely.box(-hl, -hw, hl, hw)] + [
        Point(gx, gy).buffer(p["robot.radius"], 16) for gx, gy in p["object.grasp_positions"]])
    racks = shapely.union_all([Polygon(o.polygon) for o in scenario.obstacles
                               if o.type == "wall"])
    inside = shapely.box(0, 0, *scenario.world_size).buffer(1e-6)
    line = LineString(points)
    assert line.coords[0] == pytest.approx(start)
    along = [line.interpolate(d) for d in np.linspace(0.0, line.length,
                                                      max(2, int(line.length / 0.1)))]
    placed = [shapely.transform(template, lambda c, q=q: c + np.array([q.x, q.y]))
              for q in along]
    return bool(shapely.covers(inside, placed).all()
                and shapely.area(shapely.intersection(racks, placed)).max() < 1e-6)


def test_generated_warehouses_are_valid_and_every_object_is_solvable(worlds) -> None:
    for (seed, n, k), world in zip(SEEDS, worlds, strict=True):
        s = world.scenario()
        objects = s.objects
        assert len(s.robots) == n and len(objects) == (k or n // 4)
        assert sum(o.type == "box" for o in s.obstacles) == len(objects)  # one an object
        racks = [Polygon(o.polygon) for o in s.obstacles if o.type == "wall"]
        assert len(racks) >= 8 and all(o.pose[2] == 0.0 for o in objects)
        assert len(world.routes) == len(objects)
        for ob, route in zip(objects, world.routes, strict=True):
            # The generator's route (in a window) is a route of the whole floor: the
            # whole floor's shortest is no longer, and the formation sweeps it freely.
            whole = formation_route(s.world_size, racks, s.params, ob.pose, ob.goal)
            assert whole is not None, (seed, ob.name)
            assert whole.length <= route.length + 1e-6
            assert route.length == pytest.approx(whole.length, rel=1e-6), (seed, ob.name)
            assert route.points[-1] == pytest.approx(ob.goal)
            assert swept_formation_is_free(s, ob.pose[:2], route.points), (seed, ob.name)
            assert math.dist(ob.pose[:2], ob.goal) >= 2.0
        # Some routes turn round the racks (a goal in another aisle than the dock's).
        assert any(len(r.points) > 2 for r in world.routes), seed
        assert s.duration >= world.ideal_time_s


def test_same_seed_same_world_and_noise_keeps_the_layout() -> None:
    a = generate_world(3, family="warehouse", robots=20)
    assert a.yaml_text("w.yaml") == generate_world(3, family="warehouse",
                                                   robots=20).yaml_text("w.yaml")
    assert generate(3, family="warehouse", robots=20) == a.scenario()
    assert generate_world(4, family="warehouse", robots=20).data["robots"] != a.data["robots"]
    noisy = generate_world(3, family="warehouse", robots=20, noise=True)
    assert noisy.data["obstacles"] == a.data["obstacles"]
    assert noisy.data["robots"] == a.data["robots"]
    assert noisy.data["params"]["sensor.position_noise"] > 0 and "params" not in a.data


def test_the_floor_grows_with_the_team() -> None:
    cell = float(defaults()["grid.cell"])
    for n in (16, 32, 64, 128, 256, 512, 1000, 1900):
        m, aisles = layout(n, n // 4)
        w, h = floor_size(m, aisles)
        assert m * (2 * aisles - 1) >= n // 4  # a dock slot per object
        assert 0.5 <= w / h <= 2.0
        if n >= 64:  # below, a whole rack block is more than the team's share
            assert 0.7 * FLOOR_PER_ROBOT <= w * h / n <= 1.4 * FLOOR_PER_ROBOT, n
        assert grid_cells((w, h), cell) <= MAX_GRID_CELLS
    # More objects than the floor has docks for: the floor grows to hold them.
    m, aisles = layout(16, 40)
    assert m * (2 * aisles - 1) >= 40


def test_bad_warehouse_arguments_are_one_line_errors() -> None:
    with pytest.raises(GenerateError, match="--objects: applies to --family warehouse only"):
        generate_world(1, family="few", objects=2)
    with pytest.raises(GenerateError, match="--walls: does not apply to --family warehouse"):
        generate_world(1, family="warehouse", walls=3)
    with pytest.raises(GenerateError, match="--objects: 20 objects for 16 robots"):
        generate_world(1, family="warehouse", robots=16, objects=20)
    with pytest.raises(GenerateError, match="--robots: must lie within 2-1900"):
        generate_world(1, family="warehouse", robots=5000)


def test_cli_generates_a_warehouse_validate_accepts(tmp_path: Path) -> None:
    out = tmp_path / "w.yaml"
    res = subprocess.run([sys.executable, "-m", "cotransport", "generate", "--family",
                          "warehouse", "--robots", "20", "--objects", "4", "--seed", "2", "-o",
                          str(out)], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert (f"cotransport generate --seed 2 --family warehouse --robots 20 --objects 4 -o {out}"
            in out.read_text().splitlines()[1])
    s = load_scenario(out)
    assert len(s.robots) == 20 and len(s.objects) == 4
    res = subprocess.run([sys.executable, "-m", "cotransport", "generate", "--seed", "2",
                          "--objects", "4", "-o", str(tmp_path / "bad.yaml")],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 2 and "--objects" in res.stderr and "Traceback" not in res.stderr


@pytest.mark.parametrize(("name", "robots", "objects"), [("warehouse-32", 32, 8),
                                                         ("warehouse-1000", 1000, 250)])
def test_committed_warehouses_are_the_generators_and_valid(name: str, robots: int,
                                                           objects: int) -> None:
    path = ROOT / "scenarios" / f"{name}.yaml"
    lines = path.read_text().splitlines()
    command = (f"cotransport generate --seed 1 --family warehouse --robots {robots} "
               f"--objects {objects} -o scenarios/{name}.yaml")
    assert lines[0] == "# yaml-language-server: $schema=scenario.schema.json"
    assert lines[2] == f"#   {command}"
    s = load_scenario(path)
    assert len(s.robots) == robots and len(s.objects) == objects
    if robots <= 32:  # the 1,000's takes a minute to draw
        world = generate_world(1, family="warehouse", robots=robots, objects=objects)
        assert world.yaml_text(f"scenarios/{name}.yaml") == path.read_text()


def test_warehouse_32_runs_a_few_cycles() -> None:
    """Not to the goal (the motion planners are slow at this size today);
    two cycles of all eight objects, each with its status, and the planning time's parts."""
    sim = Simulation(load_scenario("warehouse-32"))
    for _ in range(2):
        record = sim.step()
        assert not sim.done
        assert [o.name for o in record.objects] == [f"o{k}" for k in range(1, 9)]
        assert all(o.status for o in record.objects)
        wall = record.to_dict()["wall"]
        parts = sum(wall[k] for k in ("integration_s", "templates_s", "weights_s",
                                      "assignment_s", "motion_s"))
        assert parts == pytest.approx(wall["planning_time_s"], abs=1e-4)
        assert wall["assignment_s"] >= wall["solver_time_s"] - 1e-6
    assert sim.t == pytest.approx(2 * sim.params["cycle_s"])
    assert any(r.task for r in record.robots)  # somebody is doing something


def test_the_robots_discs_are_built_once_and_follow_the_poses() -> None:
    """Belief.robot_discs (a disc per robot per path was quadratic): the discs a
    motion planner built per call, robot `but` left out, shared by every object's belief
    (through the run's cache), rebuilt when a robot moves (as the planner says)."""
    from cotransport.planner.belief import Belief, ObstacleMap, RobotState, TimerGrid
    from cotransport.planner.cache import PlanCache

    robots = {f"r{k}": RobotState(f"r{k}", (1.0 + k, 2.0 + 0.5 * k, 0.3)) for k in range(5)}
    cache = PlanCache()

    def belief(index: int) -> Belief:
        return Belief(t=0.0, cycle=0, world_size=(12.0, 8.0), object_pose=(6.0, 4.0, 0.0),
                      object_size=(1.2, 0.6), goal=(10.0, 4.0), robots=robots,
                      timer=TimerGrid((12.0, 8.0), 0.2),
                      obstacles=ObstacleMap((0.6, 0.4), 0.1, 0.3), robot_radius=0.2,
                      index=index, cache=cache)

    group = [belief(0), belief(1)]
    for b in group:
        b.group = group
    want = [Point(r.position).buffer(0.2, quad_segs=2) for r in robots.values() if r.id != "r2"]
    got = group[1].robot_discs(0.2, 2, but="r2")
    assert [shapely.to_wkb(g) for g in got] == [shapely.to_wkb(g) for g in want]
    assert group[0].robot_discs(0.2, 2)[0] is got[0]  # one build for both objects
    assert len(group[0].robot_discs(0.2, 2)) == 5
    robots["r0"].pose = (7.0, 7.0, 0.0)
    cache.moved()
    moved = group[0].robot_discs(0.2, 2, but="r4")
    assert moved[0].equals(Point(7.0, 7.0).buffer(0.2, quad_segs=2))
    big = group[0].robot_discs(0.45, 4, but="r0")
    assert [shapely.to_wkb(g) for g in big] == [
        shapely.to_wkb(Point(r.position).buffer(0.45, quad_segs=4))
        for r in robots.values() if r.id != "r0"]


def test_every_shipped_scenario_is_named_after_its_file() -> None:
    """A shipped scenario reports its own name (a generated file carries no `name:`, so
    its stem names it: `warehouse-32`, not the generator's `gen-warehouse-32-1`)."""
    from cotransport import shipped

    names = shipped.names()
    assert "warehouse-32" in names
    for name in names:
        if name == "warehouse-1000":  # a minute to read; its file has no `name:` either
            assert "\nname:" not in (ROOT / "scenarios" / f"{name}.yaml").read_text()
            continue
        assert load_scenario(name).name == name
