"""CSV files as lab software exports them: the dialect detected, so that one reader takes them
all (a CSV of lab channels here, a CSV of Simulation columns in sheetsim.lab.simcsv).

- Text: UTF-8 (a BOM dropped), else Windows-1252 (what Windows tools write), else ISO-8859-1.
- Separator: a tab if the header line has one, else ``;`` if it has one, else ``,``; the first
  data line must then split into as many fields as the header.
- Decimal comma: with ``;`` or tab separators, when the data hold numbers such as ``-0,25``;
  every ``,`` in a number is then its decimal point.
- The first column is the time: ``t``, ``time`` or ``Time`` (any case; ``Zeit``), optionally
  with its unit, ``[s]``, ``[ms]``, ``(s)``; ms are converted to s.
- A units row: a second line whose first cell is not a number (``s;deg/s;mm``). A column name
  may carry its unit instead, ``Roll rate [deg/s]``.
- ``#`` lines above the header: comments; ``# cfc = 60`` states the filter class
  (sheetsim.lab.csvheader).
- An empty trailing column (every line ends in the separator, as LabVIEW writes): dropped,
  when its name and every value in it are empty.
What was detected is said in ``Table.detected``, which the provenance carries.
"""
from __future__ import annotations

import csv
import re
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import SheetsimError
from . import units
from .csvheader import Stated, read_comments
from .isomme import decode_as

_TIME = re.compile(r"^(?:t|time|zeit)\s*(?:[\[(]\s*([^\])]*?)\s*[\])])?$", re.IGNORECASE)
_UNIT_IN_NAME = re.compile(r"^(.*?)\s*[\[(]\s*([^\])]+?)\s*[\])]$")
_DECIMAL_COMMA = re.compile(r"^[-+]?\d*,\d+(?:[eE][-+]?\d+)?$")
SEPARATORS = {"\t": "tab", ";": "';'", ",": "','"}


@dataclass
class Table:
    path: Path
    names: list[str]                   # "t", then the columns (a unit in the name taken off)
    units: list[str | None]            # per column, from the units row or the name; [0] the time's
    rows: list[tuple[int, list[str]]]  # (line, cells) of the data, decimal points normalised
    time_scale: float                  # the time column x this = seconds
    detected: str                      # what was detected, for the provenance
    plain: bool = False                # ',', decimal point, 't' in s, UTF-8: nothing to say
    header_line: int = 1               # the line of the column names (after any # lines)
    stated: Stated = field(default_factory=Stated)   # what the # lines state (the filter class)

    @property
    def units_line(self) -> int:
        return self.header_line + 1


def time_column(name: str) -> str | None:
    """The unit of a time column named ``name`` ("s" when none is given), or None when the
    name is not a time column's."""
    m = _TIME.match(str(name).strip())
    if m is None:
        return None
    return m.group(1) or "s"


def read_table(path, header_only: bool = False) -> Table:
    """The table of ``path``; ``header_only``: the names and units, no data rows."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise SheetsimError(f"{path}: cannot read ({exc})") from None
    text, encoding = decode_as(raw)
    lines = [line[:-1] if line.endswith("\r") else line for line in text.split("\n")]
    skip, stated = read_comments(lines, path)
    lines, hl = lines[skip:], skip + 1            # hl: the header's line in the file
    if not lines or not lines[0].strip():
        raise SheetsimError(f"{path}:{hl}: empty; expected a header line such as 't,<channel>,...'")
    sep = next((s for s in SEPARATORS if s in lines[0]), ",")
    rows = list(csv.reader(lines[:3] if header_only else lines, delimiter=sep))
    rows = _drop_empty_tail(rows, path, hl)
    header = [h.strip() for h in rows[0]]
    if time_column(header[0]) is None:
        raise SheetsimError(f"{path}:{hl}: the first column must be 't' (test time; also time or Time, with [s] or "
                            f"[ms]), got {header[0]!r}")
    body_start, unit_row = 1, [None] * len(header)
    if len(rows) > 1 and rows[1] and _is_unit(rows[1][0]):
        unit_row = [u.strip() or None for u in rows[1]][:len(header)] + [None] * max(0, len(header) - len(rows[1]))
        body_start = 2
    first = next((r for r in rows[body_start:] if any(c.strip() for c in r)), None)
    if first is not None and len(first) != len(header):
        line = rows.index(first) + hl
        raise SheetsimError(f"{path}:{line}: {len(first)} fields with separator {SEPARATORS[sep]}, the header has "
                            f"{len(header)}; expected one separator (',', ';' or tab) throughout")
    decimal = "," if sep != "," and any(_DECIMAL_COMMA.match(c.strip()) for r in rows[body_start:] for c in r) else "."
    names, col_units = [header[0]], [unit_row[0]]
    for name, unit in zip(header[1:], unit_row[1:]):
        m = _UNIT_IN_NAME.match(name)
        if m and units.normalise(m.group(2)) is not None:
            if unit is not None and units.normalise(unit) != units.normalise(m.group(2)):
                raise SheetsimError(f"{path}:{hl + 1}: column {name!r} says {m.group(2)!r}, the units row {unit!r}")
            name, unit = m.group(1), unit or m.group(2)
        names.append(name)
        col_units.append(unit)
    in_name, in_row = _TIME.match(header[0]).group(1), unit_row[0]
    if in_name and in_row and units.normalise(in_name) != units.normalise(in_row):
        raise SheetsimError(f"{path}:{hl + 1}: the time column is {header[0]!r} but the units row says {in_row!r}")
    time_unit = in_name or in_row or "s"
    if units.quantity(time_unit) != "time":
        raise SheetsimError(f"{path}:{hl + 1 if unit_row[0] else hl}: the unit of the time column is {time_unit!r}; "
                            "expected s or ms")
    body = []
    for i, row in enumerate(rows[body_start:], body_start + hl):
        cells = [c.strip() for c in row]
        if decimal == ",":                # '1.234,5' is left as it is, to be refused as written
            cells = [c if "." in c else c.replace(",", ".") for c in cells]
        body.append((i, cells))
    detected = (f"CSV as exported: separator {SEPARATORS[sep]}, decimal {'comma' if decimal == ',' else 'point'}, "
                f"{f'a units row (line {hl + 1})' if body_start == 2 else 'no units row'}, time column {header[0]!r} in "
                f"{units.normalise(time_unit)}, text {encoding}")
    names[0] = "t"
    col_units[0] = time_unit
    plain = (sep, decimal, header[0], units.normalise(time_unit), encoding) == (",", ".", "t", "s", "UTF-8")
    return Table(path, names, col_units, body, units.factor(time_unit, "s"), detected, plain, hl, stated)


def _drop_empty_tail(rows: list[list[str]], path, hl: int) -> list[list[str]]:
    """``rows`` without an empty trailing column: a header ending in the separator (its last
    name empty) over lines that all end in it too, as LabVIEW and spreadsheet exports write.
    A value under that empty name is an error: the column is not empty, it has no name."""
    while len(rows[0]) > 1 and not rows[0][-1].strip():
        width = len(rows[0])
        for i, row in enumerate(rows[1:], hl + 1):
            if len(row) == width and row[-1].strip():
                raise SheetsimError(f"{path}:{i}: column {width} has no name in the header (line {hl}) but holds "
                                    f"{row[-1].strip()!r}; an empty trailing column (every line ending in the "
                                    "separator) is read past only when it is empty throughout: name the column")
        rows = [row[:-1] if len(row) == width else row for row in rows]
    return rows


def _is_unit(cell: str) -> bool:
    """A units row's first cell: empty or a word (``s``, ``ms``), not a number gone wrong."""
    c = cell.strip()
    return not is_number(c.replace(",", ".")) and (c == "" or re.search(r"[^0-9\s.,+\-eE]", c) is not None)


def is_number(s) -> bool:
    """Whether ``float`` reads ``s``."""
    try:
        float(s)
        return True
    except (TypeError, ValueError):
        return False
