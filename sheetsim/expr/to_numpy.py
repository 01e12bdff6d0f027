"""numpy back end: an expression tree as numpy source over arrays, one element per
parameter variant, and a row loop that advances a whole batch one timestep at a time.

Every function comes from the function table's ``array`` callable.  IF is ``np.where``,
which evaluates both branches, so the loop runs under ``np.errstate(all="ignore")``: a
dead branch's NaN or inf is computed and then discarded, never propagated.
"""
from __future__ import annotations

import math

import numpy as np

from .finite import checked_columns
from .functions import FUNCTIONS
from .nodes import BinOp, Col, Compare, Const, Expr, ExprError, Func, Match, Neg, Param, TableAt, TableRows, walk
from .to_python import SUM_TERMS

_CMP = {"<": "<", "<=": "<=", ">": ">", ">=": ">=", "=": "==", "<>": "!="}


class _Names:
    def param(self, name):
        return f"p_{name}"

    def column(self, name, lag):
        return f"{'o' if lag else 'v'}_{name}"

    def table(self, table, field):
        return f"t_{table}_{field}"


def to_numpy(node: Expr, names=None) -> str:
    names = names or _Names()
    if isinstance(node, Const):
        if not math.isfinite(node.value):
            raise ExprError(f"{node.value} cannot be evaluated as a constant")
        return f"({node.value!r})"
    if isinstance(node, Param):
        return names.param(node.name)
    if isinstance(node, Col):
        return names.column(node.name, node.lag)
    if isinstance(node, Neg):
        return f"(-{to_numpy(node.operand, names)})"
    if isinstance(node, BinOp):
        a, b = to_numpy(node.left, names), to_numpy(node.right, names)
        return f"np.power({a}, {b})" if node.op == "^" else f"({a} {node.op} {b})"
    if isinstance(node, Compare):
        return f"({to_numpy(node.left, names)} {_CMP[node.op]} {to_numpy(node.right, names)})"
    if isinstance(node, Func):
        args = [to_numpy(a, names) for a in node.args]
        if node.name == "IF":
            return f"np.where({args[0]}, {args[1]}, {args[2]})"
        if node.name not in FUNCTIONS or FUNCTIONS[node.name].array is None:
            raise ExprError(f"the numpy back end has no array form of {node.name}")
        return f"F_{node.name}({', '.join(args)})"
    if isinstance(node, Match):
        return f"_match({names.table(node.table, node.key)}, {to_numpy(node.x, names)})"
    if isinstance(node, TableAt):
        return f"_at({names.table(node.table, node.field)}, {to_numpy(node.index, names)})"
    if isinstance(node, TableRows):   # tables are (variants, rows)
        return f"float({names.table(node.table, node.field)}.shape[1])"
    raise ExprError(f"the numpy back end cannot express {type(node).__name__}: {node!r}")


def _match(key, x):
    """Per variant: 1-based segment of x in its ascending key row, clamped to 1..n-1."""
    n = key.shape[1]
    x = np.broadcast_to(x, key.shape[:1])
    count = (key[:, 1:] <= np.maximum(x, key[:, 0])[:, None]).sum(axis=1) + 1
    return np.minimum(count, n - 1).astype(float)


def _at(table, index):
    rows = np.arange(table.shape[0])
    index = np.broadcast_to(np.asarray(index, dtype=float), rows.shape).astype(np.intp) - 1
    return table[rows, index]


def vector_loop_source(columns, order, params, tables, keep, check=()) -> str:
    """Source of ``rows(P, T, out, bad=None)``: P (n_params, N), T tuple of (N, n) tables,
    out (n_rows, len(keep), N) receives the kept columns (indices into ``columns``); bad
    (N, filled with -1) the first row where a column of ``check`` is not finite (only the
    columns expr.finite says cover them all are looked at)."""
    names = _Names()
    chosen = [columns[k] for k in check]
    checked = {first: checked_columns(chosen, first) for first in (True, False)}
    tested = {first: [c.name for c in chosen if c.name in checked[first]] for first in (True, False)}
    lines = ["def rows(P, T, out, bad=None):", "    with np.errstate(all='ignore'):"]
    ind = "        "
    for i, p in enumerate(params):
        lines.append(f"{ind}p_{p} = P[{i}]")
    for i, (t, f) in enumerate(tables):
        lines.append(f"{ind}t_{t}_{f} = T[{i}]")
    lines.append(f"{ind}zero = np.zeros(P.shape[1])")
    lagged = sorted({n.name for c in columns for n in walk(c.expr) if isinstance(n, Col) and n.lag})

    def body(first, indent):
        out = []
        for k in order:
            c = columns[k]
            expr = c.init if (first and c.init is not None) else c.expr
            out.append(f"{indent}v_{c.name} = zero + {to_numpy(expr, names)}")   # always a full array
        for j, k in enumerate(keep):
            out.append(f"{indent}out[i, {j}] = v_{columns[k].name}")
        if tested[first]:
            terms = [f"np.isfinite(v_{n})" for n in tested[first]]
            # at most SUM_TERMS a statement: Python's compiler refuses a much longer chain
            out.append(f"{indent}if bad is not None:")
            out.append(f"{indent}    ok = {' & '.join(terms[:SUM_TERMS])}")
            out += [f"{indent}    ok = ok & {' & '.join(terms[k:k + SUM_TERMS])}" for k in range(SUM_TERMS, len(terms), SUM_TERMS)]
            out.append(f"{indent}    bad[(bad < 0) & ~ok] = i")
        for name in lagged:
            out.append(f"{indent}o_{name} = v_{name}")
        return out

    lines.append(f"{ind}i = 0")
    lines += body(True, ind)
    lines.append(f"{ind}for i in range(1, out.shape[0]):")
    lines += body(False, ind + "    ")
    lines.append("    return out")
    return "\n".join(lines) + "\n"


def compile_vector_loop(source: str):
    namespace = {"np": np, "_match": _match, "_at": _at}
    namespace.update({f"F_{name}": spec.array for name, spec in FUNCTIONS.items() if spec.array is not None})
    exec(compile(source, "<sheetsim vector rows>", "exec"), namespace)
    return namespace["rows"]
