"""A CSV of lab channels: a ``t`` column (test time) and one column per channel named by its
ISO channel code (or anything a mapping file names), optionally a second line of units::

    t,10VEHCCG0000AVX0,11WARC000000DSZ0
    s,deg/s,mm
    -0.1,0.13,-0.2
    ...

Exports in other dialects (``;`` or tab separators, decimal commas, ``Time [ms]``,
Windows-1252 text) are read alike: sheetsim.lab.dialect. A column named neither by a code
nor by a model column is mapped by its name in a mapping file. Each column becomes a channel
of a LabTest with the CSV's time axis, so it is mapped, converted, filtered and put on the
model's time base exactly as an ISO-MME test. A ``# cfc = N`` line above the header
(sheetsim.lab.csvheader) is every channel's filter class.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..errors import SheetsimError
from .channels import Channel, LabTest, norm
from .dialect import is_number, read_table
from .isomme import NOVALUE


def read_csv_header(path) -> list[str]:
    """The column names (``t`` first, units in names taken off), whatever the dialect."""
    return read_table(path, header_only=True).names


def read_lab_csv(path) -> LabTest:
    path = Path(path)
    table = read_table(path)
    header = table.names
    if len(header) < 2:
        raise SheetsimError(f"{path}:{table.header_line}: no channels after 't'")
    for k, h in enumerate(header):
        if header.index(h) != k:
            raise SheetsimError(f"{path}:{table.header_line}: column {h!r} appears twice")
    data = _fast(table, len(header))
    for i, row in [] if data else table.rows:         # the slow way: NOVALUE, gaps, or an error to name
        if not any(row):
            continue
        if len(row) != len(header):
            raise SheetsimError(f"{path}:{i}: {len(row)} values, expected {len(header)} ({', '.join(header)})")
        values = []
        for name, s in zip(header, row):
            if s.upper() in (NOVALUE, "") and name != "t":
                values.append(math.nan)
                continue
            v = float(s) if is_number(s) else math.nan
            if not math.isfinite(v):
                raise SheetsimError(f"{path}:{i}: column {name} = {s!r}; expected a finite number (or NOVALUE)")
            values.append(v)
        if data and not values[0] > data[-1][1][0]:
            raise SheetsimError(f"{path}:{i}: t = {values[0]:g} does not increase from {data[-1][1][0]:g}")
        data.append((i, values))
    if len(data) < 2:
        raise SheetsimError(f"{path}: needs at least two rows of samples")
    table_values = np.array([v for _, v in data])
    t = table_values[:, 0] * table.time_scale
    steps = np.diff(t)
    first_line = data[0][0]
    stated = table.stated
    # '# cfc = N' is each channel's "Channel frequency class", as an ISO-MME channel header says it
    header_of = {} if not stated.cfc else {norm("Channel frequency class"): (stated.cfc, stated.line)}
    channels = []
    for k, name in enumerate(header[1:], 1):
        values = table_values[:, k]
        ch = Channel(number=k, code=name, name=name, unit=table.units[k], file=f"{path} column {k + 1}",
                     header=dict(header_of), values=values, time=t, reference="explicit", dt=float(np.median(steps)),
                     t_first=float(t[0]), data_line=first_line, missing=int(np.sum(np.isnan(values))))
        channels.append(ch)
    return LabTest(path, path.stem, {}, channels, kind="CSV", notes=[table.detected], stated=stated)


def _fast(table, width) -> list:
    """[(line, values)] when every cell is a finite number and the times increase, else []."""
    rows = [(i, r) for i, r in table.rows if any(r)]
    try:
        values = np.array([r for _, r in rows], dtype=float)
    except ValueError:                                  # ragged, NOVALUE, empty cells, text
        return []
    if values.ndim != 2 or values.shape[1] != width or len(rows) < 2 or not np.all(np.isfinite(values)) \
            or not np.all(np.diff(values[:, 0]) > 0):
        return []
    return [(i, list(v)) for (i, _), v in zip(rows, values)]
