"""What a new user meets first: the words of `validate` and `generate`, `view` given a
scenario, what `dir(cotransport)` lists, and what the README says of families and exit
codes. The commands are called in-process (`cotransport.cli.main`)."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from cotransport.cli import main
from tests.helpers.cli import ROOT, SMALL

README = ROOT / "README.md"


def _cli(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_validate_writes_numbers_for_people(tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "big.yaml"
    path.write_text("duration: 1000\nworld: {size: [1200, 8]}\n"
                    "object: {pose: [2, 4, 0], goal: [10, 4]}\nrobots: {count: 2}\n",
                    encoding="utf-8")
    code, out, err = _cli(capsys, "validate", str(path))
    assert (code, err) == (0, "")
    assert "time limit 1000 s" in out and "world 1200 x 8 m" in out, out
    assert "e+" not in out, out
    from cotransport.scenario_limits import _fmt

    assert [_fmt(v) for v in (0.25, 12.34, 600.0, 1000.0, 12345.6, 2e15, 1e-5)] == \
        ["0.25", "12.3", "600", "1000", "12346", "2e+15", "1e-05"]


def test_validate_counts_one_robot_as_one(tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "one.yaml"
    path.write_text("params: {object.min_holders: 1}\nworld: {size: [12, 8]}\n"
                    "object: {pose: [2, 4, 0], goal: [10, 4]}\nrobots: {count: 1}\n",
                    encoding="utf-8")
    code, out, _ = _cli(capsys, "validate", str(path))
    assert code == 0 and "  1 robot: r1" in out, out


def test_generate_says_one_wall_and_one_box(tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    from cotransport.worldgen.families import count_text

    assert [count_text(n, "box", "boxes") for n in (0, 1, 2)] == ["0 boxes", "1 box", "2 boxes"]
    assert count_text(1, "rack block") == "1 rack block" and count_text(3, "row") == "3 rows"
    out_file = tmp_path / "w.yaml"
    code, out, err = _cli(capsys, "generate", "--seed", "3", "--robots", "2", "--boxes", "1",
                          "--walls", "1", "-o", str(out_file))
    assert (code, err) == (0, ""), err
    assert "2 robots" in out and "1 box," in out and "1 wall" in out, out
    assert not re.search(r"\b1 (walls|boxes|robots)\b", out), out


@pytest.mark.parametrize("how", ["file", "txt", "name"])
def test_view_and_render_of_a_scenario_say_how_to_get_a_trace(
        how: str, tmp_path: Path, capsys: pytest.CaptureFixture[str],
        monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    given = {"file": str(SMALL), "name": "sim1"}.get(how)
    if given is None:  # a scenario under another suffix, found by its keys
        (tmp_path / "s.txt").write_text(SMALL.read_text(encoding="utf-8"), encoding="utf-8")
        given = "s.txt"
    for command in ("view", "render"):
        code, out, err = _cli(capsys, command, given)
        assert code == 2 and out == "" and err.count("\n") == 1, (command, err)
        assert err.startswith(f"cotransport: {given}: is a scenario, not a trace"), err
        assert f"cotransport run {given} --out DIR" in err
        assert f"then cotransport {command} DIR" in err


def test_view_of_a_broken_trace_is_still_a_trace_error(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "trace.jsonl"
    bad.write_text('{"header": {}}\nnot json\n{"end": {}}\n', encoding="utf-8")
    code, _, err = _cli(capsys, "view", str(bad))
    assert code == 2 and "is a scenario" not in err, err


def test_dir_lists_the_lazy_names_without_importing_them() -> None:
    code = ("import sys, cotransport\n"
            "names = dir(cotransport)\n"
            "assert set(cotransport.__all__) <= set(names), names\n"
            "assert {'sweep', 'Simulation', 'generate', 'viz'} <= set(names), names\n"
            "assert not {'Any', 'TYPE_CHECKING', 'import_module'} & set(names), names\n"
            "heavy = [m for m in ('dask', 'matplotlib', 'pandas', 'pymunk', 'shapely')\n"
            "         if m in sys.modules]\n"
            "assert not heavy, heavy\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)
    assert res.returncode == 0, res.stderr
    import cotransport

    for name in cotransport.__all__:  # and each one listed resolves
        assert getattr(cotransport, name) is not None, name


def _prose(path: Path) -> str:
    return " ".join(path.read_text(encoding="utf-8").split())


def test_the_readme_names_every_generator_family() -> None:
    from cotransport.worldgen.families import FAMILIES

    (line,) = re.findall(r"Families: (.*?)\.(?: |$)", _prose(README))
    assert set(re.findall(r"`(\w+)`", line)) >= set(FAMILIES), line


def test_the_readme_says_the_experiment_exits_1() -> None:
    from cotransport.scenario import load_scenario

    text = _prose(README)
    window = load_scenario("experiment").duration
    assert "`cotransport run experiment` exits 1 by design" in text
    assert f"its {window:g} s window ends before the object reaches the goal" in text


def test_view_of_a_deeply_nested_file_is_one_line(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    deep = tmp_path / "deep.jsonl"
    deep.write_text("[" * 100_000 + "\n", encoding="utf-8")
    code, _, err = _cli(capsys, "view", str(deep))
    assert code == 2 and err.count("\n") == 1, err
    assert err.startswith(f"cotransport: {deep}:1: nested too deep"), err


@pytest.mark.parametrize(("seed", "why"), [
    (str(2**63), "--seed: at most 2**63 - 1, got 9223372036854775808"),
    ("9" * 5000, "--seed: must be a whole number, got '999"),
])
def test_generate_refuses_a_seed_a_scenario_cannot_hold(
        seed: str, why: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = _cli(capsys, "generate", "--seed", seed, "-o", str(tmp_path / "w.yaml"))
    assert code == 2 and err.count("\n") == 1 and len(err) < 200, err
    assert err.startswith(f"cotransport: command line: {why}"), err
    assert not (tmp_path / "w.yaml").exists()


def test_a_closed_pipe_is_no_traceback() -> None:
    """`cotransport schema | head -1`: the reader goes away before the output ends; the
    command ends quietly with 141 (128 + SIGPIPE), not with a BrokenPipeError traceback."""
    proc = subprocess.Popen([sys.executable, "-m", "cotransport", "schema"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()  # before the command writes (it is still importing): its write fails
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 141, err
    assert "Traceback" not in err and "Broken pipe" not in err, err
