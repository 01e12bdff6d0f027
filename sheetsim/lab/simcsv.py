"""A CSV of Simulation columns (``t`` then any column names) as a test, and the row parser
the workbook's TestData sheet shares: every problem names the file (or sheet), line and column.
The lab knows no model: the caller passes the column names (and units) it knows, and
``is_simulation_csv`` tells such a CSV from one of lab channels by them.
"""
from __future__ import annotations

import difflib
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import SheetsimError
from . import units
from .codes import ChannelCode
from .csvheader import Stated
from .dialect import read_table
from .labcsv import read_csv_header

if TYPE_CHECKING:
    import pandas as pd


@dataclass
class SimulationTest:
    """A CSV of Simulation columns as read: already the model's columns, units and signs."""

    path: Path
    frame: pd.DataFrame              # t then the columns, in the columns' units
    stated: Stated                   # its '# cfc = N' line
    notes: list
    kind: str = "Simulation CSV"


def is_simulation_csv(path, columns, mapping) -> bool:
    """True when every column after t is a Simulation column (or the header is not one of lab
    channels at all, no code and no name ``mapping`` resolves: then the reader names the bad
    column)."""
    header = read_csv_header(path)
    rest = [h for h in header[1:] if h]
    if all(h in columns for h in rest):
        return True
    return not any(ChannelCode.parse(h) or (mapping is not None and mapping.resolve(h)) for h in rest)


def read_simulation_csv(path, columns, units_of=None) -> SimulationTest:
    """``load_test_data`` as a test of the reader table (sheetsim.lab.readers)."""
    frame = load_test_data(path, columns, units_of)
    return SimulationTest(Path(path), frame, frame.attrs.pop("stated"), frame.attrs["notes"])


def load_test_data(path, columns, units_of=None) -> pd.DataFrame:
    """CSV with a ``t`` column and any Simulation column names, in any dialect
    sheetsim.lab.dialect reads (what it detected in ``attrs["notes"]``); a units row is
    converted to the columns' units (``units_of``: column -> unit); what its ``# cfc = N`` line
    states is ``attrs["stated"]`` (sheetsim.lab.csvheader). Every problem is an error naming the
    file, line and column."""
    path = Path(path)
    if not path.exists():
        raise SheetsimError(f"{path}: no such file")
    table = read_table(path)
    first = table.rows[0][0] if table.rows else table.units_line
    frame = parse_frame(table.names, [cells for _, cells in table.rows], columns, lambda line: f"{path}:{line}",
                        first_line=first, header_line=table.header_line)
    frame["t"] = frame["t"] * table.time_scale
    for name, unit in zip(table.names[1:], table.units[1:]):
        if unit is None:
            continue
        if units_of is None or name not in units_of:
            raise SheetsimError(f"{path}:{table.units_line}: column {name} has a unit ({unit!r}) but the columns' units are not known "
                                "here; give them (units_of) or drop the units row")
        frame[name] = frame[name] * units.factor(unit, units_of[name], where=f"{path}:{table.units_line}: column {name}")
    frame.attrs["notes"] = [] if table.plain else [table.detected]
    frame.attrs["stated"] = table.stated          # '# cfc = N': the class its columns already have
    return frame


def parse_frame(header, body, columns, where, first_line, header_line=None):
    """Rows of cells under ``header`` as a frame of floats; ``where(line)`` names a line."""
    import pandas as pd

    header_line = header_line or first_line - 1
    if not header or header[0] != "t":
        raise SheetsimError(f"{where(header_line)}: the first column must be 't' (time, s), got "
                            f"{header[0] if header else 'nothing'!r}")
    if len(set(header)) != len(header):
        dup = next(h for h in header if header.count(h) > 1)
        raise SheetsimError(f"{where(header_line)}: column {dup!r} appears twice")
    if columns is not None:
        for k, name in enumerate(header[1:], 2):
            if name not in columns or name == "t":
                close = difflib.get_close_matches(name, list(columns), n=1, cutoff=0.6)
                hint = f"; did you mean {close[0]}?" if close else ""
                raise SheetsimError(f"{where(header_line)}: column {k} {name!r} is not a Simulation column{hint}")
    if len(header) < 2:
        raise SheetsimError(f"{where(header_line)}: no measured channels after 't'")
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
