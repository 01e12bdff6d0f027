"""Python back end: an expression tree as Python source, and a whole row loop (and the
batch kernel) generated from it.

The generated loop is plain scalar Python over the ``math`` module (the C library's
functions, as LibreOffice uses), so it runs as is.  The compiled engine's LLVM IR
(``to_llvm``) means the same, operation for operation, so both engines give identical
numbers (a test checks this); the source also keys the compiled engine's cache.
"""
from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Protocol

import numpy as np

from .functions import FUNCTIONS
from .nodes import BinOp, Col, Compare, Const, Expr, ExprError, Func, Match, Neg, Param, TableAt, TableRows, walk

# Python precedence levels (higher binds tighter); `**` is right-associative in Python,
# so both of its operands are parenthesised unless atomic.
_PREC = {"or": 1, "and": 2, "not": 3, "cmp": 4, "+": 5, "-": 5, "*": 6, "/": 6, "^": 8}
_ATOM = 10
_CMP = {"<": "<", "<=": "<=", ">": ">", ">=": ">=", "=": "==", "<>": "!="}
_SCALAR_NAME = {"MIN": "min", "MAX": "max", "ABS": "abs", "SQRT": "math.sqrt",
                "SIN": "math.sin", "COS": "math.cos", "ATAN2": "math.atan2"}


class PythonNames(Protocol):
    def param(self, name: str) -> str: ...
    def column(self, name: str, lag: int) -> str: ...
    def table(self, table: str, field: str) -> str: ...


def to_python(node: Expr, names: PythonNames) -> str:
    text, _ = _fmt(node, names)
    return text


def _wrap(child, names, min_prec):
    text, prec = _fmt(child, names)
    return f"({text})" if prec < min_prec else text


def _fmt(node: Expr, names) -> tuple[str, int]:
    if isinstance(node, Const):
        v = node.value
        if not math.isfinite(v):
            raise ExprError(f"{v} cannot be evaluated as a constant")
        return repr(float(v)), (_ATOM if math.copysign(1.0, v) > 0 else 0)   # -0.0 too
    if isinstance(node, Param):
        return names.param(node.name), _ATOM
    if isinstance(node, Col):
        return names.column(node.name, node.lag), _ATOM
    if isinstance(node, Neg):
        return "-" + _wrap(node.operand, names, _ATOM), 0
    if isinstance(node, BinOp):
        p = _PREC[node.op]
        op = "**" if node.op == "^" else node.op
        if node.op == "^":
            # math.pow, not **: a negative base with a fractional exponent is an error (as
            # Excel's #NUM!), never a complex number; both call the C library's pow
            return f"math.pow({to_python(node.left, names)}, {to_python(node.right, names)})", _ATOM
        return f"{_wrap(node.left, names, p)} {op} {_wrap(node.right, names, p + 1)}", p
    if isinstance(node, Compare):
        p = _PREC["cmp"]
        return f"{_wrap(node.left, names, p + 1)} {_CMP[node.op]} {_wrap(node.right, names, p + 1)}", p
    if isinstance(node, Func):
        a = node.args
        if node.name == "IF":
            return f"({to_python(a[1], names)} if {to_python(a[0], names)} else {to_python(a[2], names)})", _ATOM
        if node.name in ("AND", "OR"):
            # & and | evaluate every argument, as Excel does (no short-circuit)
            op = " & " if node.name == "AND" else " | "
            return "(" + op.join(f"({to_python(x, names)})" for x in a) + ")", _ATOM
        if node.name == "NOT":
            return f"(not {_wrap(a[0], names, _PREC['not'])})", _ATOM
        if node.name in ("MIN", "MAX") and len(a) == 1:
            return _fmt(a[0], names)
        if node.name == "PI":
            return "math.pi", _ATOM
        fname = _SCALAR_NAME.get(node.name)
        if fname is None or node.name not in FUNCTIONS:
            raise ExprError(f"the Python back end has no scalar form of {node.name}")
        return f"{fname}({', '.join(to_python(x, names) for x in a)})", _ATOM
    if isinstance(node, Match):
        return f"_match({names.table(node.table, node.key)}, {to_python(node.x, names)})", _ATOM
    if isinstance(node, TableAt):
        return f"{names.table(node.table, node.field)}[int({to_python(node.index, names)}) - 1]", _ATOM
    if isinstance(node, TableRows):
        return f"float({names.table(node.table, node.field)}.shape[0])", _ATOM
    raise ExprError(f"the Python back end cannot express {type(node).__name__}: {node!r}")


# -- the generated row loop --------------------------------------------------------

_HELPERS = '''
def _match(key, x):
    """1-based segment of x in ascending key, clamped to 1..n-1 (as the Excel form)."""
    n = key.shape[0]
    if x < key[0]:
        x = key[0]
    i = 1
    while i < n and key[i] <= x:
        i += 1
    return float(min(i, n - 1))


def _all_finite(values):
    """Every value finite: a sum of finite values that overflowed is no breakdown."""
    for x in values:
        if not math.isfinite(x):
            return False
    return True
'''


class _LoopNames:
    def __init__(self, tables):
        self.tables = tables

    def param(self, name):
        return f"p_{name}"

    def column(self, name, lag):
        return f"{'o' if lag else 'v'}_{name}"

    def table(self, table, field):
        key = (table, field)
        if key not in self.tables:
            raise ExprError(f"unknown table column {table}.{field}")
        return f"t_{table}_{field}"


def loop_source(columns, order, params, tables) -> str:
    """Source of ``rows(P, T, out)``: fill ``out`` (n_rows x n_columns) row by row.

    columns: list of objects with .name, .expr, .init (or None); ``order`` the same-row
    evaluation order (indices into columns); params: parameter names in P's order;
    tables: list of (table, field) in T's order.
    """
    names = _LoopNames(tables)
    lines = [_HELPERS, "def rows(P, T, out):"]
    lines += [f"    p_{p} = P[{i}]" for i, p in enumerate(params)]
    lines += [f"    t_{t}_{f} = T[{i}]" for i, (t, f) in enumerate(tables)]
    position = {c.name: k for k, c in enumerate(columns)}
    store = [f"out[i, {position[c.name]}] = v_{c.name}" for c in columns]
    lines.append("    i = 0")
    lines += _row_body(columns, order, names, True, "    ", store)
    lines.append("    for i in range(1, out.shape[0]):")
    lines += _row_body(columns, order, names, False, "        ", store)
    lines.append("    return out")
    return "\n".join(lines) + "\n"


def kernel_source(columns, order, params, tables, items, stop: str | None = None, derived=(), record=()) -> str:
    """Source of ``summaries(PM, R, T, S, status, O=None)``: every variant's run in one
    loop, keeping only the summary and the columns ``record`` names, row by row, in O
    (variants x rows x len(record), left as the caller filled it past a run's last row).

    PM (variants x params), ``derived`` ((name, expression), ...) parameters computed from
    them per variant, in order, before its first row (the Parameters sheet's formulas), R (rows of each variant), T the tables (shared), S (variants x
    items) receives each item: ``("first_time", flag, value)`` and ``("at_first", flag,
    value)`` value (for a time, t or an interpolated time) in the first row where flag == 1,
    ``("last", None, value)`` value in the last row run (NaN where the flag never rose); ``status`` 0, or 1 + the row
    where a column stopped being finite.  ``stop`` names a column whose falling to 0 ends a
    run before that row is looked at (neither a breakdown nor an event there): the model
    guarantees no item changes after it (tests check it)."""
    names = _LoopNames(tables)
    lines = [_HELPERS, "def summaries(PM, R, T, S, status, O=None):"]
    lines += [f"    t_{t}_{f} = T[{i}]" for i, (t, f) in enumerate(tables)]
    lines.append("    for j in range(PM.shape[0]):")
    ind = "        "
    lines += [f"{ind}p_{p} = PM[j, {i}]" for i, p in enumerate(params)]
    lines += [f"{ind}p_{name} = {to_python(expr, names)}" for name, expr in derived]
    lines.append(f"{ind}status[j] = 0")
    firsts = [k for k, (kind, _, _) in enumerate(items) if kind != "last"]
    for k in firsts:
        lines += [f"{ind}s_{k} = math.nan", f"{ind}f_{k} = False"]
    # a run breaks down at the first row where a column is not finite, as the row loop's
    # caller finds it in the whole array (the kernel computes the columns its summary rests
    # on); the columns' sum tests them all at once, and only when it is not finite (an inf,
    # a NaN, or finite values overflowing) is each looked at
    values = ", ".join(f"v_{c.name}" for c in columns)
    broke = f"if not math.isfinite(total) and not _all_finite(({values},)):"
    total = _total_lines([f"v_{c.name}" for c in columns])
    check = total + [broke, "    status[j] = i + 1", "    break"]
    rises = []
    for k in firsts:
        kind, flag_, value = items[k]
        rises += [f"if (not f_{k}) and v_{flag_} == 1.0:", f"    f_{k} = True",
                  f"    s_{k} = v_{value}"]
    # a row past the window ends the run before it is looked at (as the compiled kernel)
    ending = [f"if v_{stop} == 0.0:", "    break"] if stop else []
    keep = [f"O[j, i, {k}] = v_{name}" for k, name in enumerate(record)]
    lines.append(f"{ind}i = 0")
    first_check = total + [broke, "    status[j] = 1"]
    lines += _row_body(columns, order, names, True, ind, keep + first_check + rises)
    lines.append(f"{ind}if status[j] == 0:")
    lines.append(f"{ind}    for i in range(1, R[j]):")
    lines += _row_body(columns, order, names, False, ind + "        ", keep + ending + check + rises)
    for k, (kind, _, value) in enumerate(items):
        lines.append(f"{ind}S[j, {k}] = {'v_' + value if kind == 'last' else f's_{k}'}")
    lines.append("    return S")
    return "\n".join(lines) + "\n"


# terms a statement adds at most: Python's compiler refuses an expression nested much more
# than about 3000 deep, and a sum of N terms is nested N deep
SUM_TERMS = 500


def _total_lines(terms: list[str]) -> list[str]:
    """``total = t_1 + t_2 + ...`` left to right, SUM_TERMS terms a statement."""
    lines = ["total = " + " + ".join(terms[:SUM_TERMS])]
    lines += ["total = total + " + " + ".join(terms[k:k + SUM_TERMS]) for k in range(SUM_TERMS, len(terms), SUM_TERMS)]
    return lines


def _row_body(columns, order, names, first: bool, indent: str, after: list[str]) -> list[str]:
    """One row: every column in evaluation order, then ``after`` (stores, checks), then the
    lagged values kept for the next row."""
    lagged = sorted({n.name for c in columns for n in _cols(c.expr) if n.lag})
    body = []
    for k in order:
        c = columns[k]
        expr = c.init if (first and c.init is not None) else c.expr
        body.append(f"{indent}v_{c.name} = {to_python(expr, names)}")
    body += [indent + x for x in after]
    body += [f"{indent}o_{name} = v_{name}" for name in lagged]
    return body


def _cols(expr):
    return [n for n in walk(expr) if isinstance(n, Col)]


def python_function(source: str, name: str = "rows", ieee: bool = False):
    """The function ``name`` of the generated source, as plain Python (built at once).

    ieee: over ``IEEE_MATH`` instead of ``math``, so that a run which breaks down gives NaN
    and inf where ``math`` raises, as the compiled engine does (slower: it is the second
    go of a run whose plain go raised, so both engines find the same breakdown)."""
    namespace = {"math": IEEE_MATH if ieee else math}
    exec(compile(source, f"<sheetsim {name}>", "exec"), namespace)
    return namespace[name]


class _IEEEMath:
    """``math`` as the C library and LLVM mean it: NaN or inf where Python's raises.  Every
    result is a numpy double, so a division by zero further on is inf (numpy's rule), not
    a ZeroDivisionError; the values are the C library's either way."""

    pi = math.pi
    isfinite = staticmethod(math.isfinite)

    @staticmethod
    def sqrt(x):
        return np.float64(math.sqrt(x)) if x >= 0.0 else np.float64(math.nan)   # NaN fails x >= 0

    @staticmethod
    def sin(x):
        return np.float64(math.sin(x)) if math.isfinite(x) else np.float64(math.nan)

    @staticmethod
    def cos(x):
        return np.float64(math.cos(x)) if math.isfinite(x) else np.float64(math.nan)

    @staticmethod
    def atan2(y, x):
        return np.float64(math.atan2(y, x))

    @staticmethod
    def pow(x, y):
        with np.errstate(all="ignore"):
            return np.power(np.float64(x), np.float64(y))     # the C library's pow


IEEE_MATH = _IEEEMath()


def cache_dir() -> Path:
    """Where compiled loops live: ``SHEETSIM_CACHE``, else ``$XDG_CACHE_HOME/sheetsim``."""
    base = os.environ.get("SHEETSIM_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "sheetsim")   # empty: unset (XDG)
    path = Path(base)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError:
        pass        # unwritable, or under a file: reads and writes then fail, and each caller does without
    return path
