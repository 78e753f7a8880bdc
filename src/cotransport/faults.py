"""Injected faults: the link between the planner and the drivers, and what it loses.

Sec. II-A: "If the communication from a certain robot fails in Step 1, the robot is
regarded as not existing" for that cycle. A scenario's `faults:` list (see
`cotransport.scenario`) injects four kinds of failure, each where it happens in a real
system:

- `silent` and `message_loss` are communication faults. They live here, in `FaultLink`,
  between the planner and the drivers (`cotransport.simulation` passes every report and
  every command through it): a lost report never reaches the planner, a lost command
  never reaches the robot. A robot whose command is lost keeps executing its last one
  until that ends (a path: its last waypoint; a velocity, i.e. handling: the cycle it
  was given for) and then stands still, keeping its grasp (`cotransport.world.zen`).
- `breakdown` happens to the robot: the simulated driver stops for good, lets go of the
  object and never reports again; its body stays in the physics world as a passive,
  braked obstacle (`cotransport.world.fleet`, `cotransport.world.zen`).
- `sensor_miss` happens to the sensor: a shot is lost whole (no visible region, no
  detections, no landmark) with probability p (`cotransport.world.zen`).

The planner is never told of any of this; it only sees who reported
(`cotransport.planner.belief.Belief.hear`). The fault events go into the trace's
`faults` field, the ground truth beside the planner's own `events`.

Every random draw comes from the run's seed (`cotransport.spec.Streams`, derived once a
run and handed out): stream `message_loss` here and `sensor_miss` in the fleet, one child
stream per robot (in the scenario's robot order), one draw per robot for each report and
each command whether or not anything was lost, so a robot's losses do not depend on what
the others did.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from cotransport.driver import RobotCommand, RobotReport
from cotransport.spec import FaultSpec


def loss_probability(faults: Sequence[FaultSpec], kind: str, robot_id: str) -> float:
    """The chance that one message (or shot) of `robot_id` is lost to faults of `kind`:
    independent faults combine as 1 - prod(1 - p)."""
    keep = 1.0
    for f in faults:
        if f.kind == kind and f.robot in (None, robot_id):
            keep *= 1.0 - f.p
    return 1.0 - keep


class FaultLink:
    """The radio between the planner and the robots, with the scenario's communication
    faults: silent windows (`start` <= t < `end`) and independent message loss."""

    def __init__(self, faults: Sequence[FaultSpec], robot_ids: Sequence[str],
                 stream: np.random.Generator) -> None:
        """`stream`: the run's `message_loss` stream (`cotransport.spec.Streams`)."""
        self.robot_ids = list(robot_ids)
        children = stream.spawn(len(self.robot_ids))
        self.p = {rid: loss_probability(faults, "message_loss", rid) for rid in self.robot_ids}
        self._rng: dict[str, np.random.Generator] = {
            rid: np.random.default_rng(c) for rid, c in zip(self.robot_ids, children,
                                                             strict=True)
            if self.p[rid] > 0.0
        }
        self.windows: dict[str, list[tuple[float, float]]] = {}
        for f in faults:
            if f.kind == "silent" and f.robot is not None:
                self.windows.setdefault(f.robot, []).append((f.start, f.end))
        self._silent: set[str] = set()
        self.events: list[str] = []  # since the last `drain`

    def silent(self, robot_id: str, t: float) -> bool:
        return any(a <= t < b for a, b in self.windows.get(robot_id, ()))

    def _lost(self, robot_id: str) -> bool:
        rng = self._rng.get(robot_id)
        return rng is not None and bool(rng.random() < self.p[robot_id])

    def reports(self, sent: Mapping[str, RobotReport | None], t: float
                ) -> dict[str, RobotReport]:
        """The reports that reach the planner at time `t`. None: the robot sent nothing
        (it broke down)."""
        out: dict[str, RobotReport] = {}
        for rid, rep in sent.items():
            was = rid in self._silent
            now = self.silent(rid, t)
            if now and not was:
                end = max(b for a, b in self.windows[rid] if a <= t < b)
                self._silent.add(rid)
                self.events.append(f"{rid} silent: reports and commands lost until {end:g} s")
            elif was and not now:
                self._silent.discard(rid)
                self.events.append(f"{rid} no longer silent")
            lost = self._lost(rid)  # drawn whatever happens: see the module docstring
            if rep is None or now:
                continue
            if lost:
                self.events.append(f"report of {rid} lost")
                continue
            out[rid] = rep
        return out

    def commands(self, sent: Mapping[str, RobotCommand], t: float) -> dict[str, RobotCommand]:
        """The commands that reach their robots at time `t`."""
        out: dict[str, RobotCommand] = {}
        for rid in self.robot_ids:
            lost = self._lost(rid)
            cmd = sent.get(rid)
            if cmd is None or self.silent(rid, t):
                continue
            if lost:
                self.events.append(f"command to {rid} lost")
                continue
            out[rid] = cmd
        return out

    def drain(self) -> list[str]:
        events, self.events = self.events, []
        return events
