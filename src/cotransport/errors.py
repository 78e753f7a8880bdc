"""Errors a user can cause by what they give us (files, command-line values).

Every such error prints as ONE line, `<file>: <key>: <message>`, so that `cotransport`
can report it and exit with `EXIT_BAD_INPUT` instead of showing a traceback.
"""

from __future__ import annotations

#: Process exit code for bad input (a scenario, a parameter, a command-line value).
EXIT_BAD_INPUT = 2


def _one_line(text: str) -> str:
    # A message from a library (YAML, shapely) may span lines; the contract is one line.
    return " ".join(str(text).split())


class InputError(Exception):
    """Bad input, located by `file` (a path, or "command line") and a dotted `key` path."""

    def __init__(self, file: str, key: str | None, message: str) -> None:
        self.file = str(file)
        self.key = key
        self.message = _one_line(message)
        super().__init__(str(self))

    def __str__(self) -> str:
        if self.key:
            return f"{self.file}: {self.key}: {self.message}"
        return f"{self.file}: {self.message}"

    def __reduce__(self) -> tuple[type[InputError], tuple[str, str | None, str]]:
        # keep pickling (e.g. multiprocessing) working with 3 args
        return (type(self), (self.file, self.key, self.message))


class ScenarioError(InputError):
    """A scenario file is unreadable, malformed or describes an impossible setup."""


class ParamError(InputError):
    """A parameter override names no parameter or has the wrong type, unit or sign."""


class Terminated(BaseException):
    """The process was sent SIGTERM. Raised by the command line's signal handler so that a
    run ends as on Ctrl-C (trace end line and summary saying "terminated"); a
    BaseException, like KeyboardInterrupt, so that no `except Exception` swallows it."""
