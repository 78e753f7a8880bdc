"""The planner's plugin registry: tasks and assigners by name (Sec. II-A, Fig. 2).

"The designer should prepare a 'task template' and a 'motion planner' independently for
each task": a task, like an assigner (Step 4's method), is a class registered by its
`name`, so that the cycle names it and never imports it. One `Registry` per kind of
plugin (`planner/tasks/base.py`, `planner/assigners/base.py`) knows the built-in ones (the
modules a package lists in its `BUILTIN`) and discovers the others through an entry point
group, refuses a second class under a name taken, and answers an unknown name with the
names it knows ("did you mean ...").
"""

from __future__ import annotations

from collections.abc import Iterable
from importlib import import_module
from importlib.metadata import entry_points
from typing import ClassVar, Generic, Protocol, TypeVar


class _Named(Protocol):
    name: ClassVar[str]


T = TypeVar("T", bound=_Named)


class Registry(Generic[T]):
    """Plugins of one kind by name: the built-in modules of `package` (its `BUILTIN`
    tuple, imported on first use so that registering them is their import) and those of
    the entry point group `group`. `kind` ("task", "assigner") and its `article` ("a",
    "an") word the errors."""

    def __init__(self, kind: str, package: str, group: str, article: str = "a") -> None:
        self.kind = kind
        self.package = package
        self.group = group
        self.article = article
        self._classes: dict[str, type[T]] = {}

    def register(self, cls: type[T]) -> type[T]:
        """Class decorator: make `cls` available by its `name`. A second class under a
        name taken is refused (ValueError); registering the same class again is a no-op."""
        name = cls.name
        taken = self._classes.get(name)
        if taken is not None and taken is not cls:
            raise ValueError(f"{self.article} {self.kind} named {name!r} is already "
                             f"registered ({taken!r})")
        self._classes[name] = cls
        return cls

    def load(self) -> dict[str, type[T]]:
        """Every plugin by name: the built-in ones, then the entry points' (loading one
        registers it)."""
        builtin: Iterable[str] = import_module(self.package).BUILTIN
        for name in builtin:
            import_module(f"{self.package}.{name}")
        for ep in entry_points(group=self.group):
            ep.load()
        return dict(self._classes)

    def unknown(self, name: str, known: Iterable[str] | None = None) -> str:
        """The one-line error for `name`, which is not among `known` (default: every
        plugin): the closest name when there is one, else them all."""
        from cotransport.params import suggest  # on the error path only: params loads yaml

        names = sorted(self.load() if known is None else known)
        hint = suggest(name, names)
        tail = f"did you mean {hint[0]}?" if hint else f"known: {', '.join(names)}"
        return f"unknown {self.kind} {name!r}; {tail}"

    def get(self, name: str) -> type[T]:
        """The plugin `name`; ValueError (`unknown`) when there is none."""
        known = self.load()
        if name not in known:
            raise ValueError(self.unknown(name, known))
        return known[name]
