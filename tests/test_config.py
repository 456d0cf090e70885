"""Run-file validation: every bad key is named with what is allowed; exit code 2."""
import copy

import pytest
import yaml

from sph.cli import main
from sph.config import ConfigError, validate

BASE = {
    "scene": {"type": "still_tank", "width": 0.1, "depth": 0.05},
    "phases": [{"name": "c", "tau_y": 58.0, "k": 35.0, "n": 0.33, "mu_reg": 100.0}],
    "numerics": {"dp": 0.0025, "c0": 7.0},
    "time": {"t_end": 0.1},
}


def _err(mutate):
    cfg = copy.deepcopy(BASE)
    mutate(cfg)
    with pytest.raises(ConfigError) as exc:
        validate(cfg)
    return str(exc.value)


def test_defaults_filled():
    cfg = validate(BASE)
    assert cfg["numerics"]["h_over_dp"] == 1.3
    assert cfg["numerics"]["shifting"]["coefficient"] == -10.0
    assert cfg["phases"][0]["rho0"] == 1000.0
    assert cfg["gravity"] == {"g": 9.81, "slope_deg": 0.0}
    assert BASE["numerics"] == {"dp": 0.0025, "c0": 7.0}  # input not modified


@pytest.mark.parametrize("mutate, words", [
    (lambda c: c["numerics"].update(dp=-0.001), ["numerics.dp", "-0.001", "> 0"]),
    (lambda c: c["numerics"].update(c0=0), ["numerics.c0", "0", "> 0"]),
    (lambda c: c["phases"][0].update(n=0), ["phases.0.n", "> 0"]),
    (lambda c: c["numerics"].update(dpp=1), ["unknown key", "'dpp'", "allowed: dp"]),
    (lambda c: c.pop("time"), ["missing key", "'time'"]),
    (lambda c: c["scene"].update(width="wide"), ["scene.width", "'wide'", "number"]),
    (lambda c: c["scene"].update(type="ocean"), ["scene.type", "'ocean'", "still_tank"]),
    (lambda c: c["numerics"].update(viscosity="magic"), ["numerics.viscosity", "explicit"]),
    (lambda c: c["scene"].pop("depth"), ["missing key", "'depth'", "scene"]),
    (lambda c: c["numerics"].update(rho_min=4000.0), ["numerics.rho_min", "rho_max"]),
    (lambda c: c["numerics"].update(shifting={"spread": True}),
     ["numerics.shifting.spread", "consistent true"]),
    # non-finite numbers (YAML .nan, .inf), absurd sizes, lengths against dp
    (lambda c: c["phases"][0].update(tau_y=float("nan")),
     ["phases.0.tau_y", "nan", "finite number >= 0 and <= 1e+06"]),
    (lambda c: c["numerics"].update(c0=float("inf")), ["numerics.c0", "inf", "'auto'"]),
    (lambda c: c["time"].update(t_end=1e300), ["time.t_end", "1e+300", "<= 10000"]),
    (lambda c: c["numerics"].update(implicit_max_iterations=1e300),
     ["numerics.implicit_max_iterations", "<= 100000"]),
    (lambda c: c["numerics"].update(dp=0.2), ["scene.width", "one particle spacing",
                                              "numerics.dp = 0.2"]),
    (lambda c: c["scene"].update(width=1e300), ["scene.width", "particle spacings"]),
    (lambda c: c["phases"][0].update(rho0=5000.0), ["phases.0.rho0", "density guards"]),
    (lambda c: c["time"].update(output_interval=1e-9), ["time.output_interval", "frames"]),
    (lambda c: c.update(scene={"type": "layer", "length": 0.01, "depth": 0.05}),
     ["scene.length", "three neighbour cells"]),
    (lambda c: c.update(scene={"type": "flume", "bed_depth": 0.01}),
     ["scene.bed_depth", "second phase"]),
    (lambda c: c.update(scene={"type": "flume"}, gravity={"slope_deg": -5.0}),
     ["gravity.slope_deg", "downhill"]),
    (lambda c: c.update(scene={"type": "flume", "reservoir_area": 1e-4},
                        gravity={"slope_deg": 20.0}),
     ["scene.reservoir_area", "back wall"]),
])
def test_bad_values_are_named(mutate, words):
    msg = _err(mutate)
    for w in words:
        assert w in msg, msg


def test_cli_exits_2_and_writes_nothing(tmp_path, capsys):
    bad = copy.deepcopy(BASE)
    bad["numerics"]["dp"] = -1.0
    run_file = tmp_path / "bad.yaml"
    run_file.write_text(yaml.safe_dump(bad))
    out = tmp_path / "out"
    assert main(["run", str(run_file), "-o", str(out)]) == 2
    assert not out.exists()
    assert "numerics.dp" in capsys.readouterr().err


def test_no_number_anywhere_is_non_finite():
    # the walk behind the schema: a NaN where a schema has no type is refused too
    from sph.config import validate_document
    schema = {"type": "object", "properties": {"a": {}, "b": {"type": "number"}}}
    with pytest.raises(ConfigError) as exc:
        validate_document({"a": [1.0, float("-inf")], "b": 1.0}, schema, "doc")
    assert "key 'a.1': value -inf is not allowed; allowed: a finite number" in str(exc.value)
    assert validate_document({"a": [1.0], "b": 2}, schema, "doc") == {"a": [1.0], "b": 2}


def test_memory_refusal_names_the_count(monkeypatch):
    from sph.resources import check_memory, memory_needed
    cfg = validate(BASE)
    n, need = memory_needed(cfg)
    assert 1000 < n < 1300                # the still tank: 800 fluid + the walls
    monkeypatch.setenv("SPH_MEMORY_LIMIT", str(need))   # 80 % of it is not enough
    with pytest.raises(ConfigError, match=r"about 1\.\d+e\+03 particles"):
        check_memory(cfg)
    monkeypatch.setenv("SPH_MEMORY_LIMIT", str(2 * need))
    check_memory(cfg)
