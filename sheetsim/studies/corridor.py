"""Corridors: the envelope of each channel over a grid of varied estimated parameters
(the paper's pitch-inertia +-15 %)."""
from __future__ import annotations

import itertools
import warnings
from typing import TYPE_CHECKING

import numpy as np

from ..errors import SheetsimError
from ..engine import simulate_batch
from ..params import ParamSet
from .common import CORRIDOR_CHANNELS, check_name

if TYPE_CHECKING:
    import pandas as pd


def parse_vary(spec: str) -> tuple[str, float, float]:
    """``NAME=-15%,+15%`` (relative) or ``NAME=2000,2400`` (absolute bounds)."""
    if "=" not in spec or "," not in spec.split("=", 1)[1]:
        raise SheetsimError(f"--vary {spec!r}: expected NAME=LOW,HIGH, e.g. I_pitch=-15%,+15% or I_pitch=1900,2400")
    name, rng = (x.strip() for x in spec.split("=", 1))
    check_name(name)
    return (name, *_bounds(spec, rng))


def _bounds(spec, rng):
    lo, hi = (x.strip() for x in rng.split(",", 1))
    try:
        if lo.endswith("%") and hi.endswith("%"):
            return float(lo[:-1]) / 100, float(hi[:-1]) / 100, "%"
        return float(lo), float(hi), ""
    except ValueError:
        raise SheetsimError(f"--vary {spec!r}: bounds must be numbers or percentages") from None


def corridor_variants(base: ParamSet, varies, samples: int = 3) -> list[dict]:
    """Full-factorial grid of ``samples`` values per varied parameter (3 = low, nominal, high)."""
    if samples < 2:
        raise SheetsimError("--samples must be at least 2")
    axes = []
    for name, lo, hi, kind in varies:
        nominal = base[name]
        a, b = (nominal * (1 + lo), nominal * (1 + hi)) if kind == "%" else (lo, hi)
        axes.append([(name, float(v)) for v in np.linspace(a, b, samples)])
    combos = [dict(c) for c in itertools.product(*axes)]
    if len(combos) > 20000:
        raise SheetsimError(f"{len(combos)} corridor runs: lower --samples or vary fewer parameters")
    return combos


def corridor(base: ParamSet, varies, samples: int = 3, channels=CORRIDOR_CHANNELS, progress=None):
    """The envelope (min, max over the varied set) and the nominal run of each channel;
    returns (envelope DataFrame with t, <ch>, <ch>_min, <ch>_max, model_valid; batch
    summaries).  model_valid is 1 while every run (nominal and variants) is within the
    paper's model (its model_valid column)."""
    import pandas as pd

    combos = corridor_variants(base, varies, samples)
    # the nominal run is the batch's first variant: one path for every line of the figure
    result = simulate_batch([{}] + combos, base, series=True, progress=progress)
    nominal, series = result.series[0], result.series[1:]
    if nominal is None:
        raise SheetsimError(f"the nominal run is refused: {result.summaries['refused_reason'].iloc[0]}")
    rows = len(nominal)
    # a variant refused (None) is left out (its summary row says why); one that broke down
    # after the model's window ends early: NaN past its last row, outside the band
    frames = [f for f in series if f is not None]
    envelope = {"t": nominal["t"].to_numpy()}
    for ch in channels:
        stack = np.stack([_padded(f[ch].to_numpy(), rows) for f in frames]) if frames else np.full((1, rows), np.nan)
        envelope[ch] = nominal[ch].to_numpy()
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)       # an all-NaN row past every run
            envelope[f"{ch}_min"] = np.nanmin(stack, axis=0)
            envelope[f"{ch}_max"] = np.nanmax(stack, axis=0)
    valid = np.stack([nominal["model_valid"].to_numpy()] + [_padded(f["model_valid"].to_numpy(), rows, 0.0)
                                                             for f in frames])
    envelope["model_valid"] = valid.min(axis=0)
    return pd.DataFrame(envelope), result.summaries.iloc[1:].reset_index(drop=True).rename_axis("variant")


def _padded(values: np.ndarray, rows: int, fill: float = np.nan) -> np.ndarray:
    """A run's channel over the nominal run's rows (a run cut short by a breakdown: fill)."""
    values = values[:rows]
    return values if len(values) == rows else np.concatenate([values, np.full(rows - len(values), fill)])
