"""Fixtures shared by the test modules: runs that several tests read are made once a session.

A shared run is read, never written into: a test that changes a run's folder (renders into
it, runs --overwrite over it) copies it into its own tmp_path first.
"""

from __future__ import annotations

import pytest

# The helpers' asserts report their operands as the tests' own do.
pytest.register_assert_rewrite("tests.helpers")

from tests.helpers.cli import SMALL, CliRun, cli  # noqa: E402


@pytest.fixture(scope="session")
def small_run(tmp_path_factory: pytest.TempPathFactory) -> CliRun:
    """`cotransport run tests/data/small.yaml --out DIR --quiet`: the trace, the summary
    and every figure, as a user gets them."""
    out = tmp_path_factory.mktemp("small-run") / "run"
    return CliRun(cli("run", str(SMALL), "--out", str(out), "--quiet"), out)


@pytest.fixture(scope="session")
def packed_run(tmp_path_factory: pytest.TempPathFactory) -> CliRun:
    """The same run with `--no-plots --compress --animate DIR/run.gif`: a compressed trace
    and an animation into the --out folder the run is about to make. The animation is
    cheap (a frame every 30 s of the run, 20 dpi, 5 fps): the default one costs ten times
    the run, and what the options do to the frames is tested on a synthetic trace."""
    out = tmp_path_factory.mktemp("packed-run") / "run"
    return CliRun(cli("run", str(SMALL), "--out", str(out), "--quiet", "--no-plots",
                      "--compress", "--animate", str(out / "run.gif"),
                      "--frame-step", "30", "--dpi", "20", "--fps", "5"), out)
