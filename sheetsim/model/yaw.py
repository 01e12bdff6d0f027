"""Yaw as a degree of freedom (extension yaw_on, off in the paper configuration;
docs/model.md §2 and §10).

Attitude R = Rz(yaw) Ry(-pitch) Rx(roll): the paper's order with a yaw about ground Z in
front, so a body point goes to ground axes by the paper's rotation and is then turned about Z.
With yaw on the rotation is Euler's rigid body, valid at any roll (the Euler angles are
singular only at pitch +-90 deg):

    omega_b = (p + r sin(pitch), -q cos(roll) + r cos(pitch) sin(roll), q sin(roll) + r cos(pitch) cos(roll))
    I alpha_b + omega_b x (I omega_b) = M_b = R^T M           (I = diag(I_roll_body, I_pitch_body, I_yaw))
    (p', q', r') from alpha_b = E (p', q', r') + E' (p, q, r)  (E: the rates' map above)

with p, q, r the roll, pitch and yaw rates (the Euler angles' rates).  Every column built
here is IF(yaw_on, the turned value, the paper's), so with yaw_on = 0 the paper's columns
are computed exactly as before (expr/fold.py removes the turned branch).
"""
from __future__ import annotations

from ..expr import Col, Cos, If, Param, Sin
from .columns import m_prev

P = Param


def on():
    return P("yaw_on") > 0


def attitude(m, init_p, init_q):
    """Step 2: the yaw angle from the previous rate, its sine and cosine, and the previous
    row's three rates as columns (row 0: the initial ones) for Euler's equations."""
    yaw = m.state("yaw", 0, If(on(), m_prev("yaw") + m_prev("yaw_rate") * P("dt"), 0), "rad",
                  "Yaw angle (+ nose left, about ground Z; extension yaw_on)")
    for name, rate, init in (("p", "roll_rate", init_p), ("q", "pitch_rate", init_q), ("r", "yaw_rate", 0)):
        m.state(f"euler_{name}", If(on(), init, 0), If(on(), m_prev(rate), 0), "rad/s",
                f"Previous row's {rate.replace('_', ' ')} (Euler's equations, yaw_on)")
    return m.col("sin_yaw", Sin(yaw), "-", "sin(yaw)"), m.col("cos_yaw", Cos(yaw), "-", "cos(yaw)")


def turn(x0, y0, sy, cy):
    """(X, Y) of a ground-axes vector (x0, y0, .) turned by the yaw: the paper's with yaw off."""
    return If(on(), cy * x0 - sy * y0, x0), If(on(), sy * x0 + cy * y0, y0)


def omega(m, sr, cr, sp, cp, sy, cy, init_p, init_q):
    """Angular velocity in ground axes from the previous row's rates at this row's attitude."""
    p, q, r = m_prev("roll_rate"), m_prev("pitch_rate"), m_prev("yaw_rate")
    wx = m.state("omega_x", init_p, If(on(), p * (cy * cp) + q * sy, p * cp), "rad/s",
                 "Angular velocity (previous row's rates), ground X")
    wy = m.state("omega_y", -init_q, If(on(), p * (sy * cp) - q * cy, -q), "rad/s",
                 "Angular velocity (previous row's rates), ground Y")
    wz = m.state("omega_z", 0, If(on(), p * sp + r, p * sp), "rad/s",
                 "Angular velocity (previous row's rates), ground Z")
    return wx, wy, wz


def velocity(v, w, r, paper, along=None):
    """v + omega x r (+ along, a travel rate times e_z), or the paper's expression with yaw off."""
    (vx, vy, vz), (wx, wy, wz), (rx, ry, rz) = v, w, r
    turned = [vx + wy * rz - wz * ry, vy + wz * rx - wx * rz, vz + wx * ry - wy * rx]
    if along is not None:
        turned = [t + a for t, a in zip(turned, along)]
    return tuple(If(on(), t, p) for t, p in zip(turned, paper))


def body_axes(m, sr, cr, sp, cp, sy, cy):
    """The body's x and y axes in ground axes (e_z is the suspension path, ez_*)."""
    ex = (m.col("ex_x", If(on(), cy * cp, cp), "-", "Body forward axis, ground X"),
          m.col("ex_y", If(on(), sy * cp, 0), "-", "Body forward axis, ground Y"),
          m.col("ex_z", sp, "-", "Body forward axis, ground Z"))
    ey = (m.col("ey_x", If(on(), -(cy * sr * sp) - sy * cr, -(sr * sp)), "-", "Body left axis, ground X"),
          m.col("ey_y", If(on(), cy * cr - sy * sr * sp, cr), "-", "Body left axis, ground Y"),
          m.col("ey_z", sr * cp, "-", "Body left axis, ground Z"))
    return ex, ey


def dynamics(m, moments, axes, sr, cr, sp, cp, paper_roll, paper_pitch):
    """Step 5: roll, pitch and yaw accelerations (the paper's roll and pitch with yaw off)
    and the body-frame angular acceleration the wheel mounts see (None: the paper's)."""
    mx, my, mz = moments
    p, q, r = Col("euler_p"), Col("euler_q"), Col("euler_r")
    mb = [m.col(f"moment_b_{a}", If(on(), mx * e[0] + my * e[1] + mz * e[2], 0), "N m",
                f"Moment about the c.g., body {a} axis (yaw_on)") for a, e in zip("xyz", axes)]
    wb = (m.col("omega_b_x", If(on(), p + r * sp, 0), "rad/s", "Angular velocity, body x (yaw_on)"),
          m.col("omega_b_y", If(on(), -(q * cr) + r * cp * sr, 0), "rad/s", "Angular velocity, body y (yaw_on)"),
          m.col("omega_b_z", If(on(), q * sr + r * cp * cr, 0), "rad/s", "Angular velocity, body z (yaw_on)"))
    i1, i2, i3 = P("I_roll_body"), P("I_pitch_body"), P("I_yaw")
    # Euler's equations: I alpha = M - omega x (I omega), principal axes at the c.g.
    ab = (m.col("alpha_b_x", If(on(), (mb[0] + (i2 - i3) * wb[1] * wb[2]) / i1, 0), "rad/s^2",
                "Angular acceleration, body x (Euler's equations; yaw_on)"),
          m.col("alpha_b_y", If(on(), (mb[1] + (i3 - i1) * wb[2] * wb[0]) / i2, 0), "rad/s^2",
                "Angular acceleration, body y (yaw_on)"),
          m.col("alpha_b_z", If(on(), (mb[2] + (i1 - i2) * wb[0] * wb[1]) / i3, 0), "rad/s^2",
                "Angular acceleration, body z (yaw_on)"))
    # alpha_b = E (p', q', r') + E' (p, q, r): less the rates' part, then E inverted
    b1 = ab[0] - cp * q * r
    b2 = ab[1] - (sr * p * q + (cp * cr * p - sp * sr * q) * r)
    b3 = ab[2] - (cr * p * q - (sp * cr * q + cp * sr * p) * r)
    yaw_acc = m.col("yaw_acc", If(on(), (sr * b2 + cr * b3) / cp, 0), "rad/s^2",
                    "Yaw acceleration (the yaw angle's; extension yaw_on)")
    roll_acc = m.col("roll_acc", If(on(), b1 - sp * yaw_acc, paper_roll), "rad/s^2", "Roll acceleration")
    pitch_acc = m.col("pitch_acc", If(on(), sr * b3 - cr * b2, paper_pitch), "rad/s^2",
                      "Pitch acceleration (+ nose up)")
    return roll_acc, pitch_acc, yaw_acc, ab
