"""Tuning to a test: recovery from far starts, intervals that cover the truth, what the
channels cannot tell apart, the time offset, the one-batch global stage, the tuned file
carried onto another vehicle, and bad options as one-line errors."""
from __future__ import annotations

import json
import math
import re
import subprocess
import tomllib

import numpy as np
import pandas as pd
import pytest

import sheetsim
from sheetsim.cli import main
from sheetsim.params import load_params
from sheetsim.params.files import load_toml_params
from sheetsim.studies import tune
from sheetsim.studies.tune import sample_fitted

from helpers import console_script

FREE = ["c_t_f", "k_t_f", "k_t_r"]
CHANNELS = ["roll_rate_deg", "pitch_rate_deg", "s_fl", "s_rr"]      # the paper's gyros and string pots
NOISE = {"roll_rate_deg": 3.0, "pitch_rate_deg": 2.0, "s_fl": 0.003, "s_rr": 0.003}
# truths unlike the template's (c_t_f 8000, k_t_f 2e6, k_t_r 2.5e5): each >= 3x away in some value
FAR = [{"c_t_f": 2500.0, "k_t_f": 6e5, "k_t_r": 8e5}, {"c_t_f": 20000.0, "k_t_f": 8e6, "k_t_r": 1e5},
       {"c_t_f": 4000.0, "k_t_f": 7e6, "k_t_r": 7e4}]


@pytest.fixture(scope="module")
def base():
    return load_params("convertible").with_values(t_end=1.2)


def synthetic(ps, channels=CHANNELS, noise=None, seed=0, shift=0.0):
    """The model's own run as a test; ``shift``: the test's clock starts ``shift`` s late, so
    the measured time of a model instant t is t - shift (and t_offset = shift recovers it)."""
    frame = sheetsim.simulate(ps)
    values = frame.to_numpy()
    t = values[:, 0]
    measured_t = np.arange(0.0, t[-1] - max(shift, 0) + 1e-9, ps["dt"])
    test = pd.DataFrame({"t": measured_t})
    rng = np.random.default_rng(seed)
    for ch in channels:
        y = np.interp(measured_t + shift, t, values[:, frame.columns.get_loc(ch)])
        test[ch] = y + (rng.normal(0.0, noise[ch], y.size) if noise else 0.0)
    return test


def write(test, path):
    # the model's own outputs: unfiltered, and said so (a CSV stating no class says that it does not)
    path.write_text("# cfc = 0\n" + test.to_csv(index=False, float_format="%.17g"), encoding="utf-8")
    return path


# -- recovery ----------------------------------------------------------------------------

@pytest.mark.parametrize("truth", FAR, ids=["soft", "stiff-front", "stiff-front-soft-rear"])
def test_recovers_far_values_from_the_template_start(base, truth):
    test = synthetic(base.with_values(**truth))
    r = tune(base, test, FREE, starts=64, local=4)
    for n in FREE:
        assert r.fitted[n] == pytest.approx(truth[n], rel=0.01), (n, r.fitted)
        assert r.start[n] == base[n]
    assert r.agree is True and r.residual_rms["roll_rate_deg"] < 1e-6
    assert r.params[FREE[0]] == r.fitted[FREE[0]] and "95 % interval [" in r.params.notes["c_t_f"]


def test_a_single_local_fit_from_the_template_stops_in_the_nearest_valley(base):
    """The issue's finding, kept as a fact: without the global stage the fit is wrong."""
    truth = FAR[0]
    r = tune(base, synthetic(base.with_values(**truth)), FREE, starts=0)
    assert abs(r.fitted["c_t_f"] / truth["c_t_f"] - 1) > 0.05
    assert r.residual_rms["roll_rate_deg"] > 0.5


# -- intervals ---------------------------------------------------------------------------

# coverage over 200 trials per noise level, two-sided, with its power shown: tests/test_tune_intervals.py

def test_correlated_noise_widens_the_intervals_and_says_by_how_much(base):
    """Noise filtered over 9 samples (lag-1 correlation 8/9): 9 times fewer independent errors
    than samples.  The headline intervals are widened for it, by about x3 (sqrt 9); the
    report names the channel, and the independent-error intervals are kept beside them."""
    ps = base.with_values(t_end=1.1, c_t_f=5000.0, k_t_f=3e6, k_t_r=4e5)
    test = synthetic(ps)
    white = np.random.default_rng(8).normal(0.0, 3.0 * 3, len(test) + 8)
    test["roll_rate_deg"] += np.convolve(white, np.ones(9) / 9, mode="valid")
    r = tune(ps, test, FREE, starts=0)
    assert r.autocorrelation["roll_rate_deg"] == pytest.approx(8 / 9, abs=0.03)
    (warning,) = [w for w in r.warnings if w.startswith("the residuals of roll_rate_deg are correlated")]
    assert re.search(r"too narrow, by about x(2\.[6-9]|3\.[0-3])", warning), warning
    assert 7 <= r.correlation_lags["roll_rate_deg"] <= 14            # the moving average's 8 lags, and the fit's
    for n in FREE:
        lo, hi = r.ci95[n]
        ilo, ihi = r.ci95_independent[n]
        assert lo < ilo < ihi < hi
        assert r.widening[n] == pytest.approx(math.log(hi / lo) / math.log(ihi / ilo), rel=1e-9)
        assert 2.0 < r.widening[n] < 4.0
    # the paper's row switches with correlated residuals: said too (tests/test_tune_intervals.py)
    assert any("switches forces at whole rows" in w for w in r.warnings)


def test_the_channels_that_cannot_separate_two_values_are_flagged(base):
    """The rear tyre and the rear stop act in series: a roll-rate gyro alone cannot tell them
    apart; string pots on the suspension (travel, not tyre compression) can."""
    test = synthetic(base, ["roll_rate_deg", "s_fl", "s_rr"], NOISE, seed=1)
    free = ["k_t_r", "k_tyre_r"]
    gyro = tune(base, test[["t", "roll_rate_deg"]], free, starts=0)
    assert abs(gyro.correlation["k_t_r"]["k_tyre_r"]) > 0.95
    assert any("k_t_r and k_tyre_r" in w and "cannot tell them apart" in w for w in gyro.warnings), gyro.warnings
    pots = tune(base, test[["t", "s_fl", "s_rr"]], free, starts=0)
    assert abs(pots.correlation["k_t_r"]["k_tyre_r"]) < 0.6
    assert not any("cannot tell" in w for w in pots.warnings), pots.warnings


def test_values_that_act_only_together_are_undetermined_and_the_starts_disagree(base):
    """k_s_r and arb_factor_r enter only as their product: every local fit fits perfectly,
    each somewhere else along the valley; no interval is claimed."""
    r = tune(base, synthetic(base, ["roll_rate_deg", "s_rr"]), ["k_s_r", "arb_factor_r"], starts=32, local=4)
    assert r.correlation["k_s_r"]["arb_factor_r"] == -1.0
    assert r.ci95["k_s_r"] is None and r.std_error["arb_factor_r"] is None
    assert r.agree is False and any("several minima" in w for w in r.warnings)
    products = [s["end"]["k_s_r"] * s["end"]["arb_factor_r"] for s in r.starts]
    assert np.allclose(products, base["k_s_r"] * base["arb_factor_r"], rtol=1e-3)


def test_profile_agrees_with_the_jacobian_interval_where_the_fit_is_quadratic(base):
    truth = {"c_t_f": 5000.0, "k_t_f": 3e6, "k_t_r": 4e5}
    ps = base.with_values(t_end=1.1, **truth)
    test = synthetic(ps, noise=NOISE, seed=4)
    r = tune(ps, test, FREE, starts=0, profile=["k_t_r"])
    prof, ci = r.profiles["k_t_r"], r.ci95["k_t_r"]
    assert len(prof["values"]) == 11 and min(prof["delta_chi2"]) > -1e-6 and not prof["open"]
    assert prof["interval"][0] == pytest.approx(ci[0], rel=0.005) and prof["interval"][1] == pytest.approx(ci[1], rel=0.005)
    assert not any("profile" in w for w in r.warnings)


def test_robust_loss_resists_spikes(base):
    """3 % of the roll-rate samples +300 deg/s and of s_fl dropped to 0: the linear fit is
    pulled off and its intervals miss; soft_l1 is not, and estimates the real noise."""
    truth = {"c_t_f": 5000.0, "k_t_f": 3e6, "k_t_r": 4e5}
    ps = base.with_values(t_end=1.1, **truth)
    rng = np.random.default_rng(5)
    test = synthetic(ps, noise={ch: (2.0 if "rate" in ch else 0.002) for ch in CHANNELS}, seed=5)
    test.loc[rng.choice(len(test), 30, replace=False), "roll_rate_deg"] += 300.0
    test.loc[rng.choice(len(test), 30, replace=False), "s_fl"] = 0.0
    start = ps.with_values(**{n: 1.15 * v for n, v in truth.items()})
    linear = tune(start, test, FREE, starts=0)
    robust = tune(start, test, FREE, starts=0, loss="soft_l1")
    assert abs(linear.fitted["k_t_f"] / truth["k_t_f"] - 1) > 0.04
    assert not linear.ci95["k_t_f"][0] <= truth["k_t_f"] <= linear.ci95["k_t_f"][1]
    for n in FREE:
        assert robust.fitted[n] == pytest.approx(truth[n], rel=0.03)
        assert robust.ci95[n][0] <= truth[n] <= robust.ci95[n][1]
    assert robust.noise["roll_rate_deg"] == pytest.approx(2.0, rel=0.1)


# -- what is compared --------------------------------------------------------------------

@pytest.mark.parametrize("shift", [0.0123, -0.0207])
def test_t_offset_recovers_a_shift_of_the_measured_time_base(base, shift):
    truth = FAR[0]
    test = synthetic(base.with_values(**truth), noise=NOISE, seed=2, shift=shift)
    r = tune(base, test, FREE + ["t_offset"], starts=64)
    assert abs(r.fitted["t_offset"] - shift) < base["dt"], r.fitted
    assert r.bounds["t_offset"] == (-0.05, 0.05)
    lo, hi = r.ci95["t_offset"]
    assert lo < shift < hi and hi - lo < base["dt"]
    assert "t_offset" not in r.params.values and r.values.keys() == set(FREE)


def test_a_known_shift_is_applied_when_t_offset_is_not_free(base, tmp_path, capsys):
    csv = write(synthetic(base.with_values(c_t_f=20000.0), shift=0.0123), tmp_path / "t.csv")
    out = tmp_path / "tuned.toml"
    assert main(["tune", "--test-data", str(csv), "--free", "c_t_f", "--t-offset", "0.0123", "--starts", "16",
                 "--local", "1", "--json", "-o", str(out)]) == 0
    got = json.loads(capsys.readouterr().out)
    assert got["fitted"] == {"c_t_f": pytest.approx(20000.0, rel=1e-6)} and got["residual_rms"]["s_fl"] < 1e-9
    assert "# The test's time base was shifted by t_offset = 0.0123 s (given)" in out.read_text()


def test_default_window_ends_at_the_fitted_runs_first_ground_contact(base):
    truth = base.with_values(**FAR[0], t_end=1.3)
    r = tune(base, synthetic(truth), FREE, starts=32, local=2)
    contact = sheetsim.summarize(sheetsim.simulate(truth))["model_valid_until_s"]
    assert r.window == (0.0, pytest.approx(contact)) and "first ground contact" in r.window_note
    given = tune(base, synthetic(truth), FREE, starts=0, window=(0.05, 0.6))
    assert given.window == (0.05, 0.6) and given.window_note == "given"
    whole = tune(base, synthetic(truth), FREE, starts=0, window="all")      # past contact too, as asked
    assert whole.window == (0.0, pytest.approx(1.3)) and whole.window_note == "the whole test (--window all)"


def test_default_bounds_and_a_value_on_a_bound(base):
    r = tune(base, synthetic(base.with_values(k_t_r=8e5)), ["c_t_f", "k_t_r"], {"k_t_r": (1e5, 5e5)}, starts=32)
    m_over_dt = base["m_wheel_f"] / base["dt"]                 # c dt / m < 1: explicit stability
    assert r.bounds["c_t_f"][0] == base["c_t_f"] / 10 and r.bounds["c_t_f"][1] < m_over_dt < base["c_t_f"] * 10
    assert "narrowed" in r.bound_notes["c_t_f"] and r.bounds["k_t_r"] == (1e5, 5e5)
    assert r.on_bound == ["k_t_r"] and r.fitted["k_t_r"] == pytest.approx(5e5, rel=1e-3)
    assert any("k_t_r" in w and "upper bound" in w for w in r.warnings)


def test_weights_scale_a_channel_and_zero_leaves_it_out(base):
    test = synthetic(base.with_values(**FAR[1]), noise=NOISE, seed=3)
    start = base.with_values(**{n: 1.1 * v for n, v in FAR[1].items()})
    plain = tune(start, test, FREE, starts=0)
    heavy = tune(start, test, FREE, starts=0, weights={"s_fl": 10.0, "s_rr": 0})
    assert heavy.channels == ["roll_rate_deg", "pitch_rate_deg", "s_fl"] and heavy.weights["s_fl"] == 10.0
    assert heavy.residual_rms["s_fl"] < plain.residual_rms["s_fl"]


def test_the_global_stage_is_one_batch(base, monkeypatch):
    from sheetsim.studies.tune import problem

    calls = []
    real = problem.simulate_batch

    def counting(spec, *args, **kwargs):
        calls.append((len(spec), kwargs.get("series")))
        return real(spec, *args, **kwargs)

    monkeypatch.setattr(problem, "simulate_batch", counting)
    r = tune(base, synthetic(base.with_values(**FAR[1])), FREE, starts=64, local=2)
    assert calls[0] == (65, CHANNELS)                        # 64 Sobol points and the start, one call
    assert all(n <= 2 * len(FREE) + 1 for n, _ in calls[1:])  # then one point, or one Jacobian, at a time
    assert r.batches == len(calls) and r.evaluations == sum(n for n, _ in calls)


def test_samples_of_the_fitted_normal_follow_its_intervals(base):
    """A check of the sampler (sample_fitted draws the normal in ln(value) the fit reports),
    not of the intervals' coverage (tests/test_tune_intervals.py).  Bands for 4000 draws at
    99.9 %: a share within 3.3 sd of the binomial's, moments within 3.3 of their standard errors."""
    ps = base.with_values(t_end=1.1, c_t_f=5000.0, k_t_f=3e6, k_t_r=4e5)
    r = tune(ps, synthetic(ps, noise=NOISE, seed=6), FREE, starts=0)
    draws = pd.DataFrame(sample_fitted(r, 4000, seed=1))
    for n in FREE:
        lo, hi = r.ci95[n]
        inside = ((draws[n] >= lo) & (draws[n] <= hi)).mean()
        assert inside == pytest.approx(0.95, abs=3.3 * math.sqrt(0.95 * 0.05 / 4000))
        log_sd = r.std_error[n] / r.fitted[n]                    # the delta method's, as reported
        logs = np.log(draws[n])
        assert logs.mean() == pytest.approx(math.log(r.fitted[n]), abs=3.3 * log_sd / math.sqrt(4000))
        assert logs.std() == pytest.approx(log_sd, rel=3.3 / math.sqrt(2 * 4000))
    assert np.corrcoef(np.log(draws["c_t_f"]), np.log(draws["k_t_f"]))[0, 1] == pytest.approx(
        r.correlation["c_t_f"]["k_t_f"], abs=0.05)


def test_the_fit_figure_shows_each_channel_on_the_model_time_base_and_the_correlations(base):
    import matplotlib.pyplot as plt

    from sheetsim.report.plots import column_label, plot_tune, tick_words

    test = synthetic(base.with_values(**FAR[1]), noise=NOISE, seed=9, shift=0.01)
    r = tune(base.with_values(**FAR[1]), test, FREE + ["t_offset"], starts=0, t_offset=0.01)
    frame = sheetsim.simulate(r.params)
    fig = plot_tune(r, frame, test)
    try:
        n = len(CHANNELS)              # each channel's axes, then its residual below it, then the matrix
        channel_axes, residual_axes, matrix = fig.axes[0:2 * n:2], fig.axes[1:2 * n:2], fig.axes[2 * n]
        assert [ax.get_ylabel() for ax in channel_axes] == [column_label(ch, frame) for ch in CHANNELS]
        assert all(ax.get_ylabel().startswith("model - test") for ax in residual_axes)
        measured = next(line for line in channel_axes[0].get_lines() if line.get_label().startswith("test"))
        assert measured.get_xdata()[0] == pytest.approx(test["t"].iloc[0] + r.t_offset)   # on the model's base
        shown = {t.get_text() for t in matrix.texts}
        assert f"{r.correlation['k_t_f']['t_offset']:+.2f}" in shown and "+1.00" in shown
        assert [t.get_text() for t in matrix.get_xticklabels()] == [tick_words(n, width=22) for n in FREE + ["t_offset"]]
    finally:
        plt.close(fig)


# -- the command line --------------------------------------------------------------------

def test_cli_tunes_writes_a_partial_file_that_predicts_another_vehicle(base, tmp_path, capsys):
    truth = FAR[0]
    csv = write(synthetic(base.with_values(**truth)), tmp_path / "convertible_test.csv")
    out, fig = tmp_path / "tuned.toml", tmp_path / "fit.svg"
    assert main(["tune", "--test-data", str(csv), "--free", ",".join(FREE), "--set", "t_end=1.2", "--starts", "64",
                 "-o", str(out), "--plot", str(fig)]) == 0
    printed = capsys.readouterr().out
    for text in ("bounds:", "default start /10 .. x10", "95 % interval", "correlation:", "residual RMS",
                 "local fits:", "they agree"):
        assert text in printed, text
    data = tomllib.loads(out.read_text())
    assert set(data) == {"vehicle", "ramp", "params", "fit"} and data["vehicle"] == "convertible"
    assert data["fit"]["names"] == [n for n in data["params"]] and data["fit"]["space"] == "log"
    assert set(data["params"]) == set(FREE)
    for n in FREE:
        assert data["params"][n]["value"] == pytest.approx(truth[n], rel=1e-3)
        assert data["params"][n]["source"].startswith("tuned to convertible_test.csv by sheetsim tune:")
        assert "95 % interval [" in data["params"][n]["source"]
    assert out.read_text().startswith("# sheetsim tune: c_t_f, k_t_f, k_t_r tuned to convertible_test.csv")
    assert "t_end = 1.2 (--set)" in out.read_text()          # named, not carried over
    assert load_toml_params(out)["t_end"] == load_params("convertible")["t_end"]
    # the paper's prediction: the tuned values unchanged on the mid-size car
    assert main(["run", "--json", "--params", str(out), "--vehicle", "midsize"]) == 0
    got = json.loads(capsys.readouterr().out)
    # what the file changes of the mid-size template: the three tuned values, said
    assert {c["name"] for c in got.pop("differs_from_template")} == set(FREE)
    sets = [f"--set={n}={data['params'][n]['value']!r}" for n in FREE]
    assert main(["run", "--json", "--vehicle", "midsize", *sets]) == 0
    assert got == json.loads(capsys.readouterr().out)
    svg = fig.read_text()
    assert svg.startswith("<?xml") and "Correlation of the fitted values" in svg
    assert main(["tune", "--test-data", str(csv), "--free", "c_t_f", "-o", str(out)]) == 2   # never overwrites
    assert "--force" in capsys.readouterr().err


def test_cli_json_has_the_documented_keys(base, tmp_path, capsys):
    csv = write(synthetic(base.with_values(**FAR[1]), noise=NOISE, seed=7), tmp_path / "t.csv")
    assert main(["tune", "--test-data", str(csv), "--free", "c_t_f,k_t_f,k_t_r,t_offset", "--starts", "32",
                 "--local", "2", "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    assert {"fitted", "start", "std_error", "ci95", "correlation", "residual_rms", "starts", "agree",
            "evaluations"} <= set(got)
    names = FREE + ["t_offset"]
    assert set(got["fitted"]) == set(names) and got["start"]["t_offset"] == 0.0
    for n in names:
        lo, hi = got["ci95"][n]
        assert lo < got["fitted"][n] < hi and got["std_error"][n] > 0
        assert set(got["correlation"][n]) == set(names) and got["correlation"][n][n] == 1.0
    assert len(got["starts"]) == 2 and {"start", "end", "cost", "equally_good", "same_place"} <= set(got["starts"][0])
    assert isinstance(got["agree"], bool) and got["evaluations"] > 33 and set(got["residual_rms"]) == set(CHANNELS)


def test_cli_complete_base_file_gets_a_complete_tuned_file(base, tmp_path, capsys):
    assert main(["params", "--toml"]) == 0
    complete = tmp_path / "my_car.toml"
    complete.write_text(capsys.readouterr().out.replace('vehicle = "convertible"', 'vehicle = "my_car"'))
    csv = write(synthetic(base.with_values(c_t_f=20000.0)), tmp_path / "t.csv")
    out = tmp_path / "tuned.toml"
    assert main(["tune", "--params", str(complete), "--test-data", str(csv), "--free", "c_t_f", "--starts", "16",
                 "--local", "1", "-o", str(out)]) == 0
    capsys.readouterr()
    tuned = load_toml_params(out)                         # complete: loads on its own
    assert tuned.vehicle == "my_car" and tuned["c_t_f"] == pytest.approx(20000.0, rel=1e-3)
    assert "95 % interval" in tuned.notes["c_t_f"] and tuned["mass"] == base["mass"]


@pytest.mark.parametrize("args, expected", [
    (["--starts", "100"], "--starts 100: expected a power of 2"),
    (["--local", "0"], "--local 0: expected a whole number from 1 to 65537"),
    (["--window", "1:0"], "--window 1:0: expected T0:T1 with T0 < T1"),
    (["--window", "0:9"], "--window 0:9: expected inside the measured range"),
    (["--weight", "rol_rate_deg=2"], "--weight rol_rate_deg: not a measured channel"),
    (["--weight", "s_fl=heavy"], "--weight s_fl=heavy: expected CHANNEL=W"),
    (["--free", "c_t_f,k_tf"], "--free: unknown parameter 'k_tf'; did you mean k_t_f?"),
    (["--bounds", "k_t_f=5,1"], "--bounds k_t_f=5,1: expected LOW < HIGH"),
    (["--bounds", "I_pitch=1,2"], "--bounds I_pitch: not a free parameter"),
    (["--profile", "mass"], "--profile mass: not a free parameter"),
    (["--free", "aero_on"], "--free aero_on: a switch, not a value to fit"),
    (["--starts", "16", "--local", "32"], "--local 32: more local fits than candidates"),
    (["--loss", "l2"], "argument --loss: invalid choice: 'l2'"),
    (["-o", "tuned.txt"], "expected a name ending in .toml"),
])
def test_bad_options_are_one_line_errors(base, tmp_path, capsys, args, expected):
    csv = write(synthetic(base.with_values(t_end=0.3)), tmp_path / "t.csv")
    argv = ["tune", "--test-data", str(csv), "--free", "c_t_f,k_t_f", *args]
    if args[0] == "--free":
        argv = ["tune", "--test-data", str(csv), *args]
    try:
        code = main(argv)
    except SystemExit as exc:            # argparse's own errors (a --loss not among the choices)
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err
    assert expected in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_bad_option_from_the_console_script_exits_2_without_a_traceback(base, tmp_path):
    csv = write(synthetic(base.with_values(t_end=0.3)), tmp_path / "t.csv")
    proc = subprocess.run([console_script(), "tune", "--test-data", str(csv), "--free", "c_t_f", "--starts", "3"],
                          check=False, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.strip() == ("sheetsim: error: --starts 3: expected a power of 2 (e.g. 256; a Sobol sample "
                                   "keeps its balance only at powers of 2), or 0 for a single local fit from the start")
