"""The paper's 9-degree-of-freedom corkscrew model, column by column.

Body: c.g. x, y, z, roll, pitch.  Wheels: travel s of each corner along the body's
vertical axis (+ = bump).  One row per timestep; the column groups follow the paper's
procedure, steps 1-6 (plus our outputs and events, step 7).  docs/model.md states every
equation written here; keep the two in step.

Axes: ground X forward, Y left, Z up.  Roll + = left side up, pitch + = nose up.
Body-to-ground rotation: roll about the body x axis, then pitch about the ground y axis:
    y1 = by cos(roll) - bz sin(roll),  z1 = by sin(roll) + bz cos(roll)
    X = x + bx cos(pitch) - z1 sin(pitch),  Y = y + y1,  Z = z + bx sin(pitch) + z1 cos(pitch)
"""
from __future__ import annotations

from ..expr import Abs, And, Col, Cos, If, Match, Max, Min, Or, Param, Sin, Sqrt, TableAt, flag
from . import body_contact
from .reductions import extreme, first_at, left_sum, mirror_sum
from .derived import derived as _derived
from . import extensions as ext
from . import friction
from . import yaw as yaw_dof
from . import slide_phase
from . import step_events as events
from . import suspension_tables as tables
from .columns import Model, ModelBuilder, m_prev
from .summary import summary_items

CORNERS = ("fl", "fr", "rl", "rr")
CORNER_NAMES = {"fl": "front left", "fr": "front right", "rl": "rear left", "rr": "rear right"}

P = Param


def build_model(n_rear_points: int = 6, n_body_points: int = 12) -> Model:
    """The model for rear-point and body-point tables of the given lengths (their number of
    rows is structure: columns per point); the ramp profile may have any number of rows."""
    m = ModelBuilder()
    m.table("ramp_profile", ("distance", "height"))
    m.table("rear_points", ("x", "y", "z"))
    m.table("aero", ("pitch_deg", "cd", "cl", "x_cp"))
    m.table("body_points", ("x", "y", "z"))
    for kind, key in tables.KEYS.items():
        for axle in "fr":
            m.table(tables.table(kind, axle), (key, "force"))
    d = _derived(m)
    tables.derive(m)
    events.derive(m)

    # -- step 1: previous state -----------------------------------------------------
    m.step = 1
    # t is the first column (CSV and sheet alike); it is computed from the step index, never
    # summed, so every row's time is exact in both back ends
    m.col("t", Col("step") * P("dt"), "s", "Time since the front ramp-side wheel reached the ramp toe")
    m.state("step", 0, m_prev("step") + 1, "-", "Step index")

    # -- step 2: advance one dt with the previous velocities --------------------------
    m.step = 2
    x = m.state("x", d["x_start"], m_prev("x") + m_prev("vx") * P("dt"), "m", "c.g. X (ground; ramp toe at X = 0)")
    y = m.state("y", 0, m_prev("y") + m_prev("vy") * P("dt"), "m", "c.g. Y (ground, + left)")
    z = m.state("z", d["z_start"], m_prev("z") + m_prev("vz") * P("dt"), "m", "c.g. height above ground")
    roll = m.state("roll", P("initial_roll") / P("deg_per_rad"), m_prev("roll") + m_prev("roll_rate") * P("dt"), "rad", "Roll angle (+ left side up)")
    pitch = m.state("pitch", 0, m_prev("pitch") + m_prev("pitch_rate") * P("dt"), "rad", "Pitch angle (+ nose up)")
    s = {}
    for c in CORNERS:
        s[c] = m.state(f"s_{c}", 0, m_prev(f"s_{c}") + m_prev(f"sv_{c}") * P("dt"), "m",
                       f"Suspension travel {CORNER_NAMES[c]} (+ bump, 0 at ride height)")
    sy, cy = yaw_dof.attitude(m, d["init_p"], d["init_q"])
    sr = m.col("sin_roll", Sin(roll), "-", "sin(roll)")
    cr = m.col("cos_roll", Cos(roll), "-", "cos(roll)")
    sp = m.col("sin_pitch", Sin(pitch), "-", "sin(pitch)")
    cp = m.col("cos_pitch", Cos(pitch), "-", "cos(pitch)")
    ez_x0, ez_y0 = yaw_dof.turn(-(cr * sp), -sr, sy, cy)
    ez_x = m.col("ez_x", ez_x0, "-", "Body vertical axis (suspension path), ground X component")
    ez_y = m.col("ez_y", ez_y0, "-", "Body vertical axis, ground Y component")
    ez_z = m.col("ez_z", cr * cp, "-", "Body vertical axis, ground Z component")
    # previous-row rates move the body during this step (explicit scheme)
    p_prev, q_prev = m_prev("roll_rate"), m_prev("pitch_rate")
    e_x, e_y = yaw_dof.body_axes(m, sr, cr, sp, cp, sy, cy)
    omega = yaw_dof.omega(m, sr, cr, sp, cp, sy, cy, d["init_p"], d["init_q"])
    v_prev = (m_prev("vx"), m_prev("vy"), m_prev("vz"))
    wheel = {}
    for c in CORNERS:
        bx, by = d[f"bx_{c}"], d[f"by_{c}"]
        bz = s[c] - P("h_cg")
        z1 = m.col(f"z1_{c}", by * sr + bz * cr, "m", f"Wheel centre {c}: body-frame height after roll")
        x0, y0 = yaw_dof.turn(bx * cp - z1 * sp, by * cr - bz * sr, sy, cy)
        rx = m.col(f"rx_{c}", x0, "m", f"Wheel centre {c} from c.g., ground X")
        ry = m.col(f"ry_{c}", y0, "m", f"Wheel centre {c} from c.g., ground Y")
        rz = m.col(f"rz_{c}", bx * sp + z1 * cp, "m", f"Wheel centre {c} from c.g., ground Z")
        wx = m.col(f"wx_{c}", x + rx, "m", f"Wheel centre {c}, ground X")
        wy = m.col(f"wy_{c}", y + ry, "m", f"Wheel centre {c}, ground Y")
        wz = m.col(f"wz_{c}", z + rz, "m", f"Wheel centre {c} height")
        sv_prev = m_prev(f"sv_{c}")
        # wheel velocity = c.g. velocity + omega x r + travel rate along the suspension path;
        # omega = roll rate about the pitched body x axis (cos pitch, 0, sin pitch) plus
        # pitch rate about -Y: (p cos(pitch), -q, p sin(pitch)) in ground axes
        vel = yaw_dof.velocity(v_prev, omega, (rx, ry, rz),
                               (m_prev("vx") - q_prev * rz - p_prev * sp * ry + sv_prev * ez_x,
                                m_prev("vy") + p_prev * sp * rx - p_prev * cp * rz + sv_prev * ez_y,
                                m_prev("vz") + p_prev * cp * ry + q_prev * rx + sv_prev * ez_z),
                               (sv_prev * ez_x, sv_prev * ez_y, sv_prev * ez_z))
        vwx = m.state(f"vwx_{c}", P("speed_ms") - d["init_q"] * rz, vel[0], "m/s",
                      f"Wheel centre {c} velocity, ground X")
        vwz = m.state(f"vwz_{c}", d["init_p"] * ry + d["init_q"] * rx, vel[2], "m/s",
                      f"Wheel centre {c} velocity, vertical")
        # omega x r, Y component; in row 0 the pitch, vy and sv are 0 (as bp_vy_k)
        vwy = m.state(f"vwy_{c}", If(Abs(P("initial_vy")) > 0, P("initial_vy") - d["init_p"] * rz, -(d["init_p"] * rz)),
                      vel[1],
                      "m/s", f"Wheel centre {c} velocity, ground Y (tyre friction)")
        wheel[c] = dict(rx=rx, ry=ry, rz=rz, wx=wx, wy=wy, wz=wz, vwx=vwx, vwy=vwy, vwz=vwz, sv_prev=sv_prev)

    # -- step 3: contacts ------------------------------------------------------------
    m.step = 3
    contact = {}
    for c in CORNERS:
        w, axle = wheel[c], c[0]
        on_ramp = m.col(f"on_ramp_{c}", flag(And(w["wx"] >= 0, w["wx"] <= P("ramp_length"),
                                                  Abs(w["wy"] - P("ramp_y")) <= P("ramp_half_width"))),
                        "-", f"1 when wheel {c} is over the ramp strip")
        seg = m.col(f"seg_{c}", Match("ramp_profile", "distance", w["wx"]), "-",
                    f"Ramp table segment under wheel {c}")
        d0 = TableAt("ramp_profile", "distance", seg)
        d1 = TableAt("ramp_profile", "distance", seg + 1)
        h0 = TableAt("ramp_profile", "height", seg)
        h1 = TableAt("ramp_profile", "height", seg + 1)
        slope = m.col(f"slope_{c}", If(on_ramp > 0, (h1 - h0) / (d1 - d0), 0), "-",
                      f"Surface slope dZ/dX under wheel {c} (0 on the ground)")
        surface = m.col(f"surface_{c}", If(on_ramp > 0, h0 + (w["wx"] - d0) * slope, 0), "m",
                        f"Surface height under wheel {c}")
        pen = m.col(f"pen_{c}", surface + P(f"r_free_{axle}") - w["wz"], "m",
                    f"Tyre compression {c} (+ into the surface)")
        # Fig. 5: tyre stiffness up to p_max; at p_max, add the force that in one step gives
        # the wheel the vertical velocity to travel parallel to the surface
        k, pmax, mw = P(f"k_tyre_{axle}"), P(f"p_max_{axle}"), P(f"m_wheel_{axle}")
        paper = If(pen <= 0, 0,
                   If(pen < pmax, k * pen,
                      k * pmax + Max(0, mw * (slope * w["vwx"] - w["vwz"]) / P("dt"))))
        # tyre_limit = stiff (ours): beyond p_max the rim meets the surface, a spring k_rim with
        # a damper on the approach speed (rim_damping_ratio of critical on the wheel; never
        # pulling), a force of the state alone, so it converges as dt falls
        k_rim = P(f"k_rim_{axle}")
        rim = k_rim * (pen - pmax) + 2 * P("rim_damping_ratio") * Sqrt(k_rim * mw) * (slope * w["vwx"] - w["vwz"])
        stiff = If(pen <= 0, 0, If(pen < pmax, k * pen, k * pmax + Max(0, rim)))
        # off the lip or the strip's side within the step: the force for the part still on it
        share = events.lip_share(m, c, on_ramp, w["wx"], w["vwx"], w["wy"], w["vwy"])
        fz = m.col(f"tyre_fz_{c}", If(P("tyre_limit") > 0, stiff, paper) * share,
                   "N", f"Contact force {c}, vertical part (the surface normal force's Z component)")
        # along the surface normal: horizontal part = -slope x vertical part
        f_axial = m.col(f"tyre_fa_{c}", (-(slope * fz)) * ez_x + fz * ez_z, "N",
                        f"Contact force {c}, component along the suspension path")
        contact[c] = dict(fz=fz, fa=f_axial, slope=slope, surface=surface)

    # -- step 4: suspension forces ---------------------------------------------------
    m.step = 4
    susp = {}
    for c in CORNERS:
        axle = c[0]
        sc, sv_prev = s[c], m_prev(f"sv_{c}")
        k_s = P("k_s_f") if axle == "f" else P("k_s_r_eff")
        trilinear = (P(f"preload_{axle}") + k_s * sc
                     + (P(f"k_e_{axle}") - k_s) * Min(sc + P(f"d_e_{axle}"), 0)
                     + (P(f"k_t_{axle}") - k_s) * Max(sc - P(f"d_t_{axle}"), 0))
        spring = m.col(f"spring_{c}", tables.spring(m, c, sc, trilinear),
                       "N", f"Spring force {c} (trilinear, Fig. 6, or its table; + pushes wheel and body apart)")
        share = None
        if axle == "f":
            share = events.beyond_share(m, c, sc, sv_prev, P("d_t_f"))
            c_damp = If(events.on(), P("c_n_f") + (P("c_t_f") - P("c_n_f")) * share,
                        If(sc > P("d_t_f"), P("c_t_f"), P("c_n_f")))
        else:
            c_damp = P("c_n_r")
        damper = m.state(f"damper_{c}", 0, tables.damper(m, c, sc, sv_prev, c_damp * sv_prev, share), "N",
                         f"Damper force {c} (linear, or its table; + resists bump)")
        arch = ext.arch_force(m, c, sc, sv_prev)
        force = m.col(f"susp_{c}", If(P("arch_on") > 0, spring + damper + arch, spring + damper), "N",
                      f"Suspension force {c} between wheel and body (and the arch, if on)")
        susp[c] = force

    # -- step 5: equations of motion -------------------------------------------------
    m.step = 5
    body_f = {}
    for c in CORNERS:
        fz, fa, slope = contact[c]["fz"], contact[c]["fa"], contact[c]["slope"]
        # on the body: the suspension force along the path, and the part of the contact
        # force across the path (the wheel is carried across it by the body)
        net = susp[c] - fa
        fbx = m.col(f"fbx_{c}", net * ez_x - slope * fz, "N", f"Force on body from corner {c}, X")
        fby = m.col(f"fby_{c}", net * ez_y, "N", f"Force on body from corner {c}, Y")
        fbz = m.col(f"fbz_{c}", net * ez_z + fz, "N", f"Force on body from corner {c}, Z")
        body_f[c] = (fbx, fby, fbz)
    f_axial = m.col("f_axial", left_sum(susp[c] for c in CORNERS), "N", "Sum of suspension forces (along the body axis)")
    fx = m.col("f_x", left_sum(body_f[c][0] for c in CORNERS), "N", "Total force on body, X")
    fy = m.col("f_y", left_sum(body_f[c][1] for c in CORNERS), "N", "Total force on body, Y")
    fz_tot = m.col("f_z", left_sum(body_f[c][2] for c in CORNERS), "N", "Total force on body, Z")
    # extensions (off in the paper configuration): rolling resistance and aerodynamics act
    # on the body from outside; each total is the paper's sum when they are off
    rolling = {c: ext.rolling_resistance(m, c, contact[c]["fz"], wheel[c]["vwx"]) for c in CORNERS}
    fric = {c: friction.tyre_friction(m, c, contact[c]["fz"], contact[c]["slope"], contact[c]["surface"], wheel[c], z,
                                      omega, e_y) for c in CORNERS}
    aero_fx, aero_fz, aero_my = ext.aerodynamics(m, pitch, m_prev("vx"), sp, cp)
    att = (sr, cr, sp, cp, sy, cy)
    arm = {c: ext.arm_contact(m, c, x, y, z, att, d[f"bx_{c}"], d[f"by_{c}"]) for c in ("fl", "fr")}
    ground = [ext.body_ground(m, k, x, y, z, att, p_prev, q_prev, omega, d["init_p"], d["init_q"])
              for k in range(1, n_body_points + 1)]
    sums = ext.ground_sums(m, ground)
    g_fx, g_fy, g_n, g_mx, g_my, g_mz = (ext.when_on("slide_on", g) for g in sums)
    # through the parts they act on (docs/model.md §10): along the suspension path a force
    # at a wheel or its arm is that wheel's, one on the body (aero, ground) the body's alone
    ez = (ez_x, ez_y, ez_z)
    parts = {c: ext.path_parts(m, c, rolling[c], fric[c], arm[c][:2] if c in arm else None, ez) for c in CORNERS}
    along = {c: parts[c][0] if parts[c][1] is None else parts[c][0] + parts[c][1] for c in CORNERS}
    body_fa = m.col("body_ext_fa", If(ext.on_body(), (aero_fx + g_fx) * ez_x
                                      + g_fy * ez_y
                                      + (aero_fz + g_n) * ez_z, 0), "N",
                    "Aerodynamic and ground forces on the body, component along its axis (extensions)")
    any_f = ext.any_force()
    # with an extension force the corner sums are mirror-exact (mirror_sum); the paper's stay left_sum
    f_axial = m.col("f_axial_total", If(any_f, mirror_sum(susp[c] for c in CORNERS) + body_fa, f_axial), "N",
                    "Force along the body axis on the body alone: suspension, and the extensions' on the body")
    off_path = [mirror_sum(along[c] * e for c in CORNERS) for e in ez]     # leave the body: the wheels carry them
    fy = m.col("f_y_total", If(any_f, mirror_sum(body_f[c][1] for c in CORNERS) + mirror_sum(fric[c][1] for c in CORNERS) + g_fy - off_path[1],
                               fy), "N",
               "Total force on body, Y, with tyre friction and ground friction (extensions)")
    fx = m.col("f_x_total", If(any_f, mirror_sum(body_f[c][0] for c in CORNERS) + aero_fx + mirror_sum(rolling[c] + fric[c][0] for c in CORNERS)
                               + ext.when_on("arm_on", left_sum(a[0] for a in arm.values()))
                               + g_fx - off_path[0], fx), "N",
               "Total force on body, X, with the extensions' external forces")
    fz_tot = m.col("f_z_total", If(any_f, mirror_sum(body_f[c][2] for c in CORNERS) + aero_fz + mirror_sum(fric[c][2] for c in CORNERS)
                                   + ext.when_on("arm_on", left_sum(a[1] for a in arm.values())) + g_n
                                   - off_path[2], fz_tot), "N", "Total force on body, Z, with the extensions' external forces")
    # mass along the body axis: the body alone; across it: body and wheels (see docs)
    across = lambda comp, ez: (comp - f_axial * ez) / P("mass")  # noqa: E731
    ax = m.col("ax", f_axial * ez_x / P("m_body") + across(fx, ez_x), "m/s^2", "c.g. acceleration, X")
    ay = m.col("ay", f_axial * ez_y / P("m_body") + across(fy, ez_y), "m/s^2", "c.g. acceleration, Y")
    az = m.col("az", f_axial * ez_z / P("m_body") + across(fz_tot, ez_z) - P("g"), "m/s^2",
               "c.g. acceleration, vertical")
    arms = {c: (wheel[c]["rx"], wheel[c]["ry"], wheel[c]["rz"]) for c in CORNERS}
    corner_m = [[r[1] * f[2] - r[2] * f[1], r[2] * f[0] - r[0] * f[2], r[0] * f[1] - r[1] * f[0]]
                for r, f in ((arms[c], body_f[c]) for c in CORNERS)]
    m_x = m.col("moment_x", left_sum(t[0] for t in corner_m),
                "N m", "Moment about the c.g., ground X (roll)")
    m_y = m.col("moment_y", left_sum(t[1] for t in corner_m),
                "N m", "Moment about the c.g., ground Y (+ nose down)")
    m_z = m.col("moment_z", left_sum(t[2] for t in corner_m),
                "N m", "Moment about the c.g., ground Z")
    # arm forces (Fx, 0, Fz) at (rx, ry, rz): M = (ry Fz, rz Fx - rx Fz, -ry Fx)
    # ground points (Fx, Fy, N) at (rx, ry, rz): M = (ry N - rz Fy, rz Fx - rx N, rx Fy - ry Fx)
    # less the moments of the parts along the path the wheels carry, where they act
    off = [ext.moment_of((wheel[c]["rx"], wheel[c]["ry"], wheel[c]["rz"]), parts[c][0], ez) for c in CORNERS]
    off += [[ext.when_on("arm_on", g) for g in ext.moment_of(arm[c][2:], parts[c][1], ez)] for c in arm]
    # tyre friction (Fx, Fy, Fz) at the contact point (rx, ry, fric_rz): its moment there
    fm = {c: ext.moment_of_force((wheel[c]["rx"], wheel[c]["ry"], fric[c][3]), fric[c][:3]) for c in CORNERS}
    m_x = m.col("moment_x_total", If(any_f, mirror_sum(t[0] for t in corner_m) + mirror_sum(fm[c][0] for c in CORNERS)
                                     + ext.when_on("arm_on", left_sum(a[3] * a[1] for a in arm.values()))
                                     + g_mx - mirror_sum(o[0] for o in off), m_x),
                "N m", "Moment about ground X with the extensions")
    m_y = m.col("moment_y_total", If(any_f, mirror_sum(t[1] for t in corner_m) + aero_my + mirror_sum(wheel[c]["rz"] * rolling[c] + fm[c][1] for c in CORNERS)
                                     + ext.when_on("arm_on", left_sum(a[4] * a[0] - a[2] * a[1] for a in arm.values()))
                                     + g_my - mirror_sum(o[1] for o in off), m_y),
                "N m", "Moment about ground Y with the extensions (+ nose down)")
    m_z = m.col("moment_z_total", If(any_f, mirror_sum(t[2] for t in corner_m) - mirror_sum(wheel[c]["ry"] * rolling[c] for c in CORNERS)
                                     + mirror_sum(fm[c][2] for c in CORNERS)
                                     - ext.when_on("arm_on", left_sum(a[3] * a[0] for a in arm.values()))
                                     + g_mz - mirror_sum(o[2] for o in off), m_z),
                "N m", "Moment about ground Z with the extensions")
    # roll turns about the pitched body x axis (cos pitch, 0, sin pitch): the moment about it
    # the paper's: roll about the pitched body x axis (cos pitch, 0, sin pitch), pitch about
    # -Y; with yaw_on Euler's equations for all three (model/yaw.py)
    roll_acc, pitch_acc, yaw_acc, alpha_b = yaw_dof.dynamics(
        m, (m_x, m_y, m_z), (e_x, e_y, ez), sr, cr, sp, cp,
        (m_x * cp + m_z * sp) / P("I_roll_body"), -m_y / P("I_pitch_body"))
    body_axial_acc = m.col("body_axial_acc", f_axial / P("m_body"), "m/s^2",
                           "Body acceleration along its own axis, less gravity's part")
    sa = {}
    for c in CORNERS:
        w, axle = wheel[c], c[0]
        # attachment point acceleration along the axis from rotation: (alpha x r) . e_z,
        # alpha = (roll_acc cos(pitch), -pitch_acc, roll_acc sin(pitch)) (rate products
        # neglected); gravity cancels between wheel and body
        # with yaw_on: (alpha_b x r_b) . z_b in body axes, r_b = (bx, by, .)
        rot = m.col(f"rot_acc_{c}", If(yaw_dof.on(), alpha_b[0] * d[f"by_{c}"] - alpha_b[1] * d[f"bx_{c}"],
                                       (-(pitch_acc * w["rz"]) - roll_acc * sp * w["ry"]) * ez_x
                                       + (roll_acc * sp * w["rx"] - roll_acc * cp * w["rz"]) * ez_y
                                       + (roll_acc * cp * w["ry"] + pitch_acc * w["rx"]) * ez_z),
                    "m/s^2", f"Acceleration of corner {c}'s mount along the axis from roll and pitch")
        m_w = P(f"m_wheel_{axle}")
        sa[c] = m.col(f"sa_{c}", If(ext.at_wheels(), (contact[c]["fa"] + along[c] - susp[c]) / m_w - body_axial_acc - rot,
                                    (contact[c]["fa"] - susp[c]) / m_w - body_axial_acc - rot),
                      "m/s^2", f"Suspension travel acceleration {c} (wheel relative to body)")

    # -- step 6: new velocities, angles and rates ------------------------------------
    m.step = 6
    m.state("vx", P("speed_ms"), m_prev("vx") + ax * P("dt"), "m/s", "c.g. velocity, X")
    m.state("vy", P("initial_vy"), m_prev("vy") + ay * P("dt"), "m/s", "c.g. velocity, Y")
    m.state("vz", 0, m_prev("vz") + az * P("dt"), "m/s", "c.g. velocity, vertical")
    roll_rate = m.state("roll_rate", d["init_p"], m_prev("roll_rate") + roll_acc * P("dt"), "rad/s", "Roll rate")
    pitch_rate = m.state("pitch_rate", d["init_q"], m_prev("pitch_rate") + pitch_acc * P("dt"), "rad/s",
                         "Pitch rate (+ nose up)")
    yaw_rate = m.state("yaw_rate", 0, m_prev("yaw_rate") + yaw_acc * P("dt"), "rad/s",
                       "Yaw rate (the yaw angle's, + nose left; extension yaw_on)")
    sv = {}
    for c in CORNERS:
        sv[c] = m.state(f"sv_{c}", 0, m_prev(f"sv_{c}") + sa[c] * P("dt"), "m/s",
                        f"Suspension travel speed {c} (what the damper sees)")
    deg = P("deg_per_rad")
    m.col("roll_deg", roll * deg, "deg", "Roll angle")
    m.col("pitch_deg", pitch * deg, "deg", "Pitch angle")
    roll_rate_deg = m.col("roll_rate_deg", roll_rate * deg, "deg/s", "Roll rate")
    m.col("pitch_rate_deg", pitch_rate * deg, "deg/s", "Pitch rate")
    m.col("yaw_deg", Col("yaw") * deg, "deg", "Yaw angle (+ nose left)")
    m.col("yaw_rate_deg", yaw_rate * deg, "deg/s", "Yaw rate")
    m.col("az_g", az / P("g"), "g", "c.g. vertical acceleration in g")

    # -- step 7: outputs and events (ours) ---------------------------------------------
    m.step = 7
    heights = []
    for k in range(1, n_rear_points + 1):
        bx = TableAt("rear_points", "x", k)
        by = TableAt("rear_points", "y", k)
        bz = TableAt("rear_points", "z", k)
        z1 = by * sr + bz * cr
        m.col(f"rear_y_{k}", If(yaw_dof.on(), y + yaw_dof.turn(bx * cp - z1 * sp, by * cr - bz * sr, sy, cy)[1],
                                y + (by * cr - bz * sr)), "m", f"Rear point {k}, ground Y (cross-section)")
        heights.append(m.col(f"rear_z_{k}", z + (bx * sp + z1 * cp), "m", f"Rear point {k} height"))
    lowest_z = extreme(m, "rear_min_z", Min, heights, "m", "Lowest rear point height")
    # the first point that reaches the minimum (lowest number on ties)
    first_at(m, "rear_lowest", heights, lowest_z, lambda h, low: h <= low, "Number of the lowest rear point")
    side = P("ramp_side")
    front_x = m.col("ramp_front_x", If(side > 0, wheel["fl"]["wx"], wheel["fr"]["wx"]), "m",
                    "Front ramp-side wheel centre X")
    rear_x = m.col("ramp_rear_x", If(side > 0, wheel["rl"]["wx"], wheel["rr"]["wx"]), "m",
                   "Rear ramp-side wheel centre X")
    exited = m.state("exited", flag(front_x > P("ramp_length")),
                     Max(m_prev("exited"), flag(front_x > P("ramp_length"))), "-",
                     "1 once the front ramp-side wheel has passed the launch lip")
    front_y = If(side > 0, wheel["fl"]["wy"], wheel["fr"]["wy"])
    # a wheel can only leave the strip sideways once it has been on it: a car that misses
    # the ramp altogether never slides off it
    front_on = If(side > 0, Col("on_ramp_fl"), Col("on_ramp_fr"))
    seen = m.state("front_on_strip_seen", front_on, Max(m_prev("front_on_strip_seen"), front_on), "-",
                   "1 once the front ramp-side wheel centre has been over the ramp strip")
    sideways = And(front_x >= 0, front_x <= P("ramp_length"), Abs(front_y - P("ramp_y")) > P("ramp_half_width"))
    m.state("off_ramp_sideways", 0, Max(m_prev("off_ramp_sideways"), flag(And(exited <= 0, seen > 0, sideways))), "-",
            "1 once the front ramp-side wheel, having been on the ramp strip, has left it sideways (before the lip)")
    # an event of the paper's phases: it rises only while the model applies (model_valid), so
    # a rear wheel still on the ramp at first ground contact has not left it, on every path
    m.state("rear_exited", flag(rear_x > P("ramp_length")),
            If(Col("model_valid") > 0, Max(m_prev("rear_exited"), flag(rear_x > P("ramp_length"))),
               m_prev("rear_exited")), "-",
            "1 once the rear ramp-side wheel has passed the launch lip, while the model applies (model_valid)")
    # airborne (the paper's stage 2): the front ramp-side wheel has left the ramp and no
    # tyre touches anything; a rear corner grazing the floor while a wheel is still down
    # (at launch) is part of the ramp phase, not the first ground contact
    no_tyre_force = left_sum(contact[c]["fz"] for c in CORNERS) <= 0
    airborne = m.state("airborne", 0, Max(m_prev("airborne"), flag(And(exited > 0, no_tyre_force))), "-",
                       "1 once the front ramp-side wheel has left the ramp and no tyre touches anything")
    m.state("ground_contact", 0,
            Max(m_prev("ground_contact"), flag(And(airborne > 0, lowest_z <= 0))), "-",
            "1 from the first row a rear point touches the ground after the car became airborne")
    # signed toward the ramp's roll direction, so a mirrored ramp reports the same peak
    m.state("peak_roll_rate_ramp", side * roll_rate_deg,
            If(m_prev("exited") > 0, m_prev("peak_roll_rate_ramp"),
               Max(m_prev("peak_roll_rate_ramp"), side * roll_rate_deg)),
            "deg/s", "Highest roll rate (in the ramp's roll direction) up to the row the front ramp-side wheel leaves the ramp")
    slide_phase.columns(m, x, y, sums[2], no_tyre_force)
    m.state("max_wheel_speed", 0,
            If(m_prev("ground_contact") > 0, m_prev("max_wheel_speed"),
               Max(m_prev("max_wheel_speed"), *(Abs(sv[c]) for c in CORNERS))),
            "m/s", "Largest suspension travel speed so far (until ground contact)")
    tables.damper_range(m, sv, CORNERS)
    for c in CORNERS:
        axle = c[0]
        m.state(f"stop_{c}", flag(s[c] >= P(f"d_t_{axle}")),
                If(m_prev("ground_contact") > 0, m_prev(f"stop_{c}"),
                   Max(m_prev(f"stop_{c}"), flag(s[c] >= P(f"d_t_{axle}")))),
                "-", f"1 once the {CORNER_NAMES[c]} suspension has reached its stop (before ground contact)")
    # where the paper's model stops (ours; it changes no other column): with the sliding
    # phase off nothing holds the body up after first ground contact, so every row after
    # the contact row is beyond the model; the contact row itself is valid (the headline
    # roll and pitch at contact are read there)
    valid = m.state("model_valid", 1, flag(Or(P("slide_on") > 0, m_prev("ground_contact") <= 0)), "-",
                    "1 while the paper's model applies: 0 on every row after first ground contact when "
                    "slide_on is off (no ground forces), always 1 with slide_on on")
    m.state("model_valid_until", Col("t"), If(valid > 0, Col("t"), m_prev("model_valid_until")), "s",
            "Time of the last row so far where the paper's model applies (model_valid = 1)")
    body_contact.columns(m, n_body_points)
    events.event_columns(m)

    summary_items(m)
    # once model_valid is 0 (after first ground contact, slide_on off) every summary item is
    # settled: events are first times, the stop flags, the largest travel speed and the
    # damper-table excursion freeze at contact, the first body contact is taken only while
    # model_valid is 1, and with no ground forces the car cannot come to rest; so a run kept
    # only for its summary may end there (tests/test_kernel.py checks the summaries are equal)
    m.summary_final_when_zero = "model_valid"
    return m.build()

