"""A sweep as a user starts it: the README's snippet as a plain script (no `__main__`
guard) and in a notebook, and Ctrl-C during `cotransport sweep`."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("dask.distributed")

ROOT = Path(__file__).resolve().parents[1]
SMALL = ROOT / "tests" / "data" / "small.yaml"


def _readme_sweep_snippet() -> str:
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), flags=re.S)
    (snippet,) = [b for b in blocks if "cotransport.sweep(" in b]
    return snippet


def test_the_readme_sweep_runs_as_a_plain_script(tmp_path: Path) -> None:
    """The snippet at the top level of a file, run with `python file.py`: the local
    cluster's workers must not import the script again (multiprocessing's spawn did, and
    each worker started a sweep of its own)."""
    snippet = _readme_sweep_snippet()
    assert "__main__" not in snippet
    (tmp_path / "sweeps").mkdir()
    (tmp_path / "sweeps" / "robots.yaml").write_text(
        f"scenarios: [{SMALL}]\nseeds: [1]\nduration: 9\nrobots: [2]\n"
        "assigner: [paper, greedy]\n")
    script = tmp_path / "sw.py"
    script.write_text(snippet)
    res = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True,
                         text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert "Traceback" not in res.stderr, res.stderr
    import pandas as pd

    df = pd.read_parquet(tmp_path / "results" / "robots" / "results.parquet")
    assert sorted(df["assigner"]) == ["greedy", "paper"]
    assert set(df["status"]) == {"timeout"} and (df["robots"] == 2).all()


PLUGIN_SCRIPT = """\
import cotransport
from cotransport.planner.assigners import register_assigner
from cotransport.planner.assigners.greedy import GreedyAssigner


@register_assigner
class Mine(GreedyAssigner):
    \"\"\"The greedy assigner under another name: a plugin of this script.\"\"\"

    name = "mine"


df = cotransport.sweep({"scenarios": [SMALL], "seeds": [1], "duration": 9,
                        "assigner": ["greedy", "mine"]}, out="res")
print(sorted(zip(df["assigner"], df["status"])))
"""


def test_an_assigner_the_script_defines_reaches_the_workers(tmp_path: Path) -> None:
    """The workers never import the script, so the sweep registers the caller's plugins
    on them (`study_cluster.Plugins`); without that the run of `mine` is an error row."""
    script = tmp_path / "plugin.py"
    script.write_text(PLUGIN_SCRIPT.replace("SMALL", repr(str(SMALL))))
    res = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True,
                         text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "[('greedy', 'timeout'), ('mine', 'timeout')]", res.stdout


def test_the_readme_sweep_runs_in_a_notebook(tmp_path: Path,
                                             monkeypatch: pytest.MonkeyPatch) -> None:
    """The same snippet as a notebook cell (a Jupyter kernel: no script to import)."""
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    (tmp_path / "sweeps").mkdir()
    (tmp_path / "sweeps" / "robots.yaml").write_text(
        f"scenarios: [{SMALL}]\nseeds: [1]\nduration: 9\nrobots: [2]\nassigner: paper\n")
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell(_readme_sweep_snippet() + "print(len(df))\n")]
    monkeypatch.chdir(tmp_path)
    nbclient.NotebookClient(nb, timeout=300, kernel_name="python3",
                            resources={"metadata": {"path": str(tmp_path)}}).execute()
    text = "".join(o.get("text", "") for o in nb.cells[0].outputs)
    assert text.strip().endswith("1"), nb.cells[0].outputs
    assert (tmp_path / "results" / "robots" / "results.parquet").is_file()


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_ctrl_c_stops_a_sweep_with_one_line_and_no_partial_files(tmp_path: Path, sig: int,
                                                                 code: int) -> None:
    """SIGINT to the sweep's process group (what a terminal's Ctrl-C sends) once a run has
    started: exit 130, one line on stderr, no traceback from the command or its workers,
    no half-written trace or table, no worker left running. SIGTERM likewise, exit 143."""
    psutil = pytest.importorskip("psutil")  # distributed's dependency
    long = tmp_path / "long.yaml"
    long.write_text(SMALL.read_text().replace("duration: 240", "duration: 3000")
                    .replace("size: [6.0, 4.0]", "size: [30.0, 4.0]")
                    .replace("goal: [3.5, 2.0]", "goal: [28.0, 2.0]"))
    sweep = tmp_path / "s.yaml"
    sweep.write_text(f"scenarios: [{long}]\nseeds: [1, 2, 3, 4]\n"
                     "params: {sensor.position_noise: 0.05}\n")  # no "same run" warning
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-m", "cotransport", "sweep", str(sweep), "--out", str(out),
         "--workers", "2", "--keep-traces"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 240
        traces = out / "traces"
        while time.monotonic() < deadline and proc.poll() is None:
            if traces.is_dir() and any(p.stat().st_size for p in traces.glob(".*.tmp*")):
                break  # a run is writing its trace
            time.sleep(0.1)
        assert proc.poll() is None, proc.communicate()
        workers = psutil.Process(proc.pid).children(recursive=True)
        assert workers
        os.killpg(proc.pid, sig)
        _, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == code, stderr
    assert "Traceback" not in stderr and stderr.count("\n") == 1, stderr
    assert stderr.startswith("cotransport: interrupted;") and "resumes" in stderr
    assert not [p for p in out.rglob("*") if p.name.startswith(".")]  # no temp file
    assert not (out / "results.csv").exists() and not (out / "results.parquet").exists()
    finished = {p.name.split(".")[0] for p in (out / "runs").glob("*.json")}
    assert {p.name.split(".")[0] for p in traces.iterdir()} == finished
    _, alive = psutil.wait_procs(workers, timeout=10)
    assert not alive, alive
