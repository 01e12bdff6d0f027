"""Formulas compared by meaning, not by text.

Spreadsheet clients re-save a workbook's formulas in their own spelling: LibreOffice keeps
ours, Gnumeric writes ``speed_kmh/3.59999999999999999991`` for ``speed_kmh/3.6`` (the same
double), clients differ in ``$`` anchors, spacing, the case of function names and the
``_xlfn.`` prefix of newer functions.  ``canon`` reduces a formula to a form in which all of
those agree; ``relative`` also writes every cell reference relative to the formula's own
cell (R1C1 style), so a shared formula's master stands for every cell it is shared to
without translating each one.
"""
from __future__ import annotations

import re

# a string literal, a name or cell reference (optionally sheet-qualified), a number, spaces
_TOKEN = re.compile(r'"(?:[^"]|"")*"'
                    r"|'(?:[^']|'')*'!"
                    r"|\$?[A-Za-z]{1,3}\$?[0-9]+(?![A-Za-z0-9_.(!])"
                    r"|[A-Za-z_\\][A-Za-z0-9_.]*!?"
                    r"|[0-9]+\.?[0-9]*(?:[eE][+-]?[0-9]+)?|\.[0-9]+(?:[eE][+-]?[0-9]+)?"
                    r"|\s+|.")
_REF = re.compile(r"(\$?)([A-Za-z]{1,3})(\$?)([0-9]+)")
_PREFIXES = ("_XLFN._XLWS.", "_XLFN.", "_XLWS.")
_MAX_COL, _MAX_ROW = 16384, 1048576


def col_index(letters: str) -> int:
    """1-based column number of column letters (A -> 1, AA -> 27)."""
    n = 0
    for ch in letters.upper():
        n = n * 26 + ord(ch) - 64
    return n


def _tokens(formula: str):
    """(kind, text) for each token: 's' string, 'ref' cell reference, 'num', 'name', 'op'."""
    body = formula[1:] if formula.startswith("=") else formula
    toks = _TOKEN.findall(body)
    out = []
    for i, tok in enumerate(toks):
        c = tok[0]
        if tok.isspace():
            continue
        if c == '"':
            out.append(("s", tok))
        elif c.isdigit() or (c == "." and len(tok) > 1):
            out.append(("num", tok))
        elif c == "$" or c.isalpha() or c in "_\\'":
            nxt = next((t for t in toks[i + 1:] if not t.isspace()), "")
            m = _REF.fullmatch(tok)
            if m and nxt != "(" and col_index(m.group(2)) <= _MAX_COL and 0 < int(m.group(4)) <= _MAX_ROW:
                out.append(("ref", tok))
            else:
                out.append(("name", tok))
        else:
            out.append(("op", tok))
    return out


def _name(tok: str) -> str:
    up = tok.upper()
    for p in _PREFIXES:
        if up.startswith(p):
            return up[len(p):]
    return up


def _num(tok: str) -> str:
    try:
        return repr(float(tok))
    except ValueError:        # pragma: no cover - the token pattern only admits numbers
        return tok


def canon(formula: str) -> str:
    """The formula in one spelling: no spaces or ``$``, names upper case, numbers as doubles."""
    parts = []
    for kind, tok in _tokens(formula):
        if kind == "s":
            parts.append(tok)
        elif kind == "num":
            parts.append(_num(tok))
        elif kind == "ref":
            parts.append(tok.replace("$", "").upper())
        elif kind == "name":
            parts.append(_name(tok))
        else:
            parts.append(tok)
    return "\x1f".join(parts)


def relative(formula: str, row: int, col: int) -> str | None:
    """``canon`` with every cell reference written relative to (row, col), both 1-based;
    None when a reference is anchored with ``$`` (its meaning then changes from cell to
    cell of a shared range, so the caller compares that cell on its own)."""
    parts = []
    for kind, tok in _tokens(formula):
        if kind == "ref":
            m = _REF.fullmatch(tok)
            if m.group(1) or m.group(3):
                return None
            parts.append(f"R[{int(m.group(4)) - row}]C[{col_index(m.group(2)) - col}]")
        elif kind == "s":
            parts.append(tok)
        elif kind == "num":
            parts.append(_num(tok))
        elif kind == "name":
            parts.append(_name(tok))
        else:
            parts.append(tok)
    return "\x1f".join(parts)


def translate(formula: str, d_row: int, d_col: int) -> str:
    """The formula moved by (d_row, d_col), as a shared formula's master is for each of
    its cells: relative parts of references move, ``$`` parts stay."""
    out = []
    for kind, tok in _tokens(formula):
        if kind != "ref":
            out.append(tok)
            continue
        m = _REF.fullmatch(tok)
        c = col_index(m.group(2)) + (0 if m.group(1) else d_col)
        r = int(m.group(4)) + (0 if m.group(3) else d_row)
        if not (0 < c <= _MAX_COL and 0 < r <= _MAX_ROW):
            return "#REF!"
        out.append(f"{m.group(1)}{col_letters(c)}{m.group(3)}{r}")
    return ("=" if formula.startswith("=") else "") + "".join(out)


def col_letters(n: int) -> str:
    s = ""
    while n:
        n, rem = divmod(n - 1, 26)
        s = chr(65 + rem) + s
    return s


def same_formula(found: str, want: str) -> bool:
    """Whether two formulas at the same cell mean the same (see the module's note)."""
    f, w = found.lstrip("="), want.lstrip("=")
    return f == w or canon(f) == canon(w)
