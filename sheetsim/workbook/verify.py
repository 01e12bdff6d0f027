"""Compare a workbook recalculated by a real spreadsheet application with the evaluator.

The measure: per cell |a - b| / max(|b|, floor), where the floor of a column is 1e-3 of
its largest magnitude (and at least 1e-6 in SI units), so values that pass through zero
are judged against the column's scale.  Agreement is the worst cell within ``rtol``.

Why 1e-3: a column summed from terms far larger than itself carries their last bits.  With
tyre friction and yaw on, an acceleration passing zero (``rot_acc_c``, ``roll_acc``) is the
difference of moments of 1e4-1e5 N m, and LibreOffice's addition (which sets a near-cancelling
sum to 0) leaves it 5e-11 from the evaluator's at values of 0.017: 3e-9 of the value, 3e-13 of
the column's largest, while every state (roll, y, vy, yaw) agrees to 7e-16 of its scale.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..model.labels import NOT_REACHED
from .budget_sheet import read_budget

RTOL = 1e-9
COLUMN_FLOOR = 1e-3
ABS_FLOOR = 1e-6


@dataclass
class ColumnDiff:
    name: str
    worst: float          # worst scaled difference
    abs_diff: float
    row: int              # data row (0 = t = 0) of the worst cell
    problem: str = ""     # non-numeric cell, missing column, ...


def compare_frames(sheet_rows: list[list], frame: pd.DataFrame) -> list[ColumnDiff]:
    """``sheet_rows``: the Simulation sheet as read back (header, units, then data)."""
    header = [h for h in sheet_rows[0]]
    data = sheet_rows[2:]
    out = []
    if len(data) != len(frame):
        return [ColumnDiff("(rows)", np.inf, np.inf, 0, f"sheet has {len(data)} timestep rows, evaluator {len(frame)}")]
    for name in frame.columns:
        if name not in header:
            out.append(ColumnDiff(name, np.inf, np.inf, 0, "column missing from the sheet"))
            continue
        k = header.index(name)
        raw = [row[k] if k < len(row) else None for row in data]
        bad = [i for i, v in enumerate(raw) if not isinstance(v, float)]
        if bad:
            out.append(ColumnDiff(name, np.inf, np.inf, bad[0], f"cell at t-row {bad[0]} is {raw[bad[0]]!r}"))
            continue
        out.append(_diff(name, np.array(raw), frame[name].to_numpy()))
    return out


def _diff(name, got: np.ndarray, want: np.ndarray) -> ColumnDiff:
    got, want = np.asarray(got, dtype=float), np.asarray(want, dtype=float)
    odd = ~(np.isfinite(got) & np.isfinite(want))
    if odd.any():                  # a NaN or infinity on either side never agrees (nan > tol is False)
        i = int(np.flatnonzero(odd)[0])
        return ColumnDiff(name, np.inf, np.inf, i, f"not a finite number at t-row {i}: sheet {got[i]!r}, "
                                                   f"evaluator {want[i]!r}")
    scale = float(np.max(np.abs(want))) if want.size else 0.0
    floor = max(COLUMN_FLOOR * scale, ABS_FLOOR)
    diff = np.abs(got - want)
    scaled = diff / np.maximum(np.abs(want), floor)
    i = int(np.argmax(scaled))
    return ColumnDiff(name, float(scaled[i]), float(diff[i]), i)


def compare_summary(sheet_rows: list[list], summary: dict) -> list[ColumnDiff]:
    """The Summary sheet (key in column A, value in column B) against ``summarize``."""
    got = {row[0]: row[1] for row in sheet_rows if row and isinstance(row[0], str) and len(row) > 1}
    out = []
    for key, want in summary.items():
        if key == "stops_reached":
            continue
        if key not in got:
            out.append(ColumnDiff(key, np.inf, np.inf, 0, "missing from the Summary sheet"))
            continue
        value = got[key]
        if want is None:                  # the sheet says so in words (an older workbook: blank)
            ok = value in (NOT_REACHED, "", None)
            out.append(ColumnDiff(key, 0.0 if ok else np.inf, 0.0, 0, "" if ok else f"sheet {value!r}, evaluator none"))
        elif not isinstance(value, float):
            out.append(ColumnDiff(key, np.inf, np.inf, 0, f"sheet {value!r}, evaluator {want!r}"))
        else:
            out.append(_diff(key, np.array([value]), np.array([float(want)])))
    return out


def compare_budget(sheet_rows: list[list], want: dict[str, float | None]) -> list[ColumnDiff]:
    """The Budget sheet's values (``budget_sheet.read_budget``: keys in hidden column A, parts
    in a hidden row) against the budget sheetsim computes now for the workbook's parameters
    (``budget_sheet.flat``): a block left from other parameters, or typed over, differs."""
    got, _ = read_budget(sheet_rows)
    out = []
    for key, value in want.items():
        if key not in got:
            out.append(ColumnDiff(key, np.inf, np.inf, 0, "missing from the Budget sheet"))
            continue
        cell = got[key]
        if value is None:
            ok = cell is None
            out.append(ColumnDiff(key, 0.0 if ok else np.inf, 0.0, 0, "" if ok else f"sheet {cell!r}, sheetsim none"))
        elif cell is None:
            out.append(ColumnDiff(key, np.inf, np.inf, 0, f"sheet has no number, sheetsim {value!r}"))
        else:
            out.append(_diff(key, np.array([float(cell)]), np.array([value])))
    return out


def agrees(diffs: list[ColumnDiff], rtol: float = RTOL) -> bool:
    return all(d.worst <= rtol and not d.problem for d in diffs)
