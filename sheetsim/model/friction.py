"""Tyre friction (extension friction_on, off in the paper configuration; docs/model.md §10).

A regularised Coulomb law on the contact point's lateral slip velocity: the wheel rolls
freely along its heading, so the only slip is across it, along the axle in the contact plane.
With the surface normal n and the body's forward axis e_x (in ground axes),

    h = e_x - (e_x . n) n            the rolling direction in the contact plane
    l = n x h / |h|                  the lateral direction (along the axle, in the plane)
    v_lat = (v_wheel + omega x (c - w)) . l     c the contact point, straight below w
    F = -mu_tyre N v_lat / max(|v_lat|, tyre_v_eps)  along l,  N = Fz sqrt(1 + slope^2)

The force is Coulomb's mu N against the slip above tyre_v_eps and proportional to it below
(slope mu N / v_eps), as slide_v_eps does for the hull on the ground: a force that depends
on the state only, so it converges as dt falls (the one-step grip law it replaces did not).
Longitudinally the wheel rolls: only rolling resistance (rr_coefficient) acts along X.
"""
from __future__ import annotations

from ..expr import Abs, If, Max, Param, Sqrt

P = Param


def on():
    return P("friction_on") > 0


def tyre_friction(m, c: str, fz, slope, surface, w, z, omega, e_x):
    """Columns of wheel c's friction: (Fx, Fy, Fz) in ground axes and the contact point's
    height from the c.g. (its X and Y are the wheel centre's)."""
    # the ramp's normal lies in the X-Z plane: n = (-slope, 0, 1)/sqrt(1 + slope^2)
    root = m.col(f"fric_root_{c}", Sqrt(1 + slope * slope), "-", f"sqrt(1 + slope^2) under wheel {c} (friction)")
    nx, nz = -slope / root, 1 / root
    ex, ey, ez = e_x
    d = ex * nx + ez * nz
    hx, hy, hz = ex - d * nx, ey, ez - d * nz
    h = Sqrt(hx * hx + hy * hy + hz * hz)
    lx = m.col(f"fric_lx_{c}", -(nz * hy) / h, "-", f"Lateral direction at wheel {c}'s contact, ground X (friction)")
    ly = m.col(f"fric_ly_{c}", (nz * hx - nx * hz) / h, "-", f"Lateral direction at wheel {c}'s contact, ground Y")
    lz = m.col(f"fric_lz_{c}", nx * hy / h, "-", f"Lateral direction at wheel {c}'s contact, ground Z")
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
