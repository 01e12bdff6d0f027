"""The entry speed for a target roll angle at first ground contact: the paper's headline."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import SheetsimError
from ..engine import simulate_batch
from ..params import ParamSet
from .common import announce
from .sweep import sweep


@dataclass
class SpeedForRoll:
    speed_kmh: float
    roll_at_contact_deg: float
    target_deg: float
    bracket: tuple[float, float]
    evaluations: int


def speed_for_roll(base: ParamSet, target_deg: float, lo: float = 50.0, hi: float = 110.0, samples: int = 25,
                   tol_kmh: float = 1e-3) -> SpeedForRoll:
    """Entry speed at which roll at first ground contact equals ``target_deg``: scan
    [lo, hi] for the first sign change, then Brent's method inside it."""
    from scipy.optimize import brentq

    if not (math.isfinite(target_deg) and 0 < lo < hi):
        raise SheetsimError(f"speed range {lo:g}..{hi:g} km/h and target {target_deg:g} deg: expected 0 < lo < hi")
    speeds = np.linspace(lo, hi, samples)
    announce(base, samples + 20)             # the scan, then about 10-20 Brent steps
    rolls = sweep(base, "speed_kmh", speeds, progress=False)["roll_at_contact_deg"].to_numpy(dtype=float)
    count = [samples]

    def f(v):
        # through the batch, as the scan: one definition of the roll (docs/model.md §5.9)
        count[0] += 1
        row = simulate_batch([{"speed_kmh": float(v)}], base, progress=False).summaries.iloc[0]
        if row["refused"]:
            raise SheetsimError(f"at {v:.3f} km/h the run is refused: {row['refused_reason']}")
        return float(row["roll_at_contact_deg"]) - target_deg

    g = rolls - target_deg
    for i in range(samples - 1):
        if np.isfinite(g[i]) and np.isfinite(g[i + 1]) and g[i] * g[i + 1] <= 0:
            if g[i] == 0:
                return SpeedForRoll(float(speeds[i]), float(rolls[i]), target_deg, (speeds[i], speeds[i]), count[0])
            v = brentq(f, speeds[i], speeds[i + 1], xtol=tol_kmh)
            roll = f(v) + target_deg
            return SpeedForRoll(float(v), float(roll), target_deg, (float(speeds[i]), float(speeds[i + 1])), count[0])
    finite = rolls[np.isfinite(rolls)]
    reached = (f"roll at contact ranges {finite.min():.1f} to {finite.max():.1f} deg" if finite.size
               else "no run reaches ground contact within t_end")
    raise SheetsimError(f"a roll of {target_deg:g} deg at ground contact is not reached between {lo:g} and "
                        f"{hi:g} km/h ({reached}); widen --min/--max or raise t_end")
