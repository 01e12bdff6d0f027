"""Which test channel feeds which model column, and how: the built-in mapping
(sheetsim.lab.codes.DEFAULT_MAPPING) and a user mapping file (``--channels MAP.toml``).

Mapping file::

    defaults = true                  # keep the built-in mapping for channels not listed (default)

    [channels]
    "10VEHCCG0000AVX0" = "roll_rate_deg"                    # a code -> a column
    "11WARC??????DSZ?" = { column = "s_fl", sign = -1 }     # a pattern ('?' one character, '*' any run)
    "10LAB0000000AVY0" = { column = "pitch_rate_deg", unit = "deg/s", scale = 1.02, offset = 0.0,
                           axes = "sheetsim" }
    "10VEHCCG0000ANX0" = false                              # leave this channel out

The value in the column is ``sign x axes_sign x scale x (value converted to the column's
unit) + offset`` (offset in the column's unit). ``axes_sign`` is the J211 -> sheetsim sign
of the code's dimension and direction (``axes = "J211"``, the default) or 1 when the channel
is already in sheetsim's signs (``axes = "sheetsim"``). ``unit`` replaces the channel's own
``Unit`` header (needed when it is missing). User entries are tried first, in file order.
"""
from __future__ import annotations

import difflib
import fnmatch
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import SheetsimError
from . import units
from .codes import DEFAULT_MAPPING
from .nhtsa_codes import DEFAULT_MAPPING as NHTSA_MAPPING

KEYS = {"column", "scale", "offset", "sign", "unit", "axes"}


@dataclass(frozen=True)
class MapEntry:
    pattern: str                    # upper-case fnmatch pattern or exact code
    column: str | None              # None: leave the channel out
    scale: float = 1.0
    offset: float = 0.0
    sign: int = 1
    unit: str | None = None
    axes: str = "J211"
    source: str = "built-in"        # "built-in" or "FILE:LINE"
    description: str = ""

    def matches(self, code: str) -> bool:
        """The code or name itself (so a name with brackets matches as written), or the pattern."""
        code = code.strip().upper()
        return code == self.pattern or fnmatch.fnmatchcase(code, self.pattern)


@dataclass
class Mapping:
    entries: list[MapEntry] = field(default_factory=list)
    source: str = "built-in"

    @classmethod
    def default(cls) -> "Mapping":
        return cls([MapEntry(p, c, description=d) for p, c, d in DEFAULT_MAPPING + NHTSA_MAPPING])

    def resolve(self, code: str) -> MapEntry | None:
        for entry in self.entries:
            if entry.matches(code):
                return entry
        return None


def load_mapping(path=None, columns=None) -> Mapping:
    """The built-in mapping, or ``path`` (a TOML mapping file) in front of it. ``columns``
    (the model's column names) checks every target; each problem names the file and line."""
    if path is None:
        return Mapping.default()
    if isinstance(path, Mapping):
        return path
    path = Path(path)
    if not path.is_file():
        raise SheetsimError(f"{path}: no such mapping file")
    raw = path.read_bytes()
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise SheetsimError(f"{path}: not a UTF-8 text (TOML) file") from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SheetsimError(f"{path}: not a valid TOML mapping file ({exc})") from None
    lines = text.splitlines()

    def where(key=None):
        return f"{path}:{_line_of(lines, key)}" if key else str(path)

    unknown = set(doc) - {"defaults", "channels"}
    if unknown:
        key = sorted(unknown)[0]
        raise SheetsimError(f"{where(key)}: unknown key {key!r}; a mapping file has 'defaults = true|false' "
                            "and a [channels] table")
    use_defaults = doc.get("defaults", True)
    if not isinstance(use_defaults, bool):
        raise SheetsimError(f"{where('defaults')}: defaults must be true or false")
    table = doc.get("channels")
    if not isinstance(table, dict) or not table:
        raise SheetsimError(f"{path}: expected a [channels] table of \"CODE or pattern\" = \"column\" entries")
    entries = []
    for key, value in table.items():
        entries.append(_entry(key, value, where(key), columns))
    if use_defaults:
        entries += Mapping.default().entries
    return Mapping(entries, str(path))


def _entry(key, value, where, columns) -> MapEntry:
    pattern = key.strip().upper()
    if not pattern:
        raise SheetsimError(f"{where}: an empty channel code or pattern")
    if value is False:
        return MapEntry(pattern, None, source=where)
    if isinstance(value, str):
        value = {"column": value}
    if not isinstance(value, dict):
        raise SheetsimError(f"{where}: {key!r} = {value!r}; expected a column name, false, or "
                            "{ column = \"...\", scale = ..., offset = ..., sign = 1|-1, unit = \"...\", axes = ... }")
    bad = set(value) - KEYS
    if bad:
        raise SheetsimError(f"{where}: {key!r}: unknown key {sorted(bad)[0]!r} (expected {', '.join(sorted(KEYS))})")
    column = value.get("column")
    if not isinstance(column, str) or not column:
        raise SheetsimError(f"{where}: {key!r}: 'column' (a Simulation column name) is missing")
    if columns is not None and column not in columns:
        close = difflib.get_close_matches(column, list(columns), n=1, cutoff=0.6)
        hint = f"; did you mean {close[0]}?" if close else ""
        raise SheetsimError(f"{where}: {key!r}: {column!r} is not a Simulation column{hint}")
    scale = _number(value.get("scale", 1.0), where, key, "scale")
    if scale == 0:
        raise SheetsimError(f"{where}: {key!r}: scale = 0 would erase the channel")
    offset = _number(value.get("offset", 0.0), where, key, "offset")
    sign = value.get("sign", 1)
    if sign not in (1, -1) or isinstance(sign, bool):
        raise SheetsimError(f"{where}: {key!r}: sign = {sign!r}; expected 1 or -1")
    unit = value.get("unit")
    if unit is not None and (not isinstance(unit, str) or units.normalise(unit) is None):
        raise SheetsimError(f"{where}: {key!r}: unit {unit!r} is not one sheetsim converts ({units.known_units()})")
    axes = value.get("axes", "J211")
    if axes not in ("J211", "sheetsim"):
        raise SheetsimError(f"{where}: {key!r}: axes = {axes!r}; expected \"J211\" (the code's direction, "
                            "converted) or \"sheetsim\" (already in sheetsim's signs)")
    return MapEntry(pattern, column, scale, offset, int(sign), unit, axes, where)


def _number(v, where, key, name) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise SheetsimError(f"{where}: {key!r}: {name} = {v!r}; expected a finite number")
    return float(v)


def _line_of(lines, key) -> int:
    """The first line that starts with ``key`` (quoted or bare), for error messages."""
    for i, line in enumerate(lines, 1):
        s = line.strip()
        for form in (f'"{key}"', f"'{key}'", key):
            if s.startswith(form) and s[len(form):].lstrip().startswith("="):
                return i
    return 1
