"""The JSON Schema of a scenario file, and the reference page written from it.

`scenario_schema()` is what `cotransport schema` prints: the pydantic models of
`cotransport.scenario` (`model_json_schema`), with the parameter table of
configs/paper.yaml under `params`, and the registered tasks and assigners. Editors use it
for completion and checks (the shipped scenarios point at `scenario.schema.json` beside
them with a yaml-language-server modeline). It describes the structure, the types, the
units and the bounds of single values; what needs the whole file (placements, overlaps,
robots named by faults, the limits that join values) only `cotransport validate` checks.

`reference_markdown()` is docs/scenarios.md, every key with its type, unit, default and
an example, read off the schema (`python docs/gen_scenarios.py` writes both files; a test
fails when either is stale).
"""

from __future__ import annotations

import copy
import json
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from pydantic.json_schema import GenerateJsonSchema, JsonSchemaValue

#: The schema's file name beside the shipped scenarios.
SCHEMA_FILE = "scenario.schema.json"

#: The modeline at the top of a scenario file that points an editor at the schema.
MODELINE = f"# yaml-language-server: $schema={SCHEMA_FILE}"

_DRAFT = "https://json-schema.org/draft/2020-12/schema"

# --- the parameters (configs/paper.yaml) ---------------------------------------------


def _param_schema(full: str, entry: Mapping[str, Any]) -> dict[str, Any]:
    """One parameter: its type from its default, its bounds from `cotransport.params`."""
    from cotransport.params import _bound, limits_of, quantity_pattern

    value, unit = entry["value"], str(entry["unit"])
    lo, hi = limits_of(full)
    bounds: dict[str, float] = {}
    rule = _bound(full)
    if rule in (">0", "(0,1]"):
        bounds["exclusiveMinimum"] = 0
    elif rule == ">=0":
        bounds["minimum"] = 0
    if lo is not None:
        bounds.pop("exclusiveMinimum", None) if lo > 0 else None
        bounds["minimum"] = max(lo, bounds.get("minimum", lo))
    if hi is not None:
        bounds["maximum"] = hi
    if rule == "(0,1]":
        bounds["maximum"] = min(1, bounds.get("maximum", 1))

    def scalar(v: Any) -> dict[str, Any]:
        if isinstance(v, bool):
            return {"type": "boolean"}
        kind = "integer" if isinstance(v, int) else "number"
        number = {"type": kind, **bounds}
        if not unit and kind == "integer":
            return number
        return {"anyOf": [number, {"type": "string", "pattern": quantity_pattern(unit)}]}

    if isinstance(value, list) and value and isinstance(value[0], list):
        schema: dict[str, Any] = {"type": "array", "minItems": 1, "items": {
            "type": "array", "items": scalar(value[0][0]), "minItems": len(value[0]),
            "maxItems": len(value[0])}}
    elif isinstance(value, list):
        schema = {"type": "array", "items": scalar(value[0]), "minItems": len(value),
                  "maxItems": len(value)}
    else:
        schema = scalar(value)
    schema["description"] = str(entry.get("reason", ""))
    schema["default"] = value
    schema["x-unit"] = unit
    schema["x-source"] = str(entry.get("source", ""))
    return schema


def params_schema() -> dict[str, Any]:
    """`params:`: every parameter by its full name, by its bare name where that is
    unambiguous, and nested under its namespace (`search: {T_old: 60}`)."""
    from cotransport.params import param_table

    table = param_table()
    full = {k: _param_schema(k, e) for k, e in table.items()}
    props: dict[str, Any] = dict(full)
    bare: dict[str, list[str]] = {}
    spaces: dict[str, dict[str, Any]] = {}
    for k in table:
        space, _, name = k.rpartition(".")
        bare.setdefault(name, []).append(k)
        if space:
            spaces.setdefault(space, {})[name] = full[k]
    for name, keys in bare.items():
        if len(keys) == 1 and name not in props:
            props[name] = {**full[keys[0]], "description": f"short for {keys[0]}"}
    for space, members in spaces.items():
        if space not in props:
            props[space] = {"type": "object", "properties": members,
                            "additionalProperties": False,
                            "description": f"the {space}.* parameters, by their bare names"}
    return {"type": ["object", "null"], "properties": props, "additionalProperties": False}


# --- tasks and assigners ---------------------------------------------------------------


def _assigner_schema(names: Iterable[str]) -> list[dict[str, Any]]:
    from cotransport.planner.assigners import registered_assigners

    known = registered_assigners()
    names = list(names)
    out: list[dict[str, Any]] = [{"type": "string", "enum": names}, {"type": "null"}]
    for name in names:
        cls = known[name]
        props: dict[str, Any] = {"name": {"const": name}}
        for key, default in cls.defaults.items():
            kind = ("boolean" if isinstance(default, bool) else "integer"
                    if isinstance(default, int) else "number"
                    if isinstance(default, float) else "string")
            props[key] = {"type": kind, "default": default}
        out.append({"type": "object", "properties": props, "required": ["name"],
                    "additionalProperties": False,
                    "description": getattr(cls, "summary", "") or name})
    return out


# --- the schema --------------------------------------------------------------------------


class _InOrder(GenerateJsonSchema):
    """Keys in the order the models declare them (pydantic sorts them by default), so
    that the schema and the page read like a scenario file."""

    def sort(self, value: JsonSchemaValue, parent_key: str | None = None) -> JsonSchemaValue:
        return value


def _walk(node: Any, visit: Any) -> Any:
    if isinstance(node, dict):
        node = visit(node)
        return {k: _walk(v, visit) for k, v in node.items()}
    if isinstance(node, list):
        return [_walk(v, visit) for v in node]
    return node


def scenario_schema(tasks: Sequence[str] | None = None,
                    assigners: Sequence[str] | None = None) -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of a scenario file.

    `tasks` and `assigners` are the names the schema allows (default: every one
    registered, plugins included); the committed `scenario.schema.json` has the built-in
    ones (`cotransport.planner.tasks.BUILTIN`, `cotransport.planner.assigners.BUILTIN`).
    """
    from cotransport.planner.assigners import registered_assigners
    from cotransport.planner.tasks.base import registered_tasks
    from cotransport.scenario_schema import _ScenarioFile

    raw = _ScenarioFile.model_json_schema(by_alias=True, schema_generator=_InOrder)
    defs = {k: k.lstrip("_") for k in raw.get("$defs", {})}

    def tidy(node: dict[str, Any]) -> dict[str, Any]:
        node = dict(node)
        if "$ref" in node:
            name = node["$ref"].rsplit("/", 1)[-1]
            node["$ref"] = f"#/$defs/{defs.get(name, name)}"
        if isinstance(node.get("properties"), dict):
            # pydantic titles every field after its name; they say nothing more.
            node["properties"] = {k: {kk: vv for kk, vv in v.items() if kk != "title"}
                                  for k, v in node["properties"].items()}
        if isinstance(node.get("title"), str) and node["title"].startswith("_"):
            node["title"] = node["title"].lstrip("_")
        if "discriminator" in node:
            disc = dict(node["discriminator"])
            disc["mapping"] = {k: f"#/$defs/{defs.get(v.rsplit('/', 1)[-1], v)}"
                               for k, v in disc.get("mapping", {}).items()}
            node["discriminator"] = disc
        return node

    schema = _walk(raw, tidy)
    schema["$defs"] = {defs[k]: v for k, v in schema.get("$defs", {}).items()}
    props = schema["properties"]
    props["params"] = {**params_schema(),
                       **{k: props["params"][k] for k in ("description", "examples",
                                                          "x-default")}}
    task_names = list(tasks if tasks is not None else registered_tasks())
    props["tasks"]["items"] = {"type": "string", "enum": task_names}
    names = list(assigners if assigners is not None else sorted(registered_assigners()))
    props["assigner"] = {**{k: v for k, v in props["assigner"].items() if k != "anyOf"},
                         "anyOf": _assigner_schema(names)}
    return {"$schema": _DRAFT, "title": "cotransport scenario",
            **{k: v for k, v in schema.items() if k != "title"}}


def builtin_schema() -> dict[str, Any]:
    """The schema with the built-in tasks and assigners only (the committed file)."""
    from cotransport.planner.assigners import BUILTIN as ASSIGNERS
    from cotransport.planner.tasks import BUILTIN as TASKS

    return scenario_schema(TASKS, ASSIGNERS)


def schema_text(schema: Mapping[str, Any] | None = None) -> str:
    """The schema as the JSON text written to scenario.schema.json."""
    return json.dumps(schema if schema is not None else scenario_schema(), indent=2,
                      ensure_ascii=False) + "\n"


# --- the reference page ---------------------------------------------------------------


def _resolve(schema: Mapping[str, Any], node: Mapping[str, Any]) -> Mapping[str, Any]:
    ref = node.get("$ref")
    if isinstance(ref, str) and ref.startswith("#/$defs/"):
        return schema["$defs"][ref.rsplit("/", 1)[-1]]
    return node


def _type_text(schema: Mapping[str, Any], node: Mapping[str, Any]) -> str:
    """A short reading of a value's type: "number", "3 numbers", "list of box or wall"."""
    node = _resolve(schema, node)
    if "const" in node:
        return f"`{node['const']}`"
    if "enum" in node:
        return "one of " + ", ".join(f"`{v}`" for v in node["enum"])
    if "anyOf" in node:
        parts = [p for p in node["anyOf"] if p.get("type") != "null"]
        numbers = [p for p in parts if p.get("type") in ("number", "integer")]
        if numbers and all(p.get("type") in ("number", "integer", "string") for p in parts):
            return str(numbers[0]["type"])  # a number, or the same as a quantity string
        texts = []
        for p in parts:
            t = _type_text(schema, p)
            if t not in texts:
                texts.append(t)
        return " or ".join(texts)
    kind = node.get("type")
    if isinstance(kind, list):
        kind = next((k for k in kind if k != "null"), "any")
    if kind == "array":
        items = _resolve(schema, node.get("items", {}))
        n = node.get("minItems")
        if n is not None and n == node.get("maxItems"):
            return f"{n} {_type_text(schema, items)}s"
        if "discriminator" in items:
            kinds = [f"`{k}`" for k in items["discriminator"].get("mapping", {})]
            return f"list of {', '.join(kinds[:-1])} or {kinds[-1]} entries"
        if "$ref" in node.get("items", {}):
            return f"list of {str(items.get('title', 'mapping')).lower()}"
        return f"list of {_type_text(schema, items)}"
    if kind == "object":
        return "mapping"
    return str(kind or "any")


def _default_text(node: Mapping[str, Any]) -> str:
    if "x-default" in node and node["x-default"] is not None:
        return str(node["x-default"])
    if "default" in node:
        return "none" if node["default"] is None else f"`{json.dumps(node['default'])}`"
    return "required"


def _unit(node: Mapping[str, Any]) -> str:
    if "x-unit" in node:
        return str(node["x-unit"])
    return next((str(a["x-unit"]) for a in node.get("anyOf", []) if "x-unit" in a), "")


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _example(node: Mapping[str, Any]) -> str:
    examples = node.get("examples") or []
    if not examples:
        return ""
    return f"`{json.dumps(examples[0], separators=(', ', ': '))}`"


def _entries(schema: Mapping[str, Any], node: Mapping[str, Any]
             ) -> list[tuple[str, Mapping[str, Any]]]:
    """The mappings a value may be, with the suffix their keys take: "" for a mapping,
    "[]" for the entries of a list, "[box]" for those of a list of kinds."""
    node = _resolve(schema, node)
    if "properties" in node:
        return [("", node)]
    out: list[tuple[str, Mapping[str, Any]]] = []
    for alt in node.get("anyOf", []):
        out += _entries(schema, alt)
    if node.get("type") == "array" and "items" in node:
        items = _resolve(schema, node["items"])
        for alt in items.get("oneOf", []) or [items]:
            model = _resolve(schema, alt)
            if "properties" not in model:
                continue
            tag = model["properties"].get("type") or model["properties"].get("kind") or {}
            kinds = [tag["const"]] if "const" in tag else list(tag.get("enum", []))
            out.append((f"[{'/'.join(kinds)}]", model))
    return out


def _key_rows(schema: Mapping[str, Any]) -> list[tuple[str, Mapping[str, Any]]]:
    """(dotted key, schema) for every key of a scenario file, in the file's order, the
    keys of nested mappings after their parent."""
    rows: list[tuple[str, Mapping[str, Any]]] = []
    for key, node in schema["properties"].items():
        rows.append((key, node))
        if key == "params":
            continue  # the parameter table
        if key == "assigner":  # one row per assigner parameter, not one model each
            for _, model in _entries(schema, node):
                owner = model["properties"]["name"]["const"]
                for sub, member in model["properties"].items():
                    if sub != "name":
                        rows.append((f"{key}.{sub}", {
                            **member, "description": f"a parameter of the {owner} assigner"}))
            continue
        rows += _nested_rows(schema, key, node)
    return rows


def _nested_rows(schema: Mapping[str, Any], key: str, node: Mapping[str, Any],
                 depth: int = 3) -> list[tuple[str, Mapping[str, Any]]]:
    """The rows of the keys inside `key`'s mappings and list entries, each followed by
    its own (`map.obstacles[wall].pose`), down to `depth` levels."""
    rows: list[tuple[str, Mapping[str, Any]]] = []
    if depth <= 0:
        return rows
    for suffix, model in _entries(schema, node):
        for sub, member in model.get("properties", {}).items():
            rows.append((f"{key}{suffix}.{sub}", member))
            rows += _nested_rows(schema, f"{key}{suffix}.{sub}", member, depth - 1)
    return rows


def _bounds_text(node: Mapping[str, Any]) -> str:
    def find(n: Mapping[str, Any]) -> Mapping[str, Any]:
        if "anyOf" in n:
            return next((p for p in n["anyOf"] if p.get("type") in ("number", "integer")), {})
        if n.get("type") == "array":
            return find(n.get("items", {}))
        return n

    b = find(node)
    lo = (f"> {b['exclusiveMinimum']:g}" if "exclusiveMinimum" in b
          else f">= {b['minimum']:g}" if "minimum" in b else "")
    hi = f"<= {b['maximum']:g}" if "maximum" in b else ""
    return ", ".join(t for t in (lo, hi) if t)


_INTRO = """\
# Scenario files

Generated by `python docs/gen_scenarios.py` from the JSON Schema of a scenario
(`cotransport schema`, also `scenarios/scenario.schema.json`); do not edit by hand.

A scenario is a YAML file: the workspace, the handling object and its goal, the robots,
the obstacles (which the robots do not know), the task templates, and whatever differs
from the paper's parameters (`configs/paper.yaml`). `cotransport validate FILE` checks
one and prints what it read; `cotransport run FILE --out DIR` runs it. The shipped
scenarios (`cotransport scenarios` lists them) work by name from any folder
(`cotransport run sim1`); a file of that name in the working directory wins.

**In an editor.** The shipped scenarios start with the modeline

```yaml
{modeline}
```

which points editors that use the YAML language server (VS Code's YAML extension,
Neovim, Emacs, JetBrains) at the schema beside them: completion, the description of each
key on hover, and a mark under a misspelt key or a value of the wrong type. For a
scenario of your own, write the schema beside it with
`cotransport schema > scenario.schema.json` and start the file with the same line. The
schema knows each value alone; only `cotransport validate` checks what needs the whole
file (the rules below).

**Units.** Lengths are in m, angles (headings) in rad, times in s, as the column says. A
number may also be written as a string with a unit of the same quantity, converted on
reading: `"150 cm"`, `"90 deg"`, `"2 min"`. A unit of another quantity is an error.

## An example

Every key, most of them optional:

```yaml
{example}
```

## Keys

"required": the file must give it. `[box]`, `[wall]`, `[breakdown]`, ... : the keys of an
entry of that `type` (obstacles) or `kind` (faults).

| key | type | unit | default | example | what |
| --- | --- | --- | --- | --- | --- |
"""

#: The page's example: every kind of key once. tests/test_schema.py validates it.
EXAMPLE = """\
name: corridor
description: Four robots, a box and a pillar in the way
seed: 1
duration: 600
params: {T_old: 60, sensor.range: "2 m"}
world: {size: [12.0, 8.0]}
object: {pose: [2.0, 4.0, 0.0], goal: [10.0, 4.0]}
robots: {count: 4}          # or [{id: r1, pose: [2.3, 4.5, 0.0]}, ...]
obstacles:
  - {type: box, pose: [4.6, 4.7, 0.0]}                     # size: box.size
  - {type: box, id: boxB, pose: [4.2, 3.55, "90 deg"], size: [0.6, 0.4]}
  - {type: wall, size: [0.4, 0.4], pose: [7.0, 6.5, 0.0]}
  - {type: wall, polygon: [[8, 1], [9, 1], [8.5, 2]]}
tasks: [search, displace, handle]
faults:
  - {kind: breakdown, robot: r3, at: 300}
  - {kind: silent, robot: r2, from: 30, to: 60}
  - {kind: message_loss, p: 0.05}
  - {kind: sensor_miss, p: 0.2, robot: r1}
map:                        # what the robots know at the start (optional)
  obstacles: [{type: wall, size: [0.4, 0.4], pose: [7.0, 6.5, 0.0]}]
  searched: [{polygon: [[0, 0], [3, 0], [3, 8], [0, 8]], age: 30}]
assigner: paper             # or {name: random, p_optional: 0.5}
extra: {note: a free-form mapping, carried into the trace}"""


def _rules() -> str:
    from cotransport import scenario_limits as sc

    return f"""
## The rules `cotransport validate` enforces

Every problem is one line, `<file>: <key>: <message>`, and exit code 2; `run` checks the
same before it runs anything.

- **Keys.** An unknown key is refused, with "did you mean" among the keys of its level
  (the same for task, assigner, obstacle type, fault kind and parameter names). A key
  given twice in one mapping is refused (YAML would keep the last). `params` take full
  names (`search.T_old`), bare names when only one namespace has them (`T_old`), or
  mappings by namespace (`search: {{T_old: 60}}`); `--set KEY=VALUE` on the command line
  comes last and wins.
- **Values.** Every value has its type; a parameter has its default's type (an integer
  where the default is one), and every numeric parameter has bounds (the table below;
  reasons in `docs/decisions.md`). Seeds are integers from 0 to 2**63 - 1.
- **The workspace.** Everything lies inside it: the object at its start and at its goal,
  every robot, box and wall (a wall may reach the edge, not past it).
- **Nothing overlaps** (touching is fine): a box with a wall or an earlier box; the
  object at its start with a wall or a box; the object at its goal with a wall (a box
  there can be moved away); a robot (a disc of robot.radius) with a wall, a box, an
  object or another robot. The message names both and where the other is.
- **Objects.** `object:` is one object, `objects:` a list of them (not both): each with
  its pose and goal, and optionally its own `size` and `grasp_positions` (at least
  `object.min_holders` of them). Names are unique (default o1, o2, ...); no two objects
  overlap at their starts, nor at their goals. `robots: {{count: n}}` fills the objects'
  grasp positions in turn (each one's first hole, then each one's second, ...). The run
  ends when every object has reached its goal.
- **A wall** is a rectangle (`pose` and `size`) or a `polygon`, not both; a polygon is
  simple (no self-intersection), has area and at most {sc.MAX_VERTICES:,} vertices.
- **Robots.** `count` places them at the grasp positions; robots beyond them go on rings
  around the formation, and when they do not all fit the error says how many do. There
  must be at least `object.min_holders` robots, and `object.min_holders` may not exceed
  the number of grasp positions. Ids are unique (among robots, and among obstacles).
- **Tasks** are registered task names (built-in: search, displace, handle, localize; or a
  plugin's), each listed once.
- **The map** (`map:`) is what the robots know at the start, apart from the truth
  (`obstacles:`, which they do not know): its obstacles (walls unremovable, boxes
  removable; ids default map-wall1, map-box1, ...) are known to the planner from cycle 0
  and confirmed, moved or dropped by the sensors like any other; each lies (for a box:
  wholly) inside the workspace and clear of the objects and robots at their starts.
  Each `searched` area (a polygon, a rectangle, or with neither the whole workspace)
  holds some of the workspace; its cells' timers start at its `age` (s, zero or
  positive), the smallest age where areas overlap; an area older than search.T_old is
  searched again at once. Without a map every timer starts older than any T_old.
- **Faults** name robots of the scenario; a robot breaks down at most once; `silent`
  ends after it starts.
- **Assigner** is a registered name, or a mapping with `name` and that assigner's own
  parameters, of their types.
- **Limits**, so that whatever passes runs in bounded time and memory: the file at most
  {sc.MAX_FILE_BYTES // 2**20} MB, and YAML anchors expanding to at most
  {sc.MAX_YAML_NODES:,} nodes, {sc.MAX_YAML_DEPTH} levels deep; names and ids at most
  {sc.MAX_NAME_CHARS} characters, the description {sc.MAX_TEXT_CHARS:,}; at most
  {sc.MAX_ROBOTS:,} robots, {sc.MAX_OBSTACLES:,} obstacles and {sc.MAX_OBSTACLES:,}
  faults; a side of the workspace at most {sc.MAX_WORLD_M:,.0f} m; at most
  {sc.MAX_GRID_CELLS:,} timer-grid cells (world.size / grid.cell), {sc.MAX_CYCLES:,}
  cycles (duration / cycle_s) and {sc.MAX_PHYSICS_STEPS:,} physics steps
  (duration x physics_hz); `extra` only JSON values (string keys, finite numbers), at most
  {sc.MAX_EXTRA_BYTES // 1024} kB.

**A warning, not an error.** `validate` and `run` warn (on stderr, and run anyway) when
search.T_old is shorter than the time the team needs to search the disc of search.R_s
once: the gray area would regrow faster than it is searched and the object would stop
for good (a deadlock; `docs/decisions.md`, "T_old = 90 s").
"""


def reference_markdown(schema: Mapping[str, Any] | None = None) -> str:
    """docs/scenarios.md: the keys, the rules and the parameters, read off `schema`
    (default: `builtin_schema()`)."""
    schema = copy.deepcopy(schema if schema is not None else builtin_schema())
    lines = [_INTRO.format(modeline=MODELINE, example=EXAMPLE).rstrip("\n")]
    for key, node in _key_rows(schema):
        target = _resolve(schema, node)
        what = str(node.get("description") or target.get("description") or "")
        unit = _unit(node)
        lines.append(f"| `{key}` | {_cell(_type_text(schema, node))} | {_cell(unit)} | "
                     f"{_cell(_default_text(node))} | {_cell(_example(node))} | "
                     f"{_cell(' '.join(what.split()))} |")
    lines.append(_rules().rstrip("\n"))
    lines += [
        "",
        "## Parameters",
        "",
        "Under `params:` (or `--set KEY=VALUE`). The defaults are `configs/paper.yaml`'s, "
        "with their source in the paper (\"open\": the paper leaves the number open and we "
        "chose it; `docs/decisions.md` says why).",
        "",
        "| key | type | unit | default | bounds | source | why this default |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    params = schema["properties"]["params"]["properties"]
    for key, node in params.items():
        if "x-source" not in node or node.get("description", "").startswith("short for"):
            continue  # a bare name or a namespace: the same parameter again
        lines.append(f"| `{key}` | {_cell(_type_text(schema, node))} | "
                     f"{_cell(node['x-unit'])} | `{json.dumps(node['default'])}` | "
                     f"{_cell(_bounds_text(node))} | {_cell(node['x-source'])} | "
                     f"{_cell(node['description'])} |")
    return "\n".join(lines) + "\n"
