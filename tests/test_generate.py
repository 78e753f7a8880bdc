"""The world generator: reproducible, varied, valid and solvable worlds."""

from __future__ import annotations

import itertools
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import shapely
import shapely.affinity
from shapely.geometry import LineString, Point, Polygon

import cotransport
from cotransport.errors import InputError
from cotransport.params import defaults
from cotransport.scenario import load_scenario, scenario_from_dict
from cotransport.worldgen import (
    FAMILIES,
    GenerateError,
    check_range,
    generate,
    generate_world,
    parse_range,
    scenario_route,
)
from cotransport.worldgen.cspace import minkowski_convex

BATCH = [(fam, seed) for fam in ("few", "many", "cluttered", "walled", "noisy", "mixed", "small",
                                 "any") for seed in range(5)]


@pytest.fixture(scope="module")
def batch() -> dict[tuple[str, int], cotransport.worldgen.GeneratedWorld]:
    return {(fam, seed): generate_world(seed, family=fam) for fam, seed in BATCH}


def cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "cotransport", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=300)


def true_formation(scenario: cotransport.Scenario, at: tuple[float, float]) -> Polygon:
    """The truck and round robot discs at every grasp position, placed at `at`."""
    p = scenario.params
    pose = (at[0], at[1], scenario.object_pose[2])
    c, s = np.cos(pose[2]), np.sin(pose[2])
    hl, hw = p["object.size"][0] / 2, p["object.size"][1] / 2
    truck = Polygon([(at[0] + c * dx - s * dy, at[1] + s * dx + c * dy)
                     for dx, dy in ((-hl, -hw), (hl, -hw), (hl, hw), (-hl, hw))])
    discs = [Point(at[0] + c * gx - s * gy, at[1] + s * gx + c * gy).buffer(p["robot.radius"], 16)
             for gx, gy in p["object.grasp_positions"]]
    return shapely.union_all([truck, *discs])


def test_same_seed_same_file_and_different_seeds_differ() -> None:
    a = generate_world(7, family="mixed")
    b = generate_world(7, family="mixed")
    assert a.yaml_text("w.yaml") == b.yaml_text("w.yaml")
    assert generate(7, family="mixed") == generate(7, family="mixed")
    texts = {generate_world(s, family="mixed").yaml_text("w.yaml") for s in range(6)}
    assert len(texts) == 6
    # The family is part of the seed, and --noise leaves the layout alone.
    assert generate_world(7, family="few").data["world"] != a.data["world"] or \
        generate_world(7, family="few").data["object"] != a.data["object"]
    quiet, noisy = generate_world(4, family="few", noise=False), generate_world(4, family="few",
                                                                                 noise=True)
    assert quiet.data["obstacles"] == noisy.data["obstacles"]
    assert "params" not in quiet.data and noisy.data["params"]["sensor.position_noise"] > 0


def test_every_generated_world_validates_and_its_route_is_free(batch) -> None:
    for (fam, seed), world in batch.items():
        scenario = scenario_from_dict(world.data, file=f"{fam}-{seed}")
        route = scenario_route(scenario)
        assert route is not None, (fam, seed)
        assert route.length == pytest.approx(world.route.length, abs=1e-6)
        assert route.points[0] == pytest.approx(scenario.object_pose[:2])
        assert route.points[-1] == pytest.approx(scenario.goal)
        assert np.hypot(*np.subtract(scenario.object_pose[:2], scenario.goal)) >= 2.0
        # Independently of the C-space: the true formation (round discs) swept along the
        # route stays inside the workspace and clear of every wall.
        walls = shapely.union_all([Polygon(o.polygon) for o in scenario.obstacles
                                   if o.type == "wall"])
        inside = shapely.box(0, 0, *scenario.world_size).buffer(1e-6)
        line = LineString(route.points)
        template = true_formation(scenario, (0.0, 0.0))
        placed = []
        for d in np.linspace(0.0, line.length, max(2, int(line.length / 0.1))):
            p = line.interpolate(d)
            placed.append(shapely.transform(template, lambda c, p=p: c + np.array([p.x, p.y])))
        assert shapely.covers(inside, placed).all(), (fam, seed)
        if not walls.is_empty:
            hit = shapely.intersection(walls, placed)
            assert shapely.area(hit).max() < 1e-6, (fam, seed)
        assert scenario.duration >= world.ideal_time_s


def test_solvability_rejects_a_wall_cutting_the_workspace_in_two() -> None:
    base = {"world": {"size": [12.0, 8.0]}, "object": {"pose": [2.0, 4.0, 0.0],
                                                        "goal": [10.0, 4.0]},
            "robots": {"count": 4}}

    def route_with(obstacles: list) -> object:
        return scenario_route(scenario_from_dict({**base, "obstacles": obstacles}))

    assert route_with([]) is not None and route_with([]).length == pytest.approx(8.0)
    cut = {"type": "wall", "polygon": [[5.8, -1], [6.2, -1], [6.3, 9], [5.9, 9]]}
    assert route_with([cut]) is None
    # A gap the truck fits but the formation (1.4 m deep with its robots) does not.
    narrow = [{"type": "wall", "pose": [6.0, 1.5, 0.0], "size": [0.4, 3.0]},
              {"type": "wall", "pose": [6.0, 6.15, 0.0], "size": [0.4, 3.7]}]  # gap 3.0-4.3
    assert route_with(narrow) is None
    wide = [{"type": "wall", "pose": [6.0, 1.2, 0.0], "size": [0.4, 2.4]},
            {"type": "wall", "pose": [6.0, 6.5, 0.0], "size": [0.4, 3.0]}]  # gap 2.4-5.0
    route = route_with(wide)
    assert route is not None and route.length == pytest.approx(8.0)
    # A U-shaped wall whose mouth faces away: the route goes round it, not through it.
    u = {"type": "wall", "polygon": [[5, 2], [7, 2], [7, 6], [5, 6], [5, 5.6], [6.6, 5.6],
                                     [6.6, 2.4], [5, 2.4]]}
    route = route_with([u])
    assert route is not None and route.length > 8.5


def test_minkowski_sum_is_exact_for_a_concave_polygon() -> None:
    ell = Polygon([(0, 0), (3, 0), (3, 1), (1, 1), (1, 3), (0, 3)])
    square = shapely.box(-0.25, -0.25, 0.25, 0.25)
    exact = ell.buffer(0.25, join_style="mitre")  # for axis-aligned shapes and a square
    assert minkowski_convex(ell, square).symmetric_difference(exact).area < 1e-9


def test_counts_and_ranges_are_honoured() -> None:
    for seed in range(3):
        w = generate_world(seed, robots=7, boxes=5, walls=3, size=12)
        s = w.scenario()
        assert len(s.robots) == 7
        assert sum(o.type == "box" for o in s.obstacles) == 5
        assert sum(o.type == "wall" for o in s.obstacles) == 3
        assert max(s.world_size) == 12.0
        r = generate_world(seed, robots=(2, 3), boxes=(0, 1), walls=(1, 2), size=(8, 9))
        s = r.scenario()
        assert 2 <= len(s.robots) <= 3 and 1 <= sum(o.type == "wall" for o in s.obstacles) <= 2
        assert 8.0 <= max(s.world_size) <= 9.0


def test_walls_include_concave_and_many_vertex_polygons(batch) -> None:
    polys = [Polygon(o.polygon) for w in batch.values() for o in w.scenario().obstacles
             if o.type == "wall"]
    concave = [p for p in polys if p.convex_hull.area - p.area > 1e-3]
    many = [p for p in polys if len(p.exterior.coords) > 100]
    triangles = [p for p in polys if len(p.exterior.coords) == 4]
    assert len(concave) >= 5 and len(many) >= 2 and polys
    assert len({len(p.exterior.coords) for p in polys}) >= 10, "vertex counts should vary"
    del triangles  # (a triangle may or may not come up; the convex kind allows it)


def test_robots_beyond_the_grasp_positions_and_placement_modes(batch) -> None:
    grasps = len(defaults()["object.grasp_positions"])
    worlds = [w for (fam, _), w in batch.items() if fam == "many"]
    assert any(len(w.scenario().robots) > grasps for w in worlds)
    for w in worlds:
        assert isinstance(w.data["robots"], list) or len(w.scenario().robots) <= grasps
    modes = {w.data["extra"]["generator"]["robots"] for w in batch.values()}
    assert modes == {"beside", "scattered", "both"}
    box_modes = set(itertools.chain.from_iterable(w.data["extra"]["generator"]["boxes"]
                                                  for w in batch.values()))
    assert box_modes == {"path", "beside", "cluster", "wall", "random"}


def test_noise_family_turns_on_noise_drift_and_localisation(batch) -> None:
    for seed in range(5):
        data = batch[("noisy", seed)].data
        assert data["params"]["sensor.position_noise"] > 0
        if data["params"].get("odometry.drift", 0) > 0:
            assert data["params"]["odometry.landmark_correction"] is True
            assert "localize" in data["tasks"]
    assert all("params" not in batch[("few", s)].data for s in range(5))


def test_bad_ranges_are_one_line_errors() -> None:
    with pytest.raises(GenerateError, match="--robots: range 5-2 is empty"):
        parse_range("robots", "5-2")
    with pytest.raises(GenerateError, match="--walls: must lie within 0-30"):
        check_range("walls", 31, (0, 5))
    with pytest.raises(GenerateError, match="expected A-B or a number"):
        parse_range("boxes", "lots")
    with pytest.raises(GenerateError, match="--family: unknown family 'huge'"):
        generate_world(1, family="huge")
    with pytest.raises(InputError, match="do not fit"):
        generate_world(1, robots=64, boxes=100, size=4)
    assert parse_range("size", "6-30") == (6.0, 30.0) and parse_range("robots", "3") == (3, 3)
    assert set(FAMILIES) >= {"few", "many", "cluttered", "walled", "noisy", "mixed"}


def test_cli_generate_writes_a_file_validate_accepts(tmp_path: Path) -> None:
    out = tmp_path / "w.yaml"
    res = cli("generate", "--seed", "5", "--family", "walled", "--robots", "6", "-o", str(out))
    assert res.returncode == 0, res.stderr
    text = out.read_text()
    command = f"cotransport generate --seed 5 --family walled --robots 6 -o {out}"
    assert command in text.splitlines()[1]
    assert load_scenario(out).name == "w" and len(load_scenario(out).robots) == 6
    res = cli("validate", str(out))
    assert res.returncode == 0 and "valid" in res.stdout
    # The header's command writes the same file again.
    again = tmp_path / "again.yaml"
    res = cli(*command.replace(str(out), str(again)).split()[1:])
    assert res.returncode == 0 and again.read_text() == text.replace(str(out), str(again))
    res = cli("generate", "--seed", "5", "--robots", "5-2", "-o", str(tmp_path / "bad.yaml"))
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "--robots" in res.stderr
    assert "Traceback" not in res.stderr and not (tmp_path / "bad.yaml").exists()
    res = cli("generate", "--seed", "-3", "-o", str(tmp_path / "bad.yaml"))
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "--seed" in res.stderr
