"""Parameter defaults (configs/paper.yaml) and validated overrides.

paper.yaml holds every parameter as `key: {value, unit, source, reason}`. A scenario
overrides some under `params:` and the CLI with `--set KEY=VALUE`; both go through
`check_overrides`, which insists that an override names a known parameter (a bare name such
as `T_old` is fine when only one namespace has it), has the default's type, a compatible
unit when written as a string (`"12 s"`, `"20 cm"`), and a sensible sign.
"""

from __future__ import annotations

import copy
import difflib
import functools
import importlib.resources
import math
import re
from collections.abc import Iterable, Mapping
from pathlib import Path
from types import MappingProxyType
from typing import Any

import yaml

from cotransport.errors import ParamError

#: File name shown in messages about command-line overrides.
COMMAND_LINE = "command line"

# --- units ------------------------------------------------------------------------------

# Quantity -> {unit spelling: factor to the quantity's base unit}.
_UNITS: dict[str, dict[str, float]] = {
    "time": {"s": 1.0, "sec": 1.0, "ms": 1e-3, "min": 60.0, "h": 3600.0},
    "length": {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "km": 1e3},
    "angle": {"rad": 1.0, "deg": math.pi / 180.0, "°": math.pi / 180.0},
    "speed": {"m/s": 1.0, "cm/s": 1e-2, "mm/s": 1e-3},
    "force": {"N": 1.0, "kN": 1e3},
    "mass": {"kg": 1.0, "g": 1e-3},
    "frequency": {"Hz": 1.0, "kHz": 1e3},
}
_QUANTITY_OF = {u: q for q, units in _UNITS.items() for u in units}

_NUMBER_WITH_UNIT = re.compile(
    r"^\s*(?P<num>[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(?P<unit>.*?)\s*$"
)
_INT_LITERAL = re.compile(r"^[-+]?\d+$")


class UnitError(ValueError):
    """A string value that is not `<number> [unit]` in a unit compatible with the target."""


def _a(noun: str) -> str:
    return f"an {noun}" if noun[:1] in "aeiou" else f"a {noun}"


def _describe_unit(unit: str) -> str:
    q = _QUANTITY_OF.get(unit)
    return f"{_a(q)} in {unit}" if q else (f"a number in {unit}" if unit else "a plain number")


def units_like(unit: str) -> list[str]:
    """The spellings `parse_quantity` converts to `unit` (the unit itself if it has no
    known quantity)."""
    q = _QUANTITY_OF.get(unit)
    return list(_UNITS[q]) if q else ([unit] if unit else [])


def quantity_pattern(unit: str) -> str:
    """A regular expression (JSON Schema `pattern`) for the strings `parse_quantity`
    accepts for `unit`: a number, then optionally one of `units_like(unit)`."""
    number = r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?"
    spelt = "|".join(re.escape(u) for u in sorted(units_like(unit), key=len, reverse=True))
    tail = rf"(\s*({spelt}))?" if spelt else ""
    return rf"^\s*{number}{tail}\s*$"


def parse_quantity(text: str, unit: str) -> int | float:
    """`"12 s"`, `"20 cm"`, `"1e-3"` -> the number expressed in `unit`.

    A missing unit means `unit` itself. A unit of the same quantity is converted (min -> s,
    cm -> m, deg <-> rad, ...); any other unit raises `UnitError`. An integer literal with
    no conversion stays an int, so that `"40 cycles"` fits an integer parameter.
    """
    m = _NUMBER_WITH_UNIT.match(text)
    if m is None:
        raise UnitError(f"expected {_describe_unit(unit)}, got {text!r}")
    num, given = m["num"], m["unit"]
    value: int | float = int(num) if _INT_LITERAL.match(num) else float(num)
    if given in ("", unit):
        return value
    target_q, given_q = _QUANTITY_OF.get(unit), _QUANTITY_OF.get(given)
    if target_q is not None and target_q == given_q:
        factor = _UNITS[given_q][given] / _UNITS[target_q][unit]
        return value * factor if factor != 1.0 else value
    if not unit:
        raise UnitError(f"takes a plain number (no unit), got {text!r}")
    if given_q is not None:
        raise UnitError(f"expected {_describe_unit(unit)}, got {text!r} ({_a(given_q)})")
    known = list(_UNITS[target_q]) if target_q else [unit]
    raise UnitError(f"unknown unit {given!r} in {text!r}; expected {' or '.join(known)}")


# --- the table --------------------------------------------------------------------------


def _table_text() -> tuple[str, str]:
    """(text, where) of paper.yaml: the wheel's copy first, else the source checkout's."""
    try:
        res = importlib.resources.files("cotransport").joinpath("paper.yaml")
        if res.is_file():
            return res.read_text(encoding="utf-8"), str(res)
    except (FileNotFoundError, ModuleNotFoundError, NotADirectoryError):
        pass
    path = Path(__file__).resolve().parents[2] / "configs" / "paper.yaml"
    return path.read_text(encoding="utf-8"), str(path)


@functools.cache
def _table() -> dict[str, dict[str, Any]]:
    text, where = _table_text()
    table = yaml.safe_load(text)
    # A broken paper.yaml is our bug, not the user's: fail loudly, not as an InputError.
    if not isinstance(table, dict):
        raise RuntimeError(f"{where}: expected a mapping of parameters")
    for key, entry in table.items():
        if not (isinstance(entry, dict) and "value" in entry and "unit" in entry):
            raise RuntimeError(f"{where}: {key}: expected {{value, unit, source, reason}}")
    return table


def param_table() -> dict[str, dict[str, Any]]:
    """Every parameter's whole entry (value, unit, source, reason), e.g. for the docs."""
    return copy.deepcopy(_table())


def defaults() -> dict[str, Any]:
    """Parameter name -> default value (a fresh copy: mutate it freely)."""
    return {k: copy.deepcopy(e["value"]) for k, e in _table().items()}


def unit_of(key: str) -> str:
    """The unit of a (full) parameter name, as written in paper.yaml."""
    return str(_table()[key]["unit"])


# --- names ------------------------------------------------------------------------------


def _join(prefix: str, key: str) -> str:
    if not prefix:
        return key
    return f"{prefix} {key}" if prefix.startswith("-") else f"{prefix}.{key}"


def _bare(key: str) -> str:
    return key.rsplit(".", 1)[-1]


def suggest(word: str, candidates: Iterable[str], n: int = 3) -> list[str]:
    """Close matches of `word` among `candidates` (difflib), best first."""
    return difflib.get_close_matches(word, list(candidates), n=n, cutoff=0.6)


def canonical_key(name: str, *, file: str, key: str | None = None) -> str:
    """The full parameter name for `name`, which may be bare when unambiguous.

    `key` is how the name is shown in an error (defaults to `name`).
    """
    table = _table()
    shown = key if key is not None else name
    if name in table:
        return name
    matches = [k for k in table if _bare(k) == name]
    if len(matches) == 1:
        return matches[0]
    if matches:
        raise ParamError(
            file, shown, f"ambiguous parameter name; say which: {', '.join(matches)}"
        )
    gone = next((why for k, why in REMOVED.items() if name in (k, _bare(k))), None)
    if gone:
        return _raise(file, shown, f"parameter removed: {gone}")
    # Suggest among full names and bare names (mapped back to the full names).
    by_bare: dict[str, list[str]] = {}
    for k in table:
        by_bare.setdefault(_bare(k), []).append(k)
    hints: list[str] = []
    for s in suggest(name, list(table) + list(by_bare), n=4):
        for full in [s] if s in table else by_bare[s]:
            if full not in hints:
                hints.append(full)
    hint = f"; did you mean {' or '.join(hints[:3])}?" if hints else ""
    return _raise(file, shown, f"unknown parameter{hint}")


def _short(text: str) -> str:
    """`text` quoted, cut to 60 characters (a value of 50,000 brackets is not echoed)."""
    shown = repr(text)
    return shown if len(shown) <= 60 else shown[:57] + "..."


def _raise(file: str, key: str | None, message: str) -> Any:
    raise ParamError(file, key, message)


# --- values -----------------------------------------------------------------------------

# Sign rules. By default a number with a physical unit must be > 0 and a unitless one
# >= 0; these keys differ (coordinates, noise levels that may be 0, counts of at least 1).
# A task's own parameters (`<task>.<name>`) are declared by the task (`TaskParam`: its
# sign rule and limits), not here.
_POSITIVE_UNITS = {"s", "m", "m/s", "N", "kg", "Hz", "cycles", "deg", "robots", "shots"}
_BOUNDS: dict[str, str | None] = {
    "object.grasp_positions": None,  # body-frame coordinates: any sign
    "sensor.position_noise": ">=0",
    "sensor.landmark_noise": ">=0",  # 0 (the default): the noise-free simulations
    "odometry.drift": ">=0",
    "robot.compliance": ">=0",
    "sensor.detect_fraction": "(0,1]",
    "alpha_occluded": ">0",
    "trace.motion_hz": ">=0",  # 0: no pose samples in the trace
}


# Limits, in each parameter's unit, so that any value that passes runs in bounded time and
# memory, however hostile the input: (least, most), None where the sign rule above is enough. They
# are generous, orders of magnitude around the paper's numbers; the reason for each
# is beside it. A parameter not listed gets `_DEFAULT_LIMIT` (its magnitude), so that no
# value can overflow the objective or the physics. Cross-parameter limits (cells of the
# timer grid, cycles of a run) are checked in cotransport.scenario.
_DEFAULT_LIMIT = (None, 1e6)
_LIMITS: dict[str, tuple[float | None, float | None]] = {
    # Tens of cycles a second down to one a minute; a longer cycle is a different system.
    "cycle_s": (0.1, 60.0),
    # At least 10 steps a second (slower tunnels, see paper.yaml), at most 1000.
    "physics_hz": (10, 1000),
    # Sampled on physics steps: a rate above physics_hz samples every step.
    "trace.motion_hz": (None, 1000),
    "goal_tolerance": (None, 10.0),
    "deadlock_cycles": (1, 10_000),  # a run has at most MAX_CYCLES cycles anyway
    "unheard_release_cycles": (None, 10_000),
    "object.size": (0.01, 100.0),
    "object.mass": (0.01, 1e5),  # pymunk stays stable within ~1e6 mass ratios
    "object.rolling_friction": (None, 1e6),
    "object.grasp_positions": (-100.0, 100.0),  # m from the object's centre
    "object.min_holders": (1, 1000),
    "robot.radius": (0.01, 10.0),
    "robot.speed_alone": (None, 10.0),
    "robot.speed_handling": (None, 10.0),
    "robot.mass": (0.01, 1e5),
    "robot.max_force": (None, 1e6),
    "robot.compliance": (None, 10.0),
    "robot.grasp_reach": (None, 10.0),
    "robot.arrive_tolerance": (None, 10.0),
    "robot.plan_horizon": (None, 1e6),
    "sensor.range": (None, 100.0),
    # Below a degree a shot sees no cell, and the search splits the gray area into pieces
    # no wider than a shot: a 1e-9 degree sensor would make millions of instances.
    "sensor.angle_deg": (1.0, 360.0),
    "sensor.shots_per_cycle": (1, 100),
    "sensor.position_noise": (None, 10.0),
    "sensor.detect_fraction": (None, 1.0),  # and positive: the sign rule says (0, 1]
    "odometry.drift": (None, 10.0),
    "sensor.landmark_noise": (None, 10.0),
    "odometry.max_correction": (None, 1000.0),
    "box.size": (0.01, 100.0),
    "box.mass": (0.01, 1e5),
    "box.friction": (None, 100.0),
    "grid.cell": (0.01, 100.0),  # and at most MAX_GRID_CELLS cells over the world
    "merge_radius": (None, 100.0),
    "removable_tolerance": (None, 100.0),
    # Weights: a weight is about C0 * P + C1 * alpha * distance; these keep every weight
    # and the objective (a sum over up to ~1e4 instances) far from float overflow and
    # within the coefficient range a MILP solver handles.
    "C0": (None, 1e6),
    "C1": (None, 1e6),
    "alpha_occluded": (None, 1e6),
    "solver_time_limit": (0.001, 600.0),
}

#: Parameters that existed once, and why they are gone (named in the error).
REMOVED: dict[str, str] = {
    "search.max_span_deg": "a search part is now one sensor shot by construction "
                           "(docs/decisions.md, \"The search's parts\"); delete the key",
}

#: The longest list of points a parameter (object.grasp_positions) may hold.
MAX_POINTS = 1000


@functools.cache
def _declared() -> dict[str, Any]:
    """`<task>.<name>` -> the `TaskParam` the built-in or installed task declares: the
    tasks whose parameters the table holds are the built-in ones, so the registry is read
    once."""
    from cotransport.planner.tasks.base import registered_tasks

    return {f"{name}.{q.name}": q for name, cls in registered_tasks().items()
            for q in cls.parameters}


def declared(full: str) -> Any:
    """The task parameter declaration (`TaskParam`) of parameter `full`, None if it is
    not a task's."""
    return _declared().get(full) if "." in full else None


def limits_of(full: str) -> tuple[float | None, float | None]:
    """(least, most) a numeric parameter may take, in its unit (None: the sign rule)."""
    own = declared(full)
    if own is not None:
        return own.limits
    return _LIMITS.get(full, _DEFAULT_LIMIT)


def _num(value: float) -> str:
    try:
        return f"{value:g}"
    except OverflowError:  # an int past float range
        return f"an integer of {int(value).bit_length() * 0.30103:.0f} digits"


def _check_limits(value: float, full: str, unit: str, file: str, key: str) -> None:
    lo, hi = limits_of(full)
    shown_unit = f" {unit}" if unit else ""
    if lo is not None and value < lo:
        raise ParamError(file, key, f"at least {lo:g}{shown_unit} (got {_num(value)})")
    if hi is not None and value > hi:
        raise ParamError(file, key, f"at most {hi:g}{shown_unit} (got {_num(value)})")


def _bound(full: str) -> str | None:
    if full in _BOUNDS:
        return _BOUNDS[full]
    own = declared(full)
    if own is not None and own.sign != "":
        return own.sign
    if _bare(full) == "priority":
        return ">0"
    return ">0" if unit_of(full) in _POSITIVE_UNITS else ">=0"


def _check_bound(value: float, bound: str | None, file: str, key: str) -> None:
    ok = {
        None: True,
        ">0": value > 0,
        ">=0": value >= 0,
        "(0,1]": 0 < value <= 1,
    }[bound]
    if not ok:
        need = {">0": "positive", ">=0": "zero or positive", "(0,1]": "in (0, 1]"}[str(bound)]
        raise ParamError(file, key, f"must be {need}, got {value!r}")


def _coerce(value: Any, default: Any, unit: str, bound: str | None, file: str, key: str,
            full: str | None = None) -> Any:
    """`value` converted to the type of `default` (raising ParamError naming `key`); a
    number is also held within the limits of parameter `full`."""
    where = f" ({unit})" if unit else ""
    if isinstance(default, bool):
        if isinstance(value, bool):
            return value
        return _raise(file, key, f"expected true or false, got {value!r}")
    if isinstance(default, int | float):
        if isinstance(value, str):
            try:
                value = parse_quantity(value, unit)
            except UnitError as exc:
                _raise(file, key, str(exc))
        if isinstance(default, int):
            if isinstance(value, float) and value.is_integer():
                value = int(value)  # 1e3 (read as a float) is a fine count
            if isinstance(value, bool) or not isinstance(value, int):
                _raise(file, key, f"expected an integer{where}, got {value!r}")
        elif isinstance(value, bool) or not isinstance(value, int | float):
            _raise(file, key, f"expected a number{where}, got {value!r}")
        elif (isinstance(value, int) and abs(value) > 1e300) or not math.isfinite(value):
            shown = _num(value) if isinstance(value, int) else repr(value)
            _raise(file, key, f"expected a finite number{where}, got {shown}")
        else:
            value = float(value)
        _check_bound(value, bound, file, key)
        if full is not None:
            _check_limits(value, full, unit, file, key)
        return value
    if isinstance(default, list):
        if not isinstance(value, list | tuple):
            return _raise(file, key, f"expected a list like {default!r}, got {value!r}")
        if default and isinstance(default[0], list):
            # A list of points (grasp positions): any count, each shaped like the first.
            if not value:
                _raise(file, key, "expected at least one entry")
            if len(value) > MAX_POINTS:
                _raise(file, key, f"at most {MAX_POINTS} entries (got {len(value)})")
            return [
                _coerce(v, default[0], unit, bound, file, f"{key}[{i}]", full)
                for i, v in enumerate(value)
            ]
        if len(value) != len(default):
            _raise(file, key, f"expected {len(default)} values like {default!r}, got {value!r}")
        return [
            _coerce(v, d, unit, bound, file, f"{key}[{i}]", full)
            for i, (v, d) in enumerate(zip(value, default, strict=True))
        ]
    if type(value) is not type(default):
        _raise(file, key, f"expected a {type(default).__name__}, got {value!r}")
    return value


def _flatten(overrides: Mapping[Any, Any], file: str, prefix: str) -> dict[str, tuple[str, Any]]:
    """{dotted name: (shown key, value)}; nested mappings ({search: {T_old: 9}}) flattened."""
    out: dict[str, tuple[str, Any]] = {}
    for name, value in overrides.items():
        shown = _join(prefix, str(name))
        if not isinstance(name, str) or not name:
            _raise(file, shown, "parameter names must be non-empty strings")
        if isinstance(value, Mapping) and name not in _table():
            for sub, item in _flatten(value, file, "").items():
                out[f"{name}.{sub}"] = (_join(prefix, f"{name}.{item[0]}"), item[1])
        else:
            out[name] = (shown, value)
    return out


def check_overrides(
    overrides: Mapping[str, Any], *, file: str, key_prefix: str = "params"
) -> dict[str, Any]:
    """Validate overrides: {full parameter name: value of the default's type, in its unit}.

    Errors name `file` and `<key_prefix>.<key as written>` (`--set KEY` when the prefix is
    `--set`). Idempotent: its output is valid input.
    """
    if not isinstance(overrides, Mapping):
        _raise(file, key_prefix or None, f"expected a mapping of parameters, got {overrides!r}")
    out: dict[str, Any] = {}
    for name, (shown, value) in _flatten(overrides, file, key_prefix).items():
        full, checked = _check_one(name, value, file=file, shown=shown)
        out.pop(full, None)  # `T_old` and `search.T_old` both given: the later wins
        out[full] = checked
    return out


def _check_one(name: str, value: Any, *, file: str, shown: str) -> tuple[str, Any]:
    full = canonical_key(name, file=file, key=shown)
    entry = _table()[full]
    return full, _coerce(value, entry["value"], str(entry["unit"]), _bound(full), file, shown,
                         full)


def resolve(
    overrides: Mapping[str, Any], *, file: str, key_prefix: str = "params"
) -> MappingProxyType:
    """Defaults updated with validated `overrides`, read-only (see `check_overrides`)."""
    merged = defaults()
    merged.update(check_overrides(overrides, file=file, key_prefix=key_prefix))
    return MappingProxyType(merged)


def parse_set(items: Iterable[str]) -> dict[str, Any]:
    """CLI `--set KEY=VALUE` items -> validated {full parameter name: value}.

    VALUE is read as YAML (`12`, `1.5`, `true`, `[1.2, 0.6]`, `"12 s"`); a later item wins.
    Errors read `command line: --set KEY: ...`.
    """
    out: dict[str, Any] = {}
    for item in items:
        name, sep, text = item.partition("=")
        name = name.strip()
        shown = _join("--set", name or item)
        if not sep or not name:
            _raise(COMMAND_LINE, shown, "expected KEY=VALUE, e.g. --set T_old=12")
        if not text.strip():
            _raise(COMMAND_LINE, shown, "missing value after '='")
        try:
            value = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            why = getattr(exc, "problem", None) or "not valid YAML"
            _raise(COMMAND_LINE, shown, f"cannot read value {_short(text)}: {why}")
        except RecursionError:
            _raise(COMMAND_LINE, shown, f"cannot read value {_short(text)}: nested too deep")
        except (ValueError, TypeError, OverflowError) as exc:  # an int of 5,000 digits, ...
            why = str(exc).split(";")[0]  # not Python's advice on its own limits
            _raise(COMMAND_LINE, shown, f"cannot read value {_short(text)}: {why}")
        full, checked = _check_one(name, value, file=COMMAND_LINE, shown=shown)
        out.pop(full, None)  # keep the order given
        out[full] = checked
    return out
