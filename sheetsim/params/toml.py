"""Reading a parameter file (TOML) and applying it to a parameter set: the layer below the
templates (which are such files) and the partial files that name a template as their base.

A value is ``name = { value = ..., source = "...", estimate = true }`` or plainly
``name = 1412``, under ``[params]`` or at the top level; a table is ``[tables.NAME]`` with
one array per field and replaces the base's table whole.  A partial file names its base
with ``vehicle = "midsize"`` and ``ramp = "adac"``; everything it does not list comes from
those templates.  Every error names the file and line.
"""
from __future__ import annotations

import math
import re
import tomllib
from pathlib import Path

from ..errors import ParamError
from .paramset import ParamSet, unknown_message
from .schema import PARAM_BY_NAME, TABLE_BY_NAME

# top-level keys that are not parameters
# fit: params.fit; correlation: params.spreads
_HEADER_KEYS = ("vehicle", "ramp", "description", "params", "tables", "fit", "correlation")
_TABLE_KEYS = ("source", "estimate")


MAX_NESTING = 50                       # arrays and inline tables inside each other


def read_toml(path: Path) -> dict:
    try:
        text = path.read_text(encoding="utf-8")
        _check_nesting(path, text)       # tomllib recurses: 2000 levels were a RecursionError
        return tomllib.loads(text)
    except RecursionError:
        raise ParamError(f"{path}: nested too deeply to read (at most {MAX_NESTING} levels)") from None
    except tomllib.TOMLDecodeError as exc:
        raise ParamError(f"{path}: not valid TOML: {exc}") from None
    except UnicodeDecodeError as exc:
        raise ParamError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    except OSError as exc:
        raise ParamError(f"{path}: cannot read: {exc.strerror}") from None


def _check_nesting(path: Path, text: str) -> None:
    """Refuse arrays or inline tables nested deeper than MAX_NESTING, before parsing: a
    scan that skips strings and comments (a bracket there is text)."""
    depth, i, n = 0, 0, len(text)
    while i < n:
        c = text[i]
        if c in "\"'":
            quote = text[i:i + 3] if text[i:i + 3] in ('"""', "'''") else c
            i += len(quote)
            while i < n and not text.startswith(quote, i):
                i += 2 if quote[0] == '"' and text[i] == "\\" else 1
            i += len(quote)
            continue
        if c == "#":
            end = text.find("\n", i)
            i = n if end < 0 else end
            continue
        if c in "[{":
            depth += 1
            if depth > MAX_NESTING:
                raise ParamError(f"{path}:{text.count(chr(10), 0, i) + 1}: arrays or tables nested more than "
                                 f"{MAX_NESTING} levels deep")
        elif c in "]}":
            depth = max(depth - 1, 0)
        i += 1


def line_of(text: str, name: str, table: bool = False) -> int:
    """The line defining ``name`` (a key, or with ``table`` a ``[tables.NAME]`` header); 0 if unseen."""
    # [ \t]*, not \s*: a blank line before the key must not count as its line
    pattern = rf"^[ \t]*\[tables\.{re.escape(name)}\]" if table else rf"^[ \t]*{re.escape(name)}\s*="
    match = re.search(pattern, text, re.M)
    return text.count("\n", 0, match.start()) + 1 if match else 0


def apply_file(ps: ParamSet, path: Path, label: str | None = None, data: dict | None = None):
    """Set every value and table the file holds on ``ps`` (``label`` names the file in
    messages; the bare file name by default, as for the bundled templates)."""
    data = read_toml(path) if data is None else data
    text = path.read_text(encoding="utf-8")
    label = label or path.name

    def where(name, table=False):
        return f"{label}:{line_of(text, name, table)}"

    params = data.get("params", {})
    if not isinstance(params, dict):
        raise ParamError(f"params ({where('params')}): expected a [params] section of NAME = VALUE lines")
    top = {k: v for k, v in data.items() if k not in _HEADER_KEYS}
    for name in set(top) & set(params):  # one would win silently
        lines = [text.count("\n", 0, m.start()) + 1 for m in re.finditer(rf"^[ \t]*{re.escape(name)}\s*=", text, re.M)]
        raise ParamError(f"{name} is given twice ({label}:{lines[0] if lines else 0} at the top level and "
                         f"{label}:{lines[-1] if lines else 0} under [params]); keep one")
    for name in top:
        if name not in PARAM_BY_NAME:
            known = list(PARAM_BY_NAME) + list(_HEADER_KEYS)
            raise ParamError(unknown_message("parameter", name, known) + f" ({where(name)})")
    for name, entry in {**top, **params}.items():
        at = where(name)
        if name not in PARAM_BY_NAME:
            hint = "; tables go in a [tables.NAME] section" if name in TABLE_BY_NAME else ""
            raise ParamError(unknown_message("parameter", name, PARAM_BY_NAME) + f"{hint} ({at})")
        if isinstance(entry, dict):
            if "value" not in entry:
                raise ParamError(f"{name} ({at}): expected a number or {{ value = ..., source = \"...\" }}")
            ps.set(name, entry["value"], origin=at)
            ps.notes[name] = _note(entry) or f"from {at}"
            if "log_sd" in entry:
                ps.spreads[name] = _log_sd(name, entry["log_sd"], at)
        else:
            ps.set(name, entry, origin=at)
            ps.notes[name] = f"from {at}"
    tables = data.get("tables", {})
    if not isinstance(tables, dict):
        raise ParamError(f"tables ({where('tables')}): expected [tables.NAME] sections")
    for name, entry in tables.items():
        at = where(name, table=True)
        if name not in TABLE_BY_NAME:
            raise ParamError(unknown_message("table", name, TABLE_BY_NAME) + f" ({at})")
        fields = TABLE_BY_NAME[name].fields
        if not isinstance(entry, dict):
            raise ParamError(f"table {name} ({at}): expected a [tables.{name}] section with {', '.join(fields)}")
        for key in entry:
            if key not in fields and key not in _TABLE_KEYS:
                raise ParamError(unknown_message(f"field of table {name}", key, fields + _TABLE_KEYS) + f" ({at})")
        missing = [f for f in fields if f not in entry]
        if missing:
            raise ParamError(f"table {name} ({at}): missing {', '.join(missing)} (a table is replaced whole: "
                             f"give {', '.join(fields)})")
        for f in fields:
            if not isinstance(entry[f], list):
                raise ParamError(f"table {name} ({at}): {f} must be a list of numbers, got {entry[f]!r}")
        ps.tables[name] = {f: list(entry[f]) for f in fields}
        ps.notes[name] = _note(entry) or f"from {at}"
        ps.origin[name] = at


def _log_sd(name: str, value, at: str) -> float:
    """An estimate's spread beside its value: the sd of ln(value), a number >= 0."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
        raise ParamError(f"{name} ({at}): log_sd = {value!r}, expected the sd of ln(value), a number >= 0 "
                         "(0.09: about 9 %)")
    return float(value)


def _note(entry: dict) -> str:
    source = entry.get("source", "")
    return f"Estimate: {source}" if entry.get("estimate") else source
