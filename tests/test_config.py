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
