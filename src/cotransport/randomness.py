"""Which scenarios a seed changes, so that a study never reports zero variance unawares.

The seed of a run is split into streams (`cotransport.spec.Streams`); a stream changes the
run only when something draws on it. What draws, as the simulation stands:

- `sensor.position_noise` > 0: detections are displaced (the sensing stream);
- `odometry.drift` > 0: the dead-reckoning random walk (the odometry stream);
- `sensor.landmark_noise` > 0: the landmark readings (the object's pose, odometry fixes);
- a stochastic assigner (`random`, or a plugin with `stochastic = True`);
- `faults:` of kind `message_loss` or `sensor_miss` (breakdowns and silences are timed).

sim1-3 as committed have none of these (Sec. V: the simulations are noise-free): any seed
gives the same run. The experiment (Sec. VI) has noise and drift.
"""

from __future__ import annotations

import sys
from collections.abc import Iterable
from typing import Any

from cotransport.spec import Scenario

_warned: set[str] = set()


def _on(value: Any) -> bool:
    if isinstance(value, bool):
        return value
    if isinstance(value, int | float):
        return value != 0
    return bool(value)


def random_sources(scenario: Scenario) -> list[str]:
    """What makes the run depend on its seed (empty: the seed changes nothing)."""
    p = scenario.params
    out = []
    if _on(p.get("sensor.position_noise", 0.0)):
        out.append("sensor.position_noise")
    if _on(p.get("odometry.drift", 0.0)):
        out.append("odometry.drift")
    if _on(p.get("sensor.landmark_noise", 0.0)):
        out.append("sensor.landmark_noise")
    out += [f"faults: {f.kind}" for f in getattr(scenario, "faults", ())
            if f.kind in ("message_loss", "sensor_miss") and f.p > 0]
    from cotransport.planner.assigners import registered_assigners

    cls = registered_assigners().get(scenario.assigner)
    if cls is not None and cls.stochastic:
        out.append(f"assigner {scenario.assigner}")
    return out


def warn_if_deterministic(scenario: Scenario, seeds: Iterable[int] | None) -> bool:
    """Warn once per scenario (stderr) when several seeds are asked of a scenario no seed
    changes (`seeds` None: `run --seed`, a seed chosen by hand). Returns True when the
    scenario is deterministic and several seeds were asked (warned now or before)."""
    if (seeds is not None and len(set(seeds)) < 2) or random_sources(scenario):
        return False
    key = scenario.source or scenario.name
    if key not in _warned:
        _warned.add(key)
        print(f"cotransport: warning: {key}: the scenario has no randomness (no sensor noise, "
              "no odometry drift, no faults, a deterministic assigner): every seed gives "
              "the same run, so runs differing only in their seed measure no variance",
              file=sys.stderr)
    return True
