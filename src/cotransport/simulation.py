"""A run: the planner (Steps 1-6) and a fleet (Step 7) in a fixed-step loop of `cycle_s`.

    sim = Simulation(load_scenario("scenarios/sim1.yaml"))
    record = sim.step()      # one cycle; returns that cycle's record (a CycleRecord)
    result = sim.run()       # to the end: reached, unreachable, timeout or deadlock

Each cycle's record is written to the trace as the run goes when `trace_path` is given
(`.jsonl`, or `.jsonl.gz` compressed), and is then let go: memory stays bounded however
long the run and however large the team; `trace_detail="light"` writes a light trace
(format 9, `cotransport.trace_light`: no per-pair detail, for large fleets and long runs).
`keep_records=True` keeps them too (whole, whatever the trace's detail), for a
notebook or a test that reads `sim.records`; `result.trace` is the kept records, or the
written trace read back (on first use), so one of the two is needed to look at the run.
"""

from __future__ import annotations

import datetime as _dt
import math
import statistics
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from shapely.geometry import Polygon

from cotransport._version import __version__
from cotransport.driver import Fleet, RobotReport
from cotransport.errors import Terminated
from cotransport.faults import FaultLink
from cotransport.geometry import distance
from cotransport.metrics import RunMetrics, ideal_time, overridden
from cotransport.naming import match_truth
from cotransport.planner.core import Planner, PlannerSetup
from cotransport.record import CycleRecord
from cotransport.spec import Scenario, Streams
from cotransport.trace import TRACE_FORMAT, Trace, TraceWriter


@dataclass
class RunResult:
    status: str  # reached | unreachable | timeout | deadlock | interrupted | terminated | error
    reason: str
    summary: dict[str, Any]
    #: The run's trace: the kept records (`keep_records=True`), else read from `trace_path`
    #: on first use of `trace`.
    kept: Trace | None = field(default=None, repr=False)
    trace_path: Path | None = None

    @property
    def reached(self) -> bool:
        return self.status == "reached"

    @property
    def trace(self) -> Trace:
        """The run as recorded (docs/trace.md)."""
        if self.kept is None:
            if self.trace_path is None:
                raise RuntimeError("the run kept no records and wrote no trace: pass "
                                   "keep_records=True or trace_path to Simulation")
            self.kept = Trace.load(self.trace_path)
        return self.kept


class Simulation:
    """Miyata et al.'s seven-step cycle on a simulated (or any other) fleet."""

    def __init__(self, scenario: Scenario, *, fleet: Fleet | None = None,
                 trace_path: str | Path | None = None, keep_records: bool = False,
                 trace_detail: str = "full") -> None:
        self.scenario = scenario
        self.params = scenario.params
        # The seed's streams, derived once for this run and handed to what draws on them.
        self.streams = Streams(scenario.seed)
        if fleet is None:
            from cotransport.world.fleet import SimFleet  # physics only when simulating

            fleet = SimFleet(scenario, self.streams)
        self.fleet = fleet
        # Communication faults sit between the planner and the drivers (cotransport.faults).
        self.link = FaultLink(scenario.faults, list(fleet.drivers),
                              self.streams.take("message_loss"))
        self.planner = Planner(PlannerSetup(
            world_size=scenario.world_size, objects=scenario.objects,
            params=scenario.params, tasks=scenario.tasks,
            assigner=scenario.assigner, assigner_params=scenario.assigner_params,
            assigner_rng=self.streams.take("assigner"),
        ))
        # The weights' terms are a full trace's (docs/trace.md): not built for a light one
        # unless the records are kept (they are kept whole).
        self.planner.record_terms = keep_records or trace_detail != "light"
        self.t = 0.0
        self.cycle = 0
        self._kept: list[CycleRecord] | None = [] if keep_records else None
        self.last_record: CycleRecord | None = None  # the latest cycle's, kept or not
        self._pending: CycleRecord | None = None  # made, not yet written (see step)
        # summary.json's, one record at a time
        self._metrics = RunMetrics(scenario.tasks, radius=float(scenario.params["robot.radius"]),
                                   ideal_time_s=ideal_time(scenario.extra))
        self.status: str | None = None  # set when the run has ended
        self.reason = ""
        self._unchanged = 0
        self._last_key: tuple[Any, ...] | None = None
        self._object_path = 0.0
        self._last_truth_pose: list[float] | None = None
        self.header = {
            "format": TRACE_FORMAT,
            "version": __version__,
            "seed": scenario.seed,
            "scenario": scenario.to_dict(),
            "params": dict(scenario.params),
            "assigner": {"name": scenario.assigner, "params": dict(scenario.assigner_params)},
            # Wall-clock fields live under "wall" (docs/trace.md): all else is a function
            # of the scenario and its seed.
            "wall": {"started": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")},
        }
        self.trace_path = Path(trace_path) if trace_path is not None else None
        self._writer = TraceWriter(trace_path, detail=trace_detail) \
            if trace_path is not None else None
        if self._writer:
            self._writer.header(self.header)

    @property
    def done(self) -> bool:
        return self.status is not None

    @property
    def records(self) -> list[CycleRecord]:
        """Every cycle's record so far, when the run keeps them (`keep_records=True`)."""
        if self._kept is None:
            raise RuntimeError("this Simulation keeps no records (they are streamed to the "
                               "trace): pass keep_records=True, read sim.last_record, or "
                               "Trace.load the trace")
        return self._kept

    def _reports(self) -> dict[str, RobotReport]:
        """What reaches the planner: the drivers' reports through the fault link."""
        return self.link.reports({rid: d.report() for rid, d in self.fleet.drivers.items()},
                                 self.t)

    def _fault_events(self) -> list[str]:
        return [*self.fleet.drain_faults(), *self.link.drain()]

    def step(self) -> CycleRecord:
        """Plan one cycle (Steps 1-6), execute it (Step 7), and return its record."""
        if self.done:
            raise RuntimeError(f"the run has ended ({self.status})")
        reports = self._reports()
        plan = self.planner.cycle(reports, self.t)
        record = plan.record
        # Ground truth of the faults (the planner only saw who reported).
        record.faults = self._fault_events()
        truth = self.fleet.ground_truth()
        if truth is not None:
            record.truth = truth
            # The scenario's id of each known obstacle (the planner never sees it).
            match_truth(record.known_obstacles, truth.obstacles)
            pose = truth.object_poses[0]  # the path of the first object
            if self._last_truth_pose is not None:
                self._object_path += distance(pose, self._last_truth_pose)
            self._last_truth_pose = pose
        # Termination is decided on the plan, before executing it.
        if plan.status == "reached":
            self.status, self.reason = "reached", (
                "the object's centre is within the goal tolerance"
                if len(self.planner.beliefs) == 1
                else f"every object ({len(self.planner.beliefs)}) has reached its goal")
        elif any(o.status == "unreachable" for o in record.objects):
            # The planner proved it from what it knows (`cotransport.planner.reach`).
            self.status, self.reason = "unreachable", self._unreachable_reason(record)
        else:
            self._unchanged = self._unchanged + 1 if plan.change_key == self._last_key else 0
            self._last_key = plan.change_key
            if self._unchanged >= self.params["deadlock_cycles"]:
                self.status = "deadlock"
                self.reason = (f"nothing changed for {self._unchanged} cycles "
                               f"(object status {plan.status})")
        self.last_record = self._pending = record
        self._metrics.add(record)
        if self._kept is not None:
            self._kept.append(record)
        if not self.done:
            for rid, cmd in self.link.commands(plan.commands, self.t).items():
                self.fleet.drivers[rid].send(cmd)
            self.fleet.advance(self.params["cycle_s"])
            # The true motion that executed this plan (sampled by the fleet, if it can).
            motion = self.fleet.drain_motion()
            if motion is not None and record.truth is not None:
                record.truth.motion = motion
            self.t += self.params["cycle_s"]
            self.cycle += 1
            if self.t >= self.scenario.duration - 1e-9:
                self.status, self.reason = "timeout", f"time limit of {self.scenario.duration:g} s"
        self._write_pending()
        return record

    def _unreachable_reason(self, record: CycleRecord) -> str:
        """The planner's proof, for each object it holds for, with its walls' ids in the
        scenario beside the planner's (the planner knows only what it has seen)."""
        out = []
        for view, tasks in zip(self.planner.beliefs, self.planner.task_sets, strict=True):
            entry = record.objects[view.index]
            verdict = next((t.verdict for t in tasks if t.verdict is not None), None)
            if entry.status != "unreachable" or verdict is None:
                continue
            names = {oid: sid for oid, outline in zip(verdict.walls, verdict.outlines,
                                                      strict=True)
                     if (sid := self._scenario_id(outline)) is not None}
            text = verdict.text(names)
            out.append(text if len(record.objects) == 1 else f"object {entry.name}: {text}")
        return "; ".join(out) or "the goal is unreachable"

    def _scenario_id(self, outline: Any) -> str | None:
        """The scenario's wall a known outline is the measurement of: the one it overlaps
        most (walls that meet at a corner share a little of it), and any other that lies
        mostly inside it (pieces of two walls joined into one outline)."""
        found = []
        for ob in self.scenario.obstacles:
            if ob.type != "wall":
                continue
            poly = Polygon(ob.polygon)
            area = poly.intersection(outline).area
            if area > 0.0:
                found.append((area, area > 0.5 * poly.area, ob.id))
        if not found:
            return None
        found.sort(key=lambda a: -a[0])
        ids = [found[0][2], *(oid for _, inside, oid in found[1:] if inside)]
        return ", ".join(f"the scenario's {oid}" for oid in ids)

    def _write_pending(self) -> None:
        # A record is written once its cycle has run, so that it carries its motion; a run
        # stopped inside a cycle (finish) writes that cycle's record without it. Then the
        # simulation holds it no longer (unless it keeps records).
        if self._writer and self._pending is not None:
            self._writer.record(self._pending)
        self._pending = None

    def objects(self) -> list[dict[str, Any]]:
        """Each object's name, status (reached or not) and the time it reached its goal."""
        out = []
        for view, at in zip(self.planner.beliefs, self.planner.reached_at, strict=True):
            out.append({"name": view.name, "status": "reached" if at is not None
                        else "not reached", "time_s": None if at is None else round(at, 3)})
        return out

    def summary(self) -> dict[str, Any]:
        times = self._metrics.planning_times or [0.0]
        return {
            "scenario": self.scenario.name,
            "seed": self.scenario.seed,
            "status": self.status or "running",
            "reason": self.reason,
            "time_s": round(self.t, 3),
            "cycles": self._metrics.cycles,
            "object_path_m": round(self._object_path, 4),
            "objects": self.objects(),
            "planning_time_s": {"median": round(statistics.median(times), 6),
                                "max": round(max(times), 6)},
            "robots": len(self.scenario.robots),
            "version": __version__,
            "assigner": self.scenario.assigner,
            "assigner_params": dict(self.scenario.assigner_params),
            "params_overridden": overridden(self.scenario.params),
            # One run gives its row of a sweep's results table (cotransport.metrics).
            "metrics": {k: None if isinstance(v, float) and math.isnan(v) else v
                        for k, v in self._metrics.result(status=self.status, time_s=self.t,
                                                         object_path_m=self._object_path
                                                         ).items()},
            # ... and its rows of the sweep's robots table, one per robot.
            "per_robot": [{k: None if isinstance(v, float) and math.isnan(v) else v
                           for k, v in row.items()} for row in self._metrics.robots()],
        }

    def finish(self, status: str | None = None, reason: str = "") -> RunResult:
        """End the run (also on interrupt or error): write the trace's end line, close it."""
        if status is not None:
            self.status, self.reason = status, reason
        summary = self.summary()
        end = {k: summary[k] for k in ("status", "reason", "time_s", "cycles", "objects")}
        if self._writer:
            self._write_pending()
            self._writer.end(end)
            self._writer.close()
            self._writer = None
        self._pending = None
        kept = Trace.from_records(self.header, self._kept, end) if self._kept is not None \
            else None
        return RunResult(summary["status"], summary["reason"], summary, kept, self.trace_path)

    def run(self, on_cycle: Callable[[CycleRecord], None] | None = None) -> RunResult:
        """Step until the object reaches its goal, is proven unable to, the time limit or a
        deadlock."""
        try:
            while not self.done:
                record = self.step()
                if on_cycle is not None:
                    on_cycle(record)
        except KeyboardInterrupt:
            self.finish("interrupted", "interrupted by the user")
            raise
        except Terminated:
            self.finish("terminated", "terminated by a signal (SIGTERM)")
            raise
        except Exception as exc:
            self.finish("error", f"{type(exc).__name__}: {exc}")
            raise
        return self.finish()
