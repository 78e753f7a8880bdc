"""`cotransport ...` as a user calls it: a fresh interpreter, its exit code and its output."""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
SMALL = ROOT / "tests" / "data" / "small.yaml"  # two robots, a 2 m trip: reached in 114 s


def cli(*args: str, cwd: Path | None = None,
        timeout: float = 600) -> subprocess.CompletedProcess[str]:
    """`python -m cotransport ARGS` in a subprocess, its output captured as text."""
    return subprocess.run([sys.executable, "-m", "cotransport", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=timeout)


def one_line_error(res: subprocess.CompletedProcess[str], code: int = 2) -> str:
    """The stderr of a run that failed the way a user is told: exit `code`, one line, no
    traceback."""
    assert res.returncode == code, (res.returncode, res.stderr)
    assert res.stderr.count("\n") == 1 and "Traceback" not in res.stderr, res.stderr
    return res.stderr


@dataclass(frozen=True)
class CliRun:
    """One `cotransport run`: the finished process and the --out folder it wrote."""

    res: subprocess.CompletedProcess[str]
    out: Path

    @property
    def summary(self) -> dict[str, Any]:
        return json.loads((self.out / "summary.json").read_text())
