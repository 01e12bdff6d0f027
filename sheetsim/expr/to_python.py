"""Python back end: an expression tree as Python source, and a whole row loop compiled
from it.

The generated loop is plain scalar Python over the ``math`` module (the C library's
functions, as LibreOffice uses), so it runs as is; when numba is available the very same
source is compiled with ``numba.njit`` (no fastmath: IEEE semantics are kept, so both
engines give identical numbers; a test checks this).
"""
from __future__ import annotations

import hashlib
import importlib.util
import math
import os
import sys
from pathlib import Path
from typing import Protocol

from .functions import FUNCTIONS
from .nodes import BinOp, Col, Compare, Const, Expr, ExprError, Func, Match, Neg, Param, TableAt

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
    for i, p in enumerate(params):
        lines.append(f"    p_{p} = P[{i}]")
    for i, (t, f) in enumerate(tables):
        lines.append(f"    t_{t}_{f} = T[{i}]")
    lagged = sorted({n.name for c in columns for e in (c.expr,) for n in _cols(e) if n.lag})
    position = {c.name: k for k, c in enumerate(columns)}

    def row_body(first: bool, indent: str):
        body = []
        for k in order:
            c = columns[k]
            expr = c.init if (first and c.init is not None) else c.expr
            body.append(f"{indent}v_{c.name} = {to_python(expr, names)}")
        for c in columns:
            body.append(f"{indent}out[i, {position[c.name]}] = v_{c.name}")
        for name in lagged:
            body.append(f"{indent}o_{name} = v_{name}")
        return body

    lines.append("    i = 0")
    lines += row_body(True, "    ")
    lines.append("    for i in range(1, out.shape[0]):")
    lines += row_body(False, "        ")
    lines.append("    return out")
    return "\n".join(lines) + "\n"


def _cols(expr):
    from .nodes import walk

    return [n for n in walk(expr) if isinstance(n, Col)]


def compile_loop(source: str, engine: str = "auto"):
    """The ``rows`` function of the generated source, compiled by numba when asked
    ("numba"), plain Python ("python"), or numba if importable ("auto")."""
    if engine not in ("auto", "numba", "python"):
        raise ValueError(f"engine must be auto, numba or python, not {engine!r}")
    use_numba = engine == "numba" or (engine == "auto" and _numba_available())
    if not use_numba:
        namespace = {"math": math}
        exec(compile(source, "<sheetsim rows>", "exec"), namespace)
        return namespace["rows"]
    # numba caches compiled code next to a real source file, so write one, named by hash
    header = "import math\nimport numba\n"
    jit_source = header + source.replace("\ndef ", "\n@numba.njit(cache=True, error_model='numpy')\ndef ")
    digest = hashlib.sha256(jit_source.encode()).hexdigest()[:16]
    folder = _cache_dir()
    path = folder / f"rows_{digest}.py"
    if not path.exists():
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(jit_source)
        os.replace(tmp, path)
    spec = importlib.util.spec_from_file_location(f"sheetsim_rows_{digest}", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module.rows


def _numba_available() -> bool:
    if os.environ.get("SHEETSIM_ENGINE") == "python":
        return False
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


def _cache_dir() -> Path:
    base = os.environ.get("SHEETSIM_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME", os.path.expanduser("~/.cache")), "sheetsim")
    path = Path(base)
    path.mkdir(parents=True, exist_ok=True)
    return path
