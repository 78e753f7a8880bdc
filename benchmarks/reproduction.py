"""Regenerate docs/reproduction.md: the paper's events and times next to ours.

Run `python benchmarks/reproduction.py [--runs DIR] [--out FILE]` from anywhere. It runs
scenarios/sim1.yaml, sim2.yaml, sim3.yaml and experiment.yaml (each with the seed in its
file, exactly as `cotransport run scenarios/<name>.yaml --out DIR` does), reads every
number it reports from the traces (tests/helpers/stories.py: `timeline` and the `check_*`
functions the regression tests use) and from the run summaries (planning time per step),
and writes the page atomically (write beside, then rename). With --runs DIR the traces
and summaries are kept in DIR/<name>/ (then `cotransport render DIR/<name>` draws them).

For the experiment it also sets the paper's Fig. 13 beside our trace, cycle by cycle
(benchmarks/fig13.py, the paper's table in benchmarks/data/fig13.csv): a section of the
page between the fig13 marks, with the agreement figures and the times of Fig. 13's
events, and the figure docs/fig13.png (--fig13 PATH; rewritten only when it changed).

What depends on the machine (its CPU, the wall time of each run, the planning time per
step) is in one marked block of the page, between the MACHINE_BEGIN and MACHINE_END
comments. It is printed every time but rewritten only with --timings: without it the
page's block is kept as it is, so that a run on another machine (or the same one, a
second later) leaves the tree clean unless the reproduction itself changed.

Every row of the tables is written below next to its paper reference, with the reason
why ours differs where it does; a row is marked "differs" when our value is outside the
tolerance of the regression tests (stories.PAPER) or the event did not happen.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # the tests package, for its story checks

from tests.helpers import stories  # noqa: E402  (the story checks of the regression tests)

import fig13  # noqa: E402  (benchmarks/fig13.py: Fig. 13 side by side)
from cotransport import Simulation, Trace, load_scenario  # noqa: E402
from cotransport.trace import atomic_write_text  # noqa: E402

SCENARIOS = ("sim1", "sim2", "sim3", "experiment")


@dataclass
class Row:
    event: str  # what the paper reports
    paper: str  # its time (or "-" where it gives none) and where it says so
    ours: str  # what the trace shows
    same: bool  # within the regression tests' tolerance
    why: str = ""  # why ours differs (shown when it does)
    exact: bool = True  # False: within the tolerance but not the paper's time (why shown)


def _t(t: float | None) -> str:
    return "never" if t is None else f"{t:g} s"


def _within(key: str, t: float | None) -> bool:
    """Within the regression tests' tolerance for this event (stories.PAPER)."""
    return not stories.PAPER[key].check("", t)


#: For the times the regression tests do not check: the tests' own +-15 s (five cycles).
NEAR_S = 15.0


def _near(t: float | None, paper_s: float) -> bool:
    return t is not None and abs(t - paper_s) <= NEAR_S


# --- the rows, per scenario (tl = stories.timeline(trace)) ----------------------------


def rows_sim1(trace: Trace, tl: dict[str, Any], results: dict[str, Any]) -> list[Row]:
    first_rec = trace.records[0]
    both = all(r.task == "handle" and stories.sensing_task(first_rec, r.id) == "search"
               for r in first_rec.robots)
    return [
        Row("They handle the object while searching around, from the start",
            "0 s (Sec. V-B, Fig. 6(a))",
            "all four: handle + search from 0 s" if both else "no", both),
        Row("One of the robots finds the obstacle",
            "- (before 48 s)",
            f"{_t(tl['first_removable'])} ({tl['first_finder']})",
            tl["first_removable"] is not None),
        Row("Robots are sent to search before displacing (displacing's N_min relaxed while "
            "every required search instance is assigned)",
            "- (Sec. V-B, on Fig. 7(c)-(d))", _t(tl["searched_first"]),
            tl["searched_first"] is not None,
            why="The search's N_min is capped at the parts the free robots can take at once "
                "(`search.most_at_once`), so its row is always feasible and is never "
                "relaxed; displacing's row then binds the robot that can take no part, and "
                "no displacing instance waits. Counting every part (Table I(b)) when the "
                "parts outnumber the robots brings the story back, but then the "
                "experiment's second robot also leaves to displace at seeds 3 and 5 (the "
                "reason for the cap: docs/decisions.md, \"N_min of search is what can be "
                "done at once\")."),
        Row("Two of the four robots leave the object to displace the obstacles",
            "48 s (Sec. V-B, Fig. 6(b))",
            f"{_t(tl['first_displace'])} ({', '.join(tl['displacers'])})",
            _within("sim1_displace", tl["first_displace"]) and len(tl["displacers"]) == 2,
            exact=tl["first_displace"] == 48.0,
            why="The paper's layout is not given; ours is chosen so that the boxes come into "
                "view once the object has moved 0.6 m (first box found at "
                f"{_t(tl['first_removable'])}), and the robots leave after the search that "
                "comes first."),
        Row("The rest continue transferring the object while they displace",
            "- (Fig. 6(c)-(d))", f"moves at {_t(tl['moved_while_displacing'])}",
            tl["moved_while_displacing"] is not None),
        Row("They finish displacing and go back to handle",
            "- (Fig. 6(e))",
            "; ".join(f"{k} grasps again at {_t(v)}" for k, v in sorted(tl["back"].items())),
            tl["all_back"] is not None),
        Row("All robots handle the object to the goal", "- (Fig. 6(f))",
            f"{tl['end'].get('status')} at {tl['end'].get('time_s')} s",
            tl["end"].get("status") == "reached"),
        Row("Task instances of every kind are generated as the work progresses",
            "- (Sec. V-B, Fig. 9)", _instance_ranges(trace),
            not [f for f in stories.check_common(trace, ("search", "displace", "handle"))
                 if "instance" in f]),
        Row("Move, stop to observe an unsearched area (stop1), move again",
            "'often' (Sec. V-B, Fig. 9 (1)-(2))", f"{tl['move_stop_move']} times",
            tl["move_stop_move"] >= 2),
    ]


def _instance_ranges(trace: Trace) -> str:
    """'search 0-38, displace 0-2, handle 2-4 a cycle': the range of Fig. 9's counts."""
    parts = []
    for task in ("search", "displace", "handle"):
        counts = [len(stories.instances_of(r, task)) for r in trace.records]
        parts.append(f"{task} {min(counts)}-{max(counts)}")
    return ", ".join(parts) + " instances a cycle"


def rows_sim2(trace: Trace, tl: dict[str, Any], results: dict[str, Any]) -> list[Row]:
    sim1_end = results["sim1"]["timeline"]["end"]
    end = tl["end"]
    later = end.get("status") == "reached" and end.get("time_s", 0) > sim1_end.get("time_s", 0)
    return [
        Row("After they find the obstacles, both robots leave the object to displace",
            "54 s (Sec. V-B, Fig. 7(b)-(c))",
            f"first leaves at {_t(tl['first_displace'])}, both away at "
            f"{_t(tl['all_displacing'])}",
            _within("sim2_displace", tl["first_displace"]) and tl["all_displacing"] is not None,
            exact=tl["first_displace"] == 54.0,
            why="Two robots search the disc around the object at half group A's rate: the "
                f"object first moves at {_t(tl['first_move'])} (group A: "
                f"{_t(results['sim1']['timeline']['first_move'])}), so the boxes come into "
                "view later; and a robot leaves only when the search it is needed for is "
                "done."),
        Row("While both displace, the object stays still", "- (Sec. V-B)",
            "no motion without a holder" if not _moved_unheld(trace) else "it moved",
            not _moved_unheld(trace)),
        Row("One robot comes back first and waits for the other (stop2)",
            "- (Fig. 7(d))", _t(tl["one_waits"]), tl["one_waits"] is not None),
        Row("The other comes back; they handle again", "- (Fig. 7(e))",
            "; ".join(f"{k} grasps again at {_t(v)}" for k, v in sorted(tl["back"].items())),
            tl["all_back"] is not None),
        Row("They reach the goal, later than group A", "- (Sec. V-B, Fig. 7(f))",
            f"{end.get('status')} at {end.get('time_s')} s (group A: "
            f"{sim1_end.get('time_s')} s)", later),
    ]


def _moved_unheld(trace: Trace) -> bool:
    return any(not stories.holders(r) and d > stories.MOVED
               for r, d in zip(trace.records, stories.motion(trace), strict=True))


def rows_sim3(trace: Trace, tl: dict[str, Any], results: dict[str, Any]) -> list[Row]:
    path_ok = not [f for f in stories.check_sim3(trace) if "swept" in f or "bent" in f]
    return [
        Row("Robot 2 finds the unremovable object", "3 s (Sec. V-B, Fig. 8)",
            f"{_t(tl['first_unremovable'])} ({tl['first_finder']})",
            _within("sim3_detect", tl["first_unremovable"]),
            exact=tl["first_unremovable"] == 3.0,
            why="Found by the third shot, not the first: at 3 s and 6 s the search turns "
                "the front robots' sensors back and up (the never-seen cells there weigh "
                "as much as those ahead), and the back robots' shots ahead are hidden by "
                "the front robots' bodies; the first shot turned ahead-and-up (r1, 9 s) "
                "finds it. Our robot numbers follow the grasp positions, not the paper's."),
        Row("The transport path is changed to avoid it (a subgoal beside it)",
            "3 s (Sec. V-B, Fig. 8(b))", _t(tl["subgoal"]),
            tl["subgoal"] is not None and tl["subgoal"] <= stories.PAPER["sim3_detect"].limit_s,
            why="Added in the cycle the obstacle is found, so as late as that.",
            exact=tl["subgoal"] == 3.0),
        Row("The path bends around the object and never sweeps over it",
            "- (Fig. 8(b))", "yes (true poses vs the true polygon)" if path_ok else "no",
            path_ok),
        Row("The object reaches the goal", "- (Fig. 8)",
            f"{tl['end'].get('status')} at {tl['end'].get('time_s')} s",
            tl["end"].get("status") == "reached"),
        Row("Move, stop to observe an unsearched area (stop1), move again",
            "'often' (Sec. V-B)", f"{tl['move_stop_move']} times", tl["move_stop_move"] >= 2),
    ]


def rows_experiment(trace: Trace, tl: dict[str, Any], results: dict[str, Any]) -> list[Row]:
    landmark = stories.check_landmark(trace)
    merged = tl["merged"]
    waits = not [f for f in stories.check_experiment(trace)
                 if "displaces" in f or "never searched" in f]
    first_search = next((r for r in trace.records if r.t > 0), trace.records[0])
    n_search = sum(i.required for i in stories.instances_of(first_search, "search"))
    return [
        Row("Robot 1 found the movable object", "3 s (Fig. 13)",
            f"{_t(tl['first_removable'])} ({tl['first_finder']})",
            _within("exp_detect", tl["first_removable"])),
        Row("The robots start moving (handling) for 3 s", "12 s (Fig. 13)",
            _t(tl["first_move"]), _near(tl["first_move"], 12.0),
            why="Our first search of the disc around the object is long "
                f"({n_search} required search instances at {first_search.t:g} s; the "
                "paper's Fig. 13 shows 5): each is one shot of a 20-degree sector, and the "
                "holders stand inside the limited area, so a shot holds a few of its cells "
                "(median 5 at 3 s); a smaller R_s or a minimum sensing radius do not "
                "shorten it, and the map given beforehand (scenarios/experiment.yaml "
                "map:) holds no searched area: Fig. 12(a) is lost (docs/decisions.md, "
                "'Why our first search is longer than Fig. 13's', 'The experiment's given "
                "map'). The box is within R_c from the start, so the object does not move "
                "before it is displaced."),
        Row("The box is regarded as obstructing (a displace instance)", "15 s (Fig. 13)",
            _t(tl["displace_instance"]),
            # The paper's point: found at 3 s, regarded as obstructing only after a move.
            tl["displace_instance"] is not None and tl["first_removable"] is not None
            and tl["displace_instance"] > tl["first_removable"]
            and _near(tl["displace_instance"], 15.0),
            why="Our box stands inside R_c = 2.5 m from the start: to be found in the first "
                "shot it must lie within the 2.0 m sensor range of a robot, and then it is "
                "also within 2.5 m of the object's centre, so the instance exists as soon as "
                "the box is found. In the paper it was 'not included in the area to be "
                "treated as an obstacle' until the object had moved (Sec. VI-B)."),
        Row("After the urgent area is searched, robot 2 leaves to displace", "24 s (Fig. 13)",
            f"{_t(tl['first_displace'])} ({', '.join(tl['displacers'])})",
            _near(tl["first_displace"], 24.0) and len(tl["displacers"]) == 1,
            why="It leaves when the urgent area is searched, as in the paper, but our "
                "first search takes longer (see the first move)."),
        Row("Robot 1 stays, only searching; the object waits", "24-72 s (Fig. 13)",
            "yes" if waits else "no", waits),
        Row("Robot 2 declares it finished displacing", "45-51 s (Fig. 13)",
            _t(tl["displace_done"]),
            _near(tl["displace_done"], 51.0)),
        Row("Robot 2 grasps the object again", "72 s (Fig. 13)", _t(tl["all_back"]),
            _near(tl["all_back"], 72.0)),
        Row("Dead-reckoning error corrected from the landmark on the object",
            "before 72 s (Fig. 12(e))",
            ", ".join(f"{r} by {d:.3f} m at {t:g} s" for t, r, d in tl["landmark"]) or "never",
            not landmark,
            why="Not reproduced; see 'What does not happen yet' below: "
                + "; ".join(landmark)),
        Row("The same object detected twice at different positions, merged",
            "- (Sec. VI-B, Fig. 13)",
            ", ".join(f"{r} at {t:g} s ({d:.2f} m apart)" for t, r, d in merged) or "never",
            bool(merged)),
        Row("The run stops at 120 s, short of the goal", "120 s (Fig. 12(f))",
            f"{tl['end'].get('status')} at {tl['end'].get('time_s')} s",
            tl["end"].get("status") in ("timeout", "reached")),
    ]


ROWS: dict[str, Callable[[Trace, dict[str, Any], dict[str, Any]], list[Row]]] = {
    "sim1": rows_sim1, "sim2": rows_sim2, "sim3": rows_sim3, "experiment": rows_experiment,
}

TITLES = {
    "sim1": "Simulation 1: group A, four robots, removable boxes (Sec. V-B, Fig. 6, Fig. 9)",
    "sim2": "Simulation 2: group B, two robots, the same world (Sec. V-B, Fig. 7)",
    "sim3": "Simulation 3: group A with an unremovable object (Sec. V-B, Fig. 8)",
    "experiment": "The experiment: two robots, one unknown box (Sec. VI, Table III, Fig. 13)",
}

#: The paper's one-step calculation time (SPARCstation20), Sec. V-B and Sec. VI-B.
PAPER_PLANNING = {"sim1": "0.11 s", "sim2": "0.07 s", "sim3": "- (not given)",
                  "experiment": "0.03 s (+ 0.03 s communication)"}
PLANNING_WHY = (
    "Ours differ by the machine first: a present-day CPU against a workstation of the "
    "mid-1990s (the SPARCstation20 took SuperSPARC or hyperSPARC processors of 50-200 "
    "MHz); the 0-1 program is solved by HiGHS (through scipy), a present-day MILP solver, "
    "where the paper used 'the branch-and-bound method' (Sec. VI-B) of its time; and "
    "Steps 1-6 also hold the search template's line-of-sight tests "
    "on the 0.2 m grid, which the paper does not itemise. Both are far inside the 3 s "
    "cycle, which is what the paper's numbers show.")


# --- the machine ----------------------------------------------------------------------


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def machine() -> str:
    return (f"{cpu_model()}, {os.cpu_count()} logical CPUs, {platform.machine()}, "
            f"{platform.platform()}, Python {platform.python_version()}")


# --- running and writing ----------------------------------------------------------------


#: The marks around the page's machine-dependent block (kept unless --timings).
MACHINE_BEGIN = ("<!-- machine-dependent: begin; rewritten only by "
                 "`python benchmarks/reproduction.py --timings` -->")
MACHINE_END = "<!-- machine-dependent: end -->"


def machine_block(results: dict[str, Any]) -> str:
    """Everything of the page that depends on the machine: the CPU, each run's wall time,
    the planning time per step beside the paper's."""
    lines = [
        f"Our machine: {machine()}. The paper's: a SPARCstation20 (Sec. V-B, Sec. VI-A). "
        "Ours: wall time of Steps 1-6 (`planning_time_s` of the summary); run: the wall "
        "time of the whole run, in-process.",
        "",
        "| scenario | robots | paper (SPARCstation20) | ours, median | ours, max | run |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for name in SCENARIOS:
        s = results[name]["summary"]
        p = s["planning_time_s"]
        lines.append(f"| {name} | {s['robots']} | {PAPER_PLANNING[name]} | "
                     f"{p['median'] * 1000:.1f} ms | {p['max'] * 1000:.1f} ms | "
                     f"{results[name]['wall_s']:.1f} s |")
    return "\n".join(lines)


def keep_machine_block(new: str, old: str | None) -> str:
    """`new` with its machine-dependent block replaced by `old`'s, when `old` has one."""
    if old is None or MACHINE_BEGIN not in old or MACHINE_END not in old:
        return new

    def split(text: str) -> tuple[str, str, str]:
        head, rest = text.split(MACHINE_BEGIN, 1)
        block, tail = rest.split(MACHINE_END, 1)
        return head, block, tail

    head, _, tail = split(new)
    return head + MACHINE_BEGIN + split(old)[1] + MACHINE_END + tail


def run_all(runs_dir: Path) -> dict[str, Any]:
    results: dict[str, Any] = {}
    for name in SCENARIOS:
        out = runs_dir / name
        out.mkdir(parents=True, exist_ok=True)
        scenario = load_scenario(ROOT / "scenarios" / f"{name}.yaml")
        t0 = time.perf_counter()
        result = Simulation(scenario, trace_path=out / "trace.jsonl").run()
        wall = time.perf_counter() - t0
        atomic_write_text(out / "summary.json", json.dumps(result.summary, indent=2) + "\n")
        trace = Trace.load(out)
        results[name] = {"trace": trace, "summary": result.summary, "seed": scenario.seed,
                         "wall_s": wall, "timeline": stories.timeline(trace)}
        print(f"{name}: {result.status} at {result.summary['time_s']} s "
              f"({wall:.1f} s wall)", flush=True)
    return results


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def fig13_section(results: dict[str, Any], figure: str = "fig13.png") -> str:
    """Fig. 13 beside the experiment's trace (benchmarks/fig13.py), between its marks."""
    trace = results["experiment"]["trace"]
    pairs = fig13.side_by_side(fig13.load_paper(), trace)
    return fig13.render_section(pairs, fig13.event_times(trace), trace.robot_ids(), figure,
                                t_old=float(trace.param("search.T_old", 90.0)))


def render(results: dict[str, Any], figure: str = "fig13.png") -> str:
    lines = [
        "# Reproduction of Miyata et al. (2002): the paper's events next to ours",
        "",
        "Generated by `python benchmarks/reproduction.py`; do not edit by hand. Every number "
        "below is read from the traces of the four scenarios (tests/helpers/stories.py, the same "
        "checks as tests/test_reproduction.py). Paper: Miyata, Ota, Arai, Asama, IEEE Trans. "
        "Robotics and Automation 18(5), 2002, Sec. V-VI; the design reading is "
        "../shared/design/paper-reading.md section 4.",
        "",
        "Machine-dependent figures (our machine, wall and planning times) are in one "
        "marked section, \"Planning time per step\", rewritten only by "
        "`python benchmarks/reproduction.py --timings`.",
        "",
        "\"differs\": the event did not happen, or its time is outside the tolerance of the "
        "regression tests (stories.PAPER; +-15 s, five cycles, for the times they do not "
        "check); \"close\": within it, but not the paper's time; the reason is given under "
        "the table. \"-\": the paper gives no time. "
        "Robot ids are ours: r1-r4 stand at the grasp positions front-upper, back-lower, "
        "back-upper, front-lower (configs/paper.yaml, object.grasp_positions); two-robot "
        "groups are r1 and r2. The paper does not say where its robots 1 and 2 stood.",
        "",
    ]
    for name in SCENARIOS:
        res = results[name]
        rows = ROWS[name](res["trace"], res["timeline"], results)
        lines += [
            f"## {TITLES[name]}",
            "",
            f"From `cotransport run {name} --out DIR` (seed {res['seed']}; run in-process "
            "by this script).",
            "",
            "| paper | paper's time | ours | |",
            "| --- | --- | --- | --- |",
        ]
        notes = []
        for row in rows:
            if not row.same:
                mark = f"differs ({len(notes) + 1})"
                notes.append(row.why or "(no reason recorded)")
            elif not row.exact and row.why:
                mark = f"close ({len(notes) + 1})"
                notes.append(row.why)
            else:
                mark = "same"
            lines.append(f"| {_cell(row.event)} | {_cell(row.paper)} | {_cell(row.ours)} "
                         f"| {mark} |")
        lines.append("")
        for k, why in enumerate(notes, 1):
            lines.append(f"{k}. {why}")
        if notes:
            lines.append("")
        if name == "experiment":
            lines += [fig13_section(results, figure), ""]
    lines += ["## Planning time per step", "", MACHINE_BEGIN, machine_block(results),
              MACHINE_END, "", PLANNING_WHY, ""]
    lines += [
        "## Beyond Table I",
        "",
        "The experiment's robot measured the landmark on the object deliberately before "
        "grasping again (Sec. VI-B, Fig. 12(e)). Table I details only three tasks, so "
        "scenarios/experiment.yaml adds the paper's task (2), 'recognizing own position by "
        "measuring known landmarks' (Sec. III-A), as a task plugin "
        "(src/cotransport/planner/tasks/localize.py): one required sensing instance for a "
        "free robot near the object that has walked more than 1 m since its last fix, at "
        "priority 0 so that its N_min is the last to be relaxed. Without it, the two-robot "
        "assignment gives the returning robot a required search instance every cycle and "
        "the landmark is seen only by chance.",
        "",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=Path, help="keep the traces and summaries in DIR/<name>/")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "reproduction.md",
                    help="the page to write (default: docs/reproduction.md)")
    ap.add_argument("--fig13", type=Path, default=ROOT / "docs" / "fig13.png",
                    help="the figure of Fig. 13's counts, the paper's and ours "
                         "(default: docs/fig13.png)")
    ap.add_argument("--timings", action="store_true",
                    help="also rewrite the page's machine-dependent block (kept otherwise)")
    args = ap.parse_args(argv)
    if args.runs is not None:
        results = run_all(args.runs)
    else:
        with tempfile.TemporaryDirectory(prefix="reproduction-") as tmp:
            results = run_all(Path(tmp))
    print(machine_block(results))
    exp = results["experiment"]["trace"]
    pairs = fig13.side_by_side(fig13.load_paper(), exp)
    before = args.fig13.read_bytes() if args.fig13.is_file() else None
    fig13.plot(pairs, args.fig13)
    print(f"{args.fig13} " + ("unchanged" if args.fig13.read_bytes() == before else "written"))
    agree = fig13.agreement(pairs)
    print(f"Fig. 13 agreement over {agree.cycles} cycles: S required within "
          f"{fig13.S_TOLERANCE} {agree.s_required:.0%}, S all {agree.s_total:.0%}, "
          f"D {agree.d:.0%}, H {agree.h:.0%}, status {agree.status:.0%}, roles "
          f"{agree.roles:.0%}")
    figure = Path(os.path.relpath(args.fig13.resolve(), args.out.resolve().parent)).as_posix()
    page = render(results, figure) + "\n"
    old = args.out.read_text(encoding="utf-8") if args.out.is_file() else None
    if not args.timings:
        page = keep_machine_block(page, old)
    if page == old:
        print(f"{args.out} unchanged")
    else:
        atomic_write_text(args.out, page)
        print(f"wrote {args.out}" + ("" if args.timings else
                                     " (its machine-dependent block kept; --timings "
                                     "rewrites it)"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
