"""Warnings about a valid scenario that is unlikely to work as meant.

`validate` and `run` print them on stderr and go on: they are estimates, not rules.

- **search.T_old too short for the team.** A cell of the disc of search.R_s around the
  object needs searching again T_old after it was last seen. If the robots cannot see the
  whole disc within T_old, the gray area regrows faster than it is searched: the search
  instances are never all done, the object waits for them (stop1) and the run ends in
  deadlock, the "bankruptcy of the task assignment system" of Sec. I-A.2
  (docs/decisions.md, "T_old = 90 s"). The estimate: the disc less the object, over what
  the team sees per cycle, each robot `sensor.shots_per_cycle` shots of the 20-degree
  sector, clipped where it leaves the disc (a robot stands at a grasp position, so a shot
  turned outwards sees up to R_s minus that distance). It puts sim1 (four robots) at
  30 s and sim2 (two) at 61 s; runs there deadlock at T_old 35 s and 50 s, and reach the
  goal at 40 s and 55 s (docs/decisions.md).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from cotransport.spec import Scenario


def search_refresh_s(params: Mapping[str, Any], robots: int) -> float:
    """About how long (s) `robots` robots need to see every cell of the searched disc once
    (math.inf when a shot from a grasp position cannot reach past the object's disc)."""
    r_s = float(params["search.R_s"])
    width, height = (float(v) for v in params["object.size"])
    disc = max(0.0, math.pi * r_s * r_s - width * height)
    stand = min(math.hypot(float(x), float(y)) for x, y in params["object.grasp_positions"])
    reach = min(float(params["sensor.range"]), r_s - stand)
    if reach <= 0 or robots <= 0:
        return math.inf
    shot = 0.5 * math.radians(float(params["sensor.angle_deg"])) * reach * reach
    per_cycle = robots * int(params["sensor.shots_per_cycle"]) * shot
    return disc / per_cycle * float(params["cycle_s"])


def search_warning(scenario: Scenario) -> str | None:
    """A warning when search.T_old is shorter than `search_refresh_s` for the team."""
    if "search" not in scenario.tasks:
        return None
    # The first object's size and holes (each object's own, else the parameters').
    first = scenario.objects[0]
    p = {**scenario.params, "object.size": list(first.size),
         "object.grasp_positions": [list(g) for g in first.grasp_positions]}
    n = len(scenario.robots)
    need = search_refresh_s(p, n)
    t_old = float(p["search.T_old"])
    if t_old >= need:
        return None
    about = "the time (a shot cannot reach past the object)" if math.isinf(need) \
        else f"the ~{need:.0f} s"
    shots = int(p["sensor.shots_per_cycle"])
    return (f"search.T_old = {t_old:g} s is shorter than {about} that {n} "
            f"robot{'s' if n != 1 else ''} need to see the disc of search.R_s = "
            f"{float(p['search.R_s']):g} m once ({'one' if shots == 1 else shots} "
            f"{float(p['sensor.angle_deg']):g}-degree "
            f"shot{'s' if shots != 1 else ''} each per {float(p['cycle_s']):g} s cycle): the "
            "gray area may regrow faster "
            "than it is searched, and the object stop for good (deadlock); see "
            "docs/decisions.md, \"T_old = 90 s\"")


def warnings(scenario: Scenario) -> list[str]:
    """Every warning for `scenario` (empty: none)."""
    return [w for w in (search_warning(scenario),) if w]
