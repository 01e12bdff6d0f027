"""A CSV of Simulation columns (``t`` then any column names) as a test, and the row parser
the workbook's TestData sheet shares: every problem names the file (or sheet), line and column.
"""
from __future__ import annotations

import csv
import difflib
import math
from pathlib import Path

import pandas as pd

from ..errors import SheetsimError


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
    return parse_frame(header, rows[1:], columns, lambda line: f"{path}:{line}", first_line=2)


def parse_frame(header, body, columns, where, first_line):
    """Rows of cells under ``header`` as a frame of floats; ``where(line)`` names a line."""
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
