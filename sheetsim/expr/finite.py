"""Which columns a row's finiteness test must look at.

A batch run breaks down at the first row where any column is not finite (inf or NaN), as
a single run's caller finds it in the whole table.  Testing every column every row is
about a sixth of the compiled kernel's work, and most of it is redundant: a non-finite
operand makes the result of ``+``, ``-``, ``*``, a numerator's ``/``, unary minus, ABS,
SQRT, SIN and COS non-finite too (NaN stays NaN; inf gives inf or, as in inf - inf and
inf * 0, NaN), and an IF carries it when both its branches do.  So a column that this
row's value of another column rests on through such operations alone is covered by that
other column: if it is not finite, neither is the other, in the same row.  Testing the
columns nothing covers (``checked_columns``) finds the same first row as testing all.
Not carried: a comparison, MIN and MAX (Python's keep a NaN only in first place), a
denominator (x / inf is 0), ATAN2, ``^`` (pow(NaN, 0) is 1), a table index, the previous
row's value (it was tested in its own row).
"""
from __future__ import annotations

from .nodes import BinOp, Col, Func, Neg

CARRYING_FUNCTIONS = frozenset({"ABS", "SQRT", "SIN", "COS"})


def carried(node) -> set[str]:
    """The columns whose value in this row reaches ``node``'s through carrying operations."""
    if isinstance(node, Col):
        return set() if node.lag else {node.name}
    if isinstance(node, Neg):
        return carried(node.operand)
    if isinstance(node, BinOp):
        if node.op in ("+", "-", "*"):
            return carried(node.left) | carried(node.right)
        return carried(node.left) if node.op == "/" else set()
    if isinstance(node, Func):
        if node.name == "IF":
            return carried(node.args[1]) & carried(node.args[2])
        if node.name in CARRYING_FUNCTIONS:
            return set().union(*(carried(a) for a in node.args))
    return set()


def checked_columns(columns, first: bool = False) -> set[str]:
    """The names of the columns no other column's value this row carries (the first row:
    with the columns' initial expressions, where they have one)."""
    covered = set()
    for c in columns:
        covered |= carried(c.init if (first and c.init is not None) else c.expr)
    return {c.name for c in columns} - covered
