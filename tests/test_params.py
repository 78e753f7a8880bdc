"""Parameter defaults (configs/paper.yaml) and validated overrides."""

from __future__ import annotations

import json
import math
from pathlib import Path
from types import MappingProxyType

import pytest
import yaml

from cotransport.errors import EXIT_BAD_INPUT, InputError, ParamError
from cotransport.params import (
    UnitError,
    canonical_key,
    check_overrides,
    defaults,
    param_table,
    parse_quantity,
    parse_set,
    resolve,
)

PAPER = Path(__file__).resolve().parents[1] / "configs" / "paper.yaml"
ROOT_DATA = Path(__file__).resolve().parent / "data"


def test_defaults_are_paper_yaml() -> None:
    table = yaml.safe_load(PAPER.read_text(encoding="utf-8"))
    assert defaults() == {k: e["value"] for k, e in table.items()}
    assert param_table() == table
    for entry in param_table().values():
        assert {"value", "unit", "source", "reason"} <= set(entry)


def test_defaults_are_fresh_copies() -> None:
    d = defaults()
    d["object.size"][0] = 99.0
    d["cycle_s"] = -1
    assert defaults()["object.size"][0] == 1.2
    assert defaults()["cycle_s"] == 3.0


def test_resolve_merges_and_is_read_only() -> None:
    p = resolve({"T_old": 12, "search.R_s": 2.0}, file="f.yaml")
    assert isinstance(p, MappingProxyType)
    assert p["search.T_old"] == 12.0 and isinstance(p["search.T_old"], float)
    assert p["search.R_s"] == 2.0
    assert p["cycle_s"] == 3.0
    with pytest.raises(TypeError):
        p["cycle_s"] = 1.0  # type: ignore[index]


def test_bare_names_and_nested_mappings() -> None:
    assert canonical_key("T_old", file="f") == "search.T_old"
    assert canonical_key("R_c", file="f") == "displace.R_c"
    assert canonical_key("R_s", file="f") == "search.R_s"
    assert canonical_key("cycle_s", file="f") == "cycle_s"
    assert check_overrides({"search": {"T_old": 9}}, file="f") == {"search.T_old": 9.0}


def test_ambiguous_bare_name_lists_candidates() -> None:
    with pytest.raises(ParamError) as info:
        check_overrides({"C_surp": 2.0}, file="s.yaml")
    msg = str(info.value)
    assert msg.startswith("s.yaml: params.C_surp: ambiguous")
    for ns in ("search", "displace", "handle"):
        assert f"{ns}.C_surp" in msg


@pytest.mark.parametrize(
    ("name", "hint"),
    [("T_ol", "search.T_old"), ("serch.T_old", "search.T_old"), ("cycle", "cycle_s")],
)
def test_unknown_name_suggests(name: str, hint: str) -> None:
    with pytest.raises(ParamError) as info:
        check_overrides({name: 3}, file="s.yaml")
    msg = str(info.value)
    assert msg.startswith(f"s.yaml: params.{name}: unknown parameter; did you mean ")
    assert hint in msg


@pytest.mark.parametrize("name", ["search.max_span_deg", "max_span_deg"])
def test_a_removed_parameter_says_why(name: str) -> None:
    with pytest.raises(ParamError) as info:
        check_overrides({name: 45}, file="s.yaml")
    msg = str(info.value)
    assert msg.startswith(f"s.yaml: params.{name}: parameter removed: ")
    assert "delete the key" in msg


@pytest.mark.parametrize(
    ("key", "value", "expected"),
    [
        ("search.T_old", "12 s", 12.0),
        ("search.T_old", "0.5 min", 30.0),
        ("search.T_old", "1500 ms", 1.5),
        ("search.T_old", "12", 12.0),
        ("search.R_s", "150 cm", 1.5),
        ("search.R_s", "1600mm", 1.6),
        ("search.R_s", "1.5 m", 1.5),
        ("sensor.angle_deg", "20 deg", 20.0),
        ("sensor.angle_deg", f"{math.pi / 9} rad", 20.0),
        ("robot.speed_alone", "25 cm/s", 0.25),
        ("robot.max_force", "80 N", 80.0),
        ("deadlock_cycles", "30 cycles", 30),
        ("physics_hz", "120 Hz", 120),
        ("sensor.position_noise", "1e-3", 0.001),  # YAML 1.1 reads 1e-3 as a string
        ("object.size", ["120 cm", 0.6], [1.2, 0.6]),
        ("C1", "2 1/m", 2.0),
    ],
)
def test_unit_strings(key: str, value: object, expected: object) -> None:
    got = check_overrides({key: value}, file="f")[key]
    if isinstance(expected, list):
        assert got == pytest.approx(expected)
    else:
        assert got == pytest.approx(expected)
        assert type(got) is type(expected)


@pytest.mark.parametrize(
    ("key", "value", "fragment"),
    [
        ("search.T_old", "3 m", "expected a time in s, got '3 m' (a length)"),
        ("search.R_s", "2 s", "expected a length in m"),
        ("sensor.angle_deg", "2 m", "expected an angle in deg"),
        ("search.T_old", "3 parsec", "unknown unit 'parsec'"),
        ("C0", "3 m", "plain number"),
        ("search.T_old", "soon", "expected a time in s"),
    ],
)
def test_wrong_units_refused(key: str, value: str, fragment: str) -> None:
    with pytest.raises(ParamError) as info:
        check_overrides({key: value}, file="f.yaml")
    assert str(info.value).startswith(f"f.yaml: params.{key}: ")
    assert fragment in str(info.value)


@pytest.mark.parametrize(
    ("key", "value", "fragment"),
    [
        ("search.T_old", True, "expected a number"),  # bool is never a number
        ("search.T_old", [1.0], "expected a number"),
        ("search.T_old", float("nan"), "finite"),
        ("physics_hz", 60.5, "expected an integer"),
        ("physics_hz", True, "expected an integer"),
        ("search.lookahead", 1, "true or false"),
        ("search.lookahead", "yes please", "true or false"),
        ("object.size", [1.2], "expected 2 values"),
        ("object.size", 1.2, "expected a list"),
        ("object.size", [1.2, "x"], "object.size[1]"),
        ("object.grasp_positions", [[0.3, 0.5, 1.0]], "object.grasp_positions[0]"),
        ("object.grasp_positions", [], "at least one"),
        ("search.T_old", -3, "must be positive"),
        ("search.T_old", 0, "must be positive"),
        ("robot.radius", "-20 cm", "must be positive"),
        ("object.size", [1.2, -0.6], "object.size[1]: must be positive"),
        ("sensor.detect_fraction", 1.5, "in (0, 1]"),
        ("sensor.position_noise", -0.1, "zero or positive"),
        ("handle.priority", 0, "positive"),
    ],
)
def test_bad_values_refused(key: str, value: object, fragment: str) -> None:
    with pytest.raises(ParamError) as info:
        check_overrides({key: value}, file="f.yaml")
    msg = str(info.value)
    assert msg.startswith(f"f.yaml: params.{key}")
    assert fragment in msg
    assert "\n" not in msg


def test_allowed_edge_values() -> None:
    got = check_overrides(
        {
            "sensor.position_noise": 0,  # zero noise is fine
            "object.grasp_positions": [[0.3, -0.5], [-0.3, 0.5], [0, 0.5]],  # any count, sign
            "search.lookahead": False,
            "odometry.drift": 0.01,
        },
        file="f",
    )
    assert got["sensor.position_noise"] == 0.0
    assert got["object.grasp_positions"] == [[0.3, -0.5], [-0.3, 0.5], [0.0, 0.5]]


def test_check_overrides_is_idempotent() -> None:
    once = check_overrides({"T_old": "12 s", "box.size": ["50 cm", 0.4]}, file="f")
    assert check_overrides(once, file="f") == once


def test_parse_set() -> None:
    got = parse_set(["T_old=12", "R_c=1.5 m", "search.lookahead=false", "box.size=[0.5, 0.3]",
                     "T_old=9"])
    assert got == {
        "search.T_old": 9.0,
        "displace.R_c": 1.5,
        "search.lookahead": False,
        "box.size": [0.5, 0.3],
    }
    assert parse_set([]) == {}


@pytest.mark.parametrize(
    ("item", "fragment"),
    [
        ("T_old", "--set T_old: expected KEY=VALUE"),
        ("=3", "expected KEY=VALUE"),
        ("T_old=", "--set T_old: missing value"),
        ("T_old=[1", "--set T_old: cannot read value"),
        ("T_ol=3", "--set T_ol: unknown parameter; did you mean search.T_old?"),
        ("C_surp=3", "--set C_surp: ambiguous"),
        ("T_old=3 m", "--set T_old: expected a time in s"),
        ("T_old=-1", "--set T_old: must be positive"),
    ],
)
def test_parse_set_errors(item: str, fragment: str) -> None:
    with pytest.raises(InputError) as info:
        parse_set([item])
    msg = str(info.value)
    assert msg.startswith("command line: --set ")
    assert fragment in msg
    assert "\n" not in msg


def test_parse_quantity() -> None:
    assert parse_quantity("3", "s") == 3 and isinstance(parse_quantity("3", "s"), int)
    assert parse_quantity("2 min", "s") == 120.0
    assert parse_quantity("90 deg", "rad") == pytest.approx(math.pi / 2)
    assert parse_quantity("20°", "deg") == 20
    with pytest.raises(UnitError):
        parse_quantity("3 kg", "m")


def test_error_shape() -> None:
    e = InputError("a.yaml", "params.T_old", "bad\nthing")
    assert str(e) == "a.yaml: params.T_old: bad thing"
    assert (e.file, e.key, e.message) == ("a.yaml", "params.T_old", "bad thing")
    assert str(InputError("a.yaml", None, "no such file")) == "a.yaml: no such file"
    assert EXIT_BAD_INPUT == 2


def test_wheel_copy_is_preferred(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # In an installed wheel paper.yaml sits next to the package (pyproject force-include).
    from cotransport import params

    (tmp_path / "paper.yaml").write_text(
        "cycle_s: {value: 2.0, unit: s, source: test, reason: wheel copy}\n", encoding="utf-8"
    )
    monkeypatch.setattr(params.importlib.resources, "files", lambda _pkg: tmp_path)
    params._table.cache_clear()
    try:
        assert params.defaults() == {"cycle_s": 2.0}
    finally:
        monkeypatch.undo()
        params._table.cache_clear()
    assert params.defaults()["cycle_s"] == 3.0


def test_every_numeric_parameter_has_limits_its_default_keeps() -> None:
    """Each number of paper.yaml has explicit bounds, and the paper's value
    lies within them (a new parameter must choose its own)."""
    from cotransport.params import _LIMITS, declared, limits_of

    for key, entry in param_table().items():
        value = entry["value"]
        if isinstance(value, bool) or not isinstance(value, int | float | list):
            continue
        # A task's parameters are declared by the task (`TaskParam.limits`).
        assert key in _LIMITS or declared(key) is not None, \
            f"{key} has no entry in params._LIMITS nor a task's declaration"
        lo, hi = limits_of(key)
        flat = [v for row in value for v in (row if isinstance(row, list) else [row])] \
            if isinstance(value, list) else [value]
        for v in flat:
            assert (lo is None or v >= lo) and (hi is None or v <= hi), key
    assert check_overrides({}, file="f") == {}


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("physics_hz", 1e9, "f: params.physics_hz: at most 1000 Hz (got 1e+09)"),
        ("physics_hz", 5, "f: params.physics_hz: at least 10 Hz (got 5)"),
        ("sensor.angle_deg", 1e-9, "f: params.sensor.angle_deg: at least 1 deg (got 1e-09)"),
        ("cycle_s", "1e6 s", "f: params.cycle_s: at most 60 s (got 1e+06)"),
        ("search.bin_deg", 1e-6, "f: params.search.bin_deg: at least 1 deg (got 1e-06)"),
        ("C0", 1e308, "f: params.C0: at most 1e+06 (got 1e+308)"),
        ("object.grasp_positions", [[1e9, 0.0]],
         "f: params.object.grasp_positions[0][0]: at most 100 m (got 1e+09)"),
        ("object.grasp_positions", [[0.3, 0.5]] * 1001,
         "f: params.object.grasp_positions: at most 1000 entries (got 1001)"),
        ("deadlock_cycles", 10**400, "f: params.deadlock_cycles: at most 10000 cycles (got "),
    ],
    ids=["hz-high", "hz-low", "angle", "cycle", "bin", "C0", "grasp-far", "grasp-many",
         "huge-int"],
)
def test_limits_name_the_key_and_the_limit(key: str, value: object, message: str) -> None:
    with pytest.raises(ParamError) as info:
        check_overrides({key: value}, file="f")
    assert str(info.value).startswith(message)
    assert len(str(info.value)) < 200


def test_whole_floats_fit_integer_parameters() -> None:
    assert check_overrides({"physics_hz": 120.0}, file="f") == {"physics_hz": 120}
    with pytest.raises(ParamError, match="expected an integer"):
        check_overrides({"physics_hz": 120.5}, file="f")
    with pytest.raises(ParamError, match="expected a finite number"):
        check_overrides({"cycle_s": 10**400}, file="f")


def _as_yaml(value: object) -> str:
    """A value as one would type it after `--set KEY=` (YAML flow style)."""
    return yaml.safe_dump(value, default_flow_style=True).removesuffix("\n...\n").strip()


@pytest.mark.parametrize("key", sorted(defaults()))
def test_every_default_is_accepted_as_given(key: str) -> None:
    """Each parameter's own default passes its own bounds, by every path a user has."""
    value = defaults()[key]
    assert parse_set([f"{key}={_as_yaml(value)}"]) == {key: value}
    assert check_overrides({key: value}, file="s.yaml") == {key: value}
    space, _, bare = key.rpartition(".")
    if space:  # nested by namespace, as a scenario may write it
        assert check_overrides({space: {bare: value}}, file="s.yaml") == {key: value}
    unit = param_table()[key]["unit"]
    if unit and isinstance(value, int | float) and not isinstance(value, bool):  # with its unit
        assert parse_set([f"{key}={value!r} {unit}"]) == {key: value}


def test_every_default_is_accepted_by_a_scenario_and_the_command_line(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from cotransport.cli import main
    from cotransport.scenario import load_scenario

    every = defaults()
    text = (ROOT_DATA / "small.yaml").read_text(encoding="utf-8")
    path = tmp_path / "all.yaml"
    path.write_text(text + "params: " + json.dumps(every) + "\n", encoding="utf-8")
    assert dict(load_scenario(path).params) == every
    sets = [a for k, v in every.items() for a in ("--set", f"{k}={_as_yaml(v)}")]
    assert main(["validate", str(path), *sets]) == 0
    out, err = capsys.readouterr()
    assert "params as in configs/paper.yaml" in out and err == ""
    # The one a user met: the documented default of the landmark noise.
    assert main(["validate", "sim1", "--set", "sensor.landmark_noise=0"]) == 0
    assert capsys.readouterr().err == ""


def test_every_default_fits_the_schema() -> None:
    jsonschema = pytest.importorskip("jsonschema")
    from cotransport.schema import params_schema

    schema = params_schema()
    for key, value in defaults().items():
        jsonschema.validate(value, schema["properties"][key])


@pytest.mark.parametrize(("text", "why"), [
    ("[" * 50_000, "nested too deep"),
    ("9" * 5_000, "Exceeds the limit"),
    ("[1, 2", "expected ','"),
])
def test_set_values_yaml_cannot_read_are_one_line(text: str, why: str) -> None:
    with pytest.raises(ParamError) as info:
        parse_set([f"T_old={text}"])
    msg = str(info.value)
    assert msg.startswith("command line: --set T_old: cannot read value ") and why in msg
    assert len(msg) < 200 and "\n" not in msg and "set_int_max_str_digits" not in msg
