"""The scenario's names of the planner's known obstacles: which true obstacle each one is.

The planner names what it detects in the order it detects it (`ob1`, `ob2`, ...), and
must not see the truth (Sec. II-A: it knows only what the robots report). The simulation
has the truth, so it is the simulation that links the two (`match_truth`, called on each
record once its `truth` is set): a known obstacle's `truth_id` is the scenario's id of the
true obstacle its polygon overlaps most, or, when it overlaps none (noise, drift), the
nearest within `NEAR_M`; none for a robot's stand-in (`robot` set: it stands for a robot
not heard from) and none when nothing is that near. The figures, `cotransport view` and
the Fig. 13 table then show the scenario's names (`label`, `in_text`).

A real fleet has no truth: its records carry no `truth_id`, and readers show the ids.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from functools import lru_cache
from typing import TYPE_CHECKING

from cotransport.record import CycleRecord, KnownObstacleEntry, TrueObstacle

if TYPE_CHECKING:  # shapely is imported where it is used: readers of the table need none
    from shapely.geometry import Polygon

#: The first trace format whose known obstacles carry `truth_id` (its light form is 9).
TRUTH_ID_FORMAT = 8
#: A known obstacle that overlaps no true one is matched to the nearest within this (m).
NEAR_M = 0.5
#: Overlaps smaller than this (m^2) count as none (a shared edge, rounding).
MIN_OVERLAP_M2 = 1e-9


def _polygon(ring: Sequence[Sequence[float]]) -> Polygon | None:
    from shapely.geometry import Polygon

    if len(ring) < 3:
        return None
    poly = Polygon([(float(p[0]), float(p[1])) for p in ring])
    return poly if poly.is_valid else poly.buffer(0)


def match_ids(known: Sequence[Polygon | None], truth: Mapping[str, Polygon]
              ) -> list[str | None]:
    """For each known polygon, the id of the true polygon it overlaps most (the first in
    `truth`'s order on a tie), else the nearest within `NEAR_M`, else None. Candidates are
    found with a spatial index (a warehouse has hundreds of each)."""
    import numpy as np
    import shapely

    out: list[str | None] = [None] * len(known)
    ids = list(truth)
    if not ids:
        return out
    tree = shapely.STRtree(list(truth.values()))
    kept = [k for k, p in enumerate(known) if p is not None and not p.is_empty]
    geoms = np.array([known[k] for k in kept], dtype=object)
    if len(geoms) == 0:
        return out
    pairs = tree.query(geoms, predicate="intersects")
    best_area = np.zeros(len(kept))
    best = np.full(len(kept), -1)
    if pairs.shape[1]:
        areas = shapely.area(shapely.intersection(geoms[pairs[0]],
                                                  tree.geometries[pairs[1]]))
        for a, k, t in zip(areas.tolist(), pairs[0].tolist(), pairs[1].tolist(), strict=True):
            if a > best_area[k] + MIN_OVERLAP_M2 or (
                    a > MIN_OVERLAP_M2 and abs(a - best_area[k]) <= MIN_OVERLAP_M2
                    and best[k] >= 0 and t < best[k]):
                best_area[k], best[k] = a, t
    rest = np.flatnonzero(best < 0)
    if len(rest):
        near = tree.query_nearest(geoms[rest], max_distance=NEAR_M, all_matches=False)
        for k, t in zip(near[0].tolist(), near[1].tolist(), strict=True):
            best[rest[k]] = t
    for k, t in zip(kept, best.tolist(), strict=True):
        if t >= 0:
            out[k] = ids[t]
    return out


def match_truth(known: Sequence[KnownObstacleEntry], truth: Sequence[TrueObstacle]) -> None:
    """Set each known obstacle's `truth_id` (module docstring) in place; a robot's
    stand-in gets none."""
    true_polys: dict[str, Polygon] = {}
    for tob in truth:
        poly = _polygon(tob.polygon)
        if poly is not None:
            true_polys[tob.id] = poly
    polys = [None if ob.robot is not None else _polygon(ob.polygon) for ob in known]
    for ob, tid in zip(known, match_ids(polys, true_polys), strict=True):
        ob.truth_id = tid


def match_record(record: CycleRecord) -> None:
    """`match_truth` on a record with its ground truth (nothing without one)."""
    if record.truth is not None:
        match_truth(record.known_obstacles, record.truth.obstacles)


def aliases(record: CycleRecord) -> dict[str, str]:
    """The record's known obstacle ids that have a `truth_id` -> that id."""
    return {ob.id: ob.truth_id for ob in record.known_obstacles if ob.truth_id is not None}


def label(known_id: str, truth_id: str | None) -> str:
    """How a known obstacle is named to a reader: the scenario's name with the planner's
    id in parentheses (`L (ob4)`), the planner's id alone without a match, the name alone
    when the two are the same."""
    if truth_id is None or truth_id == known_id:
        return known_id
    return f"{truth_id} ({known_id})"


@lru_cache(maxsize=64)
def _pattern(ids: tuple[str, ...]) -> re.Pattern[str]:
    """A whole known id, alone or ending an instance's (`d-ob4`), the longest first."""
    return re.compile(r"(?<![\w-])((?:\w+-)?(" + "|".join(
        re.escape(k) for k in sorted(ids, key=len, reverse=True)) + r"))(?![\w-])")


def in_text(text: str, names: Mapping[str, str]) -> str:
    """`text` (an event) with the first mention of each known obstacle id of `names`
    (`aliases`) followed by the scenario's name: `obstacle ob4 detected` -> `obstacle ob4
    [L] detected`, `r1 finished displace d-ob4` -> `... d-ob4 [L]`, `displacing ob4
    (d-ob4)` -> `displacing ob4 [L] (d-ob4)`. Whole ids only (`ob1` is not `ob12`'s); an
    id the scenario spells the same is left alone."""
    names = {k: v for k, v in names.items() if k != v}
    if not names:
        return text
    pattern = _pattern(tuple(sorted(names)))
    seen: set[str] = set()

    def named(m: re.Match[str]) -> str:
        kid = m.group(2)
        if kid in seen:
            return m.group(1)
        seen.add(kid)
        return f"{m.group(1)} [{names[kid]}]"

    return pattern.sub(named, text)
