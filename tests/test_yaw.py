"""Closed-form checks of tyre friction and yaw (issue 31 part 5): a car sliding sideways to
rest, a known friction couple's yaw acceleration at 0 and 180 deg of roll, the mirror."""
from __future__ import annotations

import numpy as np
import pytest

import sheetsim
from sheetsim.params import load_params

from helpers import flat_ground

# the suspension and tyres locked (stiff enough that the car barely rolls on them)
LOCKED = {f"{k}_{a}": 2e7 for k in ("k_s", "k_t", "k_e", "k_tyre") for a in "fr"}
LOCKED.update(arb_factor_r=1.0, d_e_f=0.001, d_e_r=0.001, d_t_f=0.001, d_t_r=0.001)


@pytest.mark.parametrize("yaw_on", [0.0, 1.0])
def test_a_car_sliding_sideways_stops_in_v2_over_2_mu_g(convertible, yaw_on):
    v0 = 5.0
    ps = flat_ground(convertible, speed_kmh=0.0, initial_vy=v0, friction_on=1.0, yaw_on=yaw_on, t_end=0.8,
                     dt=0.0002, **LOCKED)
    df = sheetsim.simulate(ps)
    assert df.y.max() == pytest.approx(v0 ** 2 / (2 * ps["mu_tyre"] * ps["g"]), rel=0.01)
    assert df.roll_deg.abs().max() < 3.0


def test_a_friction_couple_turns_the_car_at_m_over_i_yaw_on_its_wheels(convertible):
    """All four tyres slide sideways: their forces -mu N at the axles' unequal loads (wheel
    masses at unequal arms a_cg, b_cg) are a couple about Z; at rest, level, no gyroscopic term."""
    ps = flat_ground(convertible, speed_kmh=0.0, initial_vy=3.0, friction_on=1.0, yaw_on=1.0, t_end=0.01)
    row = sheetsim.simulate(ps).iloc[0]
    n = {c: row[f"tyre_fz_{c}"] for c in ("fl", "fr", "rl", "rr")}
    couple = sum(row[f"rx_{c}"] * -ps["mu_tyre"] * n[c] for c in n)        # rx Fy, Fy = -mu N (sliding +Y)
    assert abs(couple) > 1.0
    assert row.moment_z_total == pytest.approx(couple, rel=1e-9)
    assert row.yaw_acc == pytest.approx(couple / ps["I_yaw"], rel=1e-9)


def test_a_friction_couple_turns_the_car_at_m_over_i_yaw_on_its_roof(convertible):
    """Upside down (roll 180 deg) the body axis is -Z: a yaw moment about ground Z still gives
    yaw_acc = M_z/I_yaw, here the hull's ground friction as it lands sliding sideways."""
    ps = flat_ground(convertible, speed_kmh=0.0, initial_vy=3.0, initial_roll=180.0, initial_height=0.3,
                     slide_on=1.0, yaw_on=1.0, t_end=0.5)
    df = sheetsim.simulate(ps)
    n = df[[c for c in df.columns if c.startswith("bp_n_")]].sum(axis=1).to_numpy()
    first = int(np.argmax(n > 0))
    # falling, it only pitches a little (the hanging wheels): no roll or yaw rate yet
    assert first > 0 and (df[["roll_rate", "yaw_rate"]].iloc[first - 1].abs() < 1e-12).all()
    assert abs(df.pitch.iloc[first]) < 1e-3
    row = df.iloc[first]
    assert abs(row.moment_z_total) > 1.0
    assert row.yaw_acc == pytest.approx(row.moment_z_total / ps["I_yaw"], rel=1e-3)


# the mirrored ramp gives the mirrored run to the bit: with an extension force the corner
# sums add left and right first (reductions.mirror_sum), so swapping sides is exact; a left-to-right
# sum rounded differently once mirrored, and the both-on run amplified that 1 ulp to 1e-6 of
# the drift (docs/model.md §10.5)
@pytest.mark.parametrize("vehicle,switches", [("convertible", {"friction_on": 1.0}), ("convertible", {"yaw_on": 1.0}),
                                              ("suv", {"friction_on": 1.0}),
                                              ("convertible", {"friction_on": 1.0, "yaw_on": 1.0}),
                                              ("midsize", {"friction_on": 1.0, "yaw_on": 1.0}),
                                              ("suv", {"friction_on": 1.0, "yaw_on": 1.0})])
def test_the_mirrored_ramp_mirrors_drift_and_yaw(vehicle, switches):
    base = load_params(vehicle).with_values(tyre_limit="stiff", t_end=1.2, **switches)
    left, right = sheetsim.simulate(base), sheetsim.simulate(base.with_values(ramp_side=-1.0))
    for name, sign in (("y", -1), ("yaw", -1), ("roll", -1), ("pitch", 1), ("x", 1), ("vy", -1), ("yaw_rate", -1)):
        a, b = left[name].to_numpy(), sign * right[name].to_numpy()
        assert np.allclose(a, b, rtol=1e-9, atol=1e-9 * np.abs(a).max()), name
        if "friction_on" in switches:
            assert np.array_equal(a, b), name              # and to the bit
    assert np.abs(left.y).max() > 0.02
