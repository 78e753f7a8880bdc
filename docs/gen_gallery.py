"""Write docs/gallery.md: one picture and three lines per shipped scenario.

    python docs/gen_gallery.py            # runs every shipped scenario (a few minutes)

Each scenario runs as `cotransport run NAME` does (its own seed); the picture is the
workspace at its start, at the first displacing assignment (else half-way) and at its
end, drawn from the trace (`viz.snapshots`), into docs/gallery/NAME.png; the lines say
what the scenario is, what happened, and the command that runs it. Nothing here depends
on the machine, so a second run writes the same page.

A large scenario (more than FULL_RUN_ROBOTS robots: the warehouses) is not run to its end
here: a cycle of warehouse-1000 plans for a thousand robots, and its run to the end is
hours. It runs for a budget of robot-cycles instead (`cycle_cap`: ROBOT_CYCLES // robots
cycles, at least one, so its start-of-run assignment at the least), the picture ends at
the last cycle run, and its lines say so ("the first K cycles of a run to ... s"). The
rule depends only on the scenario's size, never on its name, and tests/test_docs.py
checks the page against it.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path
from typing import Any

from cotransport import Scenario, Simulation, Trace, load_scenario, shipped, viz
from cotransport.trace import atomic_write_text

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "gallery.md"
PICTURES = ROOT / "docs" / "gallery"
#: Resolution of the pictures: enough to read the legend, small enough to commit.
DPI = 80
#: Scenarios with at most this many robots are run to their end (the paper's, a few
#: seconds each); a larger one for `cycle_cap` cycles.
FULL_RUN_ROBOTS = 8
#: The budget of a large scenario's run, in robot-cycles: 32 robots get 5 cycles, 1,000
#: robots one (planning grows with the team, so this keeps each under a few minutes).
ROBOT_CYCLES = 160


def cycle_cap(scenario: Scenario) -> int | None:
    """Cycles the gallery runs `scenario` for: None (to its end) unless it is large."""
    robots = len(scenario.robots)
    return None if robots <= FULL_RUN_ROBOTS else max(1, ROBOT_CYCLES // robots)


def cap_words(cap: int, scenario: Scenario) -> str:
    """How the page says a run was cut (tests/test_docs.py looks for these words)."""
    first = "the first cycle" if cap == 1 else f"the first {cap} cycles"
    return f"{first} of a run to {scenario.duration:g} s"


def panel_times(trace: Trace) -> list[float]:
    """Start, the first displacing assignment (else half-way), end; each time once."""
    times = trace.times()
    k = trace.first_index(lambda r: any(x.task == "displace" for x in r.robots))
    middle = times[k] if k is not None else times[len(times) // 2]
    return sorted({times[0], middle, times[-1]})


def lines(name: str, summary: dict[str, Any], trace: Trace, scenario: Scenario,
          cap: int | None) -> list[str]:
    """The three lines: what it is, what happened, how to run it."""
    m = summary["metrics"]
    known = trace.records[-1].known_obstacles
    movable = sum(1 for k in known if k.removable)
    objects = summary.get("objects") or []
    if cap is None:
        what = [f"{summary['status']} at {summary['time_s']:g} s after {summary['cycles']} "
                f"cycles"]
    else:
        what = [f"{cap_words(cap, scenario)} ({len(scenario.robots)} robots, more than the "
                f"gallery's {FULL_RUN_ROBOTS}: {ROBOT_CYCLES} robot-cycles), to "
                f"{summary['time_s']:g} s"]
    if len(objects) > 1:
        reached = sum(o["status"] == "reached" for o in objects)
        what.append(f"{reached} of {len(objects)} objects at their goals")
    what += [f"the object{'s' if len(objects) > 1 else ''} travelled "
             f"{summary['object_path_m']:.2f} m",
             f"{m['displacements']} displacement{'s' if m['displacements'] != 1 else ''}"]
    if known:
        what.append(f"the robots knew {len(known)} obstacle{'s' if len(known) != 1 else ''} "
                    f"at the {'end' if cap is None else 'last cycle'} ({movable} removable)")
    return [
        f"**{shipped.description(name) or name}.**",
        "; ".join(what) + ".",
        f"`cotransport run {name} --out runs/{name}` (seed {summary['seed']}, "
        f"{summary['robots']} robots).",
    ]


def run(scenario: Scenario, trace_path: Path, cap: int | None) -> dict[str, Any]:
    """Run to the end, or for `cap` cycles; the summary."""
    sim = Simulation(scenario, trace_path=trace_path)
    if cap is None:
        return sim.run().summary
    while not sim.done and sim.cycle < cap:
        sim.step()
    if sim.done:
        return sim.finish().summary
    return sim.finish("stopped", f"gallery: {cap_words(cap, scenario)}").summary


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.parse_args(argv)
    PICTURES.mkdir(exist_ok=True)
    out = ["# Gallery", "",
           "Each shipped scenario (`cotransport scenarios`) as it runs: the workspace at "
           "its start, at the first displacing assignment (or half-way) and at its end. "
           f"A scenario of more than {FULL_RUN_ROBOTS} robots is shown over its first "
           f"{ROBOT_CYCLES} robot-cycles only (at least one cycle: the start of its run), "
           "as its lines say: planning grows with the team, and a warehouse's run to its "
           "end takes hours. Generated by `python docs/gen_gallery.py`; do not edit by "
           "hand. What the symbols mean: [the trace](trace.md) and `cotransport.viz`; what "
           "each run should show and does: [reproduction](reproduction.md).", ""]
    for name in shipped.names():
        scenario = load_scenario(name)
        cap = cycle_cap(scenario)
        with tempfile.TemporaryDirectory(prefix="gallery-") as tmp:
            summary = run(scenario, Path(tmp) / "t.jsonl", cap)
            trace = Trace.load(Path(tmp) / "t.jsonl")
        picture = PICTURES / f"{name}.png"
        times = panel_times(trace)
        last = "end" if cap is None else "last cycle"
        shown = ", ".join({1: ["start"], 2: ["start", last]}.get(len(times),
                                                                 ["start", "middle", last]))
        viz.save_figure(viz.snapshots(trace, times), picture, dpi=DPI)
        out += [f"## {name}", "", f"![{name}: {shown}](gallery/{name}.png)", "",
                "  \n".join(lines(name, summary, trace, scenario, cap)), ""]
        print(f"{name}: {summary['status']} at {summary['time_s']:g} s -> {picture}",
              flush=True)
    atomic_write_text(PAGE, "\n".join(out))
    print(f"wrote {PAGE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
