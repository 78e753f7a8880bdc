"""A third-party task packaged on its own (examples/watch-goal, docs/plugins.md),
installed with pip and found through its entry point: it passes the conformance check,
and a scenario that lists it runs with it (its instances assigned, its letter in the
task table, its stop status when the goal is unseen near it)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "watch-goal"
SMALL = ROOT / "tests" / "data" / "small.yaml"

RUN = """
import json, sys
from cotransport import Simulation, Trace, load_scenario
from cotransport.planner.tasks.base import registered_tasks
from cotransport.tasks import check

cls = registered_tasks()["watch_goal"]
check(cls)
sim = Simulation(load_scenario(sys.argv[1]))
records = [sim.step() for _ in range(60)]
trace = Trace.from_records({}, records)
print(json.dumps({
    "module": cls.__module__,
    "instances": sum(i.task == "watch_goal" for r in records for i in r.instances),
    "assigned": sum(bool(i.assigned) for r in records for i in r.instances
                    if i.task == "watch_goal"),
    "statuses": sorted({r.objects[0].status for r in records}),
    "letters": sorted({role for k in range(len(records))
                       for role in trace.roles(k).values()}),
}))
"""


@pytest.mark.slow
def test_a_task_package_installed_with_pip_runs_through_its_entry_point(tmp_path: Path
                                                                       ) -> None:
    site = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps",
                    "--target", str(site), str(EXAMPLE)], check=True, timeout=600)
    assert list(site.glob("cotransport_watch_goal-*.dist-info/entry_points.txt"))
    scenario = tmp_path / "with_plugin.yaml"
    scenario.write_text(SMALL.read_text() + "tasks: [search, displace, handle, watch_goal]\n")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(site), *filter(None, [os.environ.get("PYTHONPATH")])])}
    out = subprocess.run([sys.executable, "-c", RUN, str(scenario)], env=env, check=True,
                         capture_output=True, text=True, timeout=600)
    got = json.loads(out.stdout.strip().splitlines()[-1])
    assert got["module"] == "cotransport_watch_goal"
    assert got["instances"] >= 60 and got["assigned"] > 0
    assert "W+H" in got["letters"]  # a holder's sensor on the goal: its declared letter
    assert "stop_goal_unseen" in got["statuses"]  # near the goal, before it is seen
