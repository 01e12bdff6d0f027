"""Global sensitivity: Sobol' indices and Morris screening through SALib, on an analytic
function with known indices and on the model."""
from __future__ import annotations

import json
import math

import pytest
from scipy import stats

import sheetsim
from sheetsim.cli import main
from sheetsim.errors import SheetsimError
from sheetsim.studies.global_sensitivity import ISHIGAMI_INDICES, analyse, ishigami, model_evaluator
from sheetsim.studies.uncertain import Uncertain, load_uncertain


def _uniform(name, lo, hi):
    return Uncertain(name, "uniform", {"low": lo, "high": hi}, frozen=stats.uniform(loc=lo, scale=hi - lo))


def test_ishigami_indices_match_their_known_values():
    entries = [_uniform(n, -math.pi, math.pi) for n in ("x1", "x2", "x3")]
    got = analyse(entries, ishigami, 2048, seed=2)["y"]
    for k, name in enumerate(("x1", "x2", "x3")):
        for index in ("S1", "ST"):
            want = ISHIGAMI_INDICES[index][k]
            conf = got[name][f"{index}_conf"]
            # a fixed tolerance, not one made of the code's own interval (at N = 2048 the
            # estimates land within 0.001 here); the interval itself neither collapsed nor
            # inflated, and it covers the known value
            assert abs(got[name][index] - want) < 0.02, (name, index, got[name][index])
            assert 0.005 < conf < 0.08, (name, index, conf)
            assert abs(got[name][index] - want) <= conf, (name, index)
    # Morris ranks x2 and x1 above x3 by mu* on this function's scale
    screen = analyse(entries, ishigami, 64, method="morris", seed=2)["y"]
    assert screen["x3"]["mu_star"] < screen["x2"]["mu_star"] and screen["x2"]["sigma"] > 0


def test_a_parameter_without_effect_gets_indices_whose_intervals_include_zero(tmp_path):
    ps = sheetsim.load_params("convertible", sets={"t_end": 0.3})
    path = tmp_path / "U.toml"
    path.write_text("[uncertain]\nI_roll = { pct = 15 }\nk_t_f = { pct = 30 }\nair_density = { pct = 10 }\n")
    entries = load_uncertain(path, ps)               # air_density acts only with aero_on = 1 (off here)
    got = analyse(entries, model_evaluator(ps, ("roll_at_exit_deg",), workers=1), 32, seed=1)["roll_at_exit_deg"]
    air = got["air_density"]
    assert abs(air["S1"]) <= air["S1_conf"] + 1e-12 and abs(air["ST"]) <= air["ST_conf"] + 1e-12
    assert air["ST"] == 0.0                          # exactly: the output never changes with it
    assert got["I_roll"]["ST"] - got["I_roll"]["ST_conf"] > 0.05


def test_sensitivity_command_json_shapes(tmp_path, capsys):
    path = tmp_path / "U.toml"
    path.write_text("[uncertain]\nI_roll = { pct = 15 }\nk_t_f = { pct = 30 }\n")
    base = ["sensitivity", "--uncertain", str(path), "--set", "t_end=0.3", "--output", "roll_at_exit_deg",
            "--workers", "1", "--json"]
    assert main(base + ["--method", "sobol", "--samples", "8"]) == 0
    got = json.loads(capsys.readouterr().out)
    assert set(got) == {"roll_at_exit_deg"} and set(got["roll_at_exit_deg"]) == {"I_roll", "k_t_f"}
    assert set(got["roll_at_exit_deg"]["I_roll"]) == {"S1", "S1_conf", "ST", "ST_conf"}
    assert main(base + ["--method", "morris", "--samples", "4"]) == 0
    got = json.loads(capsys.readouterr().out)
    assert set(got["roll_at_exit_deg"]["k_t_f"]) == {"mu_star", "mu_star_conf", "sigma"}
    assert main(base + ["--method", "sobol", "--samples", "12"]) == 2
    assert "need a power of 2" in capsys.readouterr().err
    assert main(["sensitivity", "--method", "sobol"]) == 2
    assert "needs --uncertain" in capsys.readouterr().err
    assert main(base[:-1] + ["--method", "sobol", "--output", "rol_at_exit"]) == 2
    assert "unknown output 'rol_at_exit'" in capsys.readouterr().err


def test_a_missing_event_is_an_error_not_a_dropped_sample():
    entries = [_uniform("a", 0, 1), _uniform("b", 0, 1)]
    with pytest.raises(SheetsimError, match="y: 1 of 8 runs have no value"):
        analyse(entries, lambda rows: {"y": [math.nan] + [r["a"] for r in rows[1:]]}, 2, seed=0)
