"""`cotransport run / validate` end to end, as a user would call it."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

SMALL = Path(__file__).parent / "data" / "small.yaml"


def cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "cotransport", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=600)


def test_run_writes_trace_summary_and_figures(tmp_path: Path) -> None:
    out = tmp_path / "run"
    res = cli("run", str(SMALL), "--out", str(out), "--quiet")
    assert res.returncode in (0, 1), res.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["scenario"] == "small" and summary["seed"] == 3
    assert summary["status"] in {"reached", "timeout", "deadlock"}
    assert res.returncode == (0 if summary["status"] == "reached" else 1)
    lines = (out / "trace.jsonl").read_text().splitlines()
    assert "header" in json.loads(lines[0]) and "end" in json.loads(lines[-1])
    assert len(lines) == summary["cycles"] + 2
    for name in ("snapshots.png", "instances.png", "roles.png", "tasks.csv", "tasks.md"):
        assert (out / name).stat().st_size > 0
    # An existing --out is not silently mixed with old results.
    again = cli("run", str(SMALL), "--out", str(out), "--quiet")
    assert again.returncode == 2 and "--overwrite" in again.stderr
    assert "Traceback" not in again.stderr


def test_bad_input_is_one_line_and_exit_2(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(SMALL.read_text().replace("robots:", "robts:"))
    res = cli("run", str(bad), "--out", str(tmp_path / "o"))
    assert res.returncode == 2
    assert res.stderr.count("\n") == 1 and "did you mean" in res.stderr
    assert str(bad) in res.stderr and "Traceback" not in res.stderr
    assert not (tmp_path / "o").exists()
    res = cli("validate", str(tmp_path / "missing.yaml"))
    assert res.returncode == 2 and "missing.yaml" in res.stderr
    res = cli("run", str(SMALL), "--out", str(tmp_path / "o2"), "--set", "T_old=-3")
    assert res.returncode == 2 and "T_old" in res.stderr
    res = cli("run", str(SMALL), "--out", str(tmp_path / "o3"), "--animate", "x.avi")
    assert res.returncode == 2 and "Traceback" not in res.stderr


def test_validate_prints_a_summary() -> None:
    res = cli("validate", str(SMALL))
    assert res.returncode == 0 and "valid" in res.stdout
