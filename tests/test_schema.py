"""The scenario format: the JSON Schema, docs/scenarios.md, the shipped scenarios."""

from __future__ import annotations

import json
import runpy
from pathlib import Path

import pytest
import yaml

import cotransport
from cotransport import shipped
from cotransport.advice import search_refresh_s, warnings
from cotransport.cli import main
from cotransport.errors import InputError
from cotransport.scenario import load_scenario, scenario_from_dict
from cotransport.schema import EXAMPLE, MODELINE, builtin_schema, schema_text

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = sorted((ROOT / "scenarios").glob("*.yaml"))


def test_generated_files_are_fresh() -> None:
    """docs/scenarios.md and scenarios/scenario.schema.json are what the models say
    (`python docs/gen_scenarios.py` rewrites them)."""
    gen = runpy.run_path(str(ROOT / "docs" / "gen_scenarios.py"))
    for path, text in gen["outputs"]().items():
        assert path.read_text(encoding="utf-8") == text, \
            f"{path.name} is stale: run python docs/gen_scenarios.py"


def test_the_schema_command_prints_the_schema(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["schema"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["properties"]["robots"] and printed["$defs"]["Box"]
    assert json.loads(schema_text(builtin_schema()))["properties"].keys() == \
        printed["properties"].keys()


def test_the_page_names_every_key_and_parameter() -> None:
    page = (ROOT / "docs" / "scenarios.md").read_text()
    for key in ("`world.size`", "`obstacles[wall].polygon`", "`faults[silent].from`",
                "`robots[].pose`", "`assigner.p_optional`"):
        assert key in page
    from cotransport.params import param_table

    for key, entry in param_table().items():
        row = next(line for line in page.splitlines() if line.startswith(f"| `{key}` |"))
        assert f"`{json.dumps(entry['value'])}`" in row  # the default, from paper.yaml


jsonschema = pytest.importorskip("jsonschema")  # nbformat's dependency: in `.[test]`


def _validator() -> object:
    schema = json.loads((ROOT / "scenarios" / "scenario.schema.json").read_text())
    cls = jsonschema.validators.validator_for(schema)
    cls.check_schema(schema)
    return cls(schema)


def test_every_shipped_and_generated_scenario_fits_the_schema() -> None:
    v = _validator()
    files = [*SCENARIOS, ROOT / "tests" / "data" / "small.yaml"]
    for path in files:
        errors = [e.message for e in v.iter_errors(yaml.safe_load(path.read_text()))]
        assert not errors, (path.name, errors)
    from cotransport.worldgen.world import generate_world

    for seed in (1, 2):
        data = generate_world(seed).data
        assert not [e.message for e in v.iter_errors(data)], seed


def test_the_schema_refuses_what_validate_refuses() -> None:
    v = _validator()
    good = yaml.safe_load(EXAMPLE)
    assert not list(v.iter_errors(good))
    scenario_from_dict(good, file="example")  # the page's example is a valid scenario
    for old, new in (("robots:", "robts:"), ("T_old: 60", "T_odl: 60"),
                     ('"90 deg"', '"90 kg"'), ("kind: silent", "kind: quiet"),
                     ("type: wall, size", "type: wal, size"), ("p: 0.05", "p: 1.5"),
                     ("assigner: paper", "assigner: {name: random, p: 1}")):
        bad = yaml.safe_load(EXAMPLE.replace(old, new))
        assert list(v.iter_errors(bad)), new
        with pytest.raises(InputError):
            scenario_from_dict(bad, file="bad")


def test_shipped_scenarios_carry_the_modeline() -> None:
    for path in SCENARIOS:
        assert path.read_text().splitlines()[0] == MODELINE, path.name


def test_the_installed_package_ships_the_scenarios() -> None:
    """Editable: the checkout's folder; installed (CI): the wheel's copy, the same files."""
    folder = shipped.folder()
    assert folder is not None
    assert shipped.names() == sorted(p.stem for p in SCENARIOS)
    for path in SCENARIOS:
        assert (folder / path.name).read_bytes() == path.read_bytes(), path.name
    assert (folder / "scenario.schema.json").is_file()
    package = Path(cotransport.__file__).parent
    assert (package / "py.typed").is_file()
    if not package.resolve().is_relative_to(ROOT):  # a non-editable install
        assert folder.resolve().is_relative_to(package.resolve())


def test_load_scenario_by_name(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert load_scenario("sim2").name == "sim2" and load_scenario("sim2.yaml").name == "sim2"
    with pytest.raises(InputError, match="did you mean sim2"):
        load_scenario("sim22")
    with pytest.raises(InputError, match=r"no such file$"):
        load_scenario("nowhere/sim2")
    from cotransport.study import sweep_from_dict

    spec = sweep_from_dict({"scenarios": ["sim1", {"file": "sim3"}], "seeds": [1]},
                           file="s.yaml", base=tmp_path)
    assert [Path(r.scenario).name for r in spec.runs] == ["sim1.yaml", "sim3.yaml"]


def test_t_old_warning() -> None:
    sim1, sim2 = load_scenario("sim1"), load_scenario("sim2")
    # Four robots see the disc in half the time two need.
    assert search_refresh_s(sim1.params, 4) == pytest.approx(search_refresh_s(sim2.params, 2) / 2)
    assert 20 < search_refresh_s(sim1.params, 4) < 45 < search_refresh_s(sim2.params, 2) < 90
    assert not warnings(sim1) and not warnings(sim2)
    short = load_scenario("sim2", overrides={"T_old": 12})
    (text,) = warnings(short)
    assert "search.T_old = 12 s" in text and "2 robots" in text
    # A scenario without the search task gets none.
    data = yaml.safe_load((ROOT / "scenarios" / "sim2.yaml").read_text())
    data.update(tasks=["displace", "handle"], params={"T_old": 12})
    assert not warnings(scenario_from_dict(data, file="x"))
