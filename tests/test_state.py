"""Each run owns its state: several runs in one process, interleaved cycle by cycle, give
the traces they give alone and share no mutable object; running leaves no module-level
state changed; a run's random streams are derived once and each handed to one taker."""

from __future__ import annotations

import enum
import functools
import sys
import types
from collections import deque
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from shapely.geometry.base import BaseGeometry

from cotransport import Simulation, load_scenario
from cotransport.planner.assigners import registered_assigners
from cotransport.planner.tasks.base import registered_tasks
from cotransport.spec import STREAMS, Scenario, Streams, streams
from cotransport.trace import without_wall_clock

SMALL = Path(__file__).parent / "data" / "small.yaml"
#: Cycles each run is compared over: past the first detections, pushes and grasps.
CYCLES = 40


def _step(sim: Simulation) -> dict[str, Any] | None:
    return without_wall_clock(sim.step()) if not sim.done and sim.cycle < CYCLES else None


def alone(scenario: Scenario) -> list[dict[str, Any]]:
    sim = Simulation(scenario)
    out = []
    while (rec := _step(sim)) is not None:
        out.append(rec)
    return out


def interleaved(*scenarios: Scenario) -> tuple[list[Simulation], list[list[dict[str, Any]]]]:
    """The runs side by side in this process, one cycle of each in turn."""
    sims = [Simulation(s) for s in scenarios]
    out: list[list[dict[str, Any]]] = [[] for _ in sims]
    going = True
    while going:
        going = False
        for sim, recs in zip(sims, out, strict=True):
            rec = _step(sim)
            if rec is not None:
                recs.append(rec)
                going = True
    return sims, out


# --- what is reachable from a run --------------------------------------------------------

_IMMUTABLE = (str, bytes, int, float, complex, bool, type(None), range, np.generic,
              BaseGeometry, enum.Enum, type, types.ModuleType, types.FunctionType,
              types.BuiltinFunctionType, types.MethodType, functools.partial)


def _children(obj: Any) -> Iterator[Any]:
    if isinstance(obj, dict):
        yield from obj.keys()
        yield from obj.values()
    elif isinstance(obj, list | tuple | set | frozenset | deque):
        yield from obj
    elif isinstance(obj, types.MappingProxyType):
        yield from obj.values()
    elif type(obj).__module__.startswith(("pymunk", "numpy", "scipy", "highspy")):
        return  # opaque: counted as itself, not walked into
    else:
        yield from getattr(obj, "__dict__", {}).values()
        for cls in type(obj).__mro__:
            for name in getattr(cls, "__slots__", ()):
                if isinstance(name, str) and hasattr(obj, name):
                    yield getattr(obj, name)
        if hasattr(obj, "maps"):  # a ChainMap
            yield from obj.maps


def mutable_objects(*roots: Any) -> dict[int, Any]:
    """Every object reachable from `roots` that could change (by identity): containers,
    arrays, generators and instances; not strings, numbers, geometries (immutable in
    shapely 2), classes, functions or modules."""
    seen: dict[int, Any] = {}
    todo = list(roots)
    while todo:
        obj = todo.pop()
        if isinstance(obj, _IMMUTABLE) or id(obj) in seen:
            continue
        seen[id(obj)] = obj
        todo.extend(_children(obj))
    return {k: v for k, v in seen.items()
            if not isinstance(v, tuple | frozenset) or isinstance(v, list)}


def _module_globals() -> set[int]:
    """What `cotransport`'s modules hold at module level (checked on its own below)."""
    return {id(v) for name, m in list(sys.modules.items())
            if name == "cotransport" or name.startswith("cotransport.")
            for v in vars(m).values()}


def test_interleaved_runs_give_the_traces_they_give_alone() -> None:
    sim1, sim3 = load_scenario("sim1"), load_scenario("sim3")
    _, together = interleaved(sim1, sim3)
    assert together == [alone(sim1), alone(sim3)]
    assert [len(t) for t in together] == [CYCLES, CYCLES]
    assert together[0] != together[1]


def test_two_runs_of_one_scenario_side_by_side_are_the_run_alone() -> None:
    """The experiment (noise and drift: every stream drawn on), one `Scenario` object
    for both, and a two-object run beside another: all as alone, and the two copies
    the same run."""
    experiment = load_scenario("experiment")
    _, together = interleaved(experiment, experiment)
    want = alone(experiment)
    assert together == [want, want]
    two, sim2 = load_scenario("two-objects"), load_scenario("sim2")
    _, together = interleaved(two, sim2)
    assert together == [alone(two), alone(sim2)]


def test_side_by_side_runs_share_no_mutable_object() -> None:
    """Two runs of one scenario, after some cycles: nothing reachable from the one run
    that could change is reachable from the other, but the scenario they were given
    (read-only input) and what the modules hold (constants and plugin registries)."""
    scenario = load_scenario("sim3")
    (a, b), _ = interleaved(scenario, scenario)
    given = set(mutable_objects(scenario)) | _module_globals()
    ours = mutable_objects(a)
    theirs = mutable_objects(b)
    assert len(ours) > 300  # the walk does reach the planner's state
    for what in (a.planner.cache, a.planner.cache.geometry, a.planner.obstacle_map,
                 a.planner.belief, a.streams, a.link, a.fleet):
        assert id(what) in ours
    shared = {k: v for k, v in ours.items() if k in theirs and k not in given}
    assert not shared, [type(v).__name__ for v in shared.values()][:10]
    assert a.planner.cache is not b.planner.cache
    assert a.planner.cache.geometry is not b.planner.cache.geometry
    assert len(a.planner.cache.geometry) and len(b.planner.cache.geometry)


# --- module-level state ------------------------------------------------------------------


def _state(value: Any, depth: int = 0) -> Any:
    """A comparable picture of a module-level value that could hold run data."""
    if hasattr(value, "cache_info"):  # functools caches
        return ("cache", value.cache_info().currsize)
    if depth > 4:
        return ("deep", id(value))
    if isinstance(value, dict | types.MappingProxyType):
        return ("dict", {k: _state(v, depth + 1) for k, v in value.items()})
    if isinstance(value, list | deque | tuple):
        return (type(value).__name__, [_state(v, depth + 1) for v in value])
    if isinstance(value, set | frozenset):
        return ("set", sorted(map(repr, value)))
    if isinstance(value, np.ndarray):
        return ("array", value.tobytes())
    if isinstance(value, bytearray):
        return ("bytes", bytes(value))
    if type(value).__module__.startswith("cotransport") and hasattr(value, "__dict__") \
            and not isinstance(value, type):
        return ("instance", _state(vars(value), depth + 1))
    return ("value", id(value))


def module_state() -> dict[tuple[str, str], Any]:
    return {(name, key): _state(v) for name, m in sorted(sys.modules.items())
            if name == "cotransport" or name.startswith("cotransport.")
            for key, v in vars(m).items() if not key.startswith("__")}


def test_running_leaves_no_module_level_state_changed() -> None:
    """After a first run (plugins loaded, tables read), another run of other scenarios
    changes nothing any `cotransport` module holds: the planner's caches, counters and
    streams are the run's own."""
    registered_tasks(), registered_assigners()
    sim = Simulation(load_scenario(SMALL))
    for _ in range(3):
        sim.step()
    before = module_state()
    scanned = {name for name, _ in before}
    assert {"cotransport.planner.belief", "cotransport.planner.core", "cotransport.geometry",
            "cotransport.routing.disc", "cotransport.routing.cache",
            "cotransport.planner.tasks.search"} <= scanned
    for scenario in (load_scenario("sim3"), load_scenario("two-objects")):
        sim = Simulation(scenario)
        for _ in range(15):
            sim.step()
    after = module_state()
    changed = sorted(k for k in before.keys() | after.keys() if before.get(k) != after.get(k))
    assert not changed


# --- the random streams ------------------------------------------------------------------


def test_a_runs_streams_are_derived_once_and_each_handed_to_one_taker() -> None:
    sim = Simulation(load_scenario("experiment"))
    # The fleet, the fault link and the assigner have taken theirs.
    for name in ("sensing", "odometry", "sensor_miss", "message_loss", "assigner"):
        with pytest.raises(ValueError, match="handed out already"):
            sim.streams.take(name)
    # What nobody draws on is still there, as the seed gives it.
    left = sim.streams.take("scenario")
    assert left.random() == streams(sim.scenario.seed)["scenario"].random()
    own = Streams(7)
    assert [own.take(n).random() for n in STREAMS] == [g.random() for g in streams(7).values()]
    with pytest.raises(KeyError, match="no random stream"):
        Streams(7).take("weather")
    assert Simulation(load_scenario("experiment")).streams is not sim.streams
