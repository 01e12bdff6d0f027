"""Tyre friction (extension friction_on, off in the paper configuration; docs/model.md §10).

A regularised Coulomb law on the contact point's lateral slip velocity: the wheel rolls
freely along its heading, so the only slip is across it, along the axle in the contact plane.
With the surface normal n and the body's axle direction e_y (in ground axes),

    l = (e_y - (e_y . n) n) / |...|  the lateral direction: the axle projected on the contact plane
    v_lat = (v_wheel + omega x (c - w)) . l     c the contact point, straight below w
    F = -mu_tyre N v_lat / max(|v_lat|, tyre_v_eps)  along l,  N = Fz sqrt(1 + slope^2)

The force is Coulomb's mu N against the slip above tyre_v_eps and proportional to it below
(slope mu N / v_eps), as slide_v_eps does for the hull on the ground: a force that depends
on the state only, so it converges as dt falls (the one-step grip law it replaces did not).
A rigid wheel rolls along e_y x n, at right angles to its axle: its spin moves the contact point
only along that line, so the slip is the contact point's velocity along l. (The heading's
projection, e_x - (e_x . n) n, is not that line when the wheel is cambered on a surface inclined
to its heading: rolled phi on a ramp of slope angle alpha at pitch theta, the wheel is steered
by about sin(phi) sin(alpha - theta), and its rolling speed slips along the axle.)
Longitudinally the wheel rolls: only rolling resistance (rr_coefficient) acts along X.
"""
from __future__ import annotations

from ..expr import Abs, If, Max, Param, Sqrt

P = Param


def on():
    return P("friction_on") > 0


def tyre_friction(m, c: str, fz, slope, surface, w, z, omega, e_y):
    """Columns of wheel c's friction: (Fx, Fy, Fz) in ground axes and the contact point's
    height from the c.g. (its X and Y are the wheel centre's)."""
    # the ramp's normal lies in the X-Z plane: n = (-slope, 0, 1)/sqrt(1 + slope^2)
    root = m.col(f"fric_root_{c}", Sqrt(1 + slope * slope), "-", f"sqrt(1 + slope^2) under wheel {c} (friction)")
    nx, nz = -slope / root, 1 / root
    ax, ay, az = e_y
    d = ax * nx + az * nz
    lx_, ly_, lz_ = ax - d * nx, ay, az - d * nz
    size = Sqrt(lx_ * lx_ + ly_ * ly_ + lz_ * lz_)
    lx = m.col(f"fric_lx_{c}", lx_ / size, "-", f"Lateral direction at wheel {c}'s contact, ground X (friction)")
    ly = m.col(f"fric_ly_{c}", ly_ / size, "-", f"Lateral direction at wheel {c}'s contact, ground Y")
    lz = m.col(f"fric_lz_{c}", lz_ / size, "-", f"Lateral direction at wheel {c}'s contact, ground Z")
    # the contact point straight below the wheel centre, on the surface: c - w = (0, 0, -rho)
    rho = w["wz"] - surface
    wx_, wy_, _ = omega
    v_lat = m.col(f"fric_v_{c}", (w["vwx"] - wy_ * rho) * lx + (w["vwy"] + wx_ * rho) * ly + w["vwz"] * lz, "m/s",
                  f"Lateral slip velocity of wheel {c}'s contact point (friction)")
    scale = P("mu_tyre") * fz * root / Max(Abs(v_lat), P("tyre_v_eps"))
    f = m.col(f"fric_f_{c}", If(on(), -(scale * v_lat), 0), "N",
              f"Tyre friction force at wheel {c}, along the lateral direction (extension friction_on)")
    fx = m.col(f"fric_fx_{c}", f * lx, "N", f"Tyre friction force at wheel {c}, ground X")
    fy = m.col(f"fric_fy_{c}", f * ly, "N", f"Tyre friction force at wheel {c}, ground Y")
    fz_ = m.col(f"fric_fz_{c}", f * lz, "N", f"Tyre friction force at wheel {c}, ground Z")
    rcz = m.col(f"fric_rz_{c}", surface - z, "m", f"Contact point of wheel {c} from the c.g., ground Z (friction)")
    return fx, fy, fz_, rcz
