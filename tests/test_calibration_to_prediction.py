"""Calibration into prediction: the README's lab tune command recovers the shipped example's
truth within its (widened) intervals, writes the fit's joint distribution, and uq samples it
with the fit's correlation and spread, from the study's own design; the budget carries it."""
from __future__ import annotations

import json
import subprocess
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from openpyxl import load_workbook

from sheetsim.params import load_params
from sheetsim.params.files import load_toml_params
from sheetsim.params.fit import read_fit
from sheetsim.studies.global_sensitivity import analyse
from sheetsim.studies.uncertain import load_uncertain, sample
from sheetsim.workbook.budget_sheet import SHEET, read_budget

from helpers import console_script

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "corkscrew_test"
TRUTH = load_toml_params(ROOT / "examples" / "corkscrew_truth.toml")
FREE = ("c_t_f", "k_t_f", "k_t_r")


def _cli(*args, cwd):
    done = subprocess.run([console_script(), *map(str, args)], capture_output=True, text=True, cwd=cwd, timeout=1800)
    assert done.returncode == 0, done.stderr
    return done


@pytest.fixture(scope="module")
def tuned(tmp_path_factory):
    """The README's command on the shipped example (the model filtered as the test by default)."""
    where = tmp_path_factory.mktemp("tuned")
    done = _cli("tune", "--test-data", EXAMPLE, "--cfc", "60", "--t0-from", "10ZERO000000EV00:2.5",
                "--free", ",".join(FREE), "-o", "tuned.toml", "--json", cwd=where)
    return where, json.loads(done.stdout), done.stderr


def test_the_readme_tune_command_covers_the_examples_truth(tuned):
    where, r, err = tuned
    assert "model outputs filtered CFC 60" in err and "as the test" in err
    template = load_params("convertible")
    for n in FREE:
        assert abs(TRUTH[n] / template[n] - 1) >= 0.2             # the truth is not the template's
        lo, hi = r["ci95"][n]
        assert lo <= TRUTH[n] <= hi, (n, TRUTH[n], r["ci95"][n])
        assert r["widening"][n] > 1.2                             # residuals correlated: widened
        ilo, ihi = r["ci95_independent"][n]
        assert lo < ilo and ihi < hi                              # the independent one is beside it, narrower


def test_tuned_file_carries_the_joint_distribution(tuned):
    where, r, _ = tuned
    fit = read_fit(where / "tuned.toml")
    assert fit.names == FREE
    for j, n in enumerate(FREE):
        assert fit.value[j] == pytest.approx(r["fitted"][n], rel=1e-12)
        assert fit.log_sd[j] == pytest.approx(r["std_error"][n] / r["fitted"][n], rel=1e-12)
        assert fit.widening[j] == pytest.approx(fit.log_sd[j] / fit.log_sd_independent[j], rel=1e-12)
        for k, m in enumerate(FREE):
            assert fit.correlation[j][k] == pytest.approx(r["correlation"][n][m], abs=1e-12)
    # the tuned file is still a parameter file: run takes it, the fit block does not get in the way
    ps = load_toml_params(where / "tuned.toml")
    assert ps["c_t_f"] == pytest.approx(r["fitted"]["c_t_f"], rel=1e-12)


def test_uq_samples_the_fit_with_its_correlation_and_spread(tuned):
    where, r, _ = tuned
    _cli("uq", "--init", "--params", "tuned.toml", "-o", "U.toml", cwd=where)
    text = (where / "U.toml").read_text()
    data = tomllib.loads(text)["uncertain"]
    assert data["fit"]["dist"] == "joint_lognormal" and data["fit"]["names"] == list(FREE)
    assert not set(FREE) & (set(data) - {"fit"})                 # not also given their default spreads
    done = _cli("uq", "--params", "tuned.toml", "--uncertain", "U.toml", "--samples", "256", "--workers", "1",
                "--band-samples", "0", "-o", "R.csv", "--json", cwd=where)
    out = json.loads(done.stdout)
    results = pd.read_csv(where / "R.csv")
    x = np.log(results[list(FREE)].to_numpy())
    got = np.corrcoef(x.T)
    want = np.array([[r["correlation"][a][b] for b in FREE] for a in FREE])
    i, j = max(((i, j) for i in range(3) for j in range(i + 1, 3)), key=lambda ij: abs(want[ij]))
    assert abs(got[i, j] - want[i, j]) <= 0.15, (got, want)
    assert np.abs(got - want).max() <= 0.15
    sd = x.std(axis=0, ddof=1)
    for k, n in enumerate(FREE):
        assert sd[k] == pytest.approx(r["std_error"][n] / r["fitted"][n], rel=0.25)
        assert np.exp(np.median(x[:, k])) == pytest.approx(r["fitted"][n], rel=3 * sd[k])
    # uq's statistics carry the budget; the fit is sampled there, so not counted twice
    roll = out["budget"]["roll_at_contact_deg"]
    assert roll["estimates"]["sd"] == pytest.approx(out["outputs"]["roll_at_contact_deg"]["sd"])
    assert roll["calibration"]["sd"] is None and "sampled" in roll["calibration"]["note"]
    assert roll["numerical"]["error"] is not None


def test_run_budget_propagates_the_fit_as_the_calibration_part(tuned):
    where, r, _ = tuned
    done = _cli("run", "--params", "tuned.toml", "--budget", "--json", cwd=where)
    b = json.loads(done.stdout)["budget"]
    roll = b["roll_at_contact_deg"]
    assert roll["calibration"]["sd"] > 0 and set(roll["calibration"]["gradient"]) == set(FREE)
    assert roll["total"]["sd"] == pytest.approx(roll["calibration"]["sd"])


JOINT = """[uncertain]
I_pitch = {{ pct = 15 }}

[uncertain.fit]
dist = "joint_lognormal"
names = ["c_t_f", "k_t_r"]
median = [8000.0, 250000.0]
sigma = [0.1, 0.2]
correlation = {corr}
"""


def test_a_joint_entry_is_sampled_from_the_designs_own_uniforms(tmp_path):
    ps = load_params("convertible")
    path = tmp_path / "U.toml"
    path.write_text(JOINT.format(corr="[[1.0, -0.8], [-0.8, 1.0]]"))
    entries = load_uncertain(path, ps)
    rows = sample(entries, 1024, "sobol", seed=3)
    assert rows == sample(entries, 1024, "sobol", seed=3) and rows != sample(entries, 1024, "sobol", seed=4)
    x = pd.DataFrame(rows)
    assert list(x.columns) == ["I_pitch", "c_t_f", "k_t_r"]
    logs = np.log(x[["c_t_f", "k_t_r"]].to_numpy())
    assert np.corrcoef(logs.T)[0, 1] == pytest.approx(-0.8, abs=0.02)
    assert logs.std(axis=0, ddof=1) == pytest.approx([0.1, 0.2], rel=0.03)
    assert np.median(logs, axis=0) == pytest.approx(np.log([8000.0, 250000.0]), abs=0.01)
    lhs = pd.DataFrame(sample(entries, 512, "lhs", seed=1))
    assert np.corrcoef(np.log(lhs[["c_t_f", "k_t_r"]].to_numpy()).T)[0, 1] == pytest.approx(-0.8, abs=0.05)


@pytest.mark.parametrize("corr, names, message", [
    ("[[1.0, 0.9], [0.8, 1.0]]", None, r"fit: correlation \(.*U.toml:4\): expected a symmetric matrix"),
    ("[[1.0, 2.0], [2.0, 1.0]]", None, r"between -1 and 1"),
    ("[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]", None, r"expected 2 rows of 2 finite numbers"),
    ("[[1.0, 0.0], [0.0, 1.0]]", '["c_t_f", "c_tf"]', r"fit \(.*U.toml:4\): 'c_tf' is not a parameter"),
    ("[[1.0, 0.0], [0.0, 1.0]]", '["c_t_f", "slide_on"]', r"slide_on is a switch"),
])
def test_a_bad_joint_entry_names_file_line_and_what_was_expected(tmp_path, corr, names, message):
    text = JOINT.format(corr=corr)
    if names:
        text = text.replace('["c_t_f", "k_t_r"]', names)
    path = tmp_path / "U.toml"
    path.write_text(text)
    with pytest.raises(Exception, match=message):
        load_uncertain(path, load_params("convertible"))
    done = subprocess.run([console_script(), "uq", "--uncertain", str(path), "--samples", "4"], capture_output=True,
                          text=True, cwd=tmp_path, timeout=600)
    assert done.returncode == 2 and "Traceback" not in done.stderr and "U.toml:4" in done.stderr


def test_a_parameter_in_two_entries_is_refused(tmp_path):
    path = tmp_path / "U.toml"
    path.write_text(JOINT.format(corr="[[1.0, 0.0], [0.0, 1.0]]").replace("I_pitch", "c_t_f"))
    with pytest.raises(Exception, match=r"c_t_f .*already uncertain in c_t_f"):
        load_uncertain(path, load_params("convertible"))


def test_sobol_indices_treat_the_joint_entry_as_one_factor(tmp_path):
    path = tmp_path / "U.toml"
    path.write_text(JOINT.format(corr="[[1.0, 0.5], [0.5, 1.0]]"))
    entries = load_uncertain(path, load_params("convertible"))

    def evaluate(rows):                      # y = ln c_t_f + ln k_t_r: all of it in the group
        return {"y": np.array([np.log(r["c_t_f"]) + np.log(r["k_t_r"]) + 1e-3 * r["I_pitch"] / 2150 for r in rows])}

    result = analyse(entries, evaluate, 256, seed=1)["y"]
    assert set(result) == {"I_pitch", "fit"}
    assert result["fit"]["S1"] == pytest.approx(1.0, abs=0.05) and result["I_pitch"]["ST"] < 0.01


def test_the_budget_sheet_of_a_tuned_file_carries_its_calibration_part(tuned):
    """workbook --budget --params tuned.toml: the Budget sheet's calibration sd is the one
    run --budget gives (the fit's covariance, linearised), and its interval obeys the rule."""
    where, _, _ = tuned
    _cli("workbook", "--params", "tuned.toml", "--budget", "-o", "tuned.xlsx", cwd=where)
    rows = list(load_workbook(where / "tuned.xlsx", read_only=True)[SHEET].iter_rows(values_only=True))
    values, _ = read_budget(rows)
    want = json.loads(_cli("run", "--params", "tuned.toml", "--budget", "--json", cwd=where).stdout)["budget"]
    for key in ("roll_at_contact_deg", "roll_at_exit_deg"):
        sd = values[f"budget.{key}.calibration.sd"]
        assert sd is not None and sd > 0 and sd == pytest.approx(want[key]["calibration"]["sd"], rel=1e-9), key
        assert values[f"budget.{key}.total.low"] == pytest.approx(want[key]["total"]["low"], rel=1e-9)
        assert values[f"budget.{key}.total.high"] == pytest.approx(want[key]["total"]["high"], rel=1e-9)
