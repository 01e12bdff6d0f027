"""What an animation frame draws, as plain coordinates: the body outline, the wheels at
their suspension travel, the struts, the ramp and the ground, in the rear, side or top view.

Body-fixed points go to ground axes by the model's rotation (sheetsim.model.corkscrew's
docstring): roll about the body x axis, then pitch about the ground y axis,
    y1 = by cos(roll) - bz sin(roll),  z1 = by sin(roll) + bz cos(roll)
    X = x + bx cos(pitch) - z1 sin(pitch),  Y = y + y1,  Z = z + bx sin(pitch) + z1 cos(pitch)
(tests check it against the model's own rear_y_k/rear_z_k and wheel-centre columns).
With yaw_on the offset (X - x, Y - y) is then turned by the yaw about ground Z (model/yaw.py);
with yaw 0 the turn is exact (cos 0 = 1, sin 0 = 0), so the paper's drawing is unchanged.

Views (horizontal, vertical): rear (Y, Z) seen from behind, so +Y (left) is drawn on the
left by an inverted axis; side (X, Z) from the right-hand side; top (X, Y) from above.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model import CORNERS
from ..engine import derived_values

VIEWS = ("rear", "side", "top")
AXES = {"rear": (1, 2), "side": (0, 2), "top": (0, 1)}
TYRE_WIDTH = 0.2          # m, drawn only (the model has no tyre width)
CIRCLE = 24               # points on a drawn wheel circle


def to_ground(state, pts: np.ndarray) -> np.ndarray:
    """Body-frame points (n x 3: x forward, y left, z up from the c.g.) in ground axes for
    one row; ``state`` has x, y, z, roll, pitch and optionally yaw (rad)."""
    bx, by, bz = pts[:, 0], pts[:, 1], pts[:, 2]
    sr, cr = np.sin(state["roll"]), np.cos(state["roll"])
    sp, cp = np.sin(state["pitch"]), np.cos(state["pitch"])
    y1 = by * cr - bz * sr
    z1 = by * sr + bz * cr
    x0 = bx * cp - z1 * sp
    yaw = state.get("yaw", 0.0)
    if yaw:
        sy, cy = np.sin(yaw), np.cos(yaw)
        x0, y1 = cy * x0 - sy * y1, sy * x0 + cy * y1
    return np.column_stack([state["x"] + x0, state["y"] + y1, state["z"] + (bx * sp + z1 * cp)])


def hull(points: np.ndarray) -> np.ndarray:
    """Convex hull of 2-d points, counter-clockwise, first point not repeated (Andrew's
    monotone chain)."""
    pts = sorted(set(map(tuple, np.round(points, 12))))
    if len(pts) < 3:
        return np.array(pts)

    def half(seq):
        out = []
        for p in seq:
            while len(out) >= 2 and ((out[-1][0] - out[-2][0]) * (p[1] - out[-2][1])
                                     - (out[-1][1] - out[-2][1]) * (p[0] - out[-2][0])) <= 0:
                out.pop()
            out.append(p)
        return out

    lower, upper = half(pts), half(reversed(pts))
    return np.array(lower[:-1] + upper[:-1])


@dataclass
class Body:
    """The body-fixed shapes of a parameter set: rear points (outline order), body points,
    and per corner the wheel's body-frame position at zero travel and its strut mount."""

    rear: np.ndarray
    points: np.ndarray
    corners: dict
    tyre_radius: float

    @classmethod
    def of(cls, params) -> "Body":
        t = params.tables
        rear = np.column_stack([t["rear_points"][f] for f in ("x", "y", "z")]).astype(float)
        points = np.column_stack([t["body_points"][f] for f in ("x", "y", "z")]).astype(float)
        a, b = params["a_cg"], params["wheelbase"] - params["a_cg"]
        corners = {}
        for c in CORNERS:
            bx = a if c[0] == "f" else -b
            half = (params["track_f"] if c[0] == "f" else params["track_r"]) / 2
            corners[c] = (bx, half if c[1] == "l" else -half)
        return cls(rear, points, corners, params["tyre_radius"])


def wheel_outline(view: str, bx: float, by: float, bz: float, r: float) -> np.ndarray:
    """The tyre's outline in the body frame as seen in a view: a circle in the wheel plane
    (side), a rectangle across it (rear: height 2r, top: length 2r), width TYRE_WIDTH."""
    w = TYRE_WIDTH / 2
    if view == "side":
        a = np.linspace(0, 2 * np.pi, CIRCLE, endpoint=False)
        return np.column_stack([bx + r * np.cos(a), np.full_like(a, by), bz + r * np.sin(a)])
    if view == "rear":
        return np.array([[bx, by - w, bz - r], [bx, by + w, bz - r], [bx, by + w, bz + r], [bx, by - w, bz + r]])
    return np.array([[bx - r, by - w, bz], [bx + r, by - w, bz], [bx + r, by + w, bz], [bx - r, by + w, bz]])


def frame_geometry(frame, i: int, params, body: Body, view: str) -> dict:
    """Everything drawn for row ``i`` in ``view``, as (n x 2) arrays in the view's axes:
    body (hull of every body point), rear (the rear points' outline, closed), points, and
    per corner wheel (tyre outline), centre and strut (centre to its mount on the body:
    the tyre's top at ride height, so the strut shortens by the travel s_c)."""
    row = frame.iloc[i]
    h, ax = params["h_cg"], AXES[view]
    state = {k: float(row[k]) for k in ("x", "y", "z", "roll", "pitch", "yaw") if k in frame}
    everything = np.vstack([body.rear, body.points])
    g = {"body": hull(to_ground(state, everything)[:, ax]),
         "rear": to_ground(state, np.vstack([body.rear, body.rear[:1]]))[:, ax],
         "points": to_ground(state, body.points)[:, ax], "wheels": {}, "centres": {}, "struts": {}}
    for c, (bx, by) in body.corners.items():
        bz = float(row[f"s_{c}"]) - h
        g["wheels"][c] = to_ground(state, wheel_outline(view, bx, by, bz, body.tyre_radius))[:, ax]
        ends = to_ground(state, np.array([[bx, by, bz], [bx, by, -h + body.tyre_radius]]))
        g["centres"][c] = ends[0]
        g["struts"][c] = ends[:, ax]
    # the c.g.'s path so far (the drift; drawn in the top view)
    g["path"] = frame[["x", "y", "z"]].to_numpy()[: i + 1][:, ax]
    g.update(t=float(row["t"]), roll_deg=float(row["roll_deg"]), pitch_deg=float(row["pitch_deg"]),
             yaw_deg=float(row["yaw_deg"]) if "yaw_deg" in frame else 0.0,
             valid=bool(row["model_valid"] == 1) if "model_valid" in frame else True)
    return g


def ramp_shapes(params, view: str) -> dict:
    """The ramp (a polygon) and the ground (a line) in a view; the top view has no ground line."""
    ramp_y = derived_values(params)["ramp_y"]
    dist = np.asarray(params.tables["ramp_profile"]["distance"], dtype=float)
    height = np.asarray(params.tables["ramp_profile"]["height"], dtype=float)
    half = params["ramp_width"] / 2
    if view == "side":
        ramp = np.column_stack([np.r_[dist, dist[-1]], np.r_[height, 0.0]])
    elif view == "rear":
        top = float(height.max())
        ramp = np.array([[ramp_y - half, 0], [ramp_y + half, 0], [ramp_y + half, top], [ramp_y - half, top]])
    else:
        ramp = np.array([[0, ramp_y - half], [dist[-1], ramp_y - half], [dist[-1], ramp_y + half], [0, ramp_y + half]])
    return {"ramp": ramp, "ground": view != "top"}


def tilt_deg(points: np.ndarray, a: int, b: int) -> float:
    """Angle (deg) of the line from point b to point a of a drawn outline against the
    view's horizontal axis: for the rear view and two rear points mirrored across the
    body's centre plane, the body's roll as seen from behind."""
    d = points[a] - points[b]
    return float(np.degrees(np.arctan2(d[1], d[0])))
