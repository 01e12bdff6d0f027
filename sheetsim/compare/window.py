"""The window a test is compared over, for every command that compares (run, report, tune,
the workbook's TestData): by default the rows where the paper's model applies (the run's
``model_valid`` column is 1; past first ground contact it has no ground forces, so an error
there says nothing about the parameters), ``all`` for the whole test, or ``T0:T1`` in model
seconds.  ``parse_window`` reads the option, ``compared`` gives the rows and the window in words.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import SheetsimError

ALL = "all"
MODEL_APPLIES = "while the model applies"
WHOLE_TEST = "the whole test"
GIVEN = "as --window asked"
EXPECTED = "expected T0:T1 with T0 < T1, in model seconds (e.g. 0:1.05), or all (the whole test)"
# a given bound takes the model time within this of it (the workbook's t is a sum of steps)
EDGE = 1e-9


def parse_window(text, option: str = "--window"):
    """The option's text -> None (not given: while the model applies), ``ALL`` or (t0, t1)."""
    if text is None:
        return None
    if isinstance(text, tuple):
        t0, t1 = text
    elif str(text).strip().lower() == ALL:
        return ALL
    else:
        parts = str(text).split(":")
        try:
            if len(parts) != 2:
                raise ValueError
            t0, t1 = (float(x) for x in parts)
        except ValueError:
            raise SheetsimError(f"{option} {text}: {EXPECTED}") from None
    if not (math.isfinite(t0) and math.isfinite(t1) and t0 < t1):
        raise SheetsimError(f"{option} {text if not isinstance(text, tuple) else f'{t0:g}:{t1:g}'}: {EXPECTED}")
    return float(t0), float(t1)


@dataclass(frozen=True)
class Window:
    """The window applied: the first and last model time compared (None: no row), why, and
    how many rows inside the measured range it left out."""
    from_s: float | None
    to_s: float | None
    why: str
    rows: int
    left_out: int

    def words(self) -> str:
        if self.from_s is None:
            return f"no row compared ({self.why})"
        return f"over {self.from_s:g}-{self.to_s:g} s, {self.why}"

    def to_json(self) -> dict:
        return {"from_s": self.from_s, "to_s": self.to_s, "why": self.why, "rows": self.rows,
                "rows_left_out": self.left_out}


def window_mask(frame, window=None) -> np.ndarray:
    """True at the model rows the window takes (before the measured range is applied)."""
    spec = parse_window(window)
    t = frame["t"].to_numpy()
    if spec == ALL:
        return np.ones(t.shape, bool)
    if spec is None:
        if "model_valid" not in frame:
            return np.ones(t.shape, bool)
        return frame["model_valid"].to_numpy() == 1
    return (t >= spec[0] - EDGE) & (t <= spec[1] + EDGE)


def compared(frame, test, window=None) -> tuple[np.ndarray, Window]:
    """The model rows compared (inside the measured range and the window) and the Window."""
    spec = parse_window(window)
    t = frame["t"].to_numpy()
    test_t = test["t"].to_numpy()
    inside = (t >= test_t[0]) & (t <= test_t[-1])
    mask = inside & window_mask(frame, spec)
    why = MODEL_APPLIES if spec is None else WHOLE_TEST if spec == ALL else GIVEN
    rows = int(mask.sum())
    if rows == 0:
        return mask, Window(None, None, why, 0, int(inside.sum()))
    return mask, Window(float(t[mask][0]), float(t[mask][-1]), why, rows, int(inside.sum()) - rows)
