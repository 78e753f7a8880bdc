"""The sweep file: checked whole before any cluster starts, its JSON Schema, its page
(docs/sweeps.md), and the `study` extra a sweep needs."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
import yaml

from cotransport import study
from cotransport.cli import main
from cotransport.errors import InputError
from cotransport.study import SWEEP_KEYS, sweep_from_dict
from cotransport.sweep_schema import GENERATE_OPTIONS, MODELINE, sweep_schema_text
from cotransport.worldgen.families import FAMILIES

ROOT = Path(__file__).resolve().parents[1]
SMALL = ROOT / "tests" / "data" / "small.yaml"
SWEEPS = sorted((ROOT / "sweeps").glob("*.yaml"))
PAGE = ROOT / "docs" / "sweeps.md"

#: (the file's keys besides `scenarios: [small.yaml]`, the key the line names, a word of it)
BAD = [
    ({"scenarios": [str(SMALL), {"generate": "clutter"}]}, "scenarios[1].generate",
     "did you mean cluttered?"),
    ({"scenarios": [{"generate": "maze"}]}, "scenarios[0].generate", "unknown generator family"),
    ({"seed": [1]}, "seed", "did you mean seeds?"),
    ({"sweeps": 1}, "sweeps", "unknown key"),
    ({"seeds": "1-3"}, "seeds", "must be an integer"),
    ({"seeds": {"from": 1, "cout": 3}}, "seeds", "{from: first, count: n}"),
    ({"robots": [2, 0]}, "robots[1]", "at least 1"),
    ({"seeds": [1, "2"]}, "seeds[1]", "must be an integer"),
    ({"duration": "long"}, "duration", "positive number of seconds"),
    ({"combine": "cross"}, "combine", "product or zip"),
    ({"name": ["a"]}, "name", "must be a string"),
    ({"params": {"T_odl": [45, 90]}}, "params.T_odl", "unknown parameter"),
    ({"params": {"T_old": [45, "soon"]}}, "params.search.T_old", "expected a time"),
    ({"assigner": ["paper", "gredy"]}, "assigner[1]", "unknown assigner"),
    ({"assigner": {"name": "random", "p_optinal": 0.5}}, "assigner", "p_optinal"),
]


def _with_small(extra: dict[str, Any]) -> dict[str, Any]:
    return {"scenarios": [str(SMALL)], **extra}


@pytest.mark.parametrize(("extra", "key", "words"), BAD)
def test_a_bad_sweep_file_is_one_line_naming_the_key_and_nothing_starts(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], extra: dict[str, Any], key: str,
        words: str) -> None:
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(_with_small(extra)))
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith(f"cotransport: {path}: {key}: ") and words in err, err
    assert not out.exists()  # refused before the output folder, let alone a cluster


def test_the_example_sweeps_the_docstring_and_the_page_are_valid_sweeps() -> None:
    for path in SWEEPS:
        assert study.load_sweep(path).runs, path
        assert path.read_text().startswith(MODELINE), path
    blocks = [("study.py", m) for m in re.findall(r"```yaml\n(.*?)```", study.__doc__ or "",
                                                   flags=re.S)]
    blocks += [("sweeps.md", m) for m in re.findall(r"```yaml\n(.*?)```", PAGE.read_text(),
                                                     flags=re.S)]
    assert len(blocks) == 2
    for where, text in blocks:
        spec = sweep_from_dict(yaml.safe_load(text), file=where, base=ROOT / "sweeps")
        assert any(r.scenario.startswith("generate:") for r in spec.runs), where
    # The commented-out world of sweeps/assigners.yaml, uncommented, is a sweep too.
    text = (ROOT / "sweeps" / "assigners.yaml").read_text().replace("  # - {generate:",
                                                                     "  - {generate:")
    data = yaml.safe_load(text)
    assert data["scenarios"][-1] == {"generate": "cluttered"}
    sweep_from_dict(data, file="assigners.yaml", base=ROOT / "sweeps")


def test_the_page_names_every_key_option_and_family() -> None:
    page = PAGE.read_text()
    for key in SWEEP_KEYS:
        assert f"| `{key}` |" in page, key
    for option in GENERATE_OPTIONS:
        assert f"{option}: ..." in page, option
    for family in FAMILIES.values():
        assert f"| `{family.name}` | {family.description} |" in page, family.name


def test_the_committed_schema_is_the_generated_one(capsys: pytest.CaptureFixture[str]
                                                   ) -> None:
    committed = (ROOT / "sweeps" / "sweep.schema.json").read_text(encoding="utf-8")
    assert committed == sweep_schema_text(), "stale: run python docs/gen_scenarios.py"
    assert main(["schema", "--sweep"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert list(printed["properties"]) == list(SWEEP_KEYS)
    entry = printed["properties"]["scenarios"]["anyOf"][0]["anyOf"][-1]
    assert entry["properties"]["generate"]["enum"] == list(FAMILIES)


def test_the_schema_accepts_the_examples_and_refuses_the_bad_files() -> None:
    jsonschema = pytest.importorskip("jsonschema")
    schema = json.loads((ROOT / "sweeps" / "sweep.schema.json").read_text())
    cls = jsonschema.validators.validator_for(schema)
    cls.check_schema(schema)
    validator = cls(schema)
    for path in SWEEPS:
        assert not list(validator.iter_errors(yaml.safe_load(path.read_text()))), path
    page = re.findall(r"```yaml\n(.*?)```", PAGE.read_text(), flags=re.S)[0]
    assert not list(validator.iter_errors(yaml.safe_load(page)))
    refused = [extra for extra, key, _ in BAD if not key.startswith("params.search")]
    for extra in refused:  # a parameter's value of the wrong unit: only the check knows
        assert list(validator.iter_errors(_with_small(extra))), extra


def test_a_shipped_scenario_name_and_a_generated_world_expand_as_documented() -> None:
    spec = sweep_from_dict({"scenarios": [{"file": "sim1"}, {"generate": "small"}],
                            "seeds": {"from": 3, "count": 2}, "robots": [2, 3]},
                           file="s.yaml")
    assert [(Path(r.scenario).stem, r.seed, r.robots) for r in spec.runs] == [
        (stem, seed, n) for stem in ("sim1", "generate:small") for seed in (3, 4)
        for n in (2, 3)]
    with pytest.raises(InputError, match=r"scenarios\[0\]\.generate: unknown generator"):
        sweep_from_dict({"scenarios": [{"generate": "Cluttered"}]}, file="s.yaml")


def _python(code: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=300)


def test_import_cotransport_and_a_run_import_no_study_stack() -> None:
    res = _python(
        "import sys, cotransport, cotransport.cli, cotransport.study\n"
        "from cotransport import load_scenario, Simulation\n"
        f"Simulation(load_scenario({str(SMALL)!r})).run()\n"
        "print(sorted(m for m in ('dask', 'distributed', 'pandas', 'pyarrow')"
        " if m in sys.modules))\n")
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "[]"


def test_a_sweep_without_the_study_extra_names_it_in_one_line(tmp_path: Path) -> None:
    """dask missing (sys.modules entries of None make its import fail, as when it is not
    installed): one line naming the extra, exit 2, nothing written."""
    path = tmp_path / "s.yaml"
    path.write_text(f"scenarios: [{SMALL}]\n")
    out = tmp_path / "out"
    res = _python(
        "import sys\n"
        "for m in ('dask', 'dask.distributed', 'distributed'): sys.modules[m] = None\n"
        "from cotransport.cli import main\n"
        f"sys.exit(main(['sweep', {str(path)!r}, '--out', {str(out)!r}]))\n")
    assert res.returncode == 2, res.stderr
    assert res.stderr.count("\n") == 1 and "Traceback" not in res.stderr, res.stderr
    assert 'pip install "cotransport[study]"' in res.stderr
    assert not out.exists()
    api = _python(
        "import sys\n"
        "sys.modules['dask'] = None\n"
        "import cotransport\n"
        "from cotransport.errors import InputError\n"
        "try:\n"
        f"    cotransport.sweep({str(path)!r})\n"
        "except InputError as exc:\n"
        "    print(exc)\n")
    assert api.returncode == 0 and "cotransport[study]" in api.stdout, api.stderr
