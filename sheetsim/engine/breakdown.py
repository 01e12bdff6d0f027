"""Where a run breaks down, and whether its answer stands (docs/model.md §5.10).

A run breaks down at the first row where a column of its core is not finite (inf or NaN):
the columns its state, its events and its summary rest on, this row or the previous (the
columns the batch kernel computes; the others only show values of these).  Inside the
model's window (``model_valid`` = 1) the run is refused: its answer rests on that row.
After the window has closed (first ground contact, slide_on off) every summary item is
settled, so the answer stands: the rows up to the breakdown are kept.  One function finds
it, from whichever engine filled the rows, so every path says the same.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model import Model


@dataclass(frozen=True)
class Breakdown:
    row: int                        # the first row with a core column not finite
    t: float
    column: str                     # the first such column in the sheet's order
    window_closed_s: float | None   # t of the model's last valid row, when the breakdown is after it

    @property
    def refuses(self) -> bool:
        """Inside the model's window: the run has no answer."""
        return self.window_closed_s is None

    def message(self) -> str:
        if self.refuses:
            return (f"column {self.column} is not finite at t = {self.t:.4g} s (row {self.row}), while the model "
                    f"applies; check the parameters (dt, stiffnesses)")
        return (f"the run broke down at t = {self.t:.4g} s (row {self.row}: column {self.column} is not finite), "
                f"after the model's window closed at {self.window_closed_s:.4g} s (first ground contact); "
                f"the answer stands (every summary item is settled by then), and the rows up to the breakdown "
                f"are kept")


def find_breakdown(values: np.ndarray, model: Model, core: np.ndarray, dt: float) -> Breakdown | None:
    """The breakdown of a run's rows (rows x the model's columns), or None.  ``core``: the
    indices of the core columns, ascending."""
    bad = ~np.isfinite(values[:, core])
    rows = np.flatnonzero(bad.any(axis=1))
    if not rows.size:
        return None
    row = int(rows[0])
    column = model.columns[int(core[np.flatnonzero(bad[row])[0]])].name
    names = model.column_names()
    valid = values[:, names.index(model.summary_final_when_zero)]
    closed = None
    if valid[row] == 0.0:           # a NaN flag is no closed window: the run is refused
        last = np.flatnonzero(valid[:row] != 0.0)
        closed = float(values[last[-1], names.index("t")]) if last.size else 0.0
    return Breakdown(row, row * dt, column, closed)
