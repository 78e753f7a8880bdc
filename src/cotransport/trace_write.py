"""Writing a trace: `TraceWriter`, one JSON line per cycle as the run goes, and the atomic
writes every output file goes through (docs/trace.md). Reading is `cotransport.trace`.
"""

from __future__ import annotations

import gzip
import json
import os
import secrets
from pathlib import Path
from typing import Any, BinaryIO

from cotransport.record import CycleRecord
from cotransport.trace_light import LIGHT_FORMAT, Lightener, check_detail


class TraceWriter:
    """Writes `trace.jsonl` as the run goes: every line is flushed whole, so an interrupted
    or crashed run leaves a valid partial trace (each line a complete JSON object).

    A path ending in `.gz` (`trace.jsonl.gz`) is written compressed, as one gzip member
    whose deflate stream is sync-flushed after every line: the bytes on disk always decode
    to whole lines, and only `close` writes the gzip trailer, so a reader tells a run that
    was killed (no trailer: `Trace.load` warns that the stream ends early) from a whole
    file. The header carries no name and no time (`mtime=0`): one seed, one file.

    `detail="light"` writes a light trace (format 9, `cotransport.trace_light`): each
    record without its per-pair detail, its id-keyed lists as changes.
    """

    def __init__(self, path: str | os.PathLike[str], *, compresslevel: int = 6,
                 detail: str = "full") -> None:
        self._lighten = Lightener() if check_detail(detail) == "light" else None
        self.path = Path(path)
        self._fh: BinaryIO | None = self.path.open("wb")
        self._gz: gzip.GzipFile | None = None
        if is_compressed(self.path):
            # Level 6, zlib's default: on sim1, 9 is a third slower for 2 % less, 1 is 42 %
            # larger (1.4 ms a line at 6).
            self._gz = gzip.GzipFile(filename="", mode="wb", fileobj=self._fh, mtime=0,
                                     compresslevel=compresslevel)

    @property
    def compressed(self) -> bool:
        return self._gz is not None

    def _write(self, obj: dict[str, Any]) -> None:
        assert self._fh is not None, "trace already closed"
        # One write call per line, then flush: a reader never sees half a line unless the
        # process dies inside the write itself; readers skip a torn last line.
        data = (json.dumps(obj, separators=(",", ":"), allow_nan=False) + "\n").encode()
        if self._gz is not None:
            self._gz.write(data)
            self._gz.flush()  # zlib.Z_SYNC_FLUSH, then the file's own flush
        else:
            self._fh.write(data)
            self._fh.flush()

    def header(self, header: dict[str, Any]) -> None:
        if self._lighten is not None:  # what a reader needs to tell a light trace
            header = {**header, "format": LIGHT_FORMAT, "detail": "light"}
        self._write({"header": header})

    def record(self, record: CycleRecord) -> None:
        line = record.to_dict()
        self._write(self._lighten(line) if self._lighten is not None else line)

    def end(self, end: dict[str, Any]) -> None:
        self._write({"end": end})

    def close(self) -> None:
        if self._fh is not None:
            if self._gz is not None:
                self._gz.close()  # the trailer (CRC, length); leaves self._fh open
                self._gz = None
            self._fh.flush()
            os.fsync(self._fh.fileno())
            self._fh.close()
            self._fh = None


def is_compressed(path: str | os.PathLike[str]) -> bool:
    """Whether a trace at `path` is written gzip-compressed: its name ends in `.gz`."""
    return Path(path).name.endswith(".gz")


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write `data` to `path` through a temp file in the same directory and `os.replace`,
    so a reader (or a crash) never sees a half-written file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = temp_path_for(path)
    try:
        with tmp.open("xb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def temp_path_for(path: Path) -> Path:
    """A fresh hidden name next to `path`, keeping its extension (writers pick the format
    by it). Not `mkstemp`: that makes the file 0600, and outputs should honour the umask."""
    return path.with_name(f".{path.stem}.{os.getpid()}.{secrets.token_hex(4)}.tmp{path.suffix}")


def atomic_write_text(path: str | os.PathLike[str], text: str) -> Path:
    """`atomic_write_bytes` for UTF-8 text."""
    return atomic_write_bytes(path, text.encode("utf-8"))
