"""Parameter studies: a sweep file expanded into runs, run on Dask, gathered in one table.

    cotransport sweep sweeps/assigners.yaml --out results/ [--workers N] [--scheduler ADDR]

    import cotransport
    df = cotransport.sweep("sweeps/assigners.yaml", out="results/")   # a pandas DataFrame

The sweep file (YAML; paths are relative to it; docs/sweeps.md has every key, and
`cotransport schema --sweep` its JSON Schema, `sweeps/sweep.schema.json`):

```yaml
name: t_old                        # optional, default the file's stem
scenarios: [../scenarios/sim1.yaml, {file: sim2}, {generate: cluttered}]   # a path, a shipped name
seeds: [1, 2, 3]                   # or {from: 1, count: 10}
assigner: [paper, greedy]          # a name, {name: ..., params}, or a list of them
robots: [2, 3, 4]                  # optional: robots.count (or the first n listed robots)
params: {T_old: [45, 90, 180], sensor.position_noise: 0.1}   # a list is an axis
duration: 300                      # optional, s, replaces each scenario's
combine: product                   # or zip: the list-valued axes element by element
```

Scenarios and seeds are always crossed with the rest. `{generate: FAMILY}` asks
`cotransport.worldgen.generate_world(seed, family=FAMILY)` for one world per seed; FAMILY
is one of `cotransport.worldgen.FAMILIES` (`cotransport generate --help`: any, few, many,
cluttered, walled, noisy, mixed, small, warehouse). The entry may also give the
generator's ranges, as `cotransport generate` takes them:
`{generate: warehouse, robots: 64, objects: 16}` draws a warehouse sized for 64 robots
(the sweep's own `robots:` axis only keeps the first n robots of a world drawn for more).

The whole file is checked before any cluster starts (`sweep_from_dict`): its structure
and types (`cotransport.sweep_schema`), then the parameter names and values, the
assigners and their parameters, the scenario files, the families and their ranges, and
each distinct combination built once; any problem is one `SweepError` line naming the
file and the key (`cotransport sweep` exits 2).

Execution: one task per run on a Dask distributed cluster, by default one of
single-threaded worker processes, one per core (`cotransport.study_cluster`: fresh
interpreters that never import the caller's `__main__`, so a script needs no
`if __name__ == "__main__":` guard; the runs are CPU-bound Python: threads would share
the GIL), or the scheduler at `scheduler=` (a cluster of machines whose
workers have the same cotransport installed and see the scenario files at the same
paths, e.g. a shared file system; rows come back to this process, which writes them).
Each finished run is written at once to `DIR/runs/<run id>.json` (atomically), so a
sweep stopped at any point resumes where it was: a run whose file exists is not run
again. The run id hashes everything the run is made of (the scenario file's text too),
so editing a scenario or the grid re-runs only what changed. A run that raises (or whose
worker dies) is a row with status `error` and the error in `reason` and `error`; the
sweep goes on. Traces are kept in `DIR/traces/<run id>.jsonl` only with `keep_traces`
(`<run id>.jsonl.gz` with `compress_traces` too); a run without keeps no records.

The results, one row per run (inputs first, then the team-level metrics of
`cotransport.metrics`), go to `DIR/results.parquet` and `DIR/results.csv`; each robot's
metrics go beside them in long form, one row per run and robot (`run_id`, `robot`,
distance, reassignments, contacts, shares of cycles per task and idle), to
`DIR/robots.parquet` and `DIR/robots.csv` (`robots_table`; `sweep(..., per_robot=True)`
returns both). `DIR/sweep.png` draws the results (`viz.sweep`). dask and pandas (the
`study` extra, `pip install "cotransport[study]"`) are imported only here, when a sweep
runs, never by `import cotransport` nor by a run.

    runs, robots = cotransport.sweep("sweeps/robots.yaml", per_robot=True)
    robots.merge(runs[["run_id", "assigner", "robots"]], on="run_id") \
        .groupby(["assigner", "robots"])["distance_m"].mean()
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import logging
import math
import os
import shutil
import sys
import tempfile
import time
import traceback
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, NamedTuple, overload

from cotransport.errors import InputError
from cotransport.sweep_schema import GENERATE_OPTIONS, check_structure
from cotransport.trace import atomic_write_bytes, atomic_write_text, temp_path_for
from cotransport.trace_light import check_detail

if TYPE_CHECKING:
    import pandas as pd

    from cotransport.spec import Scenario

SWEEP_KEYS = ("name", "description", "scenarios", "seeds", "assigner", "robots", "params",
              "duration", "combine")
#: What the results table's first columns are, in order (then the parameters, the outputs).
INPUT_COLUMNS = ("sweep", "run_id", "scenario", "source", "seed", "assigner",
                 "assigner_params", "robots", "duration")
OUTPUT_COLUMNS = ("status", "reason", "error", "time_s", "wall_s", "cpu_s", "stochastic")


class SweepError(InputError):
    """A sweep file is unreadable or malformed."""


#: How to install what a sweep needs beyond a run (dask, distributed, pandas, pyarrow).
STUDY_INSTALL = 'pip install "cotransport[study]"'


def require_study() -> None:
    """Raise one InputError line naming the `study` extra when dask, distributed or
    pandas cannot be imported (a plain `pip install cotransport` runs simulations only)."""
    try:
        import dask.distributed  # noqa: F401
        import pandas  # noqa: F401
    except ImportError as exc:
        missing = exc.name or str(exc)
        raise InputError("sweep", None, "needs the study extra (dask, distributed, pandas, "
                         f"pyarrow); {missing} is not installed: {STUDY_INSTALL}") from None


# --- the sweep file -------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Run:
    """One run of a sweep: everything it is made of, and its id."""

    run_id: str
    scenario: str  # a file path, or "generate:<family>"
    seed: int
    assigner: Any  # a name or {name: ..., params}
    robots: int | None
    params: dict[str, Any]  # canonical parameter keys
    duration: float | None
    sweep: str = ""

    def inputs(self) -> dict[str, Any]:
        """The run's input columns (the parameters as `param.<key>`)."""
        name, aparams = _assigner_parts(self.assigner)
        row: dict[str, Any] = {
            "sweep": self.sweep, "run_id": self.run_id,
            "scenario": Path(self.scenario).stem if not self.scenario.startswith("generate:")
            else self.scenario,
            "source": self.scenario, "seed": self.seed, "assigner": name,
            "assigner_params": json.dumps(aparams, sort_keys=True) if aparams else "",
            "robots": self.robots, "duration": self.duration,
        }
        row.update({f"param.{k}": v for k, v in sorted(self.params.items())})
        return row


@dataclasses.dataclass(frozen=True)
class SweepSpec:
    name: str
    runs: tuple[Run, ...]
    file: str
    text: str  # the sweep as YAML, copied to DIR/sweep.yaml


def _assigner_parts(value: Any) -> tuple[str, dict[str, Any]]:
    if isinstance(value, Mapping):
        params = dict(value)
        return str(params.pop("name", "")), params
    return str(value), {}


def _fail(file: str, key: str | None, message: str) -> Any:
    raise SweepError(file, key, message)


def _as_list(value: Any) -> list[Any]:
    return list(value) if isinstance(value, list | tuple) else [value]


def _seeds(raw: Any, file: str) -> list[int]:
    if raw is None:
        return [0]
    if isinstance(raw, Mapping):
        extra = set(raw) - {"from", "count"}
        if extra or "count" not in raw:
            _fail(file, "seeds", "must be a list of integers or {from: first, count: n}")
        first, count = raw.get("from", 0), raw["count"]
        if not all(isinstance(v, int) and not isinstance(v, bool) for v in (first, count)) \
                or count < 1 or first < 0:
            _fail(file, "seeds", f"from and count must be integers >= 0 and >= 1, got {raw!r}")
        return list(range(first, first + count))
    seeds = _as_list(raw)
    for i, s in enumerate(seeds):
        if not isinstance(s, int) or isinstance(s, bool) or s < 0:
            _fail(file, f"seeds[{i}]", f"must be an integer >= 0, got {s!r}")
    if len(set(seeds)) != len(seeds):
        _fail(file, "seeds", "lists a seed twice")
    return seeds


def _scenarios(raw: Any, file: str, base: Path) -> list[str]:
    if raw is None:
        _fail(file, "scenarios", "required: scenario files (or {generate: family}) to run")
    out = []
    for i, item in enumerate(_as_list(raw)):
        key = f"scenarios[{i}]"
        if isinstance(item, Mapping) and set(item) == {"file"}:
            item = item["file"]
        if isinstance(item, str):
            path = (base / item).resolve() if not Path(item).is_absolute() else Path(item)
            if not path.is_file():  # a shipped scenario's name (cotransport.shipped)
                from cotransport import shipped

                path = shipped.path(item) or path
            if not path.is_file():
                _fail(file, key, f"no such scenario file {item!r} (relative to the sweep "
                      "file), nor a shipped scenario of that name")
            out.append(str(path))
        elif isinstance(item, Mapping) and "generate" in item \
                and isinstance(item["generate"], str):
            out.append(_generate_entry(item, file, key))
        else:
            _fail(file, key, f"must be a file name, {{file: ...}} or {{generate: family}}, "
                             f"got {item!r}")
    if not out:
        _fail(file, "scenarios", "lists no scenario")
    return out




def _generate_entry(item: Mapping[str, Any], file: str, key: str) -> str:
    """`{generate: warehouse, robots: 16, objects: 4}` -> "generate:warehouse(objects=4;
    robots=16)": the options are part of the run's id and its scenario column. Each range
    is checked as `cotransport generate` checks it (`worldgen.check_range`, the family's
    limits), so a bad one stops the sweep before it starts."""
    from cotransport.params import suggest
    from cotransport.worldgen import GenerateError, check_range
    from cotransport.worldgen.families import FAMILIES, LIMITS, WAREHOUSE_LIMITS

    family = item["generate"]
    if family not in FAMILIES:
        hint = suggest(family, FAMILIES)
        _fail(file, f"{key}.generate", f"unknown generator family {family!r}; "
              + (f"did you mean {hint[0]}? " if hint else "")
              + f"the families: {', '.join(FAMILIES)}")
    limits = WAREHOUSE_LIMITS if family == "warehouse" else LIMITS
    extra = sorted(set(item) - {"generate", *GENERATE_OPTIONS})
    if extra:
        _fail(file, f"{key}.{extra[0]}", "unknown generator option; expected "
                                         f"{', '.join(GENERATE_OPTIONS)}")
    opts = []
    for name in sorted(set(item) - {"generate"}):
        v = item[name]
        if name == "noise":
            if not isinstance(v, bool):
                _fail(file, f"{key}.{name}", f"must be true or false, got {v!r}")
        elif name not in limits:
            _fail(file, f"{key}.{name}", f"does not apply to the {family} family")
        else:
            try:
                check_range(name, v, (0, 0), file=file, limits=limits)
            except GenerateError as exc:
                _fail(file, f"{key}.{name}", exc.message)
        opts.append(f"{name}={json.dumps(v, separators=(',', ':'))}")
    return f"generate:{family}({';'.join(opts)})" if opts else f"generate:{family}"


def _generate_parts(scenario: str) -> tuple[str, dict[str, Any]]:
    """"generate:warehouse(objects=4;robots=16)" -> ("warehouse", {objects: 4, robots: 16})."""
    body = scenario.split(":", 1)[1]
    if not body.endswith(")") or "(" not in body:
        return body, {}
    family, _, opts = body[:-1].partition("(")
    out: dict[str, Any] = {}
    for part in opts.split(";"):
        name, _, value = part.partition("=")
        v = json.loads(value)
        out[name] = tuple(v) if isinstance(v, list) else v
    return family, out


def sweep_from_dict(data: Any, *, file: str = "<sweep>", base: str | Path = ".") -> SweepSpec:
    """Validate a parsed sweep mapping and expand it into runs (see the module docstring)."""
    from cotransport.params import canonical_key, check_overrides, defaults
    from cotransport.planner.assigners import check_assigner_params

    check_structure(data, file)  # every key known, every value of its type
    base = Path(base)
    name = str(data.get("name") or Path(file).stem)
    scenarios = _scenarios(data.get("scenarios"), file, base)
    seeds = _seeds(data.get("seeds"), file)
    combine = data.get("combine", "product")
    if combine not in ("product", "zip"):
        _fail(file, "combine", f"must be product or zip, got {combine!r}")

    axes: list[tuple[str, list[Any]]] = []  # (column, values); scalars are 1-long axes
    assigners = _as_list(data.get("assigner", "paper"))
    for i, a in enumerate(assigners):
        aname, aparams = _assigner_parts(a)
        problem = check_assigner_params(aname, aparams) if aname else "needs a name"
        if problem:
            _fail(file, f"assigner[{i}]" if isinstance(data.get("assigner"), list)
                  else "assigner", problem)
    axes.append(("assigner", assigners))
    robots = data.get("robots")
    if robots is not None:
        values = _as_list(robots)
        for v in values:
            if not isinstance(v, int) or isinstance(v, bool) or v < 1:
                _fail(file, "robots", f"must be integers >= 1, got {v!r}")
        axes.append(("robots", values))
    duration = data.get("duration")
    if duration is not None:
        values = _as_list(duration)
        for v in values:
            if isinstance(v, bool) or not isinstance(v, int | float) or not v > 0:
                _fail(file, "duration", f"must be positive numbers of seconds, got {v!r}")
        axes.append(("duration", [float(v) for v in values]))
    params = data.get("params") or {}
    if not isinstance(params, Mapping):
        _fail(file, "params", f"must be a mapping of parameters to values, got {params!r}")
    for key, value in params.items():
        canon = canonical_key(str(key), file=file, key=f"params.{key}")
        # A parameter whose value is a list (object.size) takes a list of lists as an axis.
        vector = isinstance(defaults()[canon], list)
        is_axis = isinstance(value, list) and (
            not vector or (bool(value) and all(isinstance(v, list) for v in value)))
        checked = []
        for v in value if is_axis else [value]:
            (_, cv), = check_overrides({canon: v}, file=file, key_prefix="params").items()
            checked.append(cv)
        if not checked:
            _fail(file, f"params.{key}", "an empty list of values")
        axes.append((f"param.{canon}", checked))

    lists = [(k, v) for k, v in axes if len(v) > 1]
    if combine == "zip" and lists:
        n = len(lists[0][1])
        bad = [k for k, v in lists if len(v) != n]
        if bad:
            _fail(file, "combine", f"zip needs axes of one length; {lists[0][0]} has {n}, "
                                   f"{bad[0]} has {len(dict(lists)[bad[0]])}")
        fixed = {k: v[0] for k, v in axes if len(v) == 1}
        combos = [{**fixed, **{k: v[m] for k, v in lists}} for m in range(n)]
    else:
        keys = [k for k, _ in axes]
        combos = [dict(zip(keys, c, strict=True))
                  for c in itertools.product(*(v for _, v in axes))]

    runs = []
    texts = {s: Path(s).read_text(encoding="utf-8", errors="replace") for s in scenarios
             if not s.startswith("generate:")}
    for scenario, seed, combo in itertools.product(scenarios, seeds, combos):
        p = {k[len("param."):]: v for k, v in combo.items() if k.startswith("param.")}
        ident = json.dumps({"scenario": scenario, "text": texts.get(scenario, ""), "seed": seed,
                            "assigner": combo["assigner"], "robots": combo.get("robots"),
                            "params": p, "duration": combo.get("duration")},
                           sort_keys=True, default=str)
        run_id = hashlib.sha1(ident.encode()).hexdigest()[:16]
        runs.append(Run(run_id, scenario, seed, combo["assigner"], combo.get("robots"), p,
                        combo.get("duration"), name))
    import yaml

    return SweepSpec(name, tuple(runs), file, yaml.safe_dump(dict(data), sort_keys=False))


def load_sweep(path: str | Path) -> SweepSpec:
    """Read and validate a sweep file (one-line `SweepError` on any problem)."""
    import yaml

    p = Path(path)
    file = str(path)
    if not p.is_file():
        _fail(file, None, "no such file")
    try:
        data = yaml.safe_load(p.read_text(encoding="utf-8"))
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        _fail(file, None, f"invalid YAML: {exc}")
    return sweep_from_dict(data, file=file, base=p.parent)


# --- one run (in a worker) ------------------------------------------------------------


def _patched(data: Mapping[str, Any], run: Run, file: str) -> dict[str, Any]:
    out = dict(data)
    if run.robots is not None:
        robots = out.get("robots")
        if isinstance(robots, list):
            if run.robots > len(robots):
                _fail(file, "robots", f"the sweep asks {run.robots} robots; the scenario "
                                      f"lists {len(robots)}")
            out["robots"] = robots[:run.robots]
        else:
            out["robots"] = {"count": run.robots}
    if run.duration is not None:
        out["duration"] = run.duration
    return out


def build_scenario(run: Run) -> Scenario:
    """The validated scenario of a run (InputError on a bad combination)."""
    from cotransport.scenario import scenario_from_dict
    from cotransport.scenario_yaml import _read

    if run.scenario.startswith("generate:"):
        return _generated(run)
    data = _read(run.scenario, run.scenario)
    if not isinstance(data, Mapping):
        scenario_from_dict(data, file=run.scenario)  # raises its one-line error
    return scenario_from_dict(_patched(data, run, run.scenario), file=run.scenario,
                              seed=run.seed, overrides=run.params or None,
                              assigner=run.assigner)


def generator() -> Any | None:
    """The world generator (`cotransport.worldgen`), giving a world's scenario mapping so
    that the sweep's own axes (robots, params, duration) patch it like a file's."""
    try:
        from cotransport.worldgen import generate_world
    except ImportError:
        return None
    return lambda seed, family, **options: generate_world(seed, family=family,
                                                          **options).data


def _generated(run: Run) -> Scenario:
    from cotransport.params import check_overrides
    from cotransport.scenario import scenario_from_dict
    from cotransport.scenario_schema import _assigner
    from cotransport.spec import Scenario

    family, options = _generate_parts(run.scenario)
    gen = generator()
    if gen is None:
        raise InputError(run.scenario, None, "cotransport.generate is not available")
    made = gen(run.seed, family=family, **options)
    if isinstance(made, Mapping):
        return scenario_from_dict(_patched(made, run, run.scenario), file=run.scenario,
                                  seed=run.seed, overrides=run.params or None,
                                  assigner=run.assigner)
    if not isinstance(made, Scenario):
        raise TypeError(f"generate({run.seed}, family={family!r}) gave {type(made).__name__}")
    params = dict(made.params)
    params.update(check_overrides(run.params, file=run.scenario, key_prefix="params"))
    name, aparams = _assigner(run.assigner, run.scenario, "assigner")
    robots = made.robots
    if run.robots is not None:
        if run.robots > len(robots):
            raise InputError(run.scenario, "robots", f"{run.robots} robots asked; the "
                             f"generated world has {len(robots)}")
        robots = robots[:run.robots]
    # The objects' sizes and holes not their own follow the changed parameters.
    return dataclasses.replace(made, params=params, seed=run.seed, assigner=name,
                               objects=tuple(o.resolved(params) for o in made.objects),
                               assigner_params=aparams, robots=robots,
                               duration=run.duration or made.duration)


def run_one(run: Run, traces: str | None = None, compress: bool = False,
            detail: str = "full") -> dict[str, Any]:
    """Run one sweep run to its end and return its row; never raises (an error is a row).
    With `traces` (a folder) its trace is written there, gzip-compressed with `compress`,
    light with `detail="light"` (`cotransport.trace_light`)."""
    t0, c0 = time.perf_counter(), time.process_time()
    row = run.inputs()
    try:
        from cotransport.randomness import random_sources
        from cotransport.simulation import Simulation

        scenario = build_scenario(run)
        row["robots"] = len(scenario.robots)
        row["duration"] = scenario.duration
        row["stochastic"] = bool(random_sources(scenario))
        suffix = ".jsonl.gz" if compress else ".jsonl"
        path = Path(traces) / f"{run.run_id}{suffix}" if traces else None
        # Written under a hidden temporary name, renamed when the run has ended: a run
        # stopped midway (Ctrl-C, a worker killed) leaves no half-written trace.
        partial = temp_path_for(path) if path is not None else None
        try:
            result = Simulation(scenario, trace_path=partial, trace_detail=detail).run()
        except Exception:
            _keep_trace(partial, path)  # an error ends the trace too (its end line)
            raise
        _keep_trace(partial, path)
        s = result.summary
        row.update(status=s["status"], reason=s["reason"], error="", time_s=s["time_s"])
        row.update({k: math.nan if v is None else v for k, v in s["metrics"].items()})
        row[PER_ROBOT] = s["per_robot"]  # robots.parquet's rows (`robots_table`)
    except Exception as exc:
        row.update(status="error", reason=f"{type(exc).__name__}: {exc}",
                   error=traceback.format_exc()[-4000:])
    row["wall_s"] = round(time.perf_counter() - t0, 4)
    row["cpu_s"] = round(time.process_time() - c0, 4)  # wall_s >> cpu_s: a shared machine
    return row


def _keep_trace(partial: Path | None, path: Path | None) -> None:
    if partial is not None and path is not None and partial.exists():
        os.replace(partial, path)


# --- the sweep ------------------------------------------------------------------------


def _rows_dir(out: Path) -> Path:
    return out / "runs"


def _row_files(d: Path) -> list[Path]:
    """The finished rows: a hidden name is a write under way or cut off (`temp_path_for`)."""
    return sorted(p for p in d.glob("*.json") if not p.name.startswith("."))


def finished_runs(out: str | Path) -> set[str]:
    """The run ids whose rows `out/runs/` holds (a resumed sweep skips them)."""
    d = _rows_dir(Path(out))
    return {p.stem for p in _row_files(d)} if d.is_dir() else set()


def _save_row(out: Path, row: Mapping[str, Any]) -> None:
    atomic_write_text(_rows_dir(out) / f"{row['run_id']}.json",
                      json.dumps(row, default=str, allow_nan=True) + "\n")


def _error_row(run: Run, exc: BaseException) -> dict[str, Any]:
    row = run.inputs()
    row.update(status="error", reason=f"{type(exc).__name__}: {exc}",
               error="".join(traceback.format_exception(exc))[-4000:], wall_s=math.nan)
    return row


def _check_inputs(spec: SweepSpec) -> list[Run]:
    """Validate each distinct combination in this process (bad input stops the sweep before
    it starts, with one line), warn about seeds that change nothing, drop generate entries
    when there is no generator."""
    from cotransport.randomness import warn_if_deterministic

    if any(r.scenario.startswith("generate:") for r in spec.runs) and generator() is None:
        print("cotransport: warning: the sweep's {generate: ...} scenarios are skipped: "
              "cotransport.generate is not available", file=sys.stderr)
    runs = [r for r in spec.runs
            if not r.scenario.startswith("generate:") or generator() is not None]
    seeds: dict[tuple[Any, ...], set[int]] = {}
    first: dict[tuple[Any, ...], Run] = {}
    for r in runs:
        key = (r.scenario, json.dumps(r.assigner, sort_keys=True, default=str), r.robots,
               json.dumps(r.params, sort_keys=True, default=str), r.duration)
        seeds.setdefault(key, set()).add(r.seed)
        first.setdefault(key, r)
    for key, r in first.items():
        if r.scenario.startswith("generate:"):
            continue  # a generated world changes with its seed
        scenario = build_scenario(r)
        warn_if_deterministic(scenario, seeds[key])
    return runs


def _client(workers: int | None, scheduler: str | None) -> tuple[Any, Any]:
    """A client of the scheduler at `scheduler`, or of a new local cluster of `workers`
    single-threaded worker processes (default one per core) that never import the
    caller's `__main__` (`cotransport.study_cluster`): the sweep runs from a plain
    script or a notebook without an `if __name__ == "__main__":` guard."""
    from dask.distributed import Client

    if scheduler:
        return Client(scheduler), None
    n = workers or os.cpu_count() or 1
    if sys.platform == "win32":  # no process groups: multiprocessing's spawn (the guard)
        from dask.distributed import LocalCluster

        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=logging.ERROR)
        return Client(cluster), cluster
    from cotransport.study_cluster import start_cluster

    return start_cluster(n)


def run_sweep(spec: SweepSpec, out: str | Path, *, workers: int | None = None,
              scheduler: str | None = None, client: Any = None, keep_traces: bool = False,
              compress_traces: bool = False, progress: bool | None = None,
              plots: bool = True, trace_detail: str = "full") -> pd.DataFrame:
    """Run every run of `spec` not yet in `out`, then write and return the results table.

    `workers`: processes of the local cluster (default one per core); `scheduler`: the
    address of a running Dask scheduler instead; `client`: a `dask.distributed.Client`
    already made (its cluster is used as it is). `progress`: a progress bar on stderr
    (default: when stderr is a terminal). The DataFrame's `attrs` say how many runs ran
    now (`ran`) and were found done (`skipped`). `keep_traces` writes each run's trace
    to `out/traces/`, gzip-compressed with `compress_traces`, light with
    `trace_detail="light"` (`cotransport.trace_light`).
    """
    require_study()
    out = Path(out)
    check_detail(trace_detail)
    if out.exists() and not out.is_dir():
        raise InputError(str(out), "--out", "exists and is not a directory")
    runs = _check_inputs(spec)
    _rows_dir(out).mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "sweep.yaml", spec.text)
    traces = None
    if keep_traces:
        traces = str((out / "traces").resolve())
        Path(traces).mkdir(exist_ok=True)
    done = finished_runs(out)
    todo = [r for r in runs if r.run_id not in done]
    if todo:
        _execute(todo, out, workers, scheduler, client, traces, progress, compress_traces,
                 trace_detail)
    df = results_table(out, runs)
    df.attrs.update(ran=len(todo), skipped=len(runs) - len(todo))
    _write_table(df, out)
    if plots and len(df):
        try:
            from cotransport import viz

            viz.save_figure(viz.sweep(df), out / "sweep.png")
        except Exception as exc:  # a figure never costs the table
            print(f"cotransport: warning: sweep.png not drawn: {exc}", file=sys.stderr)
    return df


def _warm() -> None:
    import cotransport.simulation
    import cotransport.world.fleet  # noqa: F401  (pymunk, shapely)


def _plugins() -> tuple[list[type[Any]], list[type[Any]]]:
    """The assigners and tasks registered in this process beyond the built-in ones: a
    plugin an entry point registers, or one the calling script defines at its top level
    (the workers do not import the script, so they learn of it only from here)."""
    from cotransport.planner.assigners import ASSIGNERS
    from cotransport.planner.assigners import BUILTIN as BUILTIN_ASSIGNERS
    from cotransport.planner.tasks import BUILTIN as BUILTIN_TASKS
    from cotransport.planner.tasks.base import TASKS

    def extra(registry: Any, builtin: Sequence[str]) -> list[type[Any]]:
        return [cls for name, cls in registry.load().items() if name not in builtin]

    return extra(ASSIGNERS, BUILTIN_ASSIGNERS), extra(TASKS, BUILTIN_TASKS)


def _register_plugins(assigners: Sequence[type[Any]], tasks: Sequence[type[Any]]) -> None:
    """In a worker: register the caller's plugins (a class of the calling script comes
    by value, cloudpickled; one of a module by reference, imported here)."""
    from cotransport.planner.assigners import ASSIGNERS
    from cotransport.planner.tasks.base import TASKS

    for cls in assigners:
        if ASSIGNERS.load().get(cls.name) is None:
            ASSIGNERS.register(cls)
    for cls in tasks:
        if TASKS.load().get(cls.name) is None:
            TASKS.register(cls)


def _execute(todo: Sequence[Run], out: Path, workers: int | None, scheduler: str | None,
             client: Any, traces: str | None, progress: bool | None,
             compress: bool = False, detail: str = "full") -> None:
    from dask.distributed import as_completed
    from tqdm import tqdm

    own = client is None
    cluster = None
    bar = tqdm(total=len(todo), unit="run", desc="sweep", file=sys.stderr,
               disable=(not sys.stderr.isatty()) if progress is None else not progress)
    futures: dict[Any, Run] = {}
    levels: dict[str, int] = {}  # the loggers _quiet_dask silenced, to restore
    try:
        if own:
            client, cluster = _client(workers, scheduler)
        client.run(_warm)  # imports once per worker, before the clock of any run starts
        assigners, tasks = _plugins()
        if assigners or tasks:
            from cotransport.study_cluster import Plugins

            try:
                client.register_plugin(Plugins(assigners, tasks))
            except Exception as exc:  # a class the workers cannot import: its runs fail
                names = ", ".join(c.name for c in [*assigners, *tasks])
                print(f"cotransport: warning: the plugins {names} did not reach the "
                      f"workers ({type(exc).__name__}: {' '.join(str(exc).split())}); "
                      "runs that use them will fail", file=sys.stderr)
        futures = {client.submit(run_one, r, traces, compress, detail,
                                 key=f"run-{r.run_id}", pure=False): r for r in todo}
        for fut in as_completed(futures):
            run = futures[fut]
            try:
                row = fut.result()
            except Exception as exc:  # the worker died (KilledWorker) or could not unpickle
                row = _error_row(run, exc)
            _save_row(out, row)
            bar.update(1)
            if row["status"] == "error":
                bar.write(f"cotransport: run {run.run_id} ({Path(run.scenario).stem}, seed "
                          f"{run.seed}) failed: {row['reason']}", file=sys.stderr)
    except BaseException as exc:
        stopped = True
        if not isinstance(exc, Exception):  # Ctrl-C, SIGTERM: stop quietly
            levels = _quiet_dask()
            if not own and futures:
                client.cancel(list(futures))  # a shared cluster stops our runs
        raise
    else:
        stopped = False
    finally:
        bar.close()
        if own:
            if client is not None:
                client.close()
            if cluster is not None:
                cluster.close()
        if traces is not None and (own or stopped):  # no worker of ours writes any more
            _remove_partial(Path(traces))
        for name, level in levels.items():
            logging.getLogger(name).setLevel(level)


def _quiet_dask() -> dict[str, int]:
    """Closing a cluster mid-run makes distributed log the connections it loses (at
    ERROR level, from its own threads): after Ctrl-C they are noise, not news. Returns
    the levels it replaced."""
    levels = {}
    for name in ("distributed", "tornado", "asyncio"):
        logger = logging.getLogger(name)
        levels[name] = logger.level
        logger.setLevel(logging.CRITICAL + 1)
    return levels


def _remove_partial(traces: Path) -> None:
    """Traces of runs that did not end (workers stopped mid-run) leave no file."""
    for p in traces.glob(".*.tmp*"):
        p.unlink(missing_ok=True)


#: The robots table's first columns (then `cotransport.metrics`'s robot keys).
ROBOT_COLUMNS = ("run_id", "robot")
#: A run row's key holding its robots' rows (`run_one`): written to robots.parquet, not
#: to the results table.
PER_ROBOT = "per_robot"


def _run_rows(out: str | Path, runs: Iterable[Run | str] | None) -> list[dict[str, Any]]:
    d = _rows_dir(Path(out))
    if runs is None:
        files = _row_files(d)
    else:
        ids = [r.run_id if isinstance(r, Run) else str(r) for r in runs]
        files = [d / f"{i}.json" for i in ids if (d / f"{i}.json").exists()]
    return [json.loads(f.read_text(encoding="utf-8")) for f in files]


def results_table(out: str | Path, runs: Iterable[Run | str] | None = None) -> pd.DataFrame:
    """The rows in `out/runs/` as a DataFrame, one row per run (its inputs, then its
    team-level metrics), in the sweep's order when `runs` (or their ids) are given. Each
    robot's metrics are `robots_table`'s."""
    import pandas as pd

    rows = [{k: v for k, v in row.items() if k != PER_ROBOT}
            for row in _run_rows(out, runs)]
    df = pd.DataFrame(rows)
    first = [c for c in INPUT_COLUMNS if c in df.columns]
    params = sorted(c for c in df.columns if c.startswith("param."))
    outs = [c for c in OUTPUT_COLUMNS if c in df.columns]
    rest = [c for c in df.columns if c not in {*first, *params, *outs}]
    return df[first + params + outs + rest]


def robots_table(out: str | Path, runs: Iterable[Run | str] | None = None) -> pd.DataFrame:
    """Each robot's metrics, long form: one row per run and robot (`run_id`, `robot`, then
    `cotransport.metrics`'s robot keys: `distance_m`, `reassignments`, `contacts`,
    `wall_contacts`, `cycles_unheard`, `share_<task>`, `share_idle`), in the order of
    `results_table`. A run that failed has no rows. Join it to the results table on
    `run_id` (`robots.merge(results, on="run_id")`)."""
    import pandas as pd

    rows = [{"run_id": row["run_id"], **rob} for row in _run_rows(out, runs)
            for rob in row.get(PER_ROBOT) or []]
    df = pd.DataFrame(rows, columns=None if rows else list(ROBOT_COLUMNS))
    shares = sorted(c for c in df.columns if c.startswith("share_") and c != "share_idle")
    rest = [c for c in df.columns if c not in {*ROBOT_COLUMNS, *shares, "share_idle"}]
    idle = ["share_idle"] if "share_idle" in df.columns else []
    return df[[*ROBOT_COLUMNS, *rest, *shares, *idle]]


def _write_parquet(df: pd.DataFrame, path: Path) -> None:
    import io

    buf = io.BytesIO()
    # Columns mixing types (a parameter that is a list) go to parquet as text.
    safe = df.copy()
    for c in safe.columns:
        if safe[c].map(lambda v: isinstance(v, list | dict)).any():
            safe[c] = safe[c].map(lambda v: json.dumps(v) if isinstance(v, list | dict)
                                  else v)
    safe.to_parquet(buf, index=False)
    atomic_write_bytes(path, buf.getvalue())


def _write_table(df: pd.DataFrame, out: Path) -> None:
    """results.csv / .parquet (one row per run) and robots.csv / .parquet (one row per
    run and robot), atomically."""
    robots = robots_table(out, list(df["run_id"]) if "run_id" in df.columns else [])
    atomic_write_text(out / "results.csv", df.to_csv(index=False))
    atomic_write_text(out / "robots.csv", robots.to_csv(index=False))
    try:
        _write_parquet(df, out / "results.parquet")
        _write_parquet(robots, out / "robots.parquet")
    except ImportError as exc:
        print(f"cotransport: warning: results.parquet and robots.parquet not written "
              f"({exc}); results.csv and robots.csv are", file=sys.stderr)


class SweepTables(NamedTuple):
    """`sweep(..., per_robot=True)`: the results table (one row per run) and the robots
    table (one row per run and robot, `robots_table`)."""

    runs: pd.DataFrame
    robots: pd.DataFrame


@overload
def sweep(spec: str | Path | Mapping[str, Any] | SweepSpec, out: str | Path | None = None,
          *, workers: int | None = None, scheduler: str | None = None, client: Any = None,
          keep_traces: bool = False, progress: bool | None = False, plots: bool = False,
          per_robot: Literal[False] = False) -> pd.DataFrame: ...


@overload
def sweep(spec: str | Path | Mapping[str, Any] | SweepSpec, out: str | Path | None = None,
          *, workers: int | None = None, scheduler: str | None = None, client: Any = None,
          keep_traces: bool = False, progress: bool | None = False, plots: bool = False,
          per_robot: Literal[True]) -> SweepTables: ...


def sweep(spec: str | Path | Mapping[str, Any] | SweepSpec, out: str | Path | None = None,
          *, workers: int | None = None, scheduler: str | None = None, client: Any = None,
          keep_traces: bool = False, progress: bool | None = False, plots: bool = False,
          per_robot: bool = False) -> pd.DataFrame | SweepTables:
    """Run a sweep and return its results as a pandas DataFrame (like Mesa's `batch_run`):
    one row per run, its inputs and team-level metrics (`cotransport.metrics`).

    `spec` is a sweep file, a mapping as such a file holds (paths relative to the working
    directory) or a `SweepSpec`. With `out` the sweep is resumable and its tables written
    there; without, it runs in a temporary directory that is removed afterwards.
    `per_robot=True` returns `SweepTables(runs, robots)`: the same table and each robot's
    metrics in long form (`robots_table`: one row per run and robot).
    """
    if isinstance(spec, SweepSpec):
        parsed = spec
    elif isinstance(spec, Mapping):
        parsed = sweep_from_dict(spec)
    else:
        parsed = load_sweep(spec)
    if out is not None:
        df = run_sweep(parsed, out, workers=workers, scheduler=scheduler, client=client,
                       keep_traces=keep_traces, progress=progress, plots=plots)
        return SweepTables(df, robots_table(out, list(df["run_id"]))) if per_robot else df
    tmp = Path(tempfile.mkdtemp(prefix="cotransport-sweep-"))
    try:
        df = run_sweep(parsed, tmp, workers=workers, scheduler=scheduler, client=client,
                       keep_traces=False, progress=progress, plots=False)
        return SweepTables(df, robots_table(tmp, list(df["run_id"]))) if per_robot else df
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
