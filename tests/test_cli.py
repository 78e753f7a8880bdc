"""`cotransport run / validate` end to end, as a user would call it.

The runs of tests/data/small.yaml that several tests read are made once a session
(tests/conftest.py: `small_run`, `packed_run`); a test that writes into one copies it first.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

from tests.helpers.cli import ROOT, SMALL, CliRun, cli, one_line_error


def test_run_writes_trace_summary_and_figures(small_run: CliRun) -> None:
    out = small_run.out
    assert small_run.res.returncode == 0, small_run.res.stderr  # reached: exit 0
    summary = small_run.summary
    assert summary["scenario"] == "small" and summary["seed"] == 3
    assert summary["status"] == "reached"
    lines = (out / "trace.jsonl").read_text().splitlines()
    assert "header" in json.loads(lines[0]) and "end" in json.loads(lines[-1])
    assert len(lines) == summary["cycles"] + 2
    for name in ("snapshots.png", "instances.png", "roles.png", "tasks.csv", "tasks.md"):
        assert (out / name).stat().st_size > 0
    # An existing --out is not silently mixed with old results (and is left as it was).
    before = {p.name: p.stat().st_mtime_ns for p in out.iterdir()}
    again = cli("run", str(SMALL), "--out", str(out), "--quiet")
    assert again.returncode == 2 and "--overwrite" in again.stderr
    assert "Traceback" not in again.stderr
    assert {p.name: p.stat().st_mtime_ns for p in out.iterdir()} == before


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


# --- hostile input, errors before and inside the run, SIGTERM ---------------------------

def test_hostile_scenarios_are_one_line_exit_2(tmp_path: Path) -> None:
    laughs = tmp_path / "laughs.yaml"
    laughs.write_text(SMALL.read_text() + "l0: &l0 [lol, lol, lol, lol, lol, lol, lol, lol]\n"
                      + "".join(f"l{k}: &l{k} [{', '.join([f'*l{k - 1}'] * 9)}]\n"
                                for k in range(1, 10)))
    err = one_line_error(cli("validate", str(laughs)))
    assert "laughs.yaml" in err and "YAML nodes" in err
    err = one_line_error(cli("run", str(laughs), "--out", str(tmp_path / "o")))
    assert not (tmp_path / "o").exists()
    huge = tmp_path / "huge.yaml"
    huge.write_text(SMALL.read_text().replace("size: [6.0, 4.0]", "size: [10000, 10000]"))
    err = one_line_error(cli("validate", str(huge)))
    assert "world.size" in err and "grid.cell" in err and "at most 1,000,000" in err
    err = one_line_error(cli("validate", str(SMALL), "--set", "physics_hz=1e9"))
    assert "--set physics_hz: at most 1000 Hz" in err


def test_errors_before_the_run_are_one_line_exit_2(tmp_path: Path) -> None:
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    err = one_line_error(cli("run", str(SMALL), "--out", str(a_file / "sub")))
    assert "--out" in err and "cannot write there" in err
    err = one_line_error(cli("run", str(SMALL), "--out", str(a_file)))
    assert "exists and is not a directory" in err
    err = one_line_error(cli("run", str(SMALL), "--out", str(tmp_path / "o"),
                             "--animate", str(tmp_path / "missing" / "run.gif")))
    assert "--animate" in err and "does not exist" in err
    assert not (tmp_path / "o").exists()


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() == 0,
                    reason="root writes anywhere")
def test_an_unwritable_out_is_one_line_exit_2(tmp_path: Path) -> None:
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        err = one_line_error(cli("run", str(SMALL), "--out", str(locked / "o")))
        assert "cannot write there" in err
        err = one_line_error(cli("run", str(SMALL), "--out", str(locked)))
        assert "cannot write there" in err
    finally:
        locked.chmod(0o700)


def test_a_failure_inside_the_run_is_exit_3_with_a_summary(tmp_path: Path) -> None:
    """The planner raises in cycle 2: one line on stderr, the traceback in error.log, the
    trace ends with status "error", and so does the summary."""
    out = tmp_path / "o"
    code = (
        "import sys\n"
        "from cotransport.planner import core\n"
        "real = core.Planner.cycle\n"
        "def cycle(self, reports, t):\n"
        "    if t > 5: raise ZeroDivisionError('planted for the test')\n"
        "    return real(self, reports, t)\n"
        "core.Planner.cycle = cycle\n"
        "from cotransport.cli import main\n"
        f"sys.exit(main(['run', {str(SMALL)!r}, '--out', {str(out)!r}, '--quiet']))\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=600)
    err = one_line_error(res, 3)
    assert "internal error during the run: ZeroDivisionError: planted for the test" in err
    assert "error.log" in err
    assert "Traceback" in (out / "error.log").read_text()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "error" and "planted for the test" in summary["reason"]
    end = json.loads((out / "trace.jsonl").read_text().splitlines()[-1])["end"]
    assert end["status"] == "error" and end["cycles"] == 2


def test_render_refuses_what_is_not_a_trace(tmp_path: Path) -> None:
    cases = {
        "empty": b"",
        "foreign": b'{"name": "not ours"}\n{"cycle": 0}\n',
        "binary": bytes(range(256)) * 8,
        "header-only": b'{"header": {"format": 2, "scenario": {}}}\n',
        "bad-record": b'{"header": {}}\n{"cycle": 0, "t": 0, "object": 3}\n',
    }
    for name, data in cases.items():
        run_dir = tmp_path / name
        run_dir.mkdir()
        (run_dir / "trace.jsonl").write_bytes(data)
        err = one_line_error(cli("render", str(run_dir)))
        assert name in err, err
    err = one_line_error(cli("render", str(tmp_path / "nowhere")))
    assert "no trace.jsonl" in err


def _signal_a_long_run(tmp_path: Path, sig: int) -> tuple[subprocess.Popen[str], str, str,
                                                          Path]:
    """Start a long run (a 26 m trip, several seconds of wall time: the small world's
    runs end in under 2 s), send `sig` once it has written two cycles; (the process,
    its stdout, its stderr, its --out)."""
    long = tmp_path / "long.yaml"
    long.write_text(SMALL.read_text().replace("duration: 240", "duration: 3000")
                    .replace("size: [6.0, 4.0]", "size: [30.0, 4.0]")
                    .replace("goal: [3.5, 2.0]", "goal: [28.0, 2.0]"))
    out = tmp_path / "o"
    # A shell's background job starts with SIGINT ignored, and Python keeps it so: the
    # run would never see the Ctrl-C. The child gets the default, as at a terminal.
    proc = subprocess.Popen([sys.executable, "-m", "cotransport", "run", str(long),
                             "--out", str(out), "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        trace = out / "trace.jsonl"
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline and proc.poll() is None:
            if trace.exists() and len(trace.read_text().splitlines()) >= 3:
                break
            time.sleep(0.1)
        assert proc.poll() is None, proc.communicate()
        proc.send_signal(sig)
        stdout, stderr = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
    return proc, stdout, stderr, out


def test_sigterm_ends_the_run_like_ctrl_c(tmp_path: Path) -> None:
    proc, _, stderr, out = _signal_a_long_run(tmp_path, signal.SIGTERM)
    trace = out / "trace.jsonl"
    assert proc.returncode == 143, stderr
    assert "Traceback" not in stderr
    end = json.loads(trace.read_text().splitlines()[-1])["end"]
    assert end["status"] == "terminated" and end["cycles"] >= 2
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "terminated" and "SIGTERM" in summary["reason"]


def test_a_failure_building_the_world_is_exit_3_with_a_summary(tmp_path: Path) -> None:
    out = tmp_path / "o"
    code = (
        "import sys\n"
        "from cotransport.world import fleet\n"
        "def boom(self, *args, **kwargs): raise RuntimeError('no physics today')\n"
        "fleet.SimFleet.__init__ = boom\n"
        "from cotransport.cli import main\n"
        f"sys.exit(main(['run', {str(SMALL)!r}, '--out', {str(out)!r}, '--quiet']))\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=600)
    err = one_line_error(res, 3)
    assert "setting up the run: RuntimeError: no physics today" in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "error" and "no physics today" in summary["reason"]
    assert "Traceback" in (out / "error.log").read_text()


def test_render_animation_options(tmp_path: Path) -> None:
    """--fps, --dpi, --frame-step and --crop reach the animation; bad values are bad input."""
    from PIL import Image

    from tests.helpers.tracegen import write_trace

    run = tmp_path / "run"
    write_trace(run, n_cycles=6)
    gif = tmp_path / "a.gif"
    res = cli("render", str(run), "--animate", str(gif), "--fps", "20", "--dpi", "40",
              "--frame-step", "6", "--crop")
    assert res.returncode == 0, res.stderr
    with Image.open(gif) as im:
        assert im.n_frames == 3 + 1  # t = 0, 6, 12 and the last cycle (15 s)
        assert im.info["duration"] == 50  # ms a frame at 20 fps
    for args, key in ((["--fps", "0"], "--fps"), (["--dpi", "nan"], "--dpi"),
                      (["--frame-step", "-1"], "--frame-step")):
        res = cli("render", str(run), "--animate", str(gif), *args)
        assert res.returncode == 2 and key in res.stderr and "Traceback" not in res.stderr
    res = cli("render", str(run), "--fps", "10")
    assert res.returncode == 2 and "applies to --animate only" in res.stderr


# --- scenarios by name, render, --overwrite, Ctrl-C ---------------------------------------

def test_shipped_scenarios_by_name_from_any_folder(tmp_path: Path) -> None:
    (tmp_path / "sim1").mkdir()  # a run's output folder does not hide the scenario
    res = cli("validate", "sim1", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert "sim1: Simulation 1" in res.stdout and "4 robots" in res.stdout
    listed = cli("scenarios", cwd=tmp_path)
    assert listed.returncode == 0
    for name in ("sim1", "sim2", "sim3", "experiment"):
        assert any(line.startswith(name + " ") and "robot" in line
                   for line in listed.stdout.splitlines()), listed.stdout
    shown = cli("scenarios", "sim3", cwd=tmp_path)
    assert shown.stdout == (ROOT / "scenarios" / "sim3.yaml").read_text()
    # A file of that name wins over the shipped scenario.
    (tmp_path / "sim1.yaml").write_text(SMALL.read_text().replace("name: small", "name: mine"))
    res = cli("validate", "sim1.yaml", cwd=tmp_path)
    assert res.returncode == 0 and "mine" in res.stdout, res.stderr
    err = one_line_error(cli("validate", "sim9", cwd=tmp_path))
    assert "no such file, nor a shipped scenario" in err and "did you mean sim" in err
    err = one_line_error(cli("scenarios", "sim9", cwd=tmp_path))
    assert "did you mean sim" in err


def test_validate_warns_when_t_old_is_too_short() -> None:
    res = cli("validate", "sim2", "--set", "T_old=12")
    assert res.returncode == 0
    assert res.stderr.count("\n") == 1 and "warning" in res.stderr
    assert "search.T_old = 12 s" in res.stderr and "deadlock" in res.stderr
    assert cli("validate", "sim2").stderr == ""


def test_run_animates_into_the_out_folder_it_makes(packed_run: CliRun) -> None:
    """--animate into the --out folder the run is about to make; the animation options
    reach the run's animation as they reach render's."""
    from PIL import Image

    assert packed_run.res.returncode == 0, packed_run.res.stderr
    summary = packed_run.summary
    assert summary["status"] == "reached" and summary["animation"] == "run.gif"
    args = packed_run.res.args
    fps = float(args[args.index("--fps") + 1])
    with Image.open(packed_run.out / "run.gif") as im:
        assert im.n_frames > 1
        assert im.info["duration"] == round(1000 / fps)


def test_render_says_what_it_draws_other_than_asked(small_run: CliRun, tmp_path: Path) -> None:
    """render takes the trace file too, and says what it draws other than asked, and when
    the trace is torn or has no end line."""
    torn = tmp_path / "torn.jsonl"
    torn.write_text((small_run.out / "trace.jsonl").read_text()[:-300])
    res = cli("render", str(torn), "--times", "0,1,9999")
    assert res.returncode == 0, res.stderr
    assert "--times 1: the same cycle as 0" in res.stderr
    assert "--times 9999: after the last cycle" in res.stderr
    assert "torn last line skipped" in res.stderr and "no end line" in res.stderr
    assert (tmp_path / "snapshots.png").stat().st_size > 0


def test_ctrl_c_says_where_the_partial_outputs_are(tmp_path: Path) -> None:
    proc, stdout, stderr, out = _signal_a_long_run(tmp_path, signal.SIGINT)
    assert proc.returncode == 130, stderr
    assert stderr.count("\n") == 1 and "Traceback" not in stderr, stderr
    assert "interrupted at" in stderr and str(out) in stderr and "partial trace" in stderr
    assert stdout == ""
    assert json.loads((out / "summary.json").read_text())["status"] == "interrupted"


def test_a_compressed_run_is_rendered_viewed_and_overwritten(packed_run: CliRun,
                                                             tmp_path: Path) -> None:
    """`run --compress` writes trace.jsonl.gz (and no trace.jsonl); render and view read it
    as they read the plain one; a cut one is a torn trace, a warning, not a traceback.
    --overwrite then removes every old output, the animation and the compressed trace
    included."""
    assert packed_run.res.returncode == 0, packed_run.res.stderr
    out = tmp_path / "run"
    shutil.copytree(packed_run.out, out)  # render and --overwrite write into it
    assert (out / "trace.jsonl.gz").is_file() and not (out / "trace.jsonl").exists()
    summary = packed_run.summary
    assert summary["status"] == "reached"
    res = cli("render", str(out))
    assert res.returncode == 0 and res.stderr == "", res.stderr
    assert (out / "snapshots.png").stat().st_size > 0
    res = cli("view", str(out))
    assert res.returncode == 0, res.stderr
    assert (out / "view.html").stat().st_size > 0
    cut = tmp_path / "cut.jsonl.gz"
    data = (out / "trace.jsonl.gz").read_bytes()
    cut.write_bytes(data[: len(data) * 2 // 3])
    res = cli("render", str(cut))
    assert res.returncode == 0, res.stderr
    assert "compressed stream ends early" in res.stderr and "no end line" in res.stderr
    assert "Traceback" not in res.stderr
    cut.write_bytes(data[:20])
    err = one_line_error(cli("render", str(cut)))
    assert "no header" in err
    # Not over old results without --overwrite: it names them, the animation too.
    err = one_line_error(cli("run", str(SMALL), "--out", str(out), "--quiet"))
    for name in ("run.gif", "trace.jsonl.gz", "snapshots.png", "view.html"):
        assert name in err, err
    # A plain run after a compressed one replaces it, and removes the old animation and
    # figures with the other outputs.
    res = cli("run", str(SMALL), "--out", str(out), "--quiet", "--no-plots", "--overwrite")
    assert res.returncode == 0, res.stderr
    assert (out / "trace.jsonl").is_file() and not (out / "trace.jsonl.gz").exists()
    for name in ("run.gif", "snapshots.png", "instances.png", "roles.png", "view.html"):
        assert not (out / name).exists(), name
    again = json.loads((out / "summary.json").read_text())
    assert again["status"] == "reached" and "animation" not in again
    assert again["cycles"] == summary["cycles"]


def test_a_compressed_run_killed_outright_leaves_a_readable_torn_trace(tmp_path: Path) -> None:
    """SIGKILL (no handler, no end line, no gzip trailer): the cycles written before are
    read, and the trace says that it is torn."""
    from cotransport.trace import Trace

    long = tmp_path / "long.yaml"
    long.write_text(SMALL.read_text().replace("duration: 240", "duration: 3000")
                    .replace("goal: [3.5, 2.0]", "goal: [5.0, 1.0]"))
    out = tmp_path / "o"
    proc = subprocess.Popen([sys.executable, "-m", "cotransport", "run", str(long),
                             "--out", str(out), "--quiet", "--no-plots", "--compress"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    trace = out / "trace.jsonl.gz"
    try:
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline and proc.poll() is None:
            if trace.exists() and len(Trace.load(trace).records) >= 3:
                break
            time.sleep(0.1)
        assert proc.poll() is None, proc.communicate()
        proc.kill()
        proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    got = Trace.load(trace)
    assert len(got.records) >= 3 and got.end is None
    assert [r.cycle for r in got.records] == list(range(len(got.records)))
    assert any("compressed stream ends early" in w for w in got.warnings)


def test_a_large_team_is_told_what_a_full_trace_costs(tmp_path: Path, monkeypatch: Any,
                                                      capsys: Any) -> None:
    """From `LARGE_TEAM` robots `run` warns that a full trace is large, and not with
    --trace-detail light."""
    from cotransport import cli as cli_mod

    monkeypatch.setattr(cli_mod, "LARGE_TEAM", 2)  # small.yaml's team, as if it were large
    common = ["--quiet", "--no-plots"]
    assert cli_mod.main(["run", str(SMALL), "--out", str(tmp_path / "full"), *common]) == 0
    assert "--trace-detail light writes a quarter" in capsys.readouterr().err
    assert cli_mod.main(["run", str(SMALL), "--out", str(tmp_path / "light"), *common,
                         "--trace-detail", "light"]) == 0
    assert "--trace-detail light" not in capsys.readouterr().err
    for name in ("full", "light"):
        assert json.loads((tmp_path / name / "summary.json").read_text())["status"] == "reached"
