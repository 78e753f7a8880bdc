"""The limits every scenario stays within, and the one-line error of each refusal.

Whatever passes `cotransport.scenario` runs in bounded time and memory: each limit below
bounds the reading (`scenario_yaml`), the schema (`scenario_schema`) or the built scenario
(`scenario`), and a refusal is one `ScenarioError` line, `<file>: <key path>: <message>`.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any, NoReturn

from cotransport.errors import ScenarioError

_EPS = 1e-9  # m^2 / m: touching is fine, overlapping is not

# --- limits: whatever passes runs in bounded time and memory ----------------------
# Generous, far past any world drawn by hand; each refusal names the key and the limit.

#: Largest scenario file read, in bytes (a 20,000-vertex wall takes some 0.5 MB; YAML is
#: read at some 1 MB/s).
MAX_FILE_BYTES = 4 * 1024 * 1024
#: Most YAML nodes after expanding anchors and aliases (a billion-laughs file has 1e9).
MAX_YAML_NODES = 1_000_000
#: Most characters of scalars after expanding aliases.
MAX_YAML_CHARS = 16 * 1024 * 1024
#: Deepest nesting of YAML collections.
MAX_YAML_DEPTH = 64
#: Longest name or id, and longest description, in characters.
MAX_NAME_CHARS = 200
MAX_TEXT_CHARS = 100_000
#: Largest `extra:` mapping, as JSON (it is copied into every trace header).
MAX_EXTRA_BYTES = 1024 * 1024
#: Most robots: the team is bounded by time and memory only, and this is far past both
#: the paper's 4-6 robots and what one cycle plans in seconds.
MAX_ROBOTS = 10_000
#: Most obstacles (and faults), and most vertices of one wall polygon. GEOS's validity check is
#: quadratic on spiky outlines (a 10,000-point star: 0.5 s; 20,000: 2 s; 50,000: 12 s;
#: 100,000: a minute), so the cap is at 20,000, twice the 10,000 asked for.
MAX_OBSTACLES = 10_000
#: Most handling objects (a warehouse of a thousand robots moves some 250).
MAX_OBJECTS = 2_500
MAX_VERTICES = 20_000
#: Longest side of the workspace (m).
MAX_WORLD_M = 10_000.0
#: Most cells of the timer grid (world.size / grid.cell): three float arrays of this size
#: are kept and scanned every cycle (the paper's 12 x 8 m at 0.2 m has 2,400).
MAX_GRID_CELLS = 1_000_000
#: Most cycles of a run (duration / cycle_s): the trace and the run's records grow by one
#: record a cycle (the paper's runs have some 200).
MAX_CYCLES = 10_000
#: Most physics steps of a run (duration x physics_hz).
MAX_PHYSICS_STEPS = 10_000_000
#: Largest seed (numpy's SeedSequence takes any, but a seed is written in file names and
#: tables; 2**63 - 1 keeps it an int64 everywhere).
MAX_SEED = 2**63 - 1


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _key_path(loc: Iterable[str | int]) -> str:
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def _fail(file: str, loc: Iterable[str | int] | str | None, message: str) -> NoReturn:
    key = loc if isinstance(loc, str) or loc is None else _key_path(loc)
    raise ScenarioError(file, key or None, message)


def _fmt(v: float) -> str:
    """A number for people: three significant digits (12.3, 0.25), a whole number from a
    thousand on in full (1000 s, not 1e+03 s); an exponent only past 1e15 or below 1e-4."""
    text = f"{v:.3g}"
    if "e+" in text and abs(v) < 1e15:
        return f"{v:.0f}"
    return text
