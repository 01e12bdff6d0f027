"""The paper's observations, reproduced by the bundled templates (each a number)."""
from __future__ import annotations

import pytest
from scipy.signal import find_peaks

import sheetsim
from sheetsim.params import load_params


@pytest.fixture(scope="module")
def convertible_run(convertible):
    frame = sheetsim.simulate(convertible)
    return frame, sheetsim.summarize(frame)


def test_convertible_leaves_the_ramp_at_about_0_28_s(convertible_run):
    _, s = convertible_run
    assert s["ramp_exit_time_s"] == pytest.approx(0.28, abs=0.02)
    assert s["rear_exit_time_s"] > s["ramp_exit_time_s"]


def test_two_roll_rate_peaks_on_the_ramp(convertible_run):
    """Sections A-B and E-F of the paper's Figure 4: the front-left wheel bottoming on the
    first stage, then on the second, steeper stage."""
    frame, _ = convertible_run
    on_ramp = frame[frame.exited == 0]
    peaks, props = find_peaks(on_ramp.roll_rate_deg.to_numpy(), prominence=15, distance=30)
    assert len(peaks) == 2
    t = on_ramp.t.to_numpy()[peaks]
    assert t[1] - t[0] > 0.1
    # the second peak comes after the front-left wheel reaches the second stage
    stage_2 = load_params("convertible").tables["ramp_profile"]["distance"][-2]
    x_fl = on_ramp.wx_fl.to_numpy()[peaks]
    assert x_fl[0] < stage_2 < x_fl[1]


def test_front_left_stop_then_rear_right(convertible_run):
    _, s = convertible_run
    order = [x["corner"] for x in s["stops_reached"]]
    assert order[:2] == ["fl", "rr"]
    assert s["stop_time_fl_s"] < s["stop_time_rr_s"] < s["ramp_exit_time_s"]


def test_raising_pitch_inertia_lowers_roll_at_contact(convertible):
    rolls = [sheetsim.summarize(sheetsim.simulate(convertible.with_values(I_pitch=convertible["I_pitch"] * f)))
             ["roll_at_contact_deg"] for f in (0.85, 1.0, 1.15)]
    assert rolls[0] > rolls[1] + 1.0 and rolls[1] > rolls[2] + 1.0


def test_rolls_onto_its_roof_before_first_ground_contact(convertible_run):
    """The paper's fact is 'the vehicle rolls onto its roof' (its text gives no number; Figures 13
    and 18 plot the angle): at first ground contact the roof faces the ground, a roll within 90
    degrees of upside down.  The value itself (193.85 deg at 1 ms) is a regression value,
    tests/test_dt_study.py."""
    _, s = convertible_run
    assert abs(s["roll_at_contact_deg"] - 180) < 90
    assert s["ground_contact_time_s"] > s["ramp_exit_time_s"]


def test_suv_suspension_travel_speed_exceeds_4_m_s():
    frame = sheetsim.simulate(load_params("suv"))
    s = sheetsim.summarize(frame)
    assert s["max_wheel_speed_m_s"] > 4.0
    before_contact = frame[frame.ground_contact == 0]
    travel_speeds = before_contact[["sv_fl", "sv_fr", "sv_rl", "sv_rr"]].abs().to_numpy().max()
    assert travel_speeds == pytest.approx(s["max_wheel_speed_m_s"])


def test_suv_pitch_inertia_corridor_narrows_roll(convertible):
    """The paper varied the SUV's estimated pitch inertia by +-15%: higher inertia, lower roll."""
    suv = load_params("suv")
    rolls = [sheetsim.summarize(sheetsim.simulate(suv.with_values(I_pitch=suv["I_pitch"] * f)))["roll_at_contact_deg"]
             for f in (0.85, 1.0, 1.15)]
    assert rolls[0] > rolls[1] > rolls[2]
