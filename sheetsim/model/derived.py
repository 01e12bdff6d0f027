"""The derived parameters: values computed once from the inputs (formula cells on the
Parameters sheet, docs/model.md §3.0), and the body-frame corner positions they give."""
from __future__ import annotations

from ..expr import Param, Pi, TableAt, TableRows
from .columns import ModelBuilder

CORNERS = ("fl", "fr", "rl", "rr")
P = Param


def derived(m: ModelBuilder) -> dict:
    """Parameters computed once from the inputs (formula cells on the Parameters sheet)."""
    g = P("g")
    b_cg = m.derive("b_cg", P("wheelbase") - P("a_cg"), "m", "c.g. ahead of the rear axle")
    m.derive("m_body", P("mass") - 2 * P("m_wheel_f") - 2 * P("m_wheel_r"), "kg",
             "Body (sprung) mass: vehicle less four wheels")
    half_tf, half_tr = P("track_f") / 2, P("track_r") / 2
    m.derive("I_roll_body", P("I_roll") - 2 * P("m_wheel_f") * half_tf ** 2 - 2 * P("m_wheel_r") * half_tr ** 2,
             "kg m^2", "Roll inertia the body carries: whole vehicle less the wheels' motion along their paths")
    m.derive("I_pitch_body", P("I_pitch") - 2 * P("m_wheel_f") * P("a_cg") ** 2 - 2 * P("m_wheel_r") * b_cg ** 2,
             "kg m^2", "Pitch inertia the body carries: whole vehicle less the wheels' motion along their paths")
    m.derive("preload_f", P("m_body") * g * b_cg / P("wheelbase") / 2, "N",
             "Front spring force at ride height (static equilibrium)")
    m.derive("preload_r", P("m_body") * g * P("a_cg") / P("wheelbase") / 2, "N",
             "Rear spring force at ride height (static equilibrium)")
    m.derive("k_s_r_eff", P("arb_factor_r") * P("k_s_r"), "N/m", "Rear ride stiffness with the anti-roll bar")
    for axle in "fr":
        m.derive(f"r_free_{axle}", P("tyre_radius") + (P(f"preload_{axle}") + P(f"m_wheel_{axle}") * g)
                 / P(f"k_tyre_{axle}"), "m", f"Unloaded tyre radius, {'front' if axle == 'f' else 'rear'} "
                 "(ride radius plus static compression)")
    m.derive("speed_ms", P("speed_kmh") / 3.6, "m/s", "Entry speed")
    m.derive("x_start", -P("a_cg") + TableAt("ramp_profile", "distance", 1.0), "m",
             "c.g. X at t = 0: the front axle over the ramp toe")
    m.derive("z_start", P("tyre_radius") + P("h_cg") + P("initial_height"), "m", "c.g. height at t = 0")
    # a named constant, so no long literal sits in the Simulation formulas
    m.derive("deg_per_rad", 180 / Pi(), "deg/rad", "Degrees per radian, 180/pi")
    m.derive("init_p", P("initial_roll_rate") / P("deg_per_rad"), "rad/s", "Roll rate at t = 0")
    m.derive("init_q", P("initial_pitch_rate") / P("deg_per_rad"), "rad/s", "Pitch rate at t = 0")
    # the lip is the table's last row, however many rows it has: the table's length is
    # data, so editing the ramp profile needs no new model (nor a new compiled loop)
    m.derive("ramp_length", TableAt("ramp_profile", "distance", TableRows("ramp_profile", "distance")), "m",
             "Ramp length: distance of the launch lip (last table row)")
    m.derive("ramp_y", P("ramp_side") * (P("track_f") / 2 + P("ramp_offset_y")), "m",
             "Ramp strip centre, ground Y")
    m.derive("ramp_half_width", P("ramp_width") / 2, "m", "Half the ramp width")
    out = {"x_start": P("x_start"), "z_start": P("z_start"), "init_p": P("init_p"), "init_q": P("init_q")}
    for c in CORNERS:
        front = c[0] == "f"
        out[f"bx_{c}"] = P("a_cg") if front else -b_cg
        half = half_tf if front else half_tr
        out[f"by_{c}"] = half if c[1] == "l" else -half
    return out
