"""expr.fold: fixed parameters written in, decided branches removed, nothing else changed."""
from __future__ import annotations

import math

import pytest

from sheetsim.expr import Abs, And, Col, Const, If, Max, Min, Not, Or, Param, Sin, flag, to_python
from sheetsim.expr.fold import fold

P = Param


class Names:
    def param(self, name):
        return name

    def column(self, name, lag):
        return name + ("_prev" if lag else "")

    def table(self, table, field):
        return f"{table}_{field}"


def text(expr):
    return to_python(expr, Names())


def test_a_decided_if_keeps_only_the_branch_taken():
    e = If(P("slide_on") > 0, Col("a") * 2, Col("b"))
    assert text(fold(e, {"slide_on": 0.0})) == "b"
    assert text(fold(e, {"slide_on": 1.0})) == "a * 2.0"
    assert fold(e, {"other": 1.0}) is e                          # nothing to fold: the same tree


def test_and_or_not_drop_decided_arguments_and_absorb():
    x = Col("x") > 0
    assert text(fold(If(And(P("s") > 0, x), 1, 2), {"s": 1.0})) == "(1.0 if x > 0.0 else 2.0)"
    assert text(fold(If(And(P("s") > 0, x), 1, 2), {"s": 0.0})) == "2.0"
    assert text(fold(If(Or(P("s") > 0, x), 1, 2), {"s": 1.0})) == "1.0"
    assert text(fold(If(Or(P("s") > 0, x, Col("y") < 1), 1, 2), {"s": 0.0})) == "(1.0 if ((x > 0.0) | (y < 1.0)) else 2.0)"
    assert text(fold(If(Not(P("s") > 0), 1, 2), {"s": 0.0})) == "1.0"
    assert text(fold(flag(P("m").eq(2)), {"m": 2.0})) == "1.0"


def test_numbers_fold_with_ieee_arithmetic_only():
    e = (P("a") + P("b")) * Col("x") / P("c") - Max(P("a"), P("b")) + Abs(P("d")) + Min(P("a"), 3)
    folded = fold(e, {"a": 0.1, "b": 0.2, "c": 3.0, "d": -2.0})
    assert text(folded) == f"{0.1 + 0.2!r} * x / 3.0 - 0.2 + 2.0 + 0.1"
    assert text(fold(P("a") / P("b"), {"a": 1.0, "b": 0.0})) == "1.0 / 0.0"     # not folded: left to run
    assert text(fold(Sin(P("a")), {"a": 1.0})) == "math.sin(1.0)"               # the C library's, at run time


def test_a_negative_zero_is_never_made_a_constant():
    # 0 * -5 is -0.0 at run time; a Const cannot hold it (it would become +0.0)
    folded = fold(P("z") * P("n"), {"z": 0.0, "n": -5.0})
    assert text(folded) == "0.0 * (-5.0)"
    assert math.copysign(1.0, eval(text(folded))) < 0
    assert text(fold(-P("z"), {"z": 0.0})) == "-0.0"
    assert isinstance(fold(P("z") * P("n"), {"z": 1.0, "n": -5.0}), Const)


def test_a_condition_alone_is_refused():
    with pytest.raises(ValueError, match="condition"):
        fold(P("s") > 0, {"s": 1.0})
