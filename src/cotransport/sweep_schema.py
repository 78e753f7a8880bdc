"""The sweep file's schema: pydantic models with unknown keys refused, and the JSON
Schema they give (`cotransport schema --sweep`, `sweeps/sweep.schema.json`).

`check_structure` is the first step of `cotransport.study.sweep_from_dict`: every key
known, every value of its type (one `SweepError` line naming the file and the key);
what needs the registries or the files (a parameter's name and value, an assigner's
name and parameters, a scenario file that exists, a generator family and its ranges)
`cotransport.study` checks after it, still before any cluster starts. docs/sweeps.md
says what each key means.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from typing import Annotated, Any

from pydantic import Field, PlainValidator, ValidationError, WithJsonSchema
from pydantic_core import PydanticCustomError

from cotransport.scenario_limits import MAX_SEED, _short
from cotransport.scenario_schema import Ident, _Strict

#: The schema's file name beside the example sweeps.
SCHEMA_FILE = "sweep.schema.json"
MODELINE = f"# yaml-language-server: $schema={SCHEMA_FILE}"

#: What a `{generate: FAMILY, ...}` entry may give the generator besides the family
#: (`cotransport generate`'s options of the same names; a number or [low, high]).
GENERATE_OPTIONS = ("robots", "objects", "boxes", "walls", "size", "noise")


def _bad(message: str) -> PydanticCustomError:
    return PydanticCustomError("bad_value", "{message}", {"message": message})


def _passed(value: Any) -> Any:
    return value  # checked by cotransport.study, which knows the registries and files


#: A value checked by hand after the structure (its schema is set in `sweep_schema`).
_BY_HAND = PlainValidator(_passed)


def _whole(value: Any, lo: int, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise _bad(f"must be an integer, got {_short(value)}")
    if value < lo:
        raise _bad(f"must be at least {lo} ({what}), got {value}")
    return value


def _one_or_list(value: Any, check: Any) -> list[Any]:
    items = list(value) if isinstance(value, list | tuple) else [value]
    if not items:
        raise _bad("an empty list")
    out = []
    for i, v in enumerate(items):
        try:
            out.append(check(v))
        except PydanticCustomError as exc:
            if not isinstance(value, list | tuple):
                raise
            raise PydanticCustomError("bad_item", "{message}",  # named key[i]
                                      {"message": exc.message(), "index": i}) from None
    return out


def _robots(value: Any) -> list[int]:
    return _one_or_list(value, lambda v: _whole(v, 1, "robots"))


def _duration(value: Any) -> list[float]:
    def one(v: Any) -> float:
        if isinstance(v, bool) or not isinstance(v, int | float) or not v > 0 \
                or v != v or v == float("inf"):
            raise _bad(f"must be a positive number of seconds, got {_short(v)}")
        return float(v)

    return _one_or_list(value, one)


def _text(value: Any) -> str | None:
    if value is not None and not isinstance(value, str):
        raise _bad(f"must be a string, got {_short(value)}")
    return value


def _combine(value: Any) -> str:
    if value not in ("product", "zip"):
        raise _bad(f"must be product or zip, got {_short(value)}")
    return str(value)


_SEED_RANGE = {
    "type": "object", "description": "{from: first, count: n}: the seeds first, first + 1, "
    "..., first + n - 1", "required": ["count"], "additionalProperties": False,
    "properties": {"from": {"type": "integer", "minimum": 0, "maximum": MAX_SEED,
                            "default": 0, "description": "the first seed"},
                   "count": {"type": "integer", "minimum": 1, "description": "how many seeds"}}}


def _seeds(value: Any) -> Any:
    if value is None:
        return [0]
    if isinstance(value, Mapping):
        if set(value) - {"from", "count"} or "count" not in value:
            raise _bad("must be a list of integers or {from: first, count: n}, got "
                       + _short(value))
        return [_whole(value.get("from", 0), 0, "the first seed"),
                _whole(value["count"], 1, "how many seeds")]
    seeds = _one_or_list(value, lambda v: _whole(v, 0, "a seed"))
    if len(set(seeds)) != len(seeds):
        raise _bad("lists a seed twice")
    return seeds


_RANGE = {"anyOf": [{"type": "number"}, {"type": "array", "items": {"type": "number"},
                                         "minItems": 2, "maxItems": 2}]}


def _families() -> list[str]:
    from cotransport.worldgen.families import FAMILIES

    return list(FAMILIES)


def _scenario_entry_schema() -> dict[str, Any]:
    generate = {
        "type": "object", "required": ["generate"], "additionalProperties": False,
        "description": "worlds drawn by the generator (cotransport generate), one per seed",
        "properties": {
            "generate": {"enum": _families(), "description": "the generator family"},
            **{k: {**_RANGE, "description": f"cotransport generate --{k}: a number or "
                   "[low, high]"} for k in GENERATE_OPTIONS if k != "noise"},
            "noise": {"type": "boolean", "description": "sensor noise and odometry drift "
                      "on or off (default: drawn)"},
        }}
    return {"anyOf": [
        {"type": "string", "description": "a scenario file (relative to the sweep file) "
         "or a shipped scenario's name"},
        {"type": "object", "properties": {"file": {"type": "string"}}, "required": ["file"],
         "additionalProperties": False},
        generate]}


def _assigner_entry_schema() -> dict[str, Any]:
    from cotransport.planner.assigners import BUILTIN
    from cotransport.schema import _assigner_schema

    return {"anyOf": [s for s in _assigner_schema(BUILTIN) if s.get("type") != "null"]}


def _params_schema() -> dict[str, Any]:
    """Every parameter by its full or unambiguous bare name; a value, or a list of
    values (an axis)."""
    from cotransport.schema import params_schema

    props = {}
    for key, node in params_schema()["properties"].items():
        if node.get("type") == "object":
            continue  # `search: {T_old: ...}` nesting is a scenario file's, not a sweep's
        props[key] = {"anyOf": [node, {"type": "array", "items": node, "minItems": 1}],
                      "description": node.get("description", "")}
    return {"type": "object", "properties": props, "additionalProperties": False}


class _SweepFile(_Strict):
    """A sweep: scenarios crossed with seeds and the axes (assigner, robots, params,
    duration); one run per combination."""

    name: Ident | None = Field(None, description="the sweep's name (the table's `sweep` "
                               "column); default the file's stem")
    description: Annotated[str | None, PlainValidator(_text),
                           WithJsonSchema({"type": ["string", "null"]})] = Field(
        None, description="one line on what the sweep studies")
    scenarios: Annotated[Any, _BY_HAND] = Field(
        description="scenario files, shipped names or {generate: FAMILY} entries")
    seeds: Annotated[Any, PlainValidator(_seeds), WithJsonSchema({"anyOf": [
        {"type": "integer", "minimum": 0},
        {"type": "array", "items": {"type": "integer", "minimum": 0}, "minItems": 1,
         "uniqueItems": True},
        _SEED_RANGE]})] = Field(
        None, description="the seeds each combination runs with; default [0]")
    assigner: Annotated[Any, _BY_HAND] = Field(
        "paper", description="Step 4's method: a name, {name: ..., <its parameters>}, or a "
        "list of them (an axis)")
    robots: Annotated[Any, PlainValidator(_robots), WithJsonSchema({"anyOf": [
        {"type": "integer", "minimum": 1},
        {"type": "array", "items": {"type": "integer", "minimum": 1}, "minItems": 1}]})] \
        = Field(None, description="robots.count (or the first n listed robots); a list is "
                "an axis")
    params: Annotated[Any, _BY_HAND] = Field(
        None, description="parameters of configs/paper.yaml; a list of values is an axis")
    duration: Annotated[Any, PlainValidator(_duration), WithJsonSchema({"anyOf": [
        {"type": "number", "exclusiveMinimum": 0},
        {"type": "array", "items": {"type": "number", "exclusiveMinimum": 0},
         "minItems": 1}]})] = Field(
        None, description="s; replaces each scenario's duration; a list is an axis")
    combine: Annotated[str, PlainValidator(_combine),
                       WithJsonSchema({"enum": ["product", "zip"]})] = Field(
        "product", description="product: every combination of the axes; zip: the "
        "list-valued axes element by element (one length)")


def check_structure(data: Any, file: str) -> None:
    """Every key known and every value of its type, or one `SweepError` line."""
    from cotransport.study import SweepError

    if not isinstance(data, Mapping):
        raise SweepError(file, None, "top level must be a mapping (scenarios:, seeds:, ...)")
    try:
        _SweepFile.model_validate(data)
    except ValidationError as exc:
        err = exc.errors(include_url=False)[0]
        where = [str(p) for p in err["loc"] if p != "from_"] + (
            ["from"] if "from_" in err["loc"] else [])
        if err["type"] == "unknown_key":
            where.append(err["ctx"]["key"])
        elif err["type"] == "bad_item" and where:
            where[-1] += f"[{err['ctx']['index']}]"
        message = ("required key is missing" if err["type"] == "missing"
                   else f"must be a mapping, got {_short(err.get('input'))}"
                   if err["type"] in ("model_type", "model_attributes_type") else err["msg"])
        raise SweepError(file, ".".join(where) or None, message) from None


# --- the JSON Schema ----------------------------------------------------------------


def sweep_schema(assigners: Sequence[str] | None = None) -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of a sweep file (`assigners`: the names allowed,
    default the built-in ones, as the committed file has them)."""
    from cotransport.schema import _DRAFT, _assigner_schema, _InOrder

    raw = _SweepFile.model_json_schema(by_alias=True, schema_generator=_InOrder)
    props = {k: {kk: vv for kk, vv in v.items() if kk != "title"}
             for k, v in raw["properties"].items()}
    scen = _scenario_entry_schema()
    props["scenarios"] = {**props["scenarios"], "anyOf": [
        scen, {"type": "array", "items": scen, "minItems": 1}]}
    if assigners is None:
        entry = _assigner_entry_schema()
    else:
        entry = {"anyOf": [s for s in _assigner_schema(assigners) if s.get("type") != "null"]}
    props["assigner"] = {**props["assigner"], "anyOf": [
        entry, {"type": "array", "items": entry, "minItems": 1}]}
    props["params"] = {**props["params"], **_params_schema()}
    return {"$schema": _DRAFT, "title": "cotransport sweep", "description": " ".join(
        str(raw.get("description", "")).split()), "type": "object", "properties": props,
        "required": raw.get("required", []), "additionalProperties": False}


def sweep_schema_text(schema: Mapping[str, Any] | None = None) -> str:
    """The schema as the JSON text written to sweeps/sweep.schema.json."""
    return json.dumps(schema if schema is not None else sweep_schema(), indent=2,
                      ensure_ascii=False) + "\n"
