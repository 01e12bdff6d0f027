"""Numbers and small helpers for the PyBullet reference (benchmarks/reference_multibody.py).

Only template *parameters* come from sheetsim (``load_params``); the mass split, inertias,
spring and damper laws and the attitude extraction are written here from their physical
meaning (docs/model.md sections 2, 5.3, 5.5, 5.6 for what the parameters mean), so that the
reference shares no equation code with sheetsim.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# NHTSA LVIPD (/work/shared/data/nhtsa-lvipd/lvipd.csv, NHTSA VRTC "Measured Vehicle Inertial
# Parameters", data through Nov. 1998; docs/sources.md S3.1): over its 146 unloaded rows with a
# measured yaw inertia, sqrt(I_yaw/m)/wheelbase has median 0.509 (10-90 %: 0.478-0.536; sedans
# 0.51, MPV/SUV 0.53). The templates give no yaw inertia, so the reference uses 0.51.
YAW_RADIUS_PER_WHEELBASE = 0.51

# Not in the templates: a tyre/wheel width for the wheel's own inertia only (195-235 mm tyres);
# the contact is a point (see reference_multibody.py), so the width never touches the ramp.
WHEEL_WIDTH = 0.20
# Of each wheel's unsprung mass, this much rides on the suspension slider (hub/knuckle, which
# does not spin) and this much on the rim contact link; the rest is the spinning wheel.
CARRIER_MASS = 1.0
RIM_MASS = 1.0
# Bullet's convex-hull collision margin (measured: a sphere rests 1.0 mm high on a hull): the
# ramp's hull vertices are lowered by it so that its working surface is the profile.
HULL_MARGIN = 0.001
# Tyre contact damping: the templates have none; a damping ratio of 0.05 of the wheel mass on
# the tyre stiffness (a light, typical tyre value) keeps Bullet's soft contact from ringing.
TYRE_DAMPING_RATIO = 0.05


@dataclass
class Corner:
    name: str            # fl, fr, rl, rr
    front: bool
    mount: tuple          # wheel centre at ride height, body coordinates from the c.g. (m)
    m_wheel: float
    k_tyre: float
    r_free: float         # unloaded radius: loaded tyre_radius plus the static compression
    p_max: float
    preload: float        # spring force at ride height (N), static share of the body weight
    k_e: float
    k_s: float            # ride rate, rear times arb_factor_r
    k_t: float
    d_e: float
    d_t: float
    c_n: float
    c_t: float            # front: beyond d_t; rear: = c_n (linear rear damper)

    def spring(self, s: float) -> float:
        """Spring force (N, + pushes wheel and body apart) at bump travel s (m, + bump)."""
        if s < -self.d_e:
            return self.preload - self.k_s * self.d_e + self.k_e * (s + self.d_e)
        if s > self.d_t:
            return self.preload + self.k_s * self.d_t + self.k_t * (s - self.d_t)
        return self.preload + self.k_s * s

    def damper(self, s: float, sv: float) -> float:
        """Damper force (N, + resists bump) at travel s and travel speed sv (m/s)."""
        return (self.c_t if (self.front and s > self.d_t) else self.c_n) * sv


@dataclass
class Vehicle:
    name: str
    speed: float          # m/s
    g: float
    m_body: float
    inertia_body: tuple   # (roll, pitch, yaw) of the sprung body about its c.g.
    I_yaw_total: float
    h_cg: float
    a_cg: float
    tyre_radius: float
    corners: list
    rear_points: np.ndarray   # (n, 3), body coordinates from the c.g.
    body_points: np.ndarray   # the template's hull (front, roof and rear points), likewise
    ramp_profile: list        # [(distance, height)]
    ramp_length: float
    ramp_width: float
    ramp_y: float
    ramp_side: int
    mu_template: float | None


# The spinning wheels' gyroscopic couple is the reference's largest departure from sheetsim
# (REFERENCE.md: 0 to 1 moves roll at contact by 20-25 deg); 1 = the solid cylinder, likely
# high (only ~20 of the 35 kg unsprung mass spins in a real corner); the CLI can scale it.
SPIN_INERTIA_FACTOR = 1.0


def wheel_own_inertia(m: float, r: float) -> tuple:
    """Solid cylinder, spin axis body y: (Ixx, Iyy, Izz) about its centre, times the factor."""
    i_d = m * (3 * r * r + WHEEL_WIDTH ** 2) / 12.0
    return tuple(SPIN_INERTIA_FACTOR * i for i in (i_d, 0.5 * m * r * r, i_d))


def vehicle_from_template(name: str) -> Vehicle:
    from sheetsim.params import load_params   # parameters only, never sheetsim's equations

    ps = load_params(name)
    g = ps["g"]
    mass, L, a = ps["mass"], ps["wheelbase"], ps["a_cg"]
    b = L - a
    h = ps["h_cg"]
    mwf, mwr = ps["m_wheel_f"], ps["m_wheel_r"]
    m_body = mass - 2 * mwf - 2 * mwr
    I_yaw = mass * (YAW_RADIUS_PER_WHEELBASE * L) ** 2
    mounts = {
        "fl": (a, ps["track_f"] / 2, -h), "fr": (a, -ps["track_f"] / 2, -h),
        "rl": (-b, ps["track_r"] / 2, -h), "rr": (-b, -ps["track_r"] / 2, -h),
    }
    # The templates' I_roll, I_pitch (and the yaw estimate) are whole-vehicle values about the
    # c.g.; the body carries them less each wheel assembly's parallel-axis and own terms
    # (sheetsim keeps only the track / axle-distance terms: a few kg m^2 apart, by design).
    I = np.array([ps["I_roll"], ps["I_pitch"], I_yaw], dtype=float)
    corners = []
    for cn, (x, y, z) in mounts.items():
        front = cn[0] == "f"
        sfx = "_f" if front else "_r"
        mw = mwf if front else mwr
        own = wheel_own_inertia(mw - CARRIER_MASS - RIM_MASS, ps["tyre_radius"])
        I -= mw * np.array([y * y + z * z, x * x + z * z, x * x + y * y]) + np.array(own)
        # statics of the body alone on its four springs (moments about the c.g. balance)
        preload = m_body * g * (b if front else a) / L / 2
        k_tyre = ps["k_tyre" + sfx]
        k_s = ps["k_s" + sfx] * (1.0 if front else ps["arb_factor_r"])
        corners.append(Corner(
            name=cn, front=front, mount=(x, y, z), m_wheel=mw, k_tyre=k_tyre,
            r_free=ps["tyre_radius"] + (preload + mw * g) / k_tyre, p_max=ps["p_max" + sfx],
            preload=preload, k_e=ps["k_e" + sfx], k_s=k_s, k_t=ps["k_t" + sfx],
            d_e=ps["d_e" + sfx], d_t=ps["d_t" + sfx], c_n=ps["c_n" + sfx],
            c_t=ps["c_t_f"] if front else ps["c_n_r"]))
    rp = ps.tables["rear_points"]
    bp = ps.tables["body_points"]
    prof = ps.tables["ramp_profile"]
    side = int(round(ps["ramp_side"]))
    mu = None
    for key in ("mu", "mu_tyre", "mu_road"):   # no template has one today (grep "mu")
        try:
            mu = float(ps[key])
            break
        except (KeyError, TypeError):
            pass
    return Vehicle(
        name=name, speed=ps["speed_kmh"] / 3.6, g=g, m_body=m_body,
        inertia_body=tuple(I), I_yaw_total=I_yaw, h_cg=h, a_cg=a,
        tyre_radius=ps["tyre_radius"], corners=corners,
        rear_points=np.column_stack([rp["x"], rp["y"], rp["z"]]).astype(float),
        body_points=np.column_stack([bp["x"], bp["y"], bp["z"]]).astype(float),
        ramp_profile=list(zip(prof["distance"], prof["height"])),
        ramp_length=float(prof["distance"][-1]), ramp_width=ps["ramp_width"],
        ramp_y=side * (ps["track_f"] / 2 + ps["ramp_offset_y"]), ramp_side=side,
        mu_template=mu)


def ramp_hulls(v: Vehicle, depth: float = 0.05) -> list:
    """One convex prism per profile segment (ground-frame vertices), flat across the strip,
    its top the segment's straight line; the last one ends in the vertical drop at the lip."""
    y0, y1 = v.ramp_y - v.ramp_width / 2, v.ramp_y + v.ramp_width / 2
    hulls = []
    for (x0, h0), (x1, h1) in zip(v.ramp_profile[:-1], v.ramp_profile[1:]):
        verts = []
        for y in (y0, y1):
            verts += [(x0, y, -depth), (x1, y, -depth),
                      (x0, y, h0 - HULL_MARGIN), (x1, y, h1 - HULL_MARGIN)]
        hulls.append(verts)
    return hulls


def rotation_from_quaternion(q) -> np.ndarray:
    x, y, z, w = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def attitude(R: np.ndarray) -> tuple:
    """(roll, pitch, yaw) in rad, sheetsim's signs: R = Rz(yaw) . Ry(-pitch) . Rx(roll), i.e.
    sheetsim's R = Ry(-pitch) Rx(roll) (docs/model.md section 2) with a yaw about ground +Z
    (nose left +) in front. Roll + left side up, pitch + nose up. Roll is in (-pi, pi]: the
    caller unwraps it."""
    pitch = math.asin(max(-1.0, min(1.0, R[2, 0])))
    yaw = math.atan2(R[1, 0], R[0, 0])
    roll = math.atan2(R[2, 1], R[2, 2])
    return roll, pitch, yaw
