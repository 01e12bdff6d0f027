"""Every row of the function table (sheetsim.expr.functions.FUNCTIONS) through both
printers, the `formulas` package and LibreOffice: Excel spelling, argument order
(ATAN2 swapped), arity and kind errors, and the row's scalar/array callables.

Also the build-time errors of the node layer: unknown functions, lags other than 0/1,
Python bools in expressions.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
import xlsxwriter

from sheetsim.expr import (And, Atan2, Col, Const, ExprError, Func, If, Max, Min, Not, Or, Param,
                           Sqrt, flag, lift, to_excel, to_python)
from sheetsim.expr.functions import FUNCTIONS, check_call
from sheetsim.expr.nodes import Compare
from sheetsim.recalc import is_error, recalculate
from strategies import XL_NAMES, Outcome, close, formulas_value

SPECS = list(FUNCTIONS.values())
IDS = [s.name for s in SPECS]
NAMES = ("u", "v", "w", "z")                  # argument parameters (valid defined names)
VALUES = (0.3, -1.7, 2.5, -0.4, 4.0, -3.0)    # sample inputs, none zero (ATAN2(0,0): trap 8)
SENTINEL = -7777.25


class Names:
    """Parameters print as themselves in both back ends."""

    def param(self, name):
        return name

    def column(self, name, lag):
        return f"{name}{lag}"

    def table(self, table, field):
        return f"{table}_{field}"


NAMES_OBJ = Names()


def arities(spec):
    top = spec.max_args if spec.max_args is not None else spec.min_args + 3
    return range(spec.min_args, min(top, len(NAMES)) + 1)


def kinds(spec, n):
    return ["bool", "num", "num"] if spec.arg_kind == "if" else [spec.arg_kind] * n


def args_of(spec, n):
    """Distinct arguments: parameter u, v, ... or the condition u>0, v>0, ..."""
    return tuple(Param(NAMES[i]) if k == "num" else Param(NAMES[i]) > 0
                 for i, k in enumerate(kinds(spec, n)))


def intended(spec, vals):
    """The function's meaning for argument values (conditions as Python bools)."""
    if spec.name == "IF":
        return vals[1] if vals[0] else vals[2]
    if spec.name == "AND":
        return all(vals)
    if spec.name == "OR":
        return any(vals)
    if spec.name == "NOT":
        return not vals[0]
    return spec.scalar(*vals)


def outcome(call) -> Outcome:
    try:
        value = call()
    except (ArithmeticError, ValueError) as e:
        return Outcome(None, f"{type(e).__name__}: {e}")
    return Outcome(float(value))


def samples(spec, n):
    for k in range(len(VALUES)):
        yield [VALUES[(k + j) % len(VALUES)] for j in range(n)]


def _agree(got: Outcome, want: Outcome) -> bool:
    return close(got.value, want.value) if got.ok and want.ok else got.ok == want.ok


# -- the table itself ----------------------------------------------------------------------


@pytest.mark.parametrize("spec", SPECS, ids=IDS)
def test_table_rows_are_complete(spec):
    assert FUNCTIONS[spec.name] is spec and spec.excel.isupper() and spec.excel.isidentifier()
    assert spec.min_args >= (0 if spec.name == "PI" else 1)
    assert spec.max_args is None or spec.max_args >= spec.min_args
    assert spec.arg_kind in ("num", "bool", "if") and spec.result_kind in ("num", "bool")
    if spec.arg_kind == "if":
        assert (spec.min_args, spec.max_args) == (3, 3)
    if spec.excel_order is not None:
        assert spec.max_args == spec.min_args
        assert sorted(spec.excel_order) == list(range(spec.min_args))
    if spec.name != "IF":                     # IF is lazy and printed specially
        assert callable(spec.array)
        assert callable(spec.scalar) == (spec.arg_kind == "num")


# -- both printers, every row, every arity -----------------------------------------------


@pytest.mark.parametrize("spec", SPECS, ids=IDS)
def test_excel_spelling_and_argument_order(spec):
    for n in arities(spec):
        args = args_of(spec, n)
        printed = [to_excel(x, NAMES_OBJ) for x in args]
        order = spec.excel_order or tuple(range(n))
        assert to_excel(Func(spec.name, args), NAMES_OBJ) == (
            f"{spec.excel}({','.join(printed[i] for i in order)})")


def test_atan2_is_swapped_for_excel():
    y, x = Param("u"), Param("v")
    assert to_excel(Atan2(y, x), NAMES_OBJ) == "ATAN2(v,u)"
    assert to_python(Atan2(y, x), NAMES_OBJ) == "math.atan2(u, v)"
    env = {"u": 1.0, "v": -2.0}                        # y = 1, x = -2: second quadrant
    want = math.atan2(1.0, -2.0)
    assert want > math.pi / 2
    assert formulas_value("ATAN2(v,u)", env).value == pytest.approx(want, rel=1e-15)
    assert eval(to_python(Atan2(y, x), NAMES_OBJ), {"math": math}, env) == want


@pytest.mark.parametrize("spec", SPECS, ids=IDS)
def test_both_printers_compute_the_function(spec):
    """Python text (math) and Excel text (`formulas`) against the function's meaning."""
    for n in arities(spec):
        tree = Func(spec.name, args_of(spec, n))
        py_text, xl_text = to_python(tree, NAMES_OBJ), to_excel(tree, NAMES_OBJ)
        for vals in samples(spec, n):
            env = dict(zip(NAMES, vals))
            truth = [v if k == "num" else v > 0 for v, k in zip(vals, kinds(spec, n))]
            want = outcome(lambda: intended(spec, truth))
            py = outcome(lambda: eval(py_text, {"math": math}, env))
            assert py.value == want.value and py.ok == want.ok, (py_text, env, py, want)
            xl = formulas_value(xl_text, env)
            assert _agree(xl, want), (xl_text, env, xl, want)


def test_pi_is_a_constant_in_every_back_end():
    spec = FUNCTIONS["PI"]
    assert spec.scalar() == math.pi and spec.array() == np.pi
    from sheetsim.expr import to_excel, to_python

    assert to_excel(180 / Func("PI", ()), None) == "180/PI()"
    assert eval(to_python(180 / Func("PI", ()), None), {"math": math}) == 180 / math.pi


@pytest.mark.parametrize("spec", [s for s in SPECS if s.scalar and s.array and s.min_args > 0], ids=lambda s: s.name)
def test_scalar_and_array_callables_agree(spec):
    rng = np.random.default_rng(7)
    exact = spec.name in ("MIN", "MAX", "ABS", "SQRT")      # correctly rounded everywhere
    for n in arities(spec):
        cols = [rng.uniform(-5, 5, 64) for _ in range(n)]
        cols[0][:3] = [0.0, 1.0, -2.0]                    # a few round values
        with np.errstate(invalid="ignore"):
            got = spec.array(*cols)
        assert isinstance(got, np.ndarray) and got.shape == (64,)   # per cell, not reduced
        for i in range(64):
            want = outcome(lambda: spec.scalar(*(float(c[i]) for c in cols)))
            if want.ok:
                assert got[i] == want.value if exact else close(got[i], want.value, 1e-14)
            else:                                         # SQRT(<0): ValueError vs nan
                assert math.isnan(got[i])


@pytest.mark.parametrize("spec", [s for s in SPECS if s.result_kind == "bool"], ids=lambda s: s.name)
def test_condition_callables(spec):
    rng = np.random.default_rng(11)
    for n in arities(spec):
        cols = [rng.uniform(-1, 1, 32) > 0 for _ in range(n)]
        got = spec.array(*cols)
        assert got.dtype == bool and got.shape == (32,)
        for i in range(32):
            assert got[i] == intended(spec, [bool(c[i]) for c in cols])


def test_min_max_scalar_one_argument():
    """The scalar callables were the builtins min/max, which reject a single float."""
    assert FUNCTIONS["MIN"].scalar(2.0) == 2.0 and FUNCTIONS["MAX"].scalar(-2.0) == -2.0
    assert FUNCTIONS["MIN"].scalar(2.0, -1.0, 3.0) == -1.0


# -- arity and kind errors -----------------------------------------------------------------


@pytest.mark.parametrize("spec", SPECS, ids=IDS)
def test_wrong_argument_counts_raise(spec):
    wrong = [spec.min_args - 1] if spec.min_args > 0 else []
    if spec.max_args is not None:
        wrong.append(spec.max_args + 1)
    for n in wrong:
        # right kinds, wrong count (IF: a condition, then numbers)
        ks = (["bool"] + ["num"] * n)[:n] if spec.arg_kind == "if" else [spec.arg_kind] * n
        args = tuple(Param(f"q{i}") if k == "num" else Param(f"q{i}") > 0 for i, k in enumerate(ks))
        with pytest.raises(ExprError, match=f"{spec.name} takes"):
            Func(spec.name, args)
        with pytest.raises(ExprError):
            check_call(spec.name, args)


@pytest.mark.parametrize("spec", SPECS, ids=IDS)
def test_wrong_argument_kinds_raise(spec):
    n = spec.min_args
    good = list(args_of(spec, n))
    assert Func(spec.name, tuple(good)).kind == spec.result_kind
    for i, k in enumerate(kinds(spec, n)):
        bad = list(good)
        bad[i] = Param("x") > 1 if k == "num" else Param("x")   # condition <-> number
        want = "a number" if k == "num" else "a condition"
        with pytest.raises(ExprError, match=f"{spec.name} argument {i + 1} must be {want}"):
            Func(spec.name, tuple(bad))
        bad[i] = 1.0                                          # a raw Python number
        with pytest.raises(ExprError, match=f"argument {i + 1}"):
            Func(spec.name, tuple(bad))


def test_results_have_the_declared_kind():
    u, v = Param("u"), Param("v")
    with pytest.raises(ExprError):
        And(u > 0) + 1                # a condition is not a number ...
    with pytest.raises(ExprError):
        Sqrt(Not(u > 0))
    with pytest.raises(ExprError):
        If(u, 1, 2)                   # ... nor a number a condition
    with pytest.raises(ExprError):
        If(u > 0, v > 0, 1)
    with pytest.raises(ExprError):
        -(u > v)
    with pytest.raises(ExprError):
        Compare("<", u > 0, v)
    assert flag(Or(u > 0, Not(v.ne(0)))).kind == "num" and Max(u, 2).kind == "num"


def test_unknown_function_raises():
    u = Param("u")
    for name in ("FOO", "min", "POWER", "EXP", "", "ATAN"):
        with pytest.raises(ExprError, match="unknown function"):
            Func(name, (u,))
    with pytest.raises(ExprError, match="unknown function"):
        check_call("LOOKUP", (u, u))


def test_column_lag_only_0_or_1():
    assert Col("x").lag == 0 and Col("x").prev.lag == 1 and Col("x", 1).name == "x"
    for lag in (2, -1, 3):
        with pytest.raises(ExprError, match="lag"):
            Col("x", lag=lag)
    assert to_excel(Col("x") - Col("x").prev, XL_NAMES) == "B5-B4"
    assert to_python(Col("x") - Col("x").prev, NAMES_OBJ) == "x0 - x1"


def test_python_bool_in_an_expression_raises():
    u = Param("u")
    for make in (lambda: lift(True), lambda: lift(False), lambda: u + True, lambda: True * u,
                 lambda: u ** False, lambda: If(u > 0, True, 0.0), lambda: Min(u, False),
                 lambda: u < True, lambda: u.eq(False), lambda: And(True), lambda: Not(False)):
        with pytest.raises(ExprError):
            make()
    for make in (lambda: lift("1"), lambda: lift(None), lambda: u + [1]):
        with pytest.raises(ExprError, match="cannot use"):
            make()
    assert lift(2).value == 2.0 and isinstance(lift(np.float64(0.5)), Const)


def test_python_truth_value_of_a_condition_raises():
    """Without it `u < v < w` silently became `v < w` and max(u, 0) picked an operand."""
    u, v, w = Param("u"), Param("v"), Param("w")
    with pytest.raises(ExprError):
        u < v < w
    with pytest.raises(ExprError):
        max(u, 0.0)
    with pytest.raises(ExprError):
        bool(u)


# -- LibreOffice: every row, every arity, the sample values inlined --------------------------


@dataclass
class Case:
    spec: object
    tree: object
    want: Outcome


def _lo_cases():
    cases = []
    for spec in SPECS:
        for n in arities(spec):
            for vals in samples(spec, n):
                args = tuple(Const(v) if k == "num" else Const(v) > 0
                             for v, k in zip(vals, kinds(spec, n)))
                truth = [v if k == "num" else v > 0 for v, k in zip(vals, kinds(spec, n))]
                tree = Func(spec.name, args)
                if spec.result_kind == "bool":
                    tree = flag(tree)            # cells hold numbers (TRUE/FALSE are 1/0)
                cases.append(Case(spec, tree, outcome(lambda: intended(spec, truth))))
    return cases


@pytest.fixture(scope="module")
def lo_cells(tmp_path_factory):
    cases = _lo_cases()
    path = tmp_path_factory.mktemp("functions") / "functions.xlsx"
    wb = xlsxwriter.Workbook(str(path))
    sim = wb.add_worksheet("Simulation")
    for row, case in enumerate(cases):
        sim.write_formula(row, 0, "=" + to_excel(case.tree, NAMES_OBJ), None, SENTINEL)
    wb.close()
    rows = recalculate(path, sheets=("Simulation",))["Simulation"]
    return cases, [r[0] for r in rows]


def test_libreoffice_computes_every_row(lo_cells):
    cases, cells = lo_cells
    assert len(cells) == len(cases) and SENTINEL not in cells
    assert {c.spec.name for c in cases} == set(FUNCTIONS)
    errors = 0
    for case, cell in zip(cases, cells):
        text = to_excel(case.tree, NAMES_OBJ)
        if case.want.ok:
            # the C library's functions, like Python: bit for bit
            assert cell == case.want.value, (text, cell, case.want.value)
        else:
            errors += 1
            assert is_error(cell), (text, cell, case.want.error)
        py = outcome(lambda: eval(to_python(case.tree, NAMES_OBJ), {"math": math}))
        assert py.value == case.want.value, (to_python(case.tree, NAMES_OBJ), py)
    assert errors > 0                             # SQRT of the negative samples
