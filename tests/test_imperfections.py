"""Sim1-3 with the experiment's imperfections reach the goal.

The benchmark (`benchmarks/imperfections.py`) runs ten seeds each and records them in
docs/imperfections.md; the suite runs two seeds of each, to keep its time."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from imperfections import run, with_imperfections


def test_the_imperfections_are_the_experiments() -> None:
    data = with_imperfections("sim1")
    experiment = Path(__file__).resolve().parents[1] / "scenarios" / "experiment.yaml"
    import yaml

    exp = yaml.safe_load(experiment.read_text())
    for key in ("sensor.position_noise", "odometry.drift", "sensor.landmark_noise",
                "odometry.landmark_correction"):
        assert data["params"][key] == exp["params"][key]
    assert "localize" in data["tasks"] and "localize" in exp["tasks"]


@pytest.mark.parametrize("name", ["sim1", "sim2", "sim3"])
@pytest.mark.parametrize("seed", [1, 2])
def test_reaches_the_goal_with_noise_and_drift(name: str, seed: int) -> None:
    _, _, status, time_s, reason = run(name, seed)
    assert status == "reached", f"{name} seed {seed}: {status} at {time_s:g} s ({reason})"
