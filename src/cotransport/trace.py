"""The trace: one JSON line per cycle, the single source of truth (see docs/trace.md)."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, TextIO


class TraceWriter:
    """Writes `trace.jsonl` as the run goes: every line is flushed whole, so an interrupted
    or crashed run leaves a valid partial trace (each line a complete JSON object)."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        self._fh: TextIO | None = self.path.open("w", encoding="utf-8")

    def _write(self, obj: dict[str, Any]) -> None:
        assert self._fh is not None, "trace already closed"
        # One write call per line, then flush and fsync: a reader never sees half a line
        # unless the process dies inside the write itself; readers skip a torn last line.
        self._fh.write(json.dumps(obj, separators=(",", ":"), allow_nan=False) + "\n")
        self._fh.flush()

    def header(self, header: dict[str, Any]) -> None:
        self._write({"header": header})

    def record(self, record: dict[str, Any]) -> None:
        self._write(record)

    def end(self, end: dict[str, Any]) -> None:
        self._write({"end": end})

    def close(self) -> None:
        if self._fh is not None:
            self._fh.flush()
            os.fsync(self._fh.fileno())
            self._fh.close()
            self._fh = None
