"""Beyond the paper: the limits the paper names, as switches that are off in the paper
configuration (docs/model.md, "Extensions").

Each switch guards its effect with IF(switch, with, without), so with every switch off the
paper's columns compute exactly what they computed before the extension existed.
"""
from __future__ import annotations

from ..expr import Abs, And, If, Match, Max, Or, Param, Sqrt, TableAt
from . import yaw as yaw_dof
from .columns import m_prev
from .reductions import total

P = Param


def any_force():
    """Any extension force: drag and lift, rolling resistance, the arm, the ground, tyre friction."""
    return Or(P("aero_on") > 0, P("rr_coefficient") > 0, P("arm_on") > 0, P("slide_on") > 0, P("friction_on") > 0)


def at_wheels():
    """A force at a wheel or through its arm: its part along the suspension path is the wheel's."""
    return Or(P("rr_coefficient") > 0, P("friction_on") > 0, P("arm_on") > 0)


def on_body():
    """A force on the body itself: its part along the suspension path is the body's alone."""
    return Or(P("aero_on") > 0, P("slide_on") > 0)


def when_on(switch: str, value):
    """``value`` while the extension ``switch`` is on, else 0: for its forces' share of a total
    that other extensions also make, so that a loop specialised with the switch off computes
    nothing the forces rest on (their geometry and velocities, a ramp lookup).  Off, its
    forces are zeros: the total differs at most in the sign of a zero."""
    return If(P(switch) > 0, value, 0)


def path_parts(m, c: str, rolling, friction, arm, ez):
    """The components along the suspension path e_z of the forces at wheel c: rolling
    resistance and tyre friction (Fx, Fy, Fz) at its tyre, and (front) the arm/ramp contact,
    which reaches the body through the wheel's suspension; returns (wheel's, arm's or None)."""
    fx, fy, fz = friction[:3]
    wheel = m.col(f"ext_fa_{c}", If(Or(P("rr_coefficient") > 0, P("friction_on") > 0),
                                    (rolling + fx) * ez[0] + fy * ez[1] + fz * ez[2], 0),
                  "N", f"Rolling resistance and tyre friction at wheel {c}, component along the suspension path "
                  "(extensions)")
    if arm is None:
        return wheel, None
    along = m.col(f"arm_fa_{c}", If(P("arm_on") > 0, arm[0] * ez[0] + arm[1] * ez[2], 0), "N",
                  f"Arm/ramp contact force {c}, component along the suspension path (into wheel {c})")
    return wheel, along


def moment_of(r, g, ez):
    """r x (g e_z) in ground axes, for a force g along the suspension path at r."""
    (rx, ry, rz), (ex, ey, ez_) = r, ez
    return g * (ry * ez_ - rz * ey), g * (rz * ex - rx * ez_), g * (rx * ey - ry * ex)


def moment_of_force(r, f):
    """r x f in ground axes."""
    (rx, ry, rz), (fx, fy, fz) = r, f
    return ry * fz - rz * fy, rz * fx - rx * fz, rx * fy - ry * fx


def arch_force(m, c: str, s, sv_prev):
    """Wheel/arch contact: past the arch clearance the tyre meets the body, a stiff contact
    with its own damping (distinct from the bump stop)."""
    axle = c[0]
    over = s - P(f"arch_clearance_{axle}")
    # a contact only pushes: the damping of a wheel moving away fast may not pull it back
    push = Max(0, P("k_arch") * over + P("c_arch") * sv_prev)
    return m.state(f"arch_{c}", If(P("arch_on") > 0, If(over > 0, P("k_arch") * over, 0), 0),
                   If(P("arch_on") > 0, If(over > 0, push, 0), 0),
                   "N", f"Wheel/arch contact force {c} (extension arch_on; + pushes wheel and body apart, never pulls)")


def rolling_resistance(m, c: str, fz, vwx):
    """A coefficient times the tyre's normal force, against the wheel's forward motion."""
    sign = If(vwx > 0, 1.0, If(vwx < 0, -1.0, 0.0))
    return m.col(f"rolling_fx_{c}", If(P("rr_coefficient") > 0, -(P("rr_coefficient") * fz * sign), 0), "N",
                 f"Rolling resistance at wheel {c}, ground X (extension rr_coefficient)")


def aerodynamics(m, pitch, vx_prev, sp, cp):
    """Drag and lift from tables against pitch angle, acting at the centre of pressure on
    the body's x axis; returns (Fx, Fz, moment about ground Y) columns."""
    pitch_deg = pitch * P("deg_per_rad")
    seg = m.col("aero_seg", Match("aero", "pitch_deg", pitch_deg), "-", "Aero table segment at this pitch")
    p0, p1 = TableAt("aero", "pitch_deg", seg), TableAt("aero", "pitch_deg", seg + 1)
    frac = m.col("aero_frac", (pitch_deg - p0) / (p1 - p0), "-", "Position in the aero table segment")

    def at(field):
        a, b = TableAt("aero", field, seg), TableAt("aero", field, seg + 1)
        return a + frac * (b - a)

    cd = m.col("aero_cd", at("cd"), "-", "Drag coefficient at this pitch")
    cl = m.col("aero_cl", at("cl"), "-", "Lift coefficient at this pitch")
    x_cp = m.col("aero_x_cp", at("x_cp"), "m", "Centre of pressure on the body x axis, from the c.g.")
    q = m.col("aero_q", 0.5 * P("air_density") * P("frontal_area"), "N s^2/m^2", "1/2 rho A")
    # air at rest: the relative wind is minus the c.g. velocity (previous row, explicit)
    def drag(v):
        return If(P("aero_on") > 0, -(q * cd * v * Abs(v)), 0)

    def lift(v):
        return If(P("aero_on") > 0, q * cl * v * v, 0)

    v0 = P("speed_ms")
    fx = m.state("aero_fx", drag(v0), drag(vx_prev), "N", "Aerodynamic drag, ground X (extension aero_on)")
    fz = m.state("aero_fz", lift(v0), lift(vx_prev), "N", "Aerodynamic lift, vertical (extension aero_on)")
    # r_cp = x_cp (cos pitch, 0, sin pitch): M_Y = r_z F_x - r_x F_z
    my = m.col("aero_my", If(P("aero_on") > 0, x_cp * sp * fx - x_cp * cp * fz, 0), "N m",
               "Aerodynamic moment about the c.g., ground Y (+ nose down)")
    return fx, fz, my


def arm_contact(m, c: str, x, y, z, att, bx, by):
    """Suspension-arm/ramp contact: a body point per front corner (the lower arm, inboard of
    and below the wheel centre) meets the ramp surface with its own stiffness; the force,
    along the surface normal, goes into the body.  Returns (Fx, Fz, rx, ry, rz)."""
    sr, cr, sp, cp, sy, cy = att
    inward = -1.0 if c[1] == "l" else 1.0
    bx = bx + P("arm_dx")
    by = by + inward * P("arm_inset")
    bz = P("arm_dz") - P("h_cg")
    z1 = by * sr + bz * cr
    x0, y0 = yaw_dof.turn(bx * cp - z1 * sp, by * cr - bz * sr, sy, cy)
    rx = m.col(f"arm_rx_{c}", x0, "m", f"Lower-arm point {c} from c.g., ground X (arm extension)")
    ry = m.col(f"arm_ry_{c}", y0, "m", f"Lower-arm point {c} from c.g., ground Y")
    rz = m.col(f"arm_rz_{c}", bx * sp + z1 * cp, "m", f"Lower-arm point {c} from c.g., ground Z")
    ax_, ay_, az_ = x + rx, y + ry, z + rz
    on = m.col(f"arm_on_ramp_{c}", If(And(ax_ >= 0, ax_ <= P("ramp_length"), Abs(ay_ - P("ramp_y")) <= P("ramp_half_width")),
                                     1.0, 0.0), "-", f"1 when lower-arm point {c} is over the ramp strip")
    seg = m.col(f"arm_seg_{c}", Match("ramp_profile", "distance", ax_), "-", f"Ramp segment under arm point {c}")
    d0, d1 = TableAt("ramp_profile", "distance", seg), TableAt("ramp_profile", "distance", seg + 1)
    h0, h1 = TableAt("ramp_profile", "height", seg), TableAt("ramp_profile", "height", seg + 1)
    slope = m.col(f"arm_slope_{c}", If(on > 0, (h1 - h0) / (d1 - d0), 0), "-", f"Ramp slope under arm point {c}")
    pen = m.col(f"arm_pen_{c}", If(on > 0, h0 + (ax_ - d0) * slope, 0) - az_, "m",
                f"Lower-arm point {c} depth into the ramp (+ inside)")
    # a contact only pushes: no force while the point is outside the ramp (pen <= 0)
    fz = m.col(f"arm_fz_{c}", If(And(P("arm_on") > 0, on > 0), Max(0, P("k_arm") * pen), 0), "N",
               f"Arm/ramp contact force {c}, vertical part (extension arm_on)")
    fx = m.col(f"arm_fx_{c}", -(slope * fz), "N", f"Arm/ramp contact force {c}, horizontal part (along the normal)")
    return fx, fz, rx, ry, rz


def body_ground(m, k: int, x, y, z, att, p_prev, q_prev, omega, init_p, init_q):
    """Ground/sliding phase: body point k (table body_points) against the ground, with
    stiffness, damping (in compression) and Coulomb friction, regularised below
    slide_v_eps so that the car can come to rest.  Returns (rx, ry, rz, Fx, Fy, N)."""
    sr, cr, sp, cp, sy, cy = att
    bx, by, bz = (TableAt("body_points", f, float(k)) for f in ("x", "y", "z"))
    z1 = by * sr + bz * cr
    x0, y0 = yaw_dof.turn(bx * cp - z1 * sp, by * cr - bz * sr, sy, cy)
    rx = m.col(f"bp_rx_{k}", x0, "m", f"Body point {k} from c.g., ground X (slide extension)")
    ry = m.col(f"bp_ry_{k}", y0, "m", f"Body point {k} from c.g., ground Y")
    rz = m.col(f"bp_rz_{k}", bx * sp + z1 * cp, "m", f"Body point {k} from c.g., ground Z")
    # velocity = v + omega x r, omega = (p cos(pitch), -q, p sin(pitch))
    vel = yaw_dof.velocity((m_prev("vx"), m_prev("vy"), m_prev("vz")), omega, (rx, ry, rz),
                           (m_prev("vx") - q_prev * rz - p_prev * sp * ry, m_prev("vy") + p_prev * sp * rx - p_prev * cp * rz,
                            m_prev("vz") + p_prev * cp * ry + q_prev * rx))
    vx = m.state(f"bp_vx_{k}", P("speed_ms") - init_q * rz, vel[0], "m/s", f"Body point {k} velocity, ground X")
    vy = m.state(f"bp_vy_{k}", If(Abs(P("initial_vy")) > 0, P("initial_vy") - init_p * rz, -(init_p * rz)), vel[1], "m/s", f"Body point {k} velocity, ground Y")
    vz = m.state(f"bp_vz_{k}", init_p * ry + init_q * rx, vel[2], "m/s", f"Body point {k} velocity, vertical")
    pen = m.col(f"bp_pen_{k}", -(z + rz), "m", f"Body point {k} depth below the ground (+ inside)")
    n = m.col(f"bp_n_{k}", If(And(P("slide_on") > 0, pen > 0), Max(0, P("k_body") * pen - P("c_body") * vz), 0), "N",
              f"Ground normal force on body point {k} (extension slide_on)")
    scale = P("mu_slide") * n / Max(Sqrt(vx * vx + vy * vy), P("slide_v_eps"))
    fx = m.col(f"bp_fx_{k}", -(scale * vx), "N", f"Ground friction on body point {k}, X")
    fy = m.col(f"bp_fy_{k}", -(scale * vy), "N", f"Ground friction on body point {k}, Y")
    return rx, ry, rz, fx, fy, n


def ground_sums(m, ground):
    """The body points' ground forces summed over the points, each left to right (a column,
    and its running parts, for a long table: model.reductions): X, Y, the normal force, and
    their moments about the c.g. about ground X, Y and Z."""
    sums = (("bp_fx_sum", "N", "Ground friction on the body points, X", lambda g: g[3]),
            ("bp_fy_sum", "N", "Ground friction on the body points, Y", lambda g: g[4]),
            ("bp_n_sum", "N", "Ground normal force on the body points", lambda g: g[5]),
            ("bp_mx_sum", "N m", "Moment of the ground forces on the body points, ground X",
             lambda g: g[1] * g[5] - g[2] * g[4]),
            ("bp_my_sum", "N m", "Moment of the ground forces on the body points, ground Y (+ nose down)",
             lambda g: g[2] * g[3] - g[0] * g[5]),
            ("bp_mz_sum", "N m", "Moment of the ground forces on the body points, ground Z",
             lambda g: g[0] * g[4] - g[1] * g[3]))
    return tuple(total(m, name, (term(g) for g in ground), unit, f"{what}, summed over the points (slide extension)")
                 for name, unit, what, term in sums)
