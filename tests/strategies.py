"""Random numeric expression trees for the differential tests of the two back ends.

One tree builder serves two sources of randomness, so the Hypothesis tests and the
seeded LibreOffice batch draw from exactly the same distribution:

* ``HypothesisChoices(draw)`` inside ``@st.composite`` (shrinks towards choice 0, which
  is always the simplest alternative: a leaf, a comparison, ...);
* ``RandomChoices(random.Random(seed))`` for a fixed, reproducible batch of trees.

Trees are kept well-defined where possible (SQRT of ABS, division by 1+ABS(y), powers
with small integer exponents or positive bases 1+ABS(x)), plus a few raw divisions so
that error cells are exercised too, and the ``TRAPS`` that printers get wrong:
``-x^2``, ``a-(b-c)``, ``a/(b*c)``, ``2^3^2``, ATAN2's argument order, IF whose dead
branch is an error, negative constants as operands.

Also here (shared by ``test_expr_hypothesis.py`` and ``test_functions.py``):
``evaluate`` -- a direct interpreter of a tree with the Python back end's semantics that
records the *events* that make a comparison with a spreadsheet engine ill-conditioned or
known to differ, and ``run_python`` -- the Python back end's text evaluated with ``math``.
"""
from __future__ import annotations

import math
import random
from dataclasses import dataclass, field

from hypothesis import strategies as st

from sheetsim.expr import (Abs, And, Atan2, Const, Cos, Expr, If, Max, Min, Not, Or, Param, Sin,
                           Sqrt, to_python)
from sheetsim.expr.nodes import BinOp, Compare, Func, Neg

PARAMS = ("a", "b", "c")
# Defined names for the parameters.  Excel forbids "c" and "r" as names (they are R1C1
# references; xlsxwriter warns and returns -1, reference/spreadsheet-clients.md trap 4),
# so parameter c lives under the defined name "c_".
DEFINED = {"a": "a", "b": "b", "c": "c_"}

COMPARISONS = ("<", "<=", ">", ">=", "=", "<>")
# A few constants that hit particular spellings of number_text (integers, short decimals,
# '1e-07', '1000000000000000.0', '2.5e+16'); the rest are drawn from [-10, 10].
CONSTANTS = (0.0, 1.0, 2.0, 3.0, -1.0, -2.5, 0.5, 0.1, 1e-07, 12345.678, 1e15, 2.5e16)


# -- sources of choices ---------------------------------------------------------------


class HypothesisChoices:
    def __init__(self, draw):
        self._draw = draw

    def integer(self, lo: int, hi: int) -> int:
        return self._draw(st.integers(lo, hi))

    def real(self, lo: float, hi: float) -> float:
        return self._draw(st.floats(lo, hi, allow_nan=False, allow_infinity=False,
                                    allow_subnormal=False))


class RandomChoices:
    def __init__(self, rng: random.Random):
        self._rng = rng

    def integer(self, lo: int, hi: int) -> int:
        return self._rng.randint(lo, hi)

    def real(self, lo: float, hi: float) -> float:
        return self._rng.uniform(lo, hi)


def _pick(ch, options):
    return options[ch.integer(0, len(options) - 1)]


# -- the tree builder -------------------------------------------------------------------


def _no_negative_zero(v: float) -> float:
    # to_excel prints Const(-0.0) as "0", losing the sign that ATAN2 sees (see
    # test_negative_zero_constant_in_excel); keep it out of the random trees.
    return v + 0.0


def constant(ch) -> Expr:
    if ch.integer(0, 1) == 0:
        return Const(_pick(ch, CONSTANTS))
    return Const(_no_negative_zero(ch.real(-10.0, 10.0)))


def leaf(ch) -> Expr:
    if ch.integer(0, 2) < 2:
        return Param(_pick(ch, PARAMS))
    return constant(ch)


def _small_int(ch, lo=0, hi=3) -> Expr:
    return Const(float(ch.integer(lo, hi)))


def _bounded_base(ch, depth) -> Expr:
    """A base in [0.5, 2] so that towers like B^3^2 stay finite."""
    if ch.integer(0, 1) == 0:
        return Const(_pick(ch, (2.0, 1.5, 0.5)))
    return 1 + Abs(Sin(number(ch, depth)))


def _min_max(ch, depth) -> Expr:
    fn = _pick(ch, (Min, Max))
    return fn(*(number(ch, depth) for _ in range(ch.integer(1, 3))))


def _power_positive_base(ch, depth) -> Expr:
    base = 1 + Abs(number(ch, depth))
    if ch.integer(0, 1) == 0:
        return base ** Const(_no_negative_zero(ch.real(-2.5, 2.5)))
    return base ** (2 * Cos(number(ch, depth)))


# Each builder gets (choices, depth left for its children).  Index 0 of NUMBER is a leaf.
NUMBER = [
    lambda ch, d: leaf(ch),
    lambda ch, d: number(ch, d) + number(ch, d),
    lambda ch, d: number(ch, d) - number(ch, d),
    lambda ch, d: number(ch, d) * number(ch, d),
    lambda ch, d: number(ch, d) / (1 + Abs(number(ch, d))),
    lambda ch, d: number(ch, d) / number(ch, d),                 # may divide by zero: an error
    lambda ch, d: number(ch, d) ** _small_int(ch),
    _power_positive_base,
    lambda ch, d: -number(ch, d),
    _min_max,
    lambda ch, d: Abs(number(ch, d)),
    lambda ch, d: Sqrt(Abs(number(ch, d))),
    lambda ch, d: Sin(number(ch, d)),
    lambda ch, d: Cos(number(ch, d)),
    lambda ch, d: Atan2(number(ch, d), number(ch, d)),
    lambda ch, d: If(condition(ch, d), number(ch, d), number(ch, d)),
    lambda ch, d: trap(ch, d),
]


def _neg_const(ch) -> Expr:
    return Const(-_pick(ch, (2.0, 0.5, 3.0, 1.25)))


TRAPS = [
    lambda ch, d: (-number(ch, d)) ** _small_int(ch, 2, 3),          # (-x)^2: minus binds first
    lambda ch, d: -(number(ch, d) ** _small_int(ch, 2, 3)),          # -(x^2)
    lambda ch, d: number(ch, d) * (-number(ch, d)) ** 2,             # y*(-x)^2, Excel's 3*-2^2
    lambda ch, d: number(ch, d) - (number(ch, d) - number(ch, d)),   # a-(b-c)
    lambda ch, d: (number(ch, d) - number(ch, d)) - number(ch, d),   # a-b-c
    lambda ch, d: number(ch, d) / ((1 + Abs(number(ch, d))) * (1 + Abs(number(ch, d)))),  # a/(b*c)
    lambda ch, d: (number(ch, d) / (1 + Abs(number(ch, d)))) * number(ch, d),             # a/b*c
    lambda ch, d: (_bounded_base(ch, d) ** _small_int(ch, 1, 3)) ** _small_int(ch, 1, 2),  # B^3^2
    lambda ch, d: _bounded_base(ch, d) ** (_small_int(ch, 1, 3) ** _small_int(ch, 1, 2)),  # B^(3^2)
    lambda ch, d: Atan2(number(ch, d), number(ch, d)),
    lambda ch, d: Atan2(_neg_const(ch), number(ch, d)),
    lambda ch, d: _if_sqrt(number(ch, d)),                           # dead branch SQRT(<0)
    lambda ch, d: _if_dead_division(number(ch, d), number(ch, d)),   # dead branch 1/0
    lambda ch, d: _neg_const(ch) * number(ch, d),                    # (-2)*x
    lambda ch, d: number(ch, d) - _neg_const(ch),                    # x-(-2)
    lambda ch, d: _neg_const(ch) ** _small_int(ch),                  # (-2)^3
    lambda ch, d: (1 + Abs(number(ch, d))) ** _neg_const(ch),        # B^(-0.5)
    lambda ch, d: -(-number(ch, d)),                                 # -(-x)
    lambda ch, d: -_neg_const(ch),                                   # -(-2)
    lambda ch, d: Sqrt(number(ch, d)),                               # a live error if x < 0
    lambda ch, d: _guarded_sqrt(ch, number(ch, d), number(ch, d), number(ch, d)),
]


def _guarded_sqrt(ch, x: Expr, y: Expr, z: Expr) -> Expr:
    """IF(AND(x>0,SQRT(x)>1),y,z) is *not* guarded: Excel's AND/OR evaluate every
    argument, so for x<=0 the cell is an error -- and the Python back end must agree."""
    if ch.integer(0, 1) == 0:
        return If(And(x > 0, Sqrt(x) > 1), y, z)
    return If(Or(x <= 0, Sqrt(x) < 1), y, z)


def _if_sqrt(x: Expr) -> Expr:
    return If(x > 0, Sqrt(x), Sqrt(-x))


def _if_dead_division(x: Expr, y: Expr) -> Expr:
    # x<>x is false for every finite x, so the live branch is y and 1/(x-x) is dead
    return If(x.ne(x), 1 / (x - x), y)


CONDITION = [
    lambda ch, d: Compare(_pick(ch, COMPARISONS), number(ch, d), number(ch, d)),
    lambda ch, d: And(*(condition(ch, d) for _ in range(ch.integer(1, 3)))),
    lambda ch, d: Or(*(condition(ch, d) for _ in range(ch.integer(1, 3)))),
    lambda ch, d: Not(condition(ch, d)),
]


def number(ch, depth: int) -> Expr:
    if depth <= 0 or ch.integer(0, 4) == 0:
        return leaf(ch)
    return NUMBER[ch.integer(1, len(NUMBER) - 1)](ch, depth - 1)


def condition(ch, depth: int) -> Expr:
    k = 0 if depth <= 0 else ch.integer(0, len(CONDITION) - 1)
    return CONDITION[k](ch, depth - 1 if k else depth)


def trap(ch, depth: int) -> Expr:
    return TRAPS[ch.integer(0, len(TRAPS) - 1)](ch, depth)


# -- Hypothesis strategies ---------------------------------------------------------------


@st.composite
def expressions(draw, max_depth: int = 4) -> Expr:
    ch = HypothesisChoices(draw)
    return number(ch, ch.integer(1, max_depth))


@st.composite
def trap_expressions(draw, max_depth: int = 2) -> Expr:
    ch = HypothesisChoices(draw)
    return trap(ch, ch.integer(0, max_depth))


param_value = st.floats(-6.0, 6.0, allow_nan=False, allow_infinity=False,
                        allow_subnormal=False).map(_no_negative_zero)
param_values = st.fixed_dictionaries({p: param_value for p in PARAMS})


def random_trees(seed: int, n: int, max_depth: int = 4) -> list[Expr]:
    """``n`` trees from the same builders, reproducibly (for the LibreOffice batch)."""
    ch = RandomChoices(random.Random(seed))
    trees = []
    for i in range(n):
        if i % 5 == 4:                       # make sure every trap shows up often
            trees.append(trap(ch, ch.integer(0, 2)))
        else:
            trees.append(number(ch, ch.integer(1, max_depth)))
    return trees


# -- evaluation -------------------------------------------------------------------------


class EvalError(Exception):
    """Python raised (division by zero, SQRT(<0), SIN(inf), a complex power, ...)."""


# Thresholds for the events that make a comparison ill-conditioned.  LibreOffice rounds
# + and - results within 2^-48 of cancellation to exactly 0 and calls values within 2^-48
# equal in comparisons (reference/spreadsheet-clients.md trap 2); the `formulas` package
# uses numpy's arctan2, which differs from math.atan2 in the last bit now and then.  Both
# are harmless unless a result is amplified afterwards, so such trees are recognised and
# not compared strictly.  The margins are generous (the tests assert how many are dropped).
CANCEL = 1e-7          # 0 < |x+y| < CANCEL * max(|x|, |y|)
TIE = 1e-9             # 0 < |x-y| <= TIE * max(|x|, |y|) in a comparison
BIG_TRIG = 1e6         # SIN/COS of an argument this large: its last bits decide

# "big-trig" matters only for an engine whose sin/cos are not the C library's: LibreOffice
# uses the C library like Python (bit-identical here), `formulas` uses numpy's.
FRAGILE = frozenset({"cancel", "tie", "big-trig"})
FRAGILE_LIBREOFFICE = frozenset({"cancel", "tie"})


@dataclass
class Outcome:
    value: float | None           # None: an error (or a non-finite result)
    error: str | None = None
    events: set = field(default_factory=set)

    @property
    def ok(self) -> bool:
        return self.value is not None

    def fragile(self, engine: str = "formulas") -> bool:
        return bool(self.events & (FRAGILE_LIBREOFFICE if engine == "libreoffice" else FRAGILE))


def evaluate(node: Expr, env: dict[str, float]) -> Outcome:
    """The tree's value with the Python back end's semantics, computed directly from
    the tree (not from printed text) with the operations in the same order, so the
    result is bit-identical to ``run_python`` whenever the printer groups correctly.

    Events (``Outcome.events``; only from the live path of IFs):
      "cancel", "tie", "big-trig": ill-conditioned (see CANCEL, TIE, BIG_TRIG);
      "non-finite": an intermediate inf/nan.  Python carries on (1/inf = 0) where a
        spreadsheet stops with #NUM! (LibreOffice: Err:503);
      "atan2-00": ATAN2 of (0, 0) -- 0 in Python and LibreOffice, #DIV/0! in Excel.
    AND/OR evaluate every argument (as Excel does), IF only its live branch, and ^ is
    math.pow (a negative base with a fractional exponent is an error, like #NUM!).
    """
    events: set = set()
    try:
        value = _ev(node, env, events)
    except EvalError as e:
        return Outcome(None, str(e), events)
    if not math.isfinite(value):
        return Outcome(None, f"non-finite result {value!r}", events)
    return Outcome(value, None, events)


def _num(r, what, events):
    if isinstance(r, complex):
        raise EvalError(f"{what}: complex result {r!r}")
    if not math.isfinite(r):
        events.add("non-finite")
    return r


def _cancel(x, y, r, events):
    if r != 0 and abs(r) < CANCEL * max(abs(x), abs(y)):
        events.add("cancel")


_MATH = {"MIN": min, "MAX": max, "ABS": abs, "SQRT": math.sqrt, "SIN": math.sin,
         "COS": math.cos, "ATAN2": math.atan2}
_CMP = {"<": lambda x, y: x < y, "<=": lambda x, y: x <= y, ">": lambda x, y: x > y,
        ">=": lambda x, y: x >= y, "=": lambda x, y: x == y, "<>": lambda x, y: x != y}


def _ev(node, env, events):
    if isinstance(node, Const):
        return node.value
    if isinstance(node, Param):
        return env[node.name]
    if isinstance(node, Neg):
        return -_ev(node.operand, env, events)
    if isinstance(node, BinOp):
        x = _ev(node.left, env, events)
        y = _ev(node.right, env, events)
        what = f"{x!r} {node.op} {y!r}"
        try:
            if node.op == "+":
                r = x + y
                _cancel(x, y, r, events)
            elif node.op == "-":
                r = x - y
                _cancel(x, y, r, events)
            elif node.op == "*":
                r = x * y
            elif node.op == "/":
                r = x / y
            else:
                r = math.pow(x, y)
        except (ArithmeticError, ValueError) as e:
            raise EvalError(f"{what}: {e}") from None
        return _num(r, what, events)
    if isinstance(node, Compare):
        x = _ev(node.left, env, events)
        y = _ev(node.right, env, events)
        if x != y and abs(x - y) <= TIE * max(abs(x), abs(y)):
            events.add("tie")
        return _CMP[node.op](x, y)
    if isinstance(node, Func):
        name, args = node.name, node.args
        if name == "IF":
            return _ev(args[1] if _ev(args[0], env, events) else args[2], env, events)
        if name in ("AND", "OR"):
            vals = [_ev(a, env, events) for a in args]     # every argument, no short-circuit
            return all(vals) if name == "AND" else any(vals)
        if name == "NOT":
            return not _ev(args[0], env, events)
        vals = [_ev(a, env, events) for a in args]
        if name in ("SIN", "COS") and abs(vals[0]) > BIG_TRIG:
            events.add("big-trig")
        if name == "ATAN2" and vals[0] == 0 and vals[1] == 0:
            events.add("atan2-00")
        if name in ("MIN", "MAX") and len(vals) == 1:
            return vals[0]                         # min(x) of one float is a TypeError
        try:
            return _num(_MATH[name](*vals), name, events)
        except (ArithmeticError, ValueError) as e:
            raise EvalError(f"{name}{tuple(vals)}: {e}") from None
    raise TypeError(f"evaluate: unsupported node {node!r}")


# -- the Python back end, evaluated --------------------------------------------------------


class PythonNames:
    """to_python names: parameters are plain variables of the eval namespace."""

    def param(self, name):
        return name

    def column(self, name, lag):
        return f"col_{name}_{lag}"

    def table(self, table, field):
        return f"tab_{table}_{field}"


class ExcelNames:
    """to_excel names: parameters as defined names, columns as A1 cells."""

    def param(self, name):
        return DEFINED.get(name, name)

    def column(self, name, lag):
        return {"x": "B", "y": "C"}.get(name, "D") + ("4" if lag else "5")

    def table(self, table, field):
        return f"{table}_{field}"


class InlineExcelNames(ExcelNames):
    """Parameters inlined as number literals, negative ones in parentheses.

    Excel needs no parentheses: its leading minus binds tighter than every binary
    operator, so '1+-2^2' is 1+(-2)^2 = 5 and '1--2^2' is 1-(-2)^2 = -3 (trap 7;
    LibreOffice agrees, see RAW in test_expr_hypothesis.py).  The `formulas` package
    folds a minus that follows + or - into that operator and gets -3 and 5
    (test_formulas_package_semantics), so the literal is bracketed for it."""

    def __init__(self, env):
        self.env = env

    def param(self, name):
        from sheetsim.expr.to_excel import number_text

        text = number_text(self.env[name])
        return f"({text})" if text.startswith("-") else text


PY_NAMES = PythonNames()
XL_NAMES = ExcelNames()
_PY_BUILTINS = {"min": min, "max": max, "abs": abs}


def run_python(node: Expr, env: dict[str, float]) -> Outcome:
    """The Python back end's text for ``node``, evaluated with ``math`` and ``env``."""
    text = to_python(node, PY_NAMES)
    try:
        value = eval(compile(text, "<to_python>", "eval"),
                     {"math": math, "__builtins__": _PY_BUILTINS}, dict(env))
    except (ArithmeticError, ValueError, TypeError) as e:   # TypeError: math.f(complex)
        return Outcome(None, f"{type(e).__name__}: {e}")
    if isinstance(value, complex) or not math.isfinite(value):
        return Outcome(None, f"non-finite result {value!r}")
    return Outcome(float(value))


# -- the `formulas` package as an evaluator of formula text ---------------------------------

_compiled: dict[str, object] = {}


def formulas_value(text: str, env: dict[str, float]) -> Outcome:
    """Evaluate '=text' with the `formulas` package.  Names in the text take the values
    of ``env`` (keyed by parameter name; DEFINED maps it to its defined name)."""
    import formulas
    import numpy as np
    from formulas.tokens.operand import XlError

    fn = _compiled.get(text)
    if fn is None:
        fn = _compiled[text] = formulas.Parser().ast("=" + text)[1].compile()
    by_name = {DEFINED.get(k, k).upper(): v for k, v in env.items()}  # formulas upper-cases
    args = [by_name[name] for name in fn.inputs]
    with np.errstate(all="ignore"):
        result = fn(*args)
    value = np.asarray(result, dtype=object).ravel()[0]
    if isinstance(value, XlError):
        return Outcome(None, str(value))
    if isinstance(value, complex):    # formulas' ^ is Python's ** (test_formulas_package_semantics)
        return Outcome(None, f"complex {value!r}")
    value = float(value)              # numpy bools (AND, comparisons) become 1.0/0.0
    if not math.isfinite(value):
        return Outcome(None, f"non-finite {value!r}")
    return Outcome(value)


def close(x: float, y: float, rel: float = 1e-9, abs_floor: float = 1e-12) -> bool:
    return abs(x - y) <= max(rel * max(abs(x), abs(y)), abs_floor)


__all__ = ["PARAMS", "DEFINED", "CONSTANTS", "TRAPS", "expressions", "trap_expressions",
           "param_values", "random_trees", "evaluate", "run_python", "formulas_value", "close",
           "Outcome", "PY_NAMES", "XL_NAMES", "ExcelNames", "InlineExcelNames", "PythonNames"]
