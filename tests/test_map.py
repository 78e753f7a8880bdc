"""The map given beforehand (`map:`, Sec. VI-B "after being given the map in Fig. 12(a)
beforehand"): the schema's one-line errors, and what the planner knows from it at cycle 0.

A known wall is in the planner's obstacle map before any sensor has seen it (and the
handling route goes round it from the first cycle); an area the map says was searched
recently generates no search instance until its timers pass T_old; an area searched
longer ago than T_old is as good as unsearched.
"""

from __future__ import annotations

import io
from contextlib import redirect_stderr
from pathlib import Path

import pytest
import shapely

from cotransport import Simulation, load_scenario
from cotransport.cli import main
from cotransport.planner.core import Planner, PlannerSetup
from cotransport.scenario import describe, scenario_from_dict
from cotransport.spec import MapSpec, Scenario

BASE = """\
name: m
duration: 12
world: {size: [8.0, 6.0]}
object: {pose: [1.5, 3.0, 0.0], goal: [6.5, 3.0]}
robots: {count: 2}
"""

WALL = "{type: wall, pose: [4.0, 3.0, 0.0], size: [0.4, 1.6]}"


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "m.yaml"
    path.write_text(text, encoding="utf-8")
    return path


def _validate(path: Path) -> tuple[int, str]:
    err = io.StringIO()
    with redirect_stderr(err):
        code = main(["validate", str(path)])
    return code, err.getvalue()


@pytest.mark.parametrize(("entry", "key", "words"), [
    ("  obstacles:\n    - {type: wall, polygon: [[20, 20], [21, 20], [21, 21]]}",
     "map.obstacles[0]", "outside the workspace"),
    ("  obstacles:\n    - {type: box, pose: [7.9, 3.0, 0.0]}",
     "map.obstacles[0]", "outside the workspace"),
    ("  obstacles:\n    - {type: wall, pose: [1.5, 3.0, 0.0], size: [0.2, 0.2]}",
     "map.obstacles[0]", "overlaps the object"),
    ("  obstacles:\n    - {type: wall, pose: [1.8, 3.5, 0.0], size: [0.2, 0.2]}",
     "map.obstacles[0]", "overlaps robot r1"),
    ("  obstacles:\n    - {type: wal, pose: [4, 3, 0], size: [0.2, 0.2]}",
     "map.obstacles[0].type", "did you mean wall"),
    ("  obstacles:\n    - {type: wall, pose: [4, 3, 0]}",
     "map.obstacles[0]", "needs pose and size"),
    ("  obstacles:\n    - {type: wall, id: a, pose: [4, 3, 0], size: [1, 1]}\n"
     "    - {type: wall, id: a, pose: [6, 3, 0], size: [1, 1]}",
     "map.obstacles[1].id", "duplicate id"),
    ("  searched:\n    - {age: -1}", "map.searched[0].age", "zero or positive"),
    ("  searched:\n    - {age: 3 kg}", "map.searched[0].age", ""),
    ("  searched:\n    - {polygon: [[20, 20], [21, 20], [21, 21]], age: 3}",
     "map.searched[0]", "outside the workspace"),
    ("  searched:\n    - {pose: [1, 1, 0], age: 3}", "map.searched[0]", "pose and size"),
    ("  searched:\n    - {age: 3, when: 2}", "map.searched[0].when", "unknown key"),
    ("  searched:\n    - 5", "map.searched[0]", "mapping"),
    ("  seen:\n    - {age: 3}", "map.seen", "unknown key"),
])
def test_bad_map_entries_are_one_line_exit_2(tmp_path: Path, entry: str, key: str,
                                             words: str) -> None:
    code, err = _validate(_write(tmp_path, BASE + "map:\n" + entry + "\n"))
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert f"m.yaml: {key}: " in lines[0] and words in lines[0], lines[0]


def test_a_map_that_is_not_a_mapping(tmp_path: Path) -> None:
    code, err = _validate(_write(tmp_path, BASE + "map: 3\n"))
    assert code == 2 and "m.yaml: map: must be a mapping" in err, err


def _scenario(tmp_path: Path, map_text: str, obstacles: str = "") -> Scenario:
    return load_scenario(_write(tmp_path, BASE + obstacles + "map:\n" + map_text))


def test_the_map_is_read_into_the_spec(tmp_path: Path) -> None:
    s = _scenario(tmp_path, f"  obstacles:\n    - {WALL}\n    - {{type: box, pose: [5, 1, 0]}}\n"
                  "  searched:\n    - {age: 1 min}\n"
                  "    - {pose: [2, 3, 0], size: [2, 2], age: 5}\n")
    assert [(o.id, o.type) for o in s.map.obstacles] == [("map-wall1", "wall"),
                                                          ("map-box1", "box")]
    assert s.map.obstacles[1].size == (0.6, 0.4)  # the parameter box.size
    whole, rect = s.map.searched
    assert whole.age == 60.0 and shapely.Polygon(whole.polygon).area == pytest.approx(48.0)
    assert rect.age == 5.0 and shapely.Polygon(rect.polygon).area == pytest.approx(4.0)
    assert s.to_dict()["map"]["searched"][0]["age"] == 60.0
    assert "  map: 2 known obstacles (map-wall1, map-box1), 2 searched areas (ages 60, 5 s)" \
        in describe(s).splitlines()
    # No map: nothing known, and the header is as it was (no "map" key).
    plain = load_scenario(_write(tmp_path, BASE))
    assert not plain.map and "map" not in plain.to_dict()


def _first_record(s: Scenario) -> tuple[list[tuple[str, bool]], int, str]:
    """Cycle 0: the known obstacles (id, removable), the required search instances, and
    the object's status."""
    rec = Simulation(s, keep_records=True).run().trace.records[0]
    known = [(o.id, o.removable) for o in rec.known_obstacles]
    searches = sum(1 for i in rec.instances if i.task == "search" and i.required)
    return known, searches, rec.objects[0].status


def test_a_given_wall_is_known_at_cycle_0(tmp_path: Path) -> None:
    """The wall stands in the world and on the map: the planner knows it before any
    sensor has seen it, and routes the object round it from the first cycle."""
    s = _scenario(tmp_path, f"  obstacles:\n    - {WALL}\n    - {{type: box, pose: [5, 1, 0]}}\n",
                  obstacles=f"obstacles:\n  - {WALL}\n")
    known, _, _ = _first_record(s)
    assert known == [("map-wall1", False), ("map-box1", True)]
    rec = Simulation(s, keep_records=True).run().trace.records[0]
    assert any("route around unremovable map-wall1" in e for e in rec.events), rec.events
    # Without the map nothing is known at cycle 0: the sensors have not yet reported.
    known, _, _ = _first_record(load_scenario(_write(tmp_path, BASE + f"obstacles:\n  - {WALL}\n")))
    assert known == []


def test_no_search_where_the_map_says_searched_recently(tmp_path: Path) -> None:
    """Table I(a): a search instance is generated for cells older than T_old (90 s)."""
    _, fresh, status = _first_record(_scenario(tmp_path, "  searched:\n    - {age: 0}\n"))
    assert fresh == 0 and status != "stop_unsearched"
    _, young, _ = _first_record(_scenario(tmp_path, "  searched:\n    - {age: 80}\n"))
    assert young == 0
    _, old, _ = _first_record(_scenario(tmp_path, "  searched:\n    - {age: 100}\n"))
    _, none, _ = _first_record(load_scenario(_write(tmp_path, BASE)))
    assert old == none > 0  # older than T_old: as good as never searched


def test_a_searched_half_leaves_the_other_half_to_search(tmp_path: Path) -> None:
    """Only the instances' cells on the side the map does not cover are searched."""
    s = _scenario(tmp_path, "  searched:\n    - {polygon: [[0, 0], [1.5, 0], [1.5, 6], [0, 6]], "
                  "age: 0}\n")
    planner = Planner(PlannerSetup(world_size=s.world_size, objects=s.objects,
                                   params=s.params, tasks=s.tasks, given_map=s.map))
    timer = planner.belief.timer
    behind = timer.cx < 1.5
    assert (timer.age[behind] == 0.0).all() and (timer.age[~behind] == float("inf")).all()
    _, half, _ = _first_record(s)
    _, none, _ = _first_record(load_scenario(_write(tmp_path, BASE)))
    assert 0 < half < none


def test_overlapping_areas_the_latest_search_counts(tmp_path: Path) -> None:
    s = _scenario(tmp_path, "  searched:\n    - {age: 50}\n"
                  "    - {pose: [4, 3, 0], size: [2, 2], age: 10}\n    - {age: 70}\n")
    planner = Planner(PlannerSetup(world_size=s.world_size, objects=s.objects,
                                   params=s.params, given_map=s.map))
    timer = planner.belief.timer
    centre = (abs(timer.cx - 4) < 1) & (abs(timer.cy - 3) < 1)
    assert (timer.age[centre] == 10.0).all() and (timer.age[~centre] == 50.0).all()


def test_a_map_obstacle_named_like_a_detection_keeps_its_name(tmp_path: Path) -> None:
    """The planner names its detections ob1, ob2, ...: one of the map's may hold such a
    name, and the first detection then takes the next free one."""
    data = {"world": {"size": [8.0, 6.0]}, "duration": 6,
            "object": {"pose": [1.5, 3.0, 0.0], "goal": [6.5, 3.0]},
            "robots": {"count": 2},
            "obstacles": [{"type": "box", "pose": [3.0, 2.4, 0.0]}],
            "params": {"sensor.range": 2.0},
            "map": {"obstacles": [{"type": "wall", "id": "ob1",
                                   "pose": [6.0, 5.0, 0.0], "size": [0.4, 0.4]}]}}
    s = scenario_from_dict(data, file="m.yaml")
    recs = Simulation(s, keep_records=True).run().trace.records
    ids = {o.id for r in recs for o in r.known_obstacles}
    assert "ob1" in ids and len(ids) >= 2, ids


def test_planner_without_a_map_is_unchanged() -> None:
    """`given_map` None or empty: every timer starts at +inf, nothing is known."""
    s = load_scenario("experiment")
    for given in (None, MapSpec()):
        planner = Planner(PlannerSetup(world_size=s.world_size, objects=s.objects,
                                       params=s.params, given_map=given))
        assert (planner.belief.timer.age == float("inf")).all()
        assert not planner.obstacle_map.known


def test_a_given_box_in_the_way_is_a_displace_instance_at_cycle_0() -> None:
    """Table I(c): a displace instance for each known removable obstacle within R_c in the
    path. A box on the map is known before any sensor has seen it."""
    data = {"world": {"size": [8.0, 6.0]}, "duration": 6,
            "object": {"pose": [1.5, 3.0, 0.0], "goal": [6.5, 3.0]},
            "robots": {"count": 2},
            "obstacles": [{"type": "box", "pose": [3.5, 3.0, 0.0]}]}
    given = {**data, "map": {"obstacles": [{"type": "box", "pose": [3.5, 3.0, 0.0]}]}}
    first = {}
    for name, d in (("unknown", data), ("given", given)):
        rec = Simulation(scenario_from_dict(d, file="m.yaml"),
                         keep_records=True).run().trace.records[0]
        first[name] = [i.id for i in rec.instances if i.task == "displace"]
    assert first == {"unknown": [], "given": ["d-map-box1"]}
