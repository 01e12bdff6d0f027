"""Physics invariants, each checked against a number (analytic or the scheme's own)."""
from __future__ import annotations

import math

import numpy as np
import pytest

import sheetsim
from sheetsim.engine import derived_values

from helpers import flat_ground, symmetric

DISPLACEMENTS = ["x", "y", "z", "roll", "pitch", "s_fl", "s_fr", "s_rl", "s_rr"]


def test_parked_car_on_flat_ground_does_not_move(convertible):
    ps = flat_ground(convertible, speed_kmh=0.0, t_end=2.0)
    df = sheetsim.simulate(ps)
    drift = (df[DISPLACEMENTS] - df[DISPLACEMENTS].iloc[0]).abs().to_numpy().max()
    assert drift < 1e-9
    assert df.on_ramp_fl.max() == 0.0          # the ramp really is out of the way


def test_rolling_car_on_flat_ground_stays_at_ride_height(convertible):
    df = sheetsim.simulate(flat_ground(convertible, t_end=2.0))
    vertical = ["z", "roll", "pitch", "s_fl", "s_fr", "s_rl", "s_rr", "y"]
    assert (df[vertical] - df[vertical].iloc[0]).abs().to_numpy().max() < 1e-9
    # with a frictionless ground nothing slows it: x is exactly speed * t in the scheme
    v0 = convertible["speed_kmh"] / 3.6
    assert np.allclose(df.x - df.x.iloc[0], v0 * df.t, rtol=0, atol=1e-9)


def test_free_flight_system_cg_is_ballistic(convertible):
    """Well above the ground, the c.g. of body plus wheels follows the scheme's discrete
    ballistic solution exactly, whatever the suspension does inside."""
    # symmetric, so the wheels dropping to full extension do not pitch the body
    ps = symmetric(flat_ground(convertible, initial_height=5.0, t_end=0.6))
    df = sheetsim.simulate(ps)
    p = derived_values(ps)
    assert df[[f"tyre_fz_{c}" for c in ("fl", "fr", "rl", "rr")]].to_numpy().max() == 0.0
    wheels = sum(p[f"m_wheel_{c[0]}"] * df[f"wz_{c}"] for c in ("fl", "fr", "rl", "rr"))
    z_sys = (p["m_body"] * df.z + wheels) / p["mass"]
    n = np.arange(len(df))
    dt, g = ps["dt"], ps["g"]
    expected = z_sys.iloc[0] - g * dt * dt * n * (n - 1) / 2      # v0 = 0: z_n = z_0 - g dt^2 n(n-1)/2
    assert np.max(np.abs(z_sys - expected)) < 1e-9
    assert df.s_fl.iloc[-1] < -convertible["d_e_f"]                # the wheels did drop to full extension


def test_free_flight_rates_stay_constant(convertible):
    ps = symmetric(flat_ground(convertible, initial_height=5.0, t_end=0.5, initial_roll_rate=120.0,
                               initial_pitch_rate=-40.0))
    df = sheetsim.simulate(ps)
    assert np.max(np.abs(df.roll_rate_deg - 120.0)) < 1e-9
    assert np.max(np.abs(df.pitch_rate_deg + 40.0)) < 1e-9
    # and the angles advance linearly with them
    assert np.allclose(df.roll_deg, 120.0 * df.t, atol=1e-9)


def test_mirrored_ramp_gives_same_pitch_and_negated_roll(convertible):
    left = sheetsim.simulate(convertible)
    right = sheetsim.simulate(convertible.with_values(ramp_side=-1))
    assert np.max(np.abs(left.roll + right.roll)) < 1e-9
    assert np.max(np.abs(left.pitch - right.pitch)) < 1e-9
    assert np.max(np.abs(left.y + right.y)) < 1e-9
    assert np.max(np.abs(left.s_fl - right.s_fr)) < 1e-9
    a, b = sheetsim.summarize(left), sheetsim.summarize(right)
    assert b["roll_at_contact_deg"] == pytest.approx(-a["roll_at_contact_deg"], abs=1e-6)
    assert b["peak_roll_rate_on_ramp_deg_s"] == pytest.approx(a["peak_roll_rate_on_ramp_deg_s"], abs=1e-6)


def _energy(df, p):
    """Kinetic (body along/across its axis, rotation, wheels along their paths) plus
    potential (gravity, springs, tyres)."""
    ez = df[["ez_x", "ez_y", "ez_z"]].to_numpy()
    v = df[["vx", "vy", "vz"]].to_numpy()
    v_along = (v * ez).sum(1)
    kinetic = (0.5 * p["m_body"] * v_along ** 2 + 0.5 * p["mass"] * ((v * v).sum(1) - v_along ** 2)
               + 0.5 * p["I_roll_body"] * df.roll_rate ** 2 + 0.5 * p["I_pitch_body"] * df.pitch_rate ** 2)
    potential = p["m_body"] * p["g"] * df.z
    for c in ("fl", "fr", "rl", "rr"):
        a, s = c[0], df[f"s_{c}"]
        k_s = p["k_s_f"] if a == "f" else p["k_s_r_eff"]
        kinetic = kinetic + 0.5 * p[f"m_wheel_{a}"] * (v_along + df[f"sv_{c}"]) ** 2
        potential = (potential + p[f"m_wheel_{a}"] * p["g"] * df[f"wz_{c}"] + p[f"preload_{a}"] * s
                     + 0.5 * k_s * s ** 2 + 0.5 * (p[f"k_e_{a}"] - k_s) * np.minimum(s + p[f"d_e_{a}"], 0) ** 2
                     + 0.5 * (p[f"k_t_{a}"] - k_s) * np.maximum(s - p[f"d_t_{a}"], 0) ** 2
                     + 0.5 * p[f"k_tyre_{a}"] * np.maximum(df[f"pen_{c}"], 0) ** 2)
    return kinetic.to_numpy(), potential.to_numpy()


def test_energy_bounded_without_dampers_or_velocity_constraint(convertible):
    ps = convertible.with_values(c_n_f=0.0, c_t_f=0.0, c_n_r=0.0, p_max_f=1.0, p_max_r=1.0)
    df = sheetsim.simulate(ps)
    kinetic, potential = _energy(df, derived_values(ps))
    energy = kinetic + potential
    on_ramp = (df.exited == 0).to_numpy()
    deviation = np.abs(energy[on_ramp] - energy[0])
    assert deviation.max() < 0.01 * kinetic[0]
    # no drift: the last tenth of the traversal is no further off than the whole
    tail = deviation[int(0.9 * deviation.size):]
    assert tail.mean() < 0.005 * kinetic[0]
    # and the model with its dampers does lose energy on the ramp
    damped = sheetsim.simulate(convertible)
    k2, p2 = _energy(damped, derived_values(convertible))
    last = int(np.flatnonzero((damped.exited == 0).to_numpy())[-1])
    assert (k2 + p2)[last] < (k2 + p2)[0] - 0.01 * k2[0]


def test_heave_rings_at_the_two_mass_natural_frequencies(convertible):
    """Symmetric car, dampers off, dropped 5 mm: body bounce and wheel hop at the
    eigenfrequencies of the two-mass heave model, within the FFT's resolution."""
    ps = symmetric(flat_ground(convertible, speed_kmh=0.0, initial_height=0.005, t_end=40.0,
                               c_n_f=0.0, c_t_f=0.0, c_n_r=0.0))
    df = sheetsim.simulate(ps)
    p = derived_values(ps)
    assert (df[[f"pen_{c}" for c in ("fl", "fr", "rl", "rr")]].to_numpy().min()) > 0   # never leaves the ground
    M, m, k, kt = p["m_body"] / 4, ps["m_wheel_f"], ps["k_s_f"], ps["k_tyre_f"]
    # det([[k - M w^2, -k], [-k, k + kt - m w^2]]) = 0
    a, b, c = M * m, -(M * (k + kt) + m * k), k * kt
    roots = sorted(math.sqrt((-b + s * math.sqrt(b * b - 4 * a * c)) / (2 * a)) / (2 * math.pi) for s in (-1, 1))
    signal = df.z.to_numpy() - df.z.mean()
    spectrum = np.abs(np.fft.rfft(signal * np.hanning(signal.size)))
    freqs = np.fft.rfftfreq(signal.size, ps["dt"])

    def peak_near(f0):
        window = (freqs > 0.7 * f0) & (freqs < 1.3 * f0)
        i = np.flatnonzero(window)[np.argmax(spectrum[window])]
        y0, y1, y2 = np.log(spectrum[i - 1: i + 2])          # parabolic interpolation of the peak
        return freqs[i] + 0.5 * (y0 - y2) / (y0 - 2 * y1 + y2) * (freqs[1] - freqs[0])

    body, hop = roots
    assert peak_near(body) == pytest.approx(body, rel=0.003)
    wheel = df.s_fl.to_numpy() - df.s_fl.mean()
    spectrum = np.abs(np.fft.rfft(wheel * np.hanning(wheel.size)))
    assert peak_near(hop) == pytest.approx(hop, rel=0.003)


def test_finite_differences_of_positions_match_velocities(convertible):
    df = sheetsim.simulate(convertible)
    dt = convertible["dt"]
    on = (df.exited == 0).to_numpy()[1:]
    # the scheme's own identity: x_n = x_{n-1} + v_{n-1} dt
    for pos, vel in (("x", "vx"), ("z", "vz"), ("roll", "roll_rate"), ("s_fl", "sv_fl")):
        fd = np.diff(df[pos].to_numpy()) / dt
        assert np.max(np.abs(fd - df[vel].to_numpy()[:-1])) < 1e-9 * max(1.0, np.abs(df[vel]).max())
    # wheel centres move as the kinematics say (rigid body plus travel), to O(dt)
    for c in ("fl", "rr"):
        for axis in ("x", "z"):
            fd = np.diff(df[f"w{axis}_{c}"].to_numpy()) / dt
            v = df[f"vw{axis}_{c}"].to_numpy()[1:]
            assert np.max(np.abs(fd - v)[on]) < 0.02


def test_halving_dt_converges(convertible):
    rolls = [sheetsim.summarize(sheetsim.simulate(convertible.with_values(dt=dt)))["roll_at_contact_deg"]
             for dt in (0.001, 0.0005, 0.00025, 0.000125)]
    steps = np.abs(np.diff(rolls))
    # the observed order of each halving, log2 of the ratio of successive changes: 0.81 and 0.74
    # measured (commit 69f49b2; first order in the limit, not yet asymptotic at these dt).  The
    # band catches a change of scheme or of event handling either way, and a loss of convergence.
    orders = np.log2(steps[:-1] / steps[1:])
    assert ((0.65 < orders) & (orders < 0.95)).all(), orders
    assert np.all(np.diff(rolls) > 0)                              # monotone, from below
