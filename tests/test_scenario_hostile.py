"""Every key of the scenario schema given a value of the wrong type: one line, exit 2.

The keys come from the JSON Schema that `cotransport schema` prints (walking properties,
array items, nested objects and the branches of a union), not from a list kept here; so a
key added to the schema is tried without touching this file. Each key gets each of a list,
a mapping, a string, a number, a bool and null that the schema refuses there, inside
an otherwise valid scenario; `cotransport validate` (in-process) must then exit 2 with one
line on stderr naming the file and the key, and no traceback.
"""

from __future__ import annotations

import copy
import functools
import io
import json
import time
from collections.abc import Iterator
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path
from typing import Any

import pytest

from cotransport.cli import main

jsonschema = pytest.importorskip("jsonschema")  # nbformat's dependency: in `.[test]`

Path_ = tuple[str | int, ...]

#: Valid scenarios that between them hold every kind of value the schema describes: one
#: object with every obstacle and fault kind and an assigner with parameters, and a list of
#: objects with listed robots.
BASES: list[dict[str, Any]] = [
    {
        "name": "a", "description": "hostile base", "seed": 1, "duration": 60,
        "params": {"T_old": 120},
        "world": {"size": [12, 8]},
        "object": {"pose": [2, 4, 0], "goal": [10, 4], "size": [1.2, 0.6],
                   "grasp_positions": [[0.3, 0.5], [-0.3, -0.5], [-0.3, 0.5], [0.3, -0.5]]},
        "robots": {"count": 4},
        "obstacles": [
            {"type": "box", "id": "b1", "pose": [6.5, 4.2, 0], "size": [0.6, 0.4]},
            {"type": "wall", "id": "w1", "size": [1, 2], "pose": [6, 6.5, 0]},
            {"type": "wall", "id": "w2", "polygon": [[7, 1], [8, 1], [7.5, 2]]},
        ],
        "tasks": ["search", "displace", "handle"],
        "faults": [
            {"kind": "breakdown", "robot": "r3", "at": 30},
            {"kind": "silent", "robot": "r2", "from": 10, "to": 20},
            {"kind": "message_loss", "p": 0.1, "robot": "r1"},
        ],
        "assigner": {"name": "random", "p_optional": 0.5},
        "extra": {"note": "x"},
    },
    {
        "world": {"size": [12, 8]},
        "objects": [{"name": "a", "pose": [2, 2, 0], "goal": [10, 2]},
                    {"name": "b", "pose": [2, 6, 0], "goal": [10, 6]}],
        "robots": [{"id": "r1", "pose": [5, 4, 0]}, {"pose": [6, 4, 0]}],
        "assigner": "greedy",
    },
]

#: One value of each JSON type; those the schema allows at a key are not tried there.
WRONG: list[Any] = [[1], {"wrong": 1}, "wrong", 2.5, True, None]


def _schema() -> dict[str, Any]:
    """What `cotransport schema` prints."""
    out = io.StringIO()
    with redirect_stdout(out):
        assert main(["schema"]) == 0
    return json.loads(out.getvalue())


class _Walk:
    """The (scenario, key path) pairs to try, read off the schema over the base scenarios."""

    def __init__(self, root: dict[str, Any]) -> None:
        self.root = root
        self.defs = root.get("$defs", {})
        self.cases: list[tuple[dict[str, Any], Path_, Any]] = []
        self.seen: set[tuple[str, int]] = set()
        self.visited: set[tuple[int, str]] = set()  # (id(object schema), property)

    def valid(self, schema: dict[str, Any], value: Any) -> bool:
        return jsonschema.Draft202012Validator({**schema, "$defs": self.defs}).is_valid(value)

    def resolve(self, schema: dict[str, Any]) -> dict[str, Any]:
        while "$ref" in schema:
            schema = self.defs[schema["$ref"].rsplit("/", 1)[-1]]
        return schema

    def branches(self, schema: dict[str, Any]) -> list[dict[str, Any]]:
        schema = self.resolve(schema)
        union = schema.get("anyOf") or schema.get("oneOf")
        if not union:
            return [schema]
        return [b for u in union for b in self.branches(u)]

    def walk(self, doc: dict[str, Any], path: Path_, schema: dict[str, Any]) -> None:
        pattern = ".".join("[]" if isinstance(p, int) else p for p in path)
        value = _get(doc, path)
        for branch in self.branches(schema):
            key = (pattern, id(branch))
            if path and key in self.seen:  # the root: once per base scenario
                continue
            if path and not self.valid(branch, value):
                # Another branch than the value's: walk it over its own smallest instance
                # (an object whose required keys are constants, e.g. {name: auction}).
                minimal = _minimal(branch)
                if minimal is None:
                    continue
                self.seen.add(key)
                self.descend(_set(doc, path, minimal), path, branch)
                continue
            self.seen.add(key)
            self.descend(doc, path, branch)
        # Once per key of each kind (a box's pose and a wall's are two keys).
        if path and (pattern, -id(schema)) not in self.seen:
            self.seen.add((pattern, -id(schema)))
            for wrong in WRONG:
                if not self.valid(schema, wrong):
                    self.cases.append((doc, path, wrong))

    def descend(self, doc: dict[str, Any], path: Path_, schema: dict[str, Any]) -> None:
        value = _get(doc, path)
        if isinstance(value, dict):
            for prop, sub in schema.get("properties", {}).items():
                self.visited.add((id(schema), prop))
                if prop in value:
                    self.walk(doc, (*path, prop), sub)
                    continue
                filler = _filler(self.resolve(sub))
                self.walk(_set(doc, (*path, prop), filler), (*path, prop), sub)
        elif isinstance(value, list) and isinstance(schema.get("items"), dict):
            for i in range(len(value)):
                self.walk(doc, (*path, i), schema["items"])

    def objects(self) -> Iterator[tuple[dict[str, Any], str]]:
        """Every (object schema, property) reachable from the root."""
        stack: list[Any] = [self.root]
        done: set[int] = set()
        while stack:
            node = stack.pop()
            if isinstance(node, list):
                stack.extend(node)
            if not isinstance(node, dict) or id(node) in done:
                continue
            done.add(id(node))
            for prop in node.get("properties", {}) if isinstance(
                    node.get("properties"), dict) else ():
                yield node, prop
            stack.extend(v for k, v in node.items() if k not in ("default", "examples"))


def _get(doc: Any, path: Path_) -> Any:
    for p in path:
        doc = doc[p]
    return doc


def _set(doc: dict[str, Any], path: Path_, value: Any) -> dict[str, Any]:
    out = copy.deepcopy(doc)
    _get(out, path[:-1])[path[-1]] = value
    return out


def _minimal(schema: dict[str, Any]) -> dict[str, Any] | None:
    props = schema.get("properties", {})
    required = schema.get("required", [])
    if schema.get("type") != "object" or not all("const" in props.get(r, {})
                                                 for r in required):
        return None
    return {r: props[r]["const"] for r in required}


def _filler(schema: dict[str, Any]) -> Any:
    """What to put at an absent key to walk inside it: its default, its example, or an
    empty mapping for an object."""
    for value in (schema.get("default"), *schema.get("examples", [])[:1]):
        if isinstance(value, dict | list) and value:
            return copy.deepcopy(value)
    return {} if "object" in (schema.get("type") or ()) else None


def _key(path: Path_) -> str:
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else p)
    return out


def _named(path: Path_) -> str:
    """The key an error must name: the path without its trailing list indices."""
    while path and isinstance(path[-1], int):
        path = path[:-1]
    return _key(path)


def _validate(path: Path) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = main(["validate", str(path)])
    return code, out.getvalue(), err.getvalue()


def _once_per_test(monkeypatch: pytest.MonkeyPatch) -> None:
    """What each call would build again the same: the plugin registries' scan of the
    installed distributions' entry points (some 30 ms in a large environment; nothing is
    installed during the test) and the command line's argparse parser (some 20 ms)."""
    from cotransport import cli
    from cotransport.planner import registry

    monkeypatch.setattr(registry, "entry_points", functools.cache(registry.entry_points))
    monkeypatch.setattr(cli, "_parser", functools.cache(cli._parser))


def test_the_bases_are_valid(tmp_path: Path) -> None:
    schema = _schema()
    for n, base in enumerate(BASES):
        assert jsonschema.Draft202012Validator(schema).is_valid(base), n
        path = tmp_path / f"base{n}.yaml"
        path.write_text(json.dumps(base), encoding="utf-8")
        code, _, err = _validate(path)
        assert (code, err) == (0, ""), (n, err)


def test_every_key_with_every_wrong_type_is_one_line(tmp_path: Path,
                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    _once_per_test(monkeypatch)
    walk = _Walk(_schema())
    for base in BASES:
        walk.walk(base, (), walk.root)
    # Every key of the schema was reached (a new key needs a base scenario that holds it
    # only when it lies inside a new kind of list item).
    missed = [(node.get("title", "?"), prop) for node, prop in walk.objects()
              if (id(node), prop) not in walk.visited]
    assert not missed, missed
    assert len(walk.cases) > 500  # every parameter, in three spellings, and the rest

    started = time.process_time()  # CPU time: what the cases cost, whatever the load
    failures: list[str] = []
    for n, (doc, path, wrong) in enumerate(walk.cases):
        file = tmp_path / f"case{n}.yaml"
        file.write_text(json.dumps(_set(doc, path, wrong)), encoding="utf-8")
        shown = f"{_key(path)} = {json.dumps(wrong)}"
        try:
            code, out, err = _validate(file)
        except Exception as exc:  # a traceback: what this test hunts
            failures.append(f"{shown}: raised {type(exc).__name__}: {exc}")
            continue
        prefix = f"cotransport: {file}: {_named(path)}"
        if code != 2 or err.count("\n") != 1 or "Traceback" in err \
                or not err.startswith(prefix) or err[len(prefix)] not in ":.[":
            failures.append(f"{shown}: exit {code}, stderr {err!r}, stdout {out[:60]!r}")
        file.unlink()
    elapsed = time.process_time() - started
    assert not failures, f"{len(failures)} of {len(walk.cases)}:\n" + "\n".join(failures[:40])
    assert elapsed < 30, f"{len(walk.cases)} cases took {elapsed:.0f} s of CPU"


def test_every_parameter_set_with_every_wrong_type_is_one_line(
        capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    """`--set KEY=VALUE` the same way: each parameter (by every name the schema gives it),
    each wrong value written as YAML on the command line."""
    _once_per_test(monkeypatch)
    root = _schema()
    props = root["properties"]["params"]["properties"]
    small = Path(__file__).resolve().parent / "data" / "small.yaml"
    failures: list[str] = []
    tried = 0
    for name, schema in props.items():
        if schema.get("type") == "object":  # a namespace: `--set search={...}` is no name
            continue
        for wrong in WRONG:
            if jsonschema.Draft202012Validator(schema).is_valid(wrong):
                continue
            text = json.dumps(wrong)
            tried += 1
            code = main(["validate", str(small), "--set", f"{name}={text}"])
            out, err = capsys.readouterr()
            prefix = f"cotransport: command line: --set {name}"
            if code != 2 or err.count("\n") != 1 or not err.startswith(prefix) \
                    or err[len(prefix)] not in ":[" or out:
                failures.append(f"--set {name}={text}: exit {code}, stderr {err!r}")
    assert tried > 300
    assert not failures, "\n".join(failures[:40])
