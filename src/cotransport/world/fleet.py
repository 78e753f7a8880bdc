"""The simulated fleet: the physics and one ZEN driver per robot, stepped together.

Sec. II-A, Step 7: the robots execute their commands for one sampling cycle (3.0 s,
Table II). This is `cotransport.driver.Fleet` with pymunk as the clock; a real fleet would
wait for the wall clock instead (only the time driver differs).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from cotransport.driver import Fleet
from cotransport.faults import loss_probability
from cotransport.record import Motion, TrueObstacle, TrueRobot, Truth
from cotransport.spec import Scenario, Streams
from cotransport.world.physics import PhysicsWorld
from cotransport.world.zen import SimZenDriver


class SimFleet(Fleet):
    """`Fleet` over a `PhysicsWorld`: every physics step, each driver sets its base's
    velocity, the space steps, then each driver integrates odometry and shoots if due."""

    def __init__(self, scenario: Scenario, streams: Streams | None = None) -> None:
        """`streams`: the run's (`Simulation` hands out one set per run); None: the
        scenario's seed's own, for a fleet used on its own."""
        self.scenario = scenario
        self.world = PhysicsWorld(scenario)
        rngs = streams if streams is not None else Streams(scenario.seed)
        n = len(scenario.robots)
        # One child stream per robot: a robot's noise does not depend on the others' work.
        odometry = rngs.take("odometry").spawn(n)
        sensing = rngs.take("sensing").spawn(n)
        missing = rngs.take("sensor_miss").spawn(n)
        faults = scenario.faults
        self.drivers: dict[str, SimZenDriver] = {}
        for i, spec in enumerate(scenario.robots):
            miss = loss_probability(faults, "sensor_miss", spec.id)
            self.drivers[spec.id] = SimZenDriver(
                spec.id, self.world, scenario.params, odometry[i], sensing[i],
                miss_p=miss, miss_rng=np.random.default_rng(missing[i]) if miss > 0 else None,
            )
        self.time = 0.0
        #: Breakdowns still to come, (time, robot id) in time order (cotransport.faults).
        self._breakdowns = sorted((f.start, f.robot) for f in faults
                                  if f.kind == "breakdown" and f.robot is not None)
        self.fault_events: list[str] = []  # since the last `drain_faults`
        self._break_due(0.0)
        # Pose samples within a cycle (the trace's truth.motion): every this many physics
        # steps; 0 for none.
        hz = float(scenario.params.get("trace.motion_hz", 0.0))
        self.sample_every = max(1, round(1.0 / (hz * self.world.dt))) if hz > 0 else 0
        self._samples: list[tuple[Any, ...]] = []

    def _break_due(self, now: float) -> None:
        while self._breakdowns and self._breakdowns[0][0] <= now + 1e-9:
            _, rid = self._breakdowns.pop(0)
            held = self.drivers[rid].break_down()
            self.fault_events.append(f"{rid} broke down" + (" and let go of the object"
                                                            if held else ""))

    def drain_faults(self) -> list[str]:
        """The fault events since the last call (for the trace)."""
        events, self.fault_events = self.fault_events, []
        return events

    def advance(self, duration: float, on_step: Callable[[], None] | None = None) -> None:
        """Run round(duration * physics_hz) physics steps (Step 7 of the cycle).

        `on_step`, if given, is called after every physics step (recording, tests).
        """
        world = self.world
        n = round(duration / world.dt)
        drivers = list(self.drivers.values())
        for d in drivers:
            d.begin_cycle(n)
        dt = world.dt
        every = self.sample_every
        self._samples = [self._poses()] if every else []
        for k in range(n):
            for d in drivers:
                d.control(dt)
            world.step()
            for d in drivers:
                d.after_step()
            if self._breakdowns:
                self._break_due(self.time + (k + 1) * dt)
            if every and (k + 1) % every == 0:
                self._samples.append(self._poses())
            if on_step is not None:
                on_step()
        self.time += n * dt

    def _poses(self) -> tuple[Any, ...]:
        w = self.world
        return (w.truck_pose(), [d.true_pose() for d in self.drivers.values()],
                {bid: w.box_pose(bid) for bid in w.box_ids},
                [w.truck_pose(k) for k in range(1, len(w.trucks))])

    def drain_motion(self) -> Motion | None:
        """The true poses sampled during the last `advance`, for the trace's
        `truth.motion` (docs/trace.md); None when sampling is off or nothing ran.

        Sample k is at the cycle's start + k * dt. Poses to the millimetre and the
        milliradian; a box is listed only if it moved (1 mm or 1 mrad).
        """
        samples, self._samples = self._samples, []
        if not samples:
            return None

        def pose(p: Any) -> list[float]:
            return [round(float(p[0]), 3), round(float(p[1]), 3), round(float(p[2]), 3)]

        boxes: dict[str, list[list[float]]] = {}
        for bid in samples[0][2]:
            track = [pose(s[2][bid]) for s in samples]
            if any(max(abs(a - b) for a, b in zip(q, track[0], strict=True)) >= 1e-3
                   for q in track[1:]):
                boxes[bid] = track
        return Motion(
            dt=round(self.sample_every * self.world.dt, 6),
            # Every object's track, in the scenario's order.
            objects=[[pose(s[0]) for s in samples],
                     *([pose(s[3][k]) for s in samples]
                       for k in range(len(self.world.trucks) - 1))],
            robots=[[pose(s[1][k]) for s in samples] for k in range(len(self.drivers))],
            boxes=boxes,
        )

    def ground_truth(self) -> Truth:
        """The true state, for the trace (the planner never reads it)."""
        return Truth(
            object_poses=[[float(v) for v in self.world.truck_pose(k)]
                          for k in range(len(self.world.trucks))],
            robots=[TrueRobot(id=rid, pose=[float(v) for v in d.true_pose()],
                              broken=bool(d.broken))
                    for rid, d in self.drivers.items()],
            obstacles=[
                TrueObstacle(id=oid, type=kind,
                             polygon=[[float(px), float(py)] for px, py in ring])
                for oid, (kind, ring) in self.world.obstacle_rings().items()],
        )
