"""Test measurements against the model: reading a CSV (or a workbook's TestData sheet),
and the RMS and peak error of each channel on the model's time base.

The interpolation is exactly the TestData sheet's formulas: for a model time t inside the
measured range, i = the last measured time <= t (clamped to the last segment), then
y[i] + (t - T[i]) * (y[i+1] - y[i]) / (T[i+1] - T[i]).
"""
from __future__ import annotations

import csv
import difflib
import math
from pathlib import Path

import numpy as np
import pandas as pd

from .errors import SheetsimError


def load_test_data(path, columns) -> pd.DataFrame:
    """CSV with a ``t`` column and any Simulation column names; every problem is an error
    naming the file, line and column."""
    path = Path(path)
    if not path.exists():
        raise SheetsimError(f"{path}: no such file")
    try:
        text = path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError:
        raise SheetsimError(f"{path}: not a UTF-8 text (CSV) file") from None
    rows = list(csv.reader(text.splitlines()))
    if not rows or not any(cell.strip() for cell in rows[0]):
        raise SheetsimError(f"{path}: empty; expected a header line 't,<channel>,...'")
    header = [h.strip() for h in rows[0]]
    return _frame(header, rows[1:], columns, lambda line: f"{path}:{line}", first_line=2)


def read_test_data_sheet(ws, path, columns=None) -> pd.DataFrame:
    """The measurements block of a workbook's TestData sheet (header in row 3, data below)."""
    values = [list(r) for r in ws.iter_rows(min_row=3, values_only=True)]
    if not values:
        raise SheetsimError(f"{path}: the TestData sheet is empty")
    header = []
    for cell in values[0]:
        if cell is None or cell == "":
            break
        header.append(str(cell).strip())
    body = []
    for r in values[1:]:
        cells = r[:len(header)]
        if all(c is None for c in cells):
            break
        body.append(["" if c is None else c for c in cells])
    frame = _frame(header, body, columns, lambda line: f"{path} TestData!row {line}", first_line=4)
    from .workbook.testdata_sheet import read_provenance

    frame.attrs.update(read_provenance(values))     # a lab test's provenance and --cfc-model, if any
    return frame


def _frame(header, body, columns, where, first_line):
    if not header or header[0] != "t":
        raise SheetsimError(f"{where(first_line - 1)}: the first column must be 't' (time, s), got "
                            f"{header[0] if header else 'nothing'!r}")
    if len(set(header)) != len(header):
        dup = next(h for h in header if header.count(h) > 1)
        raise SheetsimError(f"{where(first_line - 1)}: column {dup!r} appears twice")
    if columns is not None:
        for k, name in enumerate(header[1:], 2):
            if name not in columns or name == "t":
                close = difflib.get_close_matches(name, list(columns), n=1, cutoff=0.6)
                hint = f"; did you mean {close[0]}?" if close else ""
                raise SheetsimError(f"{where(first_line - 1)}: column {k} {name!r} is not a Simulation column{hint}")
    if len(header) < 2:
        raise SheetsimError(f"{where(first_line - 1)}: no measured channels after 't'")
    data = []
    for i, row in enumerate(body):
        line = first_line + i
        if not any(str(c).strip() for c in row):
            continue
        if len(row) != len(header):
            raise SheetsimError(f"{where(line)}: {len(row)} values, expected {len(header)} ({', '.join(header)})")
        values = []
        for name, cell in zip(header, row):
            try:
                number = float(cell) if not isinstance(cell, bool) else math.nan
            except (TypeError, ValueError):
                number = math.nan
            if not math.isfinite(number):
                raise SheetsimError(f"{where(line)}: column {name} = {str(cell)!r}; expected a finite number")
            values.append(number)
        if data and not values[0] > data[-1][0]:
            what = "repeats" if values[0] == data[-1][0] else "goes back from"
            raise SheetsimError(f"{where(line)}: t = {values[0]:g} {what} the previous time {data[-1][0]:g}; "
                                "times must increase")
        data.append(values)
    if len(data) < 2:
        raise SheetsimError(f"{where(first_line)}: needs at least two measurement rows")
    return pd.DataFrame(data, columns=header)


def interpolate(test_t: np.ndarray, test_y: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Measured values at model times t (NaN outside the measured range), as the sheet does."""
    n = test_t.size
    out = np.full(t.shape, np.nan)
    inside = (t >= test_t[0]) & (t <= test_t[-1])
    i = np.clip(np.searchsorted(test_t, t[inside], side="right"), 1, n - 1) - 1   # 0-based segment
    t0, t1, y0, y1 = test_t[i], test_t[i + 1], test_y[i], test_y[i + 1]
    out[inside] = y0 + (t[inside] - t0) * (y1 - y0) / (t1 - t0)
    return out


def errors(frame: pd.DataFrame, test: pd.DataFrame) -> dict[str, dict[str, float | None]]:
    """Per channel: RMS and peak of (model - measured) over the model rows inside the
    measured time range; None when no model row falls inside it. With
    ``test.attrs["cfc_model"]`` (--cfc-model) the model is CFC filtered first."""
    t = frame["t"].to_numpy()
    test_t = test["t"].to_numpy()
    out = {}
    for ch in test.columns[1:]:
        measured = interpolate(test_t, test[ch].to_numpy(), t)
        err = model_values(frame, test, ch) - measured
        err = err[~np.isnan(measured)]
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
    from .lab.cfc import cfc_filter

    t = frame["t"].to_numpy()
    return cfc_filter(values, float(t[1] - t[0]), cfc, test.attrs.get("cfc_standard", "J211"))
