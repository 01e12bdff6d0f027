"""Thresholds crossed within a step (step_events, docs/model.md §5.11): the shares are the
crossing's place in the step, the events read there are the interpolation at it, the paper
configuration keeps the paper's switches, and the stiff tyre law converges at first order."""
from __future__ import annotations

import math

import numpy as np
import pytest

import sheetsim
from helpers import REGRESSION_CONTACT_S, REGRESSION_RAMP_EXIT_S
from sheetsim.cli import main
from sheetsim.engine import derived_values
from sheetsim.params import load_params
from sheetsim.studies.dt_study import dt_study

CORNERS = ("fl", "fr", "rl", "rr")
SHARES = [f"lip_share_{c}" for c in CORNERS] + ["stop_share_fl", "stop_share_fr", "exit_share", "contact_share",
                                                 "touch_share"]


@pytest.fixture(scope="module")
def runs():
    row = load_params("convertible")
    fraction = load_params("convertible", sets={"step_events": "fraction"})
    return row, sheetsim.simulate(row), fraction, sheetsim.simulate(fraction)


def test_auto_is_row_with_the_paper_tyre_and_fraction_with_the_stiff_one():
    def fraction(**sets):
        return derived_values(load_params("convertible", sets=sets))["step_fraction"]

    assert load_params("convertible").values["step_events"] == 2.0                 # the templates' auto
    assert fraction() == 0.0 and fraction(tyre_limit="stiff") == 1.0
    assert fraction(step_events="row", tyre_limit="stiff") == 0.0
    assert fraction(step_events="fraction") == 1.0


def test_with_row_every_share_is_the_paper_switch(runs):
    ps, df, *_ = runs
    for name in SHARES:
        if name.startswith("stop_share"):
            c = name[-2:]
            assert np.array_equal(df[name].to_numpy(), (df[f"s_{c}"] > ps["d_t_f"]).to_numpy(dtype=float))
        else:
            assert (df[name] == 1.0).all(), name
    for event, values in (("exit", ("t", "roll_deg", "roll_rate_deg")), ("contact", ("t", "roll_deg", "pitch_deg"))):
        for v in values:
            assert np.array_equal(df[f"{event}_{v}"].to_numpy(), df[v].to_numpy())


def test_the_tyre_runs_off_the_lip_for_the_part_of_the_step_before_it(runs):
    *_, ps, df = runs
    lip, dt = derived_values(ps)["ramp_length"], ps["dt"]
    for c in ("fl", "rl"):                                      # the ramp-side wheels cross the lip
        share = df[f"lip_share_{c}"].to_numpy()
        (rows,) = np.nonzero(share < 1.0)
        assert len(rows) == 1                                   # one step straddles the lip
        i = rows[0]
        wx, vwx = df[f"wx_{c}"].iloc[i], df[f"vwx_{c}"].iloc[i]
        assert wx <= lip < wx + vwx * dt
        assert share[i] == pytest.approx((lip - wx) / (vwx * dt), rel=1e-12) and 0 <= share[i] < 1
        assert df[f"on_ramp_{c}"].iloc[i] == 1 and df[f"on_ramp_{c}"].iloc[i + 1] == 0
    # the front ramp-side tyre leaves the lip loaded (9.5 kN a row before); the rear one is
    # already clear of the ramp when it passes the lip (the car has rolled away from it)
    i = int(np.argmin(df["lip_share_fl"].to_numpy()))
    assert df["tyre_fz_fl"].iloc[i - 1] > 5000 and 0 < df["tyre_fz_fl"].iloc[i] < df["tyre_fz_fl"].iloc[i - 1]
    for c in ("fr", "rr"):
        assert (df[f"lip_share_{c}"] == 1.0).all()


def test_the_stop_damping_counts_for_the_travel_beyond_d_t(runs):
    *_, ps, df = runs
    dt, d_t = ps["dt"], ps["d_t_f"]
    s, sv_prev = df["s_fl"].to_numpy()[1:], df["sv_fl"].to_numpy()[:-1]
    share = df["stop_share_fl"].to_numpy()[1:]
    end = s + sv_prev * dt
    lo, hi = np.minimum(s, end), np.maximum(s, end)
    straddles = (lo < d_t) & (hi > d_t)
    assert straddles.sum() >= 4                                 # on and off the stop, twice on the ramp
    want = (hi[straddles] - d_t) / (hi[straddles] - lo[straddles])
    assert np.allclose(share[straddles], want, rtol=1e-12, atol=0)
    whole = np.where(hi > lo, lo >= d_t, s > d_t).astype(float)            # all of the step on one side
    assert np.array_equal(share[~straddles], whole[~straddles])
    damper = df["damper_fl"].to_numpy()[1:]
    c = ps["c_n_f"] + (ps["c_t_f"] - ps["c_n_f"]) * share
    assert np.allclose(damper, c * sv_prev, rtol=1e-12, atol=1e-9)


def test_events_are_read_at_the_interpolated_crossing(runs):
    *_, ps, df = runs
    s = sheetsim.summarize(df)
    i = int(np.argmax(df["ground_contact"].to_numpy() > 0))
    z0, z1 = df["rear_min_z"].iloc[i - 1], df["rear_min_z"].iloc[i]
    share = df["contact_share"].iloc[i]
    assert z0 > 0 >= z1 and share == pytest.approx(z0 / (z0 - z1), rel=1e-12)
    assert z0 + share * (z1 - z0) == pytest.approx(0.0, abs=1e-12)          # the lowest point is at the ground
    t0, t1 = df["t"].iloc[i - 1], df["t"].iloc[i]
    assert t0 < s["ground_contact_time_s"] <= t1
    for key, col in (("roll_at_contact_deg", "roll_deg"), ("pitch_at_contact_deg", "pitch_deg")):
        a, b = df[col].iloc[i - 1], df[col].iloc[i]
        assert s[key] == pytest.approx(a + share * (b - a), rel=1e-12)
    j = int(np.argmax(df["exited"].to_numpy() > 0))
    lip = derived_values(ps)["ramp_length"]
    x0, x1 = df["ramp_front_x"].iloc[j - 1], df["ramp_front_x"].iloc[j]
    t_exit = df["t"].iloc[j - 1] + (lip - x0) / (x1 - x0) * ps["dt"]
    assert s["ramp_exit_time_s"] == pytest.approx(t_exit, rel=1e-12)
    assert s["first_body_contact_time_s"] <= s["ground_contact_time_s"]


def test_the_paper_configuration_reads_events_at_rows(runs):
    _, df, *_ = runs
    s = sheetsim.summarize(df)
    assert s["ground_contact_time_s"] == REGRESSION_CONTACT_S and s["ramp_exit_time_s"] == REGRESSION_RAMP_EXIT_S
    for t in (s["ground_contact_time_s"], s["ramp_exit_time_s"]):                  # multiples of dt
        assert t / 0.001 == pytest.approx(round(t / 0.001), abs=1e-9)


def _rolls(vehicle, dts, **sets):
    base = load_params(vehicle, sets=sets)
    table = sheetsim.simulate_batch([{"dt": dt} for dt in dts], base, engine="python", progress=False).summaries
    return table["roll_at_contact_deg"].to_numpy(dtype=float)


def test_under_the_stiff_law_roll_at_contact_is_smooth_in_dt_and_under_row_switches_it_is_not():
    """Eight steps from 0.6 to 0.95 ms: a first-order scheme gives a value that moves one way
    as dt shrinks; a force switched at the first row past a threshold scatters it."""
    dts = np.linspace(0.6e-3, 0.95e-3, 8)
    # the elastic rim (no rim damper): its first-order drift in dt is large enough to see the
    # step events' effect on; with the damped rim roll at contact moves under 0.2 deg here
    fraction = _rolls("convertible", dts, tyre_limit="stiff", rim_damping_ratio=0)
    assert (np.diff(fraction) < 0).all()                        # monotone: less roll as dt grows
    row = _rolls("convertible", dts, tyre_limit="stiff", rim_damping_ratio=0, step_events="row")
    assert np.ptp(np.diff(row)) > 5 * np.ptp(np.diff(fraction))
    assert ((np.diff(row) > 0).any() and (np.diff(row) < 0).any())


def test_the_dt_study_reads_interpolated_events_as_values_not_row_times():
    ps = load_params("midsize", sets={"tyre_limit": "stiff", "rim_damping_ratio": 0})    # elastic rim: first order
    study = dt_study(ps, keys=["ground_contact_time_s", "rear_exit_time_s", "roll_at_contact_deg"], engine="python")
    assert study.time_keys == ("rear_exit_time_s",)
    times = study.values["ground_contact_time_s"]
    assert any(abs(t / dt - round(t / dt)) > 1e-6 for t, dt in zip(times, study.dts))   # not multiples of dt
    assert study.status["ground_contact_time_s"] == "ok" and 0.7 < study.order["roll_at_contact_deg"] < 1.3


def test_a_bad_step_events_value_names_the_choices(capsys):
    assert main(["run", "--set", "step_events=half"]) == 2
    err = capsys.readouterr().err
    assert "step_events = 'half' (--set): expected row (0), fraction (1) or auto (2)" in err
    assert main(["run", "--set", "step_events=3"]) == 2
    assert "step_events = 3 (--set): expected row (0), fraction (1) or auto (2)" in capsys.readouterr().err
    assert math.isclose(load_params(sets={"step_events": "Fraction"}).values["step_events"], 1.0)
