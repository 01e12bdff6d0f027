"""The energy check of issue 31 part 5: on flat ground with the dampers off, the total energy
(kinetic, potential, springs and tyres) is conserved without friction and never rises with it,
and what it loses is the tyre friction's work.

The energy is the model's own (docs/model.md §4.2): along the suspension path the body's sprung
mass and each wheel's mass with its own speed along the path, across it the whole vehicle with
the c.g.'s speed; the body's rotation with I_roll_body and I_pitch_body (and I_yaw); gravity on
the body at its c.g. and on each wheel at its centre; the trilinear springs' and the tyres'
stored energy.  The scheme (semi-implicit Euler) and the model's neglected centripetal terms
(§4.4) make it conserved to O(dt), not exactly: the frictionless run measures how well."""
from __future__ import annotations

import numpy as np
import pytest

import sheetsim
from sheetsim.engine import derived_values

from helpers import flat_ground

CORNERS = ("fl", "fr", "rl", "rr")
NO_DAMPERS = {"c_n_f": 0.0, "c_t_f": 0.0, "c_n_r": 0.0}


def energy(ps, df) -> np.ndarray:
    d = derived_values(ps)
    m, mb, g = ps["mass"], d["m_body"], ps["g"]
    v = df[["vx", "vy", "vz"]].to_numpy()
    ez = df[["ez_x", "ez_y", "ez_z"]].to_numpy()
    p, q, r, th = (df[k].to_numpy() for k in ("roll_rate", "pitch_rate", "yaw_rate", "pitch"))
    psi = df["yaw"].to_numpy()
    # the angular velocity in ground axes (docs/model.md §10.2; yaw 0 when yaw_on is 0)
    om = np.stack([p * np.cos(psi) * np.cos(th) + q * np.sin(psi), p * np.sin(psi) * np.cos(th) - q * np.cos(psi),
                   p * np.sin(th) + r], axis=1)
    along = (v * ez).sum(1)
    e = 0.5 * mb * along ** 2 + 0.5 * m * ((v * v).sum(1) - along ** 2) + mb * g * df.z.to_numpy()
    if ps["yaw_on"] > 0:
        wb = df[["omega_b_x", "omega_b_y", "omega_b_z"]].to_numpy()
        e += 0.5 * (d["I_roll_body"] * wb[:, 0] ** 2 + d["I_pitch_body"] * wb[:, 1] ** 2 + ps["I_yaw"] * wb[:, 2] ** 2)
    else:
        e += 0.5 * d["I_roll_body"] * p ** 2 + 0.5 * d["I_pitch_body"] * q ** 2
    for c in CORNERS:
        a = c[0]
        arm = df[[f"rx_{c}", f"ry_{c}", f"rz_{c}"]].to_numpy()
        wheel = along + (np.cross(om, arm) * ez).sum(1) + df[f"sv_{c}"].to_numpy()
        e += 0.5 * ps[f"m_wheel_{a}"] * wheel ** 2 + ps[f"m_wheel_{a}"] * g * df[f"wz_{c}"].to_numpy()
        e += 0.5 * ps[f"k_tyre_{a}"] * np.maximum(df[f"pen_{c}"].to_numpy(), 0.0) ** 2
        s = df[f"s_{c}"].to_numpy()
        k_s = ps["k_s_f"] if a == "f" else d["k_s_r_eff"]
        k_e, k_t, d_e, d_t = (ps[f"{k}_{a}"] for k in ("k_e", "k_t", "d_e", "d_t"))
        # the integral from 0 to s of the trilinear spring force (docs/model.md §5.3)
        e += (d[f"preload_{a}"] * s + 0.5 * k_s * s ** 2 + 0.5 * (k_e - k_s) * np.minimum(s + d_e, 0.0) ** 2
              + 0.5 * (k_t - k_s) * np.maximum(s - d_t, 0.0) ** 2)
    return e


@pytest.fixture(scope="module")
def convertible():
    return sheetsim.load_params("convertible")


def test_without_friction_the_energy_is_conserved_to_the_schemes_order(convertible):
    """A roll set going on flat ground: the energy stays within 1 % of the kinetic energy given."""
    ps = flat_ground(convertible, speed_kmh=0.0, initial_roll_rate=60.0, t_end=1.0, dt=0.0002, **NO_DAMPERS)
    df = sheetsim.simulate(ps)
    e = energy(ps, df)
    given = 0.5 * derived_values(ps)["I_roll_body"] * np.radians(60.0) ** 2
    assert df.roll_deg.abs().max() > 4.0                                    # it did roll on its springs
    assert np.abs(e - e[0]).max() < 0.01 * given


@pytest.mark.parametrize("yaw_on", [0.0, 1.0])
def test_on_a_sideways_slide_the_energy_never_rises_and_falls_by_the_frictions_work(convertible, yaw_on):
    ps = flat_ground(convertible, speed_kmh=0.0, initial_vy=5.0, friction_on=1.0, yaw_on=yaw_on, t_end=1.0,
                     dt=0.0002, **NO_DAMPERS)
    df = sheetsim.simulate(ps)
    e = energy(ps, df)
    given = 0.5 * ps["mass"] * 5.0 ** 2
    rise = e - np.minimum.accumulate(e)                                      # above the lowest so far
    assert rise.max() < 1e-3 * given                                        # measured 0.9 J / 4.8 J of 16 kJ
    assert e[0] - e[-1] > 0.9 * given                                       # the slide's energy is gone
    power = sum(df[f"fric_f_{c}"].to_numpy() * df[f"fric_v_{c}"].to_numpy() for c in CORNERS)
    assert (power <= 0).all()                                               # friction only takes
    work = np.concatenate([[0.0], np.cumsum(power[1:]) * ps["dt"]])
    assert e[-1] - e[0] == pytest.approx(work[-1], rel=0.03)                # measured 1.8 %
