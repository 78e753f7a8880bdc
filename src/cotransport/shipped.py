"""The scenarios shipped with the package: the paper's Simulations 1-3 and its experiment.

The wheel carries the repository's `scenarios/` folder as `cotransport/scenarios/`
(pyproject's force-include); a source checkout (an editable install) reads the folder
itself. So `cotransport run sim1` and `load_scenario("sim1")` work from any folder, and a
file of that name in the working directory still wins.

    from cotransport import shipped
    shipped.names()              # ['experiment', 'sim1', 'sim2', 'sim3']
    shipped.path("sim1")         # where its YAML is
    shipped.resolve("sim1")      # a path if one exists, else the shipped scenario's
"""

from __future__ import annotations

import functools
import importlib.resources
import os
from pathlib import Path

import yaml

#: Suffixes a scenario name may carry (`sim1.yaml` names sim1 too).
SUFFIXES = (".yaml", ".yml")


@functools.cache
def folder() -> Path | None:
    """The folder of the shipped scenarios: the wheel's copy, else the source checkout's."""
    try:
        res = importlib.resources.files("cotransport").joinpath("scenarios")
        if res.is_dir():
            return Path(str(res))
    except (FileNotFoundError, ModuleNotFoundError, NotADirectoryError):
        pass
    checkout = Path(__file__).resolve().parents[2] / "scenarios"
    return checkout if checkout.is_dir() else None


def names() -> list[str]:
    """The shipped scenarios' names, sorted."""
    where = folder()
    if where is None:
        return []
    return sorted(p.stem for p in where.iterdir() if p.suffix in SUFFIXES and p.is_file())


def path(name: str) -> Path | None:
    """The file of the shipped scenario `name` (with or without .yaml), or None."""
    where = folder()
    stem = name_of(name)
    if where is None or stem is None:
        return None
    for suffix in SUFFIXES:
        candidate = where / f"{stem}{suffix}"
        if candidate.is_file():
            return candidate
    return None


def name_of(name: str) -> str | None:
    """`name` without a .yaml suffix, or None when it is a path (has a folder in it)."""
    if not name or os.sep in name or (os.altsep and os.altsep in name) or "/" in name:
        return None
    for suffix in SUFFIXES:
        if name.endswith(suffix):
            return name[: -len(suffix)]
    return name


def resolve(given: str | os.PathLike[str]) -> Path:
    """`given` when it is a file; else the shipped scenario so named (a folder `sim1/`,
    say a run's output, does not hide the scenario sim1); else `given` unchanged (the
    reader then says what is wrong with it)."""
    p = Path(given)
    if p.is_file():
        return p
    return path(str(given)) or p


def description(name: str) -> str:
    """The `description:` of a shipped scenario ("" if it has none or cannot be read)."""
    file = path(name)
    if file is None:
        return ""
    try:
        data = yaml.safe_load(file.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError):
        return ""
    text = data.get("description") if isinstance(data, dict) else None
    return " ".join(str(text).split()) if text else ""
