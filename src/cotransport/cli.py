"""The command line: `cotransport run | validate | render | view | generate | sweep |
scenarios | schema`.

Exit codes: 0 the object reached its goal (sweep: the sweep ran); 1 it did not (timeout,
deadlock, unreachable); 2 bad input (one line on stderr, nothing run); 3 an internal error
(one line on stderr, the traceback in `<out>/error.log`, the summary's status "error";
sweep: every run failed); 130 interrupted (Ctrl-C; a sweep resumes where it stopped); 143 terminated
(SIGTERM). On 130 and 143 the trace has its end line and the summary is written. 141: the
reader of the standard output went away (`cotransport run ... | head`); what the command
writes to files is written before it prints, so it stands.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import sys
import threading
import traceback
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from types import FrameType
from typing import Any

from cotransport._version import __version__
from cotransport.errors import EXIT_BAD_INPUT, InputError, Terminated
from cotransport.record import CycleRecord
from cotransport.trace import (
    TRACE_NAME,
    TRACE_NAME_GZ,
    TraceError,
    atomic_write_text,
    temp_path_for,
)
from cotransport.trace_light import TRACE_DETAILS

EXIT_REACHED, EXIT_NOT_REACHED, EXIT_ERROR, EXIT_INTERRUPTED = 0, 1, 3, 130
#: From this team on `run` says what a full trace costs (docs/performance.md, "Light
#: traces": 0.6 MB a cycle at 256 robots, 1 MB at 512, 6 MB at a thousand).
LARGE_TEAM = 256
#: 128 + SIGTERM, what a shell reports for a process SIGTERM ended.
EXIT_TERMINATED = 143
#: 128 + SIGPIPE: the standard output's reader closed the pipe.
EXIT_BROKEN_PIPE = 141

#: Where an internal error's traceback goes (in --out for `run`, the run dir for `render`).
ERROR_LOG = "error.log"

COMMAND_LINE_FILE = "command line"

#: What `run` writes into --out; --overwrite removes exactly these first.
OUTPUTS = (TRACE_NAME, TRACE_NAME_GZ, "summary.json", "snapshots.png", "instances.png", "roles.png",
           "tasks.csv", "tasks.md", "view.html", ERROR_LOG)


def write_json_atomic(path: Path, data: Any) -> None:
    """Write beside `path`, then rename over it: a crash never leaves half a file."""
    atomic_write_text(path, json.dumps(data, indent=2) + "\n")


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="cotransport",
        description="Cooperative transport by multiple mobile robots with real-time task "
                    "assignment (Miyata et al., IEEE T-RA 2002).",
    )
    ap.add_argument("--version", action="version", version=f"cotransport {__version__}")
    sub = ap.add_subparsers(dest="command", required=True)

    scenario_help = "scenario YAML file, or the name of a shipped one (cotransport scenarios)"
    run = sub.add_parser("run", help="run a scenario and write its trace and summary")
    run.add_argument("scenario", help=scenario_help)
    run.add_argument("--out", required=True, help="output directory (must be new or empty)")
    run.add_argument("--seed", type=int, default=None, help="override the scenario's seed")
    run.add_argument("--assigner", default=None, metavar="NAME",
                     help="Step 4's method: paper (default), greedy, hungarian, auction, "
                          "random, or a plugin's name")
    run.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                     help="override a parameter of configs/paper.yaml (repeatable)")
    run.add_argument("--overwrite", action="store_true",
                     help="replace the outputs of an earlier run in --out")
    run.add_argument("--no-plots", action="store_true", help="write no figures")
    run.add_argument("--compress", action="store_true",
                     help="write the trace gzip-compressed, as trace.jsonl.gz (render, view "
                          "and Trace.load read either)")
    _detail_option(run, "the trace")
    _animation_options(run)
    run.add_argument("--crop", action="store_true",
                     help="snapshots show only the region where things happened")
    run.add_argument("--quiet", action="store_true", help="no progress bar, no summary")

    val = sub.add_parser("validate", help="check a scenario without running it")
    val.add_argument("scenario", help=scenario_help)
    val.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")

    swp = sub.add_parser("sweep", help="run a parameter study on Dask; one table row per run")
    swp.add_argument("sweep", help="sweep YAML file (scenarios, seeds, assigner, params, ...)")
    swp.add_argument("--out", required=True,
                     help="output directory; re-running with the same one resumes")
    swp.add_argument("--workers", type=int, default=None,
                     help="worker processes of the local cluster (default: one per core)")
    swp.add_argument("--scheduler", metavar="ADDRESS", default=None,
                     help="a running Dask scheduler (tcp://host:8786) instead of a local one")
    swp.add_argument("--keep-traces", action="store_true",
                     help="keep each run's trace in OUT/traces/")
    swp.add_argument("--compress", action="store_true",
                     help="with --keep-traces: write them gzip-compressed (.jsonl.gz)")
    _detail_option(swp, "with --keep-traces: the traces")
    swp.add_argument("--no-plots", action="store_true", help="do not draw OUT/sweep.png")
    swp.add_argument("--quiet", action="store_true", help="no progress bar, no summary")

    ren = sub.add_parser("render", help="draw the figures of an existing run from its trace")
    ren.add_argument("run_dir", help="a directory written by `cotransport run`, or its "
                                     "trace.jsonl (or trace.jsonl.gz)")
    ren.add_argument("--times", help="snapshot times in s, comma-separated, e.g. 0,48,90")
    _animation_options(ren)
    ren.add_argument("--crop", action="store_true",
                     help="snapshots and animation show only where things happened")

    vw = sub.add_parser("view", help="write DIR/view.html: the run replayed in any browser, "
                        "cycle by cycle (one file, no server)")
    vw.add_argument("run_dir", help="a directory written by `cotransport run`, or its "
                                    "trace.jsonl (or trace.jsonl.gz)")
    vw.add_argument("-o", "--out", metavar="FILE.html", default=None,
                    help="where to write the page (default: DIR/view.html)")

    lst = sub.add_parser("scenarios", help="list the shipped scenarios, or print one")
    lst.add_argument("name", nargs="?", help="print this scenario's YAML (to copy and change)")

    sch = sub.add_parser("schema", help="print the JSON Schema of a scenario file (for "
                         "editors), or of a sweep file")
    sch.add_argument("--sweep", action="store_true",
                     help="the sweep file's schema instead (docs/sweeps.md)")

    gen = sub.add_parser("generate", help="write a random, valid, solvable scenario")
    gen.add_argument("--seed", required=True, help="generator seed (a whole number >= 0)")
    for key, text in (("robots", "2-16"), ("boxes", "0-15"), ("walls", "0-5"),
                      ("size", "6-30 m, the longer side")):
        gen.add_argument(f"--{key}", metavar="A-B", help=f"range or number (default {text}, "
                         "or the family's)")
    gen.add_argument("--objects", metavar="A-B", help="handling objects, with --family "
                     "warehouse only (default a quarter of the robots)")
    gen.add_argument("--noise", action=argparse.BooleanOptionalAction, default=None,
                     help="sensor noise and odometry drift on (--no-noise: off; default: "
                          "drawn)")
    gen.add_argument("--family", help="a preset: " + ", ".join(_family_names()))
    gen.add_argument("-o", "--out", required=True, metavar="FILE.yaml", help="file to write")
    return ap


def _detail_option(cmd: argparse.ArgumentParser, what: str) -> None:
    cmd.add_argument("--trace-detail", choices=TRACE_DETAILS, default="full",
                     help=f"{what}: full (default) or light, without the weights, the "
                          "sensors' visible areas, the gray cells and the sampled motion "
                          "(for large fleets and long runs; docs/trace.md)")


def _animation_options(cmd: argparse.ArgumentParser) -> None:
    cmd.add_argument("--animate", metavar="FILE", help="also write an animation (.gif or .mp4)")
    cmd.add_argument("--fps", type=float, default=None,
                     help="animation frames per second (default 10)")
    cmd.add_argument("--dpi", type=float, default=None, help="animation resolution (default 100)")
    cmd.add_argument("--frame-step", type=float, default=None, metavar="S",
                     help="simulated seconds between frames (default: the trace's pose "
                          "sampling, 0.5 s; a cycle, 3 s, without it)")


def _animation_args(args: argparse.Namespace) -> dict[str, Any]:
    """--fps, --dpi, --frame-step checked; bad ones are bad input (exit 2)."""
    out: dict[str, Any] = {}
    for key, name, lo, hi in (("fps", "--fps", 0.1, 120.0), ("dpi", "--dpi", 20.0, 600.0),
                              ("frame_step", "--frame-step", 0.01, 3600.0)):
        value = getattr(args, key, None)
        if value is None:
            continue
        if not args.animate:
            raise InputError(COMMAND_LINE_FILE, name, "applies to --animate only")
        if not (math.isfinite(value) and lo <= value <= hi):
            raise InputError(COMMAND_LINE_FILE, name, f"must lie within {lo:g}-{hi:g}, "
                             f"got {value:g}")
        out[key] = value
    return out


def _family_names() -> list[str]:
    from cotransport.worldgen.families import FAMILIES

    return list(FAMILIES)


def _old_animation(out: Path) -> Path | None:
    """The animation an earlier run in `out` wrote (its summary's `animation`), when it
    lies inside `out`: --overwrite removes it with the rest. One elsewhere is left alone."""
    try:
        name = json.loads((out / "summary.json").read_text(encoding="utf-8")).get("animation")
    except (OSError, ValueError, AttributeError):
        return None
    if not isinstance(name, str) or not name:
        return None
    path = (out / name).resolve()
    return path if path.parent == out.resolve() and path.is_file() else None


def _prepare_out(out: Path, overwrite: bool) -> None:
    if out.exists() and not out.is_dir():
        raise InputError(str(out), "--out", "exists and is not a directory")
    if out.is_dir():
        clash = [out / name for name in OUTPUTS if (out / name).exists()]
        animation = _old_animation(out)
        if animation is not None:
            clash.append(animation)
        if clash and not overwrite:
            raise InputError(str(out), "--out", "already holds results ("
                             + ", ".join(p.name for p in clash)
                             + "); choose a new directory or pass --overwrite")
    else:
        clash = []
    try:
        for path in clash:
            path.unlink()
        out.mkdir(parents=True, exist_ok=True)
        probe = temp_path_for(out / "probe")  # writable? find out now, not after the run
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise InputError(str(out), "--out", f"cannot write there ({exc.strerror or exc})") \
            from None


def _check_animate(target: str, out: Path | None = None) -> None:
    """The format is known and the folder is there (or is `out`, which the run makes):
    refuse before the run, not after it."""
    from cotransport.viz import check_animation_target

    try:
        check_animation_target(target)
    except ValueError as exc:
        raise InputError(target, "--animate", str(exc)) from None
    folder = Path(target).parent
    if out is not None and folder.resolve() == out.resolve():
        return
    if not folder.is_dir():
        what = "is not a folder" if folder.exists() else "does not exist"
        raise InputError(target, "--animate", f"its folder {folder} {what}")


def _one_line(exc: BaseException) -> str:
    return " ".join(f"{type(exc).__name__}: {exc}".split())


def _report_internal(folder: Path | None, what: str, exc: BaseException) -> None:
    """One line on stderr; the traceback in `folder`/error.log (stderr when that fails)."""
    text = "".join(traceback.format_exception(exc))
    where = ""
    if folder is not None:
        try:
            atomic_write_text(folder / ERROR_LOG, text)
            where = f" (traceback in {folder / ERROR_LOG})"
        except OSError:
            pass
    if not where:
        sys.stderr.write(text)
    print(f"cotransport: internal error {what}: {_one_line(exc)}{where}", file=sys.stderr)


def _run(args: argparse.Namespace) -> int:
    from cotransport.params import parse_set
    from cotransport.scenario import load_scenario

    overrides = parse_set(args.set)
    scenario = load_scenario(args.scenario, seed=args.seed, overrides=overrides,
                             assigner=args.assigner)
    _warn(scenario)
    if args.trace_detail == "full" and len(scenario.robots) >= LARGE_TEAM:
        print(f"cotransport: warning: {scenario.source}: a full trace of "
              f"{len(scenario.robots)} robots is half a megabyte a cycle or more (6 MB at "
              "a thousand robots); --trace-detail light writes a quarter of it or less "
              "(a tenth at a thousand; docs/trace.md, \"Light traces\")", file=sys.stderr)
    if args.seed is not None:
        from cotransport.randomness import warn_if_deterministic

        # Choosing a seed is asking for a second sample of the scenario.
        warn_if_deterministic(scenario, None)
    anim = _animation_args(args)
    out = Path(args.out)
    if args.animate:
        _check_animate(args.animate, out)
    _prepare_out(out, args.overwrite)

    from cotransport.progress import Progress, summary_lines
    from cotransport.simulation import Simulation

    try:
        sim = Simulation(scenario,
                         trace_path=out / (TRACE_NAME_GZ if args.compress else TRACE_NAME),
                         trace_detail=args.trace_detail)
    except Exception as exc:  # building the world failed: nothing ran
        write_json_atomic(out / "summary.json", {
            "scenario": scenario.name, "seed": scenario.seed, "status": "error",
            "reason": f"setting up the run: {_one_line(exc)}", "time_s": 0.0, "cycles": 0,
            "robots": len(scenario.robots), "version": __version__})
        _report_internal(out, "setting up the run", exc)
        return EXIT_ERROR
    progress = Progress(scenario.duration, header=sim.header,
                        enabled=False if args.quiet else None)
    code = EXIT_ERROR
    result = None
    failure: Exception | None = None
    def on_cycle(record: CycleRecord) -> None:
        progress.update(record)
        _SIGNALS.check()  # inside run(): it finishes the trace as "terminated"

    try:
        _SIGNALS.deferring = True
        result = sim.run(on_cycle=on_cycle)
        code = EXIT_REACHED if result.reached else EXIT_NOT_REACHED
    except KeyboardInterrupt:
        code = EXIT_INTERRUPTED
    except Terminated:
        code = EXIT_TERMINATED
    except Exception as exc:  # the run finished its trace and says "error"
        failure = exc
        code = EXIT_ERROR
    finally:
        _SIGNALS.deferring = False
        progress.close()
        summary = sim.summary()
        if args.animate:
            summary["animation"] = _relative(Path(args.animate), out)
        write_json_atomic(out / "summary.json", summary)
        if code in (EXIT_INTERRUPTED, EXIT_TERMINATED):
            _say_stopped(summary, out)
    _SIGNALS.check()  # a signal that came as the run ended: the summary is written
    if failure is not None:
        _report_internal(out, "during the run", failure)
    # The figures read the trace back from the file (the run kept no records); not at all
    # with --no-plots, so that a large run stays within its memory.
    if result is not None and result.summary["cycles"] and (not args.no_plots or args.animate):
        from cotransport import viz

        try:
            if not args.no_plots:
                viz.write_figures(result.trace, out, crop=args.crop)
            if args.animate:
                viz.write_animation(result.trace, Path(args.animate), crop=args.crop, **anim)
        except Exception as exc:  # the run and its trace stand; only a drawing failed
            _report_internal(out, "drawing the figures", exc)
            code = EXIT_ERROR
        except (KeyboardInterrupt, Terminated):
            print(f"cotransport: interrupted while drawing the figures; the run's trace and "
                  f"summary in {out} are complete (cotransport render {out} draws them)",
                  file=sys.stderr)
            raise
    if not args.quiet:
        for line in summary_lines(summary, out):
            print(line)
    return code


def _relative(path: Path, folder: Path) -> str:
    """`path` relative to `folder` when inside it, else absolute (as the summary keeps it)."""
    try:
        return str(path.resolve().relative_to(folder.resolve()))
    except ValueError:
        return str(path.resolve())


def _say_stopped(summary: dict[str, Any], out: Path) -> None:
    """The one line after Ctrl-C or SIGTERM: how far the run got, where its outputs are."""
    how = "interrupted" if summary.get("status") == "interrupted" else "terminated"
    print(f"cotransport: {how} at {summary.get('time_s', 0):g} s simulated "
          f"({summary.get('cycles', 0)} cycles); the partial trace and summary are in {out} "
          f"(cotransport render {out} draws them)", file=sys.stderr)


def _warn(scenario: Any) -> None:
    """The scenario's warnings (cotransport.advice) on stderr, one line each."""
    from cotransport.advice import warnings

    for text in warnings(scenario):
        print(f"cotransport: warning: {scenario.source}: {text}", file=sys.stderr)


def _validate(args: argparse.Namespace) -> int:
    from cotransport.params import parse_set
    from cotransport.scenario import describe, load_scenario

    scenario = load_scenario(args.scenario, overrides=parse_set(args.set))
    print(f"{scenario.source}: valid")
    print(describe(scenario))
    _warn(scenario)
    return 0


def _scenarios(args: argparse.Namespace) -> int:
    from cotransport import shipped

    names = shipped.names()
    if args.name is not None:
        path = shipped.path(args.name)
        if path is None:
            from cotransport.params import suggest

            hint = suggest(args.name, names)
            tail = f"did you mean {hint[0]}?" if hint else f"shipped: {', '.join(names)}"
            raise InputError(COMMAND_LINE_FILE, "scenarios",
                             f"no shipped scenario {args.name!r}; {tail}")
        sys.stdout.write(path.read_text(encoding="utf-8"))
        return 0
    width = max((len(n) for n in names), default=0)
    for name in names:
        print(f"{name:<{width}}  {shipped.description(name)}")
    print(f"\n{len(names)} scenarios in {shipped.folder()}; run one by name "
          "(cotransport run sim1 --out runs/sim1), or copy one to change it "
          "(cotransport scenarios sim1 > mine.yaml)")
    return 0


def _schema(args: argparse.Namespace) -> int:
    if args.sweep:
        from cotransport.planner.assigners import registered_assigners
        from cotransport.sweep_schema import sweep_schema, sweep_schema_text

        sys.stdout.write(sweep_schema_text(sweep_schema(sorted(registered_assigners()))))
        return 0
    from cotransport.schema import schema_text

    sys.stdout.write(schema_text())
    return 0


def _time_notes(trace: Any, times: Sequence[float]) -> list[str]:
    """What `render --times` draws other than asked: a time before the first or after the
    last cycle (clamped), and times that fall in one cycle (the same panel twice)."""
    starts = trace.times()
    notes = []
    first: dict[int, float] = {}
    for t in times:
        k = trace.index_at(t)
        shown = starts[k]
        if t < starts[0] - 1e-6:
            notes.append(f"--times {t:g}: before the first cycle; drawn at {shown:g} s")
        elif t > starts[-1] + trace.cycle_s - 1e-6:
            notes.append(f"--times {t:g}: after the last cycle ({starts[-1]:g} s); drawn "
                         f"at {shown:g} s")
        elif k in first:
            notes.append(f"--times {t:g}: the same cycle as {first[k]:g} (the record at "
                         f"{shown:g} s, cycles are {trace.cycle_s:g} s); drawn twice")
        else:
            first[k] = t
    return notes


#: Keys a scenario file has and a trace's header line does not: `render` or `view` given
#: a scenario says so, and how to get a trace, instead of failing on its first line.
_SCENARIO_KEYS = frozenset({"world", "object", "objects", "robots", "obstacles"})


def _is_scenario(given: Path) -> bool:
    """`given` is (or names) a scenario file, not a trace: a .yaml file, a YAML mapping
    with a scenario's keys, or the name of a shipped scenario that is no file here."""
    from cotransport import shipped

    if not given.exists():
        return shipped.path(str(given)) is not None
    if not given.is_file():
        return False
    if given.suffix.lower() in (".yaml", ".yml"):
        return True
    try:
        with given.open("rb") as fh:
            head = fh.read(1 << 20)
        text = head.decode("utf-8")
    except (OSError, UnicodeDecodeError):  # a gzip trace, or unreadable: the loader says
        return False
    if text.lstrip().startswith("{"):  # JSON lines: a trace (perhaps a broken one)
        return False
    import yaml

    try:
        data = yaml.safe_load(text)
    except (yaml.YAMLError, RecursionError, ValueError, TypeError):  # not YAML: a trace?
        return False
    return isinstance(data, dict) and bool(_SCENARIO_KEYS & set(data))


def _trace_file(given: Path, command: str) -> Path:
    """The trace a run directory (or a trace file) names: its trace.jsonl or .jsonl.gz.
    A scenario given instead is bad input that says how to get a trace."""
    from cotransport.trace import find_trace

    if _is_scenario(given):
        raise InputError(str(given), None, f"is a scenario, not a trace; run it first "
                         f"(cotransport run {given} --out DIR), then cotransport {command} DIR")
    if given.is_file():
        return given
    if not given.is_dir():
        raise InputError(str(given), None, f"holds no {TRACE_NAME} or {TRACE_NAME_GZ} (not "
                         "a run directory or a trace file)")
    try:
        return find_trace(given)
    except TraceError as exc:
        raise InputError(str(given), None, str(exc).removeprefix(f"{given}: ")) from None


def _render(args: argparse.Namespace) -> int:
    from cotransport import viz
    from cotransport.trace import Trace

    given = Path(args.run_dir)
    run_dir = given.parent if given.is_file() else given
    _trace_file(given, "render")
    times = None
    if args.times:
        try:
            times = [float(x) for x in args.times.split(",") if x.strip()]
            if not all(math.isfinite(t) for t in times) or len(times) > 100:
                raise ValueError
        except ValueError:
            raise InputError(args.times, "--times", "expected at most 100 finite numbers in "
                             "s, e.g. 0,48,90") from None
    if args.animate:
        _check_animate(args.animate)
    trace = Trace.load(given)
    if trace.records:  # else render_run refuses it, one line, and no warning is news
        for text in trace.warnings:  # a torn last line, no end line, lines after the end
            print(f"cotransport: warning: {text}", file=sys.stderr)
    if times is not None and trace.records:
        for text in _time_notes(trace, times):
            print(f"cotransport: note: {text}", file=sys.stderr)
    anim = _animation_args(args)
    try:
        paths = viz.render_run(given, times=times, animate=args.animate, crop=args.crop,
                               **anim)
    except TraceError:
        raise  # an unreadable trace is bad input: one line, exit 2
    except Exception as exc:
        _report_internal(run_dir, "drawing the figures", exc)
        return EXIT_ERROR
    for path in paths:
        print(path)
    return 0


def _view(args: argparse.Namespace) -> int:
    from cotransport.viz.viewer import write_view

    run_dir = Path(args.run_dir)
    trace_file = _trace_file(run_dir, "view")
    target = Path(args.out) if args.out else trace_file.parent / "view.html"
    if target.is_dir():
        raise InputError(str(target), "--out", "is a directory; give a file name, e.g. view.html")
    if not target.parent.is_dir():
        raise InputError(str(target), "--out", f"its folder {target.parent} does not exist")
    from cotransport.trace import Trace

    trace = Trace.load(trace_file)  # TraceError: bad input, exit 2
    try:
        path = write_view(trace, target)
    except TraceError:
        raise
    except OSError as exc:
        raise InputError(str(target), "--out", f"cannot write ({exc.strerror or exc})") from None
    except Exception as exc:
        _report_internal(trace_file.parent, "writing the view", exc)
        return EXIT_ERROR
    print(path)
    return 0


class _Signals:
    """SIGTERM raises `Terminated`, as Ctrl-C raises KeyboardInterrupt, but not inside a
    run: there the handler only notes it and the run stops at the end of the cycle.

    Raising from a signal handler can land inside pymunk's collision callbacks, where
    cffi prints the exception and swallows it: the run would go on and leave a traceback
    on stderr. Between cycles nothing is swallowed. A second signal acts at once.
    """

    def __init__(self) -> None:
        self.deferring = False
        self.pending: BaseException | None = None

    def _handler(self, make: type[BaseException], restore: Any) -> Any:
        def handler(signum: int, frame: FrameType | None) -> None:
            signal.signal(signum, restore)  # a second signal acts at once
            if not self.deferring:
                raise make()
            self.pending = make()

        return handler

    @contextmanager
    def installed(self) -> Iterator[None]:
        if threading.current_thread() is not threading.main_thread():
            yield  # signal handlers can only be set from the main thread
            return
        before = {sig: signal.getsignal(sig) for sig in (signal.SIGTERM, signal.SIGINT)}
        signal.signal(signal.SIGTERM, self._handler(Terminated, signal.SIG_DFL))
        if before[signal.SIGINT] is signal.default_int_handler:  # not when Ctrl-C is off
            signal.signal(signal.SIGINT,
                          self._handler(KeyboardInterrupt, signal.default_int_handler))
        try:
            yield
        finally:
            for sig, handler in before.items():
                signal.signal(sig, handler)

    def check(self) -> None:
        """Raise the signal noted while deferring (called between cycles)."""
        if self.pending is not None:
            pending, self.pending = self.pending, None
            raise pending


_SIGNALS = _Signals()


def _generate(args: argparse.Namespace) -> int:
    from cotransport.params import COMMAND_LINE
    from cotransport.worldgen.families import GenerateError, parse_range
    from cotransport.worldgen.world import generate_world

    try:
        seed = int(args.seed)
    except ValueError:
        shown = args.seed if len(args.seed) <= 40 else args.seed[:37] + "..."
        raise GenerateError(COMMAND_LINE, "--seed", f"must be a whole number, got {shown!r}") \
            from None
    ranges = {key: parse_range(key, getattr(args, key),
                               warehouse=args.family == "warehouse")
              for key in ("robots", "objects", "boxes", "walls", "size")
              if getattr(args, key) is not None}
    # Keep a single number single, so the header's command reads as the user wrote it.
    given = {k: (v[0] if v[0] == v[1] else v) for k, v in ranges.items()}
    out = Path(args.out)
    if out.is_dir():
        raise InputError(args.out, "-o", "is a directory; give a file name, e.g. w.yaml")
    world = generate_world(seed, noise=args.noise, family=args.family, **given)
    try:
        atomic_write_text(out, world.yaml_text(args.out))
    except OSError as exc:
        raise InputError(args.out, "-o", f"cannot write ({exc.strerror or exc})") from None
    print(f"{args.out}: {world.data['description']}; route {world.route.length:.2f} m")
    return 0


def _sweep(args: argparse.Namespace) -> int:
    from cotransport.study import finished_runs, load_sweep, require_study, run_sweep

    require_study()  # the study extra, before the file: one line, exit 2
    if args.workers is not None and args.workers < 1:
        raise InputError(str(args.workers), "--workers", "must be at least 1")
    if args.workers is not None and args.scheduler:
        raise InputError(COMMAND_LINE_FILE, "--workers",
                         "applies to the local cluster only, not with --scheduler")
    spec = load_sweep(args.sweep)
    try:
        df = run_sweep(spec, args.out, workers=args.workers, scheduler=args.scheduler,
                       keep_traces=args.keep_traces, compress_traces=args.compress,
                       trace_detail=args.trace_detail,
                       progress=False if args.quiet else None,
                       plots=not args.no_plots)
    except InputError:
        raise
    except Exception as exc:  # the cluster did not start, the table could not be written
        out = Path(args.out)
        _report_internal(out if out.is_dir() else None, "running the sweep", exc)
        return EXIT_ERROR
    except (KeyboardInterrupt, Terminated):
        done = len(finished_runs(args.out))
        print(f"cotransport: interrupted; {done} finished runs are kept in "
              f"{Path(args.out) / 'runs'} (the same command resumes the sweep)",
              file=sys.stderr)
        raise
    if not args.quiet:
        counts = df["status"].value_counts().to_dict() if len(df) else {}
        print(f"{len(df)} runs ({df.attrs.get('ran', 0)} run now, "
              f"{df.attrs.get('skipped', 0)} found done): "
              + ", ".join(f"{n} {s}" for s, n in sorted(counts.items())))
        print(f"results: {Path(args.out) / 'results.parquet'}, "
              f"{Path(args.out) / 'results.csv'}; per robot: "
              f"{Path(args.out) / 'robots.parquet'}, {Path(args.out) / 'robots.csv'}")
    return EXIT_ERROR if len(df) and (df["status"] == "error").all() else 0


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    handlers = {"run": _run, "validate": _validate, "render": _render, "view": _view,
                "generate": _generate, "sweep": _sweep, "scenarios": _scenarios,
                "schema": _schema}
    try:
        with _SIGNALS.installed():
            return handlers[args.command](args)
    except (InputError, TraceError) as exc:
        print(f"cotransport: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED
    except Terminated:
        return EXIT_TERMINATED
    except BrokenPipeError:
        # Python would flush stdout again at exit and print a second error: point it at
        # /dev/null (the recipe of the `signal` module's documentation).
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_BROKEN_PIPE


if __name__ == "__main__":
    sys.exit(main())
