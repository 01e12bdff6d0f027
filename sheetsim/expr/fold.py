"""Parameters fixed to their values, and the branches that then cannot be taken removed.

``fold(expr, values)`` replaces each parameter named in ``values`` by its number and
simplifies what that decides: a comparison of two numbers, an IF whose condition is
decided, AND/OR/NOT of decided conditions, and + - * / MIN MAX ABS and unary minus of two
numbers (IEEE arithmetic, as either back end would do it at run time; no other identity is
used, so the folded tree computes every value to the bit).  The compiled back ends use it to
specialise a loop on the switches of a run (docs/model.md §1): the extensions that are off
leave no code to compile.  ``decided`` maps comparisons (the nodes) to their outcome, known
though their operands stay parameters (``rr_coefficient > 0`` in a loop for every run
without rolling resistance): each is then folded as a decided comparison of two numbers.
"""
from __future__ import annotations

import math

from .nodes import BinOp, Col, Compare, Const, Expr, Func, Match, Neg, Param, TableAt, TableRows

_TRUE, _FALSE = object(), object()        # a decided condition (conditions have no constant node)
_CMP = {"<": lambda a, b: a < b, "<=": lambda a, b: a <= b, ">": lambda a, b: a > b, ">=": lambda a, b: a >= b,
        "=": lambda a, b: a == b, "<>": lambda a, b: a != b}
_ARITH = {"+": lambda a, b: a + b, "-": lambda a, b: a - b, "*": lambda a, b: a * b}


def fold(expr: Expr, values: dict[str, float], decided: dict | None = None) -> Expr:
    memo = {id(node): _TRUE if holds else _FALSE for node, holds in (decided or {}).items()}
    out = _fold(expr, values, memo)
    if out is _TRUE or out is _FALSE:
        raise ValueError("fold: a condition is not an expression on its own")
    return out


def _fold(node, values, memo):
    key = id(node)
    if key in memo:
        return memo[key]
    out = _fold_node(node, values, memo)
    memo[key] = out
    return out


def _num(node) -> float | None:
    return node.value if isinstance(node, Const) else None


def _const(value: float, unfolded: Expr) -> Expr:
    """A folded number, unless it is -0.0, which a constant cannot hold (kept as computed)."""
    if value == 0 and math.copysign(1.0, value) < 0:
        return unfolded
    return Const(value)


def _fold_node(node, values, memo):
    if isinstance(node, Param):
        return Const(float(values[node.name])) if node.name in values else node
    if isinstance(node, (Const, Col, TableRows)):
        return node
    if isinstance(node, Neg):
        x = _fold(node.operand, values, memo)
        same = node if x is node.operand else Neg(x)
        return _const(-x.value, same) if isinstance(x, Const) else same
    if isinstance(node, BinOp):
        a, b = _fold(node.left, values, memo), _fold(node.right, values, memo)
        same = node if (a is node.left and b is node.right) else BinOp(node.op, a, b)
        va, vb = _num(a), _num(b)
        if va is not None and vb is not None:
            if node.op in _ARITH:
                return _const(_ARITH[node.op](va, vb), same)
            if node.op == "/" and vb != 0:
                return _const(va / vb, same)
        return same
    if isinstance(node, Compare):
        a, b = _fold(node.left, values, memo), _fold(node.right, values, memo)
        va, vb = _num(a), _num(b)
        if va is not None and vb is not None:
            return _TRUE if _CMP[node.op](va, vb) else _FALSE
        return node if (a is node.left and b is node.right) else Compare(node.op, a, b)
    if isinstance(node, Match):
        x = _fold(node.x, values, memo)
        return node if x is node.x else Match(node.table, node.key, x)
    if isinstance(node, TableAt):
        i = _fold(node.index, values, memo)
        return node if i is node.index else TableAt(node.table, node.field, i)
    if isinstance(node, Func):
        return _fold_func(node, values, memo)
    raise TypeError(f"fold: unknown node {type(node).__name__}")


def _fold_func(node, values, memo):
    name = node.name
    if name == "IF":
        cond = _fold(node.args[0], values, memo)
        if cond is _TRUE:
            return _fold(node.args[1], values, memo)
        if cond is _FALSE:
            return _fold(node.args[2], values, memo)
        args = (cond, _fold(node.args[1], values, memo), _fold(node.args[2], values, memo))
    elif name in ("AND", "OR"):
        decided, absorbing = (_TRUE, _FALSE) if name == "AND" else (_FALSE, _TRUE)
        args = []
        for a in node.args:
            f = _fold(a, values, memo)
            if f is absorbing:
                return absorbing
            if f is not decided:
                args.append(f)
        if not args:
            return decided
        if len(args) == 1:
            return args[0]
        args = tuple(args)
    elif name == "NOT":
        x = _fold(node.args[0], values, memo)
        if x is _TRUE or x is _FALSE:
            return _FALSE if x is _TRUE else _TRUE
        args = (x,)
    else:
        args = tuple(_fold(a, values, memo) for a in node.args)
        nums = [_num(a) for a in args]
        if args and all(v is not None for v in nums) and name in ("MIN", "MAX", "ABS"):
            value = {"MIN": min, "MAX": max, "ABS": lambda v: abs(v[0])}[name](nums)
            return _const(value, Func(name, args))
    if all(a is b for a, b in zip(args, node.args)) and len(args) == len(node.args):
        return node
    return Func(name, tuple(args))
