"""A test against a run, on the run's time base: the measured values interpolated at the
model's times, and the RMS and peak error of each channel.

The interpolation is exactly the TestData sheet's formulas: for a model time t inside the
measured range, i = the last measured time <= t (clamped to the last segment), then
y[i] + (t - T[i]) * (y[i+1] - y[i]) / (T[i+1] - T[i]).
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..lab.cfc import cfc_filter
from .window import compared

if TYPE_CHECKING:
    import pandas as pd


def interpolate(test_t: np.ndarray, test_y: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Measured values at model times t (NaN outside the measured range), as the sheet does."""
    n = test_t.size
    out = np.full(t.shape, np.nan)
    inside = (t >= test_t[0]) & (t <= test_t[-1])
    i = np.clip(np.searchsorted(test_t, t[inside], side="right"), 1, n - 1) - 1   # 0-based segment
    t0, t1, y0, y1 = test_t[i], test_t[i + 1], test_y[i], test_y[i + 1]
    out[inside] = y0 + (t[inside] - t0) * (y1 - y0) / (t1 - t0)
    return out


def errors(frame: pd.DataFrame, test: pd.DataFrame, window=None) -> dict[str, dict[str, float | None]]:
    """Per channel: RMS and peak of (model - measured) over the model rows inside the
    measured time range and the window (``compare.window``: by default the rows where the
    model applies, ``"all"`` or (t0, t1)); None when no model row is left. With
    ``test.attrs["cfc_model"]`` (--cfc-model) the model is CFC filtered first."""
    t = frame["t"].to_numpy()
    test_t = test["t"].to_numpy()
    rows, _ = compared(frame, test, window)
    out = {}
    for ch in test.columns[1:]:
        measured = interpolate(test_t, test[ch].to_numpy(), t)
        err = (model_values(frame, test, ch) - measured)[rows]
        if err.size == 0:
            out[ch] = {"rms": None, "peak": None}
        else:
            out[ch] = {"rms": float(math.sqrt(float(np.sum(err * err)) / err.size)),
                       "peak": float(max(err.max(), -err.min()))}
    return out


def model_values(frame: pd.DataFrame, test: pd.DataFrame, ch: str) -> np.ndarray:
    """The model's column ``ch`` as it is compared with ``test``: CFC filtered on the model's
    own time step when the test asks for it (``test.attrs["cfc_model"]``, --cfc-model)."""
    values = frame[ch].to_numpy()
    cfc = test.attrs.get("cfc_model")
    if not cfc:
        return values
    t = frame["t"].to_numpy()
    return cfc_filter(values, float(t[1] - t[0]), cfc, test.attrs.get("cfc_standard", "J211"))
