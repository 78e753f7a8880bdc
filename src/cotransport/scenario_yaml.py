"""Reading a scenario file: hardened YAML in, plain data out.

A safe loader that refuses duplicate keys, with anchors and aliases counted as expanded
(a billion-laughs file is refused, not loaded), nesting, file size and encoding bounded
(`scenario_limits`); a missing file that names a shipped scenario gets its closest name.
Every problem is one `ScenarioError` line.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml
from yaml.constructor import ConstructorError

from cotransport import shipped
from cotransport.params import (
    suggest,
)
from cotransport.scenario_limits import (
    MAX_FILE_BYTES,
    MAX_YAML_CHARS,
    MAX_YAML_DEPTH,
    MAX_YAML_NODES,
    _fail,
)

# --- reading ------------------------------------------------------------------------


# libyaml's parser when PyYAML has it: some ten times faster on long polygons.
_SafeLoader: type = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class _Loader(_SafeLoader):
    """SafeLoader that refuses duplicate keys (PyYAML would silently keep the last)."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        seen: set = set()
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue
            key = self.construct_object(key_node, deep=deep)
            try:
                duplicate = key in seen
            except TypeError:  # unhashable: the base class reports it
                continue
            if duplicate:
                raise ConstructorError(
                    None, None, f"duplicate key {key!r}", key_node.start_mark
                )
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


def _check_expansion(root: yaml.Node, file: str) -> None:
    """Refuse a document whose anchors and aliases expand past the limits.

    PyYAML shares an aliased node's object, so loading a billion-laughs file is cheap; but
    everything after (validation, the JSON of the trace header) walks the expanded tree.
    The expanded size is counted per distinct node (memoised), so this takes time in the
    file's size, not in the expansion's.
    """
    sizes: dict[int, tuple[int, int]] = {}  # id(node) -> (nodes, characters) expanded
    open_: set[int] = set()

    def size(node: yaml.Node, depth: int) -> tuple[int, int]:
        key = id(node)
        if key in sizes:
            return sizes[key]
        if key in open_:
            _fail(file, None, "an alias refers to a node that contains it (a recursive "
                  "anchor); scenario files must be trees")
        if depth > MAX_YAML_DEPTH:
            _fail(file, None, f"nested deeper than {MAX_YAML_DEPTH} levels")
        if isinstance(node, yaml.ScalarNode):
            out = (1, len(node.value))
        else:
            open_.add(key)
            children = (node.value if isinstance(node, yaml.SequenceNode)
                        else [n for pair in node.value for n in pair])
            nodes, chars = 1, 0
            for child in children:
                n, c = size(child, depth + 1)
                nodes, chars = nodes + n, chars + c
                if nodes > MAX_YAML_NODES:
                    _fail(file, None, f"expands (anchors and aliases included) to more than "
                          f"{MAX_YAML_NODES:,} YAML nodes")
                if chars > MAX_YAML_CHARS:
                    _fail(file, None, f"expands (anchors and aliases included) to more than "
                          f"{MAX_YAML_CHARS:,} characters of text")
            open_.discard(key)
            out = (nodes, chars)
        sizes[key] = out
        return out

    size(root, 0)


def _parse(text: str, file: str) -> Any:
    """`yaml.load` with the expansion checked between composing and constructing."""
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        _check_expansion(node, file)
        return loader.construct_document(node)
    finally:
        loader.dispose()


def _no_such_file(given: str) -> str:
    """The message for a missing file, naming the shipped scenarios when `given` is a name."""
    known = shipped.names()
    stem = shipped.name_of(given)
    if stem is None or not known:
        return "no such file"
    hint = suggest(stem, known)
    tail = f"did you mean {hint[0]}?" if hint else f"shipped: {', '.join(known)}"
    return f"no such file, nor a shipped scenario of that name; {tail}"


def _read(path: str | Path, file: str) -> Any:
    p = Path(path)
    if not p.exists():
        _fail(file, None, _no_such_file(file))
    if p.is_dir():
        _fail(file, None, "is a directory, not a scenario file")
    if not p.is_file():
        _fail(file, None, "is not a regular file")
    try:
        with p.open("rb") as fh:
            raw = fh.read(MAX_FILE_BYTES + 1)
        if len(raw) > MAX_FILE_BYTES:
            _fail(file, None, f"is larger than {MAX_FILE_BYTES // 2**20} MB, the most a "
                  "scenario file may be")
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        _fail(file, None, "is not UTF-8 text")
    except OSError as exc:
        _fail(file, None, f"cannot read ({exc.strerror or exc})")
    try:
        return _parse(text, file)  # a SafeLoader subclass
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        problem = getattr(exc, "problem", None) or str(exc)
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        _fail(file, None, f"invalid YAML{at}: {problem}")
    except RecursionError:
        _fail(file, None, f"nested deeper than {MAX_YAML_DEPTH} levels")
    except (ValueError, TypeError, OverflowError) as exc:
        # A scalar the constructor cannot make: an int of 5,000 digits, a bad date, ...
        _fail(file, None, f"invalid YAML: {exc}")
