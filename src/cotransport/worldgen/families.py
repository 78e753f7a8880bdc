"""The world generator's arguments: ranges, their limits and the named families.

A range is a number or (lo, hi), inclusive, checked against `LIMITS` (the warehouse
family's own in `WAREHOUSE_LIMITS`); a family is a named preset of ranges, for `--family`
and the robustness benchmark. `GenerateError` is what a bad argument raises.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

from cotransport.errors import InputError
from cotransport.params import COMMAND_LINE
from cotransport.worldgen import shapes

Range = int | float | tuple[float, float]

#: What each range may be (inclusive), so that a world stays quick to draw and to run.
LIMITS: dict[str, tuple[float, float]] = {
    "robots": (2, 64), "boxes": (0, 100), "walls": (0, 30), "size": (4.0, 100.0),
    "objects": (1, 1),
}

#: The warehouse's (`worldgen.warehouse`): its floor grows with the team, so only the
#: timer grid bounds it (1,900 robots: some 196 x 193 m, under a million 0.2 m cells).
WAREHOUSE_LIMITS: dict[str, tuple[float, float]] = {
    "robots": (2, 1900), "objects": (1, 1900), "boxes": (0, 4000),
}


class GenerateError(InputError):
    """The generator's arguments are out of range, or no world fits them."""


@dataclass(frozen=True)
class Family:
    """A named preset of ranges (for `--family` and the robustness benchmark)."""

    name: str
    description: str
    robots: tuple[int, int]
    boxes: tuple[int, int]
    walls: tuple[int, int]
    size: tuple[float, float]
    noise: float  # probability that sensor noise and odometry drift are on
    wall_shapes: Mapping[str, float] = field(default_factory=lambda: dict.fromkeys(shapes.SHAPES,
                                                                                  1.0))

_POLYGONS = {"rect": 0.5, "convex": 1.0, "L": 1.0, "U": 1.0, "star": 1.0, "blob": 1.0,
             "many": 0.7}

#: The families. `any` is what `generate` draws from when no family is named (the widest
#: ranges); `small` is the fixed small family of tests/test_robustness_worlds.py.
FAMILIES: dict[str, Family] = {f.name: f for f in (
    Family("any", "the full ranges of every argument", (2, 16), (0, 15), (0, 5),
           (6.0, 30.0), 0.3),
    Family("few", "2-4 robots", (2, 4), (0, 6), (0, 3), (6.0, 14.0), 0.0),
    Family("many", "5-16 robots: more robots than grasp positions", (5, 16), (0, 6), (0, 3),
           (8.0, 16.0), 0.0),
    Family("cluttered", "8-15 boxes", (2, 8), (8, 15), (0, 2), (8.0, 16.0), 0.0),
    Family("walled", "3-5 walls, mostly polygons", (2, 8), (0, 4), (3, 5), (8.0, 18.0), 0.0,
           _POLYGONS),
    Family("noisy", "sensor noise and odometry drift on", (2, 6), (0, 6), (0, 3), (6.0, 14.0),
           1.0),
    Family("mixed", "everything, modest sizes", (2, 12), (0, 12), (0, 4), (6.0, 18.0), 0.3),
    Family("small", "small and quick (the test's fixed worlds)", (2, 4), (0, 3), (0, 2),
           (6.0, 9.0), 0.0),
    # Walls and size follow from the team (racks and floor); boxes default to one an
    # object and objects to a quarter of the robots (worldgen.warehouse).
    Family("warehouse", "racks, docks and goals; many objects, the floor grows with the team",
           (16, 64), (0, 0), (0, 0), (0.0, 0.0), 0.0),
)}

#: The families the robustness benchmark cycles through.
BENCHMARK_FAMILIES = ("few", "many", "cluttered", "walled", "noisy", "mixed")


def format_range(value: Range) -> str:
    if isinstance(value, tuple):
        lo, hi = value
        return f"{_num(lo)}-{_num(hi)}"
    return _num(value)


def count_text(n: int, one: str, many: str | None = None) -> str:
    """`1 wall`, `3 walls`, `0 boxes`: a count with its noun, singular for one."""
    return f"{n} {one if n == 1 else (many or one + 's')}"


def _num(v: float) -> str:
    return str(int(v)) if float(v).is_integer() else f"{v:g}"


def check_range(key: str, value: Range | None, default: tuple[float, float],
                *, file: str = COMMAND_LINE,
                limits: Mapping[str, tuple[float, float]] = LIMITS) -> tuple[float, float]:
    """`value` (a number or (lo, hi)) as a checked (lo, hi); `default` when None."""
    if value is None:
        return default
    where = f"--{key}"
    integer = key != "size"
    if isinstance(value, tuple | list):
        if len(value) != 2:
            raise GenerateError(file, where, f"expected a number or (lo, hi), got {value!r}")
        lo, hi = value
    else:
        lo = hi = value
    for v in (lo, hi):
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise GenerateError(file, where, f"expected numbers, got {value!r}")
        if integer and not float(v).is_integer():
            raise GenerateError(file, where, f"expected whole numbers, got {value!r}")
    if lo > hi:
        raise GenerateError(file, where, f"range {format_range((lo, hi))} is empty "
                            "(low end above high end)")
    a, b = limits[key]
    if lo < a or hi > b:
        raise GenerateError(file, where, f"must lie within {_num(a)}-{_num(b)}, got "
                            f"{format_range((lo, hi))}")
    return (int(lo), int(hi)) if integer else (float(lo), float(hi))


def parse_range(key: str, text: str, *, warehouse: bool = False) -> tuple[float, float]:
    """A command-line range, `A-B` or `A`, checked like `check_range` (against the
    warehouse family's limits when `warehouse`)."""
    parts = text.strip().split("-")
    try:
        nums = [float(p) for p in parts]
    except ValueError:
        raise GenerateError(COMMAND_LINE, f"--{key}", f"expected A-B or a number, got {text!r}") \
            from None
    if len(nums) not in (1, 2):
        raise GenerateError(COMMAND_LINE, f"--{key}", f"expected A-B or a number, got {text!r}")
    nums = [int(n) if n.is_integer() and key != "size" else n for n in nums]
    if key == "objects" and not warehouse:
        raise GenerateError(COMMAND_LINE, "--objects", "applies to --family warehouse only "
                            "(the other families have one object)")
    limits = WAREHOUSE_LIMITS if warehouse and key in WAREHOUSE_LIMITS else LIMITS
    return check_range(key, (nums[0], nums[1]) if len(nums) == 2 else nums[0], (0, 0),
                       limits=limits)
