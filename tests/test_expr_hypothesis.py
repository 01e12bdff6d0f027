"""Differential tests of the two expression back ends.

The same random tree is printed by ``to_excel`` and by ``to_python``; the Excel text is
evaluated by an independent engine (the ``formulas`` package, and LibreOffice in one
batch workbook) and must agree with the Python text evaluated with ``math``.  The
Python text must in turn compute bit for bit what a direct interpreter of the tree
(``strategies.evaluate``) computes, which pins its grouping.

Where the engines legitimately differ (reference/spreadsheet-clients.md traps 2, 7, 8)
the comparison is told so by the *events* ``strategies.evaluate`` records; where the
`formulas` package differs from Excel it is pinned in ``test_formulas_package_semantics``.
Back-end bugs these tests found are regression tests at the end.
"""
from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import formulas
import numpy as np
import pytest
import xlsxwriter
from hypothesis import HealthCheck, assume, given, note, settings

from sheetsim.expr import (Abs, And, Atan2, Const, If, Max, Min, Not, Or, Param, Sqrt, flag,
                          to_excel, to_python)
from sheetsim.expr.to_excel import number_text
from sheetsim.expr.to_python import loop_source, python_function
from sheetsim.recalc import is_error, recalculate
from strategies import (CONSTANTS, DEFINED, PARAMS, PY_NAMES, XL_NAMES, InlineExcelNames,
                        Outcome, close, evaluate, expressions, formulas_value, param_values,
                        random_trees, run_python, trap_expressions)

a, b, c = Param("a"), Param("b"), Param("c")
SENTINEL = -7777.25


def _same(p: Outcome, q: Outcome) -> bool:
    return p.value == q.value if p.ok and q.ok else p.ok == q.ok


def check_engine(engine: str, got: Outcome, py: Outcome, events: set, what: str) -> None:
    """The spreadsheet engine's result `got` against the Python back end's `py`.

    events (from strategies.evaluate) that change the expectation:
      atan2-00     -- ATAN2(0,0): #DIV/0! in Excel and `formulas`, 0 in LibreOffice/Python;
      non-finite   -- an intermediate inf: LibreOffice stops with Err:503 (#NUM!);
                      `formulas` carries on with IEEE inf like Python, or errors (#VALUE!
                      for x^y overflow), so it is not constrained.
    """
    if engine == "formulas" and "atan2-00" in events:
        assert not got.ok, f"{engine}: expected an error, got {got.value!r} for {what}"
        return
    if "non-finite" in events:
        if engine == "libreoffice":
            assert not got.ok, f"{engine}: expected an error, got {got.value!r} for {what}"
        return
    if py.ok:
        assert got.ok, f"{engine}: error {got.error} where Python gives {py.value!r}: {what}"
        assert close(got.value, py.value), f"{engine} {got.value!r} != Python {py.value!r}: {what}"
    else:
        assert not got.ok, f"{engine} {got.value!r} where Python fails ({py.error}): {what}"


# -- Hypothesis: to_excel through `formulas` vs to_python ---------------------------------

# derandomized: the same examples every run, so a failure comes back (issue 23); no database to drift
HYPOTHESIS = settings(deadline=None, database=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])


@settings(HYPOTHESIS, max_examples=300)
@given(tree=expressions(), env=param_values)
def test_excel_text_evaluates_like_python_text(tree, env):
    ref = evaluate(tree, env)
    py = run_python(tree, env)
    note(f"tree={tree!r} env={env} python={to_python(tree, PY_NAMES)}")
    assert _same(py, ref), f"to_python text {to_python(tree, PY_NAMES)} gives {py}, tree {ref}"
    assume(not ref.fragile())    # ill-conditioned: last-bit differences may be amplified
    for names in (XL_NAMES, InlineExcelNames(env)):
        text = to_excel(tree, names)
        check_engine("formulas", formulas_value(text, env), py, ref.events, f"={text} {env}")


@settings(HYPOTHESIS, max_examples=150)
@given(tree=trap_expressions(), env=param_values)
def test_trap_trees_evaluate_like_python(tree, env):
    ref = evaluate(tree, env)
    py = run_python(tree, env)
    note(f"tree={tree!r} env={env} python={to_python(tree, PY_NAMES)}")
    assert _same(py, ref), f"to_python text {to_python(tree, PY_NAMES)} gives {py}, tree {ref}"
    assume(not ref.fragile())
    text = to_excel(tree, XL_NAMES)
    check_engine("formulas", formulas_value(text, env), py, ref.events, f"={text} {env}")


def test_formulas_package_semantics():
    """What the differential test relies on, and where `formulas` 1.3 is not Excel."""
    def ev(text, **env):
        return formulas_value(text, {p: env.get(p, 0.0) for p in PARAMS})

    # Excel's rules (trap 7), which `formulas` follows: unary minus binds tighter than ^,
    # ^ is left-associative, ATAN2 takes (x, y), IF does not evaluate its dead branch.
    assert ev("-2^2").value == 4.0 and ev("3*-2^2").value == 12.0
    assert ev("-a^2", a=3.0).value == 9.0 and ev("0-a^2", a=3.0).value == -9.0
    assert ev("2^3^2").value == 64.0 and ev("2^-3^2").value == 1 / 64
    assert ev("ATAN2(1,2)").value == pytest.approx(math.atan2(2, 1), rel=1e-15)
    assert ev("IF(1>0,1,SQRT(-1))").value == 1.0 and ev("IF(1<0,1/0,2)").value == 2.0
    # AND/OR evaluate every argument, like Excel and LibreOffice
    assert not ev("IF(AND(1<0,SQRT(-1)>0),1,2)").ok and not ev("IF(OR(1>0,1/0>0),1,2)").ok
    # ATAN2(0,0) is #DIV/0! as Excel documents (LibreOffice: 0; trap 8)  -> "atan2-00"
    assert ev("ATAN2(0,0)").error == "#DIV/0!"
    # Quirks (not Excel):
    # * a minus right after a binary + or - is folded into that operator, so it binds
    #   looser than ^: '1+-2^2' = -3 and '1--2^2' = 5, where Excel and LibreOffice give
    #   1+(-2)^2 = 5 and 1-(-2)^2 = -3 (trap 7; LibreOffice checked in RAW below).  After
    #   * / ^ or a comparison the precedence is right.  to_excel never prints '+-' or
    #   '--' (a negation or negative constant operand is parenthesised); the test's
    #   inlined parameters are parenthesised when negative (InlineExcelNames).
    assert ev("1+-2^2").value == -3.0 and ev("1--2^2").value == 5.0
    assert ev("1+-a^2", a=2.0).value == -3.0 and ev("1+(-a)^2", a=2.0).value == 5.0
    assert ev("1*-2^2").value == 4.0 and ev("IF(1>-2^2,1,0)").value == 0.0
    # * ^ is Python's **: a negative base with a fractional exponent gives a complex
    #   number (Excel #NUM!, LibreOffice -2 for (-8)^(1/3)); formulas_value maps it to an
    #   error, and the random trees only raise negative bases to integer powers.
    raw = formulas.Parser().ast("=(-8)^(1/3)")[1].compile()()
    assert isinstance(np.asarray(raw, dtype=object).ravel()[0], complex)
    # * 0^-1 and 10^400 are #VALUE! (Excel: #DIV/0! and #NUM!): still errors.
    assert ev("0^-1").error == "#VALUE!" and ev("10^400").error == "#VALUE!"
    # * 0^0 is 1 (Excel documents #NUM!; LibreOffice and Python give 1).
    assert ev("0^0").value == 1.0
    # * a number with an unsigned exponent ("1E3") is "not a valid formula"; Python's
    #   repr, which number_text uses, always signs the exponent, so printed text is fine.
    with pytest.raises(Exception, match="Not a valid formula"):
        formulas.Parser().ast("=1E3")
    assert ev(number_text(1e300) + "*0").value == 0.0
    # * plain IEEE sums, unlike LibreOffice's approxSub (trap 2)
    assert ev("0.1+0.2-0.3").value == 0.1 + 0.2 - 0.3 != 0.0


# -- golden precedence cases ---------------------------------------------------------------


@dataclass(frozen=True)
class Golden:
    tree: object
    excel: str
    intended: object        # the intended value as plain Python, from (a, b, c)


GOLDEN = [
    Golden((-a) ** 2, "(-a)^2", lambda a, b, c: (-a) ** 2),
    Golden(-(a ** 2), "-(a^2)", lambda a, b, c: -(a * a)),
    Golden(b * (-a) ** 2, "b*(-a)^2", lambda a, b, c: b * a * a),
    Golden(-(-a), "-(-a)", lambda a, b, c: a),
    Golden(-(a + b), "-(a+b)", lambda a, b, c: -a - b),
    Golden((-a) * b, "(-a)*b", lambda a, b, c: -(a * b)),
    Golden(a - (b - c), "a-(b-c_)", lambda a, b, c: a - (b - c)),
    Golden((a - b) - c, "a-b-c_", lambda a, b, c: (a - b) - c),
    Golden(a - b + c, "a-b+c_", lambda a, b, c: (a - b) + c),
    Golden(a + (b + c), "a+(b+c_)", lambda a, b, c: a + (b + c)),
    Golden(a / (b * c), "a/(b*c_)", lambda a, b, c: a / (b * c)),
    Golden((a / b) * c, "a/b*c_", lambda a, b, c: (a / b) * c),
    Golden(a * (b / c), "a*(b/c_)", lambda a, b, c: a * (b / c)),
    Golden((Const(2) ** 3) ** 2, "2^3^2", lambda a, b, c: 64.0),
    Golden(Const(2) ** (Const(3) ** 2), "2^(3^2)", lambda a, b, c: 512.0),
    Golden((1 + Abs(a)) ** 2 ** -b, "(1+ABS(a))^(2^(-b))",
           lambda a, b, c: (1 + abs(a)) ** (2 ** -b)),
    Golden(Atan2(b, a), "ATAN2(a,b)", lambda a, b, c: math.atan2(b, a)),
    Golden(Const(-2.0) * a, "(-2)*a", lambda a, b, c: -2 * a),
    Golden(a * -2.0, "a*(-2)", lambda a, b, c: -2 * a),
    Golden(a - Const(-2.0), "a-(-2)", lambda a, b, c: a + 2),
    Golden(Const(-2.0) ** 3, "(-2)^3", lambda a, b, c: -8.0),
    Golden(a ** -1, "a^(-1)", lambda a, b, c: 1 / a),
    Golden(Const(-2.5), "-2.5", lambda a, b, c: -2.5),
    Golden(Min(Const(-2.0), a), "MIN(-2,a)", lambda a, b, c: min(-2.0, a)),
    Golden(Min(a + b) * c, "MIN(a+b)*c_", lambda a, b, c: (a + b) * c),
    Golden(Max(-a) ** 2, "MAX(-a)^2", lambda a, b, c: a * a),
    Golden(If(a + b > c, Sqrt(a + b - c), Sqrt(c - a - b)),
           "IF(a+b>c_,SQRT(a+b-c_),SQRT(c_-a-b))",
           lambda a, b, c: math.sqrt(abs(a + b - c))),
    Golden(flag(And(a > b, Not(b.eq(c)))), "IF(AND(a>b,NOT(b=c_)),1,0)",
           lambda a, b, c: float(a > b and b != c)),
    Golden(Max(a, b, c) - Min(a, b, c), "MAX(a,b,c_)-MIN(a,b,c_)",
           lambda a, b, c: max(a, b, c) - min(a, b, c)),
    Golden(Const(1e-07) * a + Const(2.5e16), "1e-07*a+2.5e+16",
           lambda a, b, c: a * 1e-07 + 2.5e16),
]


@pytest.mark.parametrize("g", GOLDEN, ids=[g.excel for g in GOLDEN])
def test_golden_precedence(g):
    """Excel text exactly; the Python text (whose spelling is its own business) and the
    Excel text through `formulas` by value, against the intended plain-Python value."""
    assert to_excel(g.tree, XL_NAMES) == g.excel
    for env in ({"a": 1.7, "b": -2.3, "c": 0.45}, {"a": -0.8, "b": 3.0, "c": -1.25}):
        want = g.intended(env["a"], env["b"], env["c"])
        py = run_python(g.tree, env)
        assert py.ok and close(py.value, want), (to_python(g.tree, PY_NAMES), env, py, want)
        got = formulas_value(g.excel, env)
        assert got.ok and close(got.value, want), (g.excel, env, got, want)


def test_number_text_spellings():
    assert [number_text(v) for v in (3.0, -2.0, 0.5, 0.1, 1e-07, 1e15, 2.5e16, -1.5e-300)] == [
        "3", "-2", "0.5", "0.1", "1e-07", "1000000000000000.0", "2.5e+16", "-1.5e-300"]
    for v in CONSTANTS + (1e300, 1e-300, 1.2345678901234567, 0.30000000000000004):
        text = number_text(v)
        assert float(text) == v                               # round trip, bit for bit
        assert "e" not in text or "e+" in text or "e-" in text   # `formulas` needs a sign
    for bad in (math.inf, -math.inf, math.nan):
        with pytest.raises(ValueError):
            number_text(bad)


# -- LibreOffice: one batch workbook, two recalculations ------------------------------------

SEED, N_TREES = 20240607, 300
ENV = {"a": 1.7, "b": -2.3, "c": 0.45}
OVERRIDES = {"a": -0.8, "b": 3.1}                  # c stays
ENV2 = {**ENV, **OVERRIDES}
# Rules of LibreOffice 7.4 the printer depends on (trap 7), checked on the naive text
RAW = [("-a^2", lambda e: e["a"] ** 2), ("0-a^2", lambda e: -e["a"] ** 2),
       ("2^3^2", lambda e: 64.0), ("3*-2^2", lambda e: 12.0),
       ("1+-2^2", lambda e: 5.0), ("1--2^2", lambda e: -3.0), ("1+-a^2", lambda e: 1 + e["a"] ** 2),
       ("ATAN2(1,2)", lambda e: math.atan2(2, 1)),
       ("IF(a>0,SQRT(a),SQRT(-a))", lambda e: math.sqrt(abs(e["a"]))),
       # LibreOffice only: an odd root of a negative base is real (Excel: #NUM!; the Python
       # back end's math.pow raises), so models must not rely on it either way
       ("(-8)^(1/3)", lambda e: -2.0)]
# Trees with error cells for sure, checked by the same rules as the random ones
ERROR_TREES = [
    Sqrt(a - 10), a / (b - b), 1 / Min(a - a, 3),             # Err:502, #DIV/0!
    (1 + Abs(a)) ** Const(1e4),                                # overflow: Python raises, Err:503
    1 / (Const(1e300) * (1e10 + b)),                           # inf, then 0 in Python; Err:503
    If(And(a > 5, Sqrt(-a) > 1), 1.0, 2.0),                    # errors for a > 0:
    If(Or(a < 5, Sqrt(-a) > 1), 1.0, 2.0),                     # AND/OR are eager
    If(a.ne(a), 1 / (a - a), Sqrt(-Abs(b))),                   # dead branch fine, live one not
]


@pytest.fixture(scope="module")
def batch(tmp_path_factory):
    trees = random_trees(SEED, N_TREES) + ERROR_TREES + [g.tree for g in GOLDEN]
    texts = [to_excel(t, XL_NAMES) for t in trees] + [text for text, _ in RAW]
    path = tmp_path_factory.mktemp("expr") / "trees.xlsx"
    wb = xlsxwriter.Workbook(str(path))
    params = wb.add_worksheet("Parameters")
    sim = wb.add_worksheet("Simulation")
    params.write_row(0, 0, ["name", "value"])
    for i, p in enumerate(PARAMS, start=1):
        params.write_row(i, 0, [DEFINED[p], ENV[p]])
        assert wb.define_name(DEFINED[p], f"=Parameters!$B${i + 1}") != -1
    sim.write(0, 0, "formula")
    for row, text in enumerate(texts, start=1):
        sim.write_formula(row, 0, "=" + text, None, SENTINEL)
    wb.close()
    with ThreadPoolExecutor(2) as pool:
        first = pool.submit(recalculate, path, sheets=("Simulation",))
        second = pool.submit(recalculate, path, overrides=OVERRIDES, sheets=("Simulation",))
        results = {"base": first.result()["Simulation"], "override": second.result()["Simulation"]}
    return trees, texts, results


def _lo_outcome(cell) -> Outcome:
    if is_error(cell):
        return Outcome(None, cell)
    assert isinstance(cell, float), f"unexpected cell {cell!r}"
    return Outcome(cell)


@pytest.mark.parametrize("run, env", [("base", ENV), ("override", ENV2)])
def test_libreoffice_batch_matches_python(batch, run, env):
    trees, texts, results = batch
    rows = results[run]
    assert len(rows) == 1 + len(texts) and rows[0] == ["formula"]
    cells = [row[0] for row in rows[1:]]
    assert SENTINEL not in cells, "a cached value survived the recalculation"
    fragile = errors = exact = 0
    n_checked = N_TREES + len(ERROR_TREES)
    for tree, text, cell in zip(trees[:n_checked], texts, cells):
        ref, py = evaluate(tree, env), run_python(tree, env)
        assert _same(py, ref), (to_python(tree, PY_NAMES), py, ref)
        if ref.fragile("libreoffice"):
            fragile += 1
            continue
        errors += is_error(cell)
        exact += py.ok and cell == py.value
        check_engine("libreoffice", _lo_outcome(cell), py, ref.events, f"={text} {env}")
    assert fragile <= 0.05 * n_checked, f"{fragile} ill-conditioned trees: the filter is too wide"
    assert errors >= len(ERROR_TREES) - 2, "error cells not exercised"
    # with the C library's functions and IEEE arithmetic LibreOffice is bit-identical to
    # Python except after near-cancellations (trap 2): so a re-associating printer shows
    assert exact >= 0.9 * N_TREES, f"only {exact} cells bit-identical to Python"
    for g, cell in zip(GOLDEN, cells[n_checked:]):
        want = g.intended(env["a"], env["b"], env["c"])
        assert isinstance(cell, float) and close(cell, want), (g.excel, cell, want)
    for (text, want), cell in zip(RAW, cells[n_checked + len(GOLDEN):]):
        assert cell == want(env), (text, cell)


def test_libreoffice_override_changed_the_cells(batch):
    """The override reached the cells through the defined names (most trees use a or b)."""
    base, over = ([row[0] for row in batch[2][k][1:N_TREES + 1]] for k in ("base", "override"))
    assert sum(x != y for x, y in zip(base, over)) >= 0.5 * N_TREES


def test_row_loop_matches_python_text(batch):
    """The same trees as columns of a generated row loop (pure-Python engine)."""
    trees = [t for t in batch[0] if run_python(t, ENV).ok and run_python(t, ENV2).ok]

    @dataclass
    class Column:
        name: str
        expr: object
        init: object = None

    columns = [Column(f"k{i}", t) for i, t in enumerate(trees)]
    rows = python_function(loop_source(columns, list(range(len(columns))), list(PARAMS), []))
    for env in (ENV, ENV2):
        with np.errstate(all="ignore"):     # P is a float64 array: numpy scalars overflow to inf
            out = rows(np.array([env[p] for p in PARAMS]), (), np.zeros((2, len(columns))))
        want = [run_python(t, env).value for t in trees]
        assert out[0].tolist() == want and out[1].tolist() == want


# -- regressions: back-end bugs found by these tests --------------------------------------


def test_single_argument_min_max_keeps_grouping():
    """to_python printed MIN(x) as bare x with atom precedence: Min(a+b)*c -> a + b * c."""
    env = {"a": 3.0, "b": 2.0, "c": 5.0}
    cases = [(Min(a + b) * c, 25.0), (Max(a - b) ** 2, 1.0), (-Min(a - b), -1.0),
             (Min(-a) ** 2, 9.0), (c - Max(a - b), 4.0)]
    for tree, want in cases:
        assert run_python(tree, env).value == want, to_python(tree, PY_NAMES)
        assert formulas_value(to_excel(tree, XL_NAMES), env).value == want


def test_negative_zero_constant_in_python():
    """to_python printed Const(-0.0) as the atom '-0.0': '-0.0**0.0' is -(0.0**0.0) = -1."""
    assert run_python(Const(-0.0) ** Const(0.0), {}).value == 1.0
    assert run_python(Const(-0.0) ** a, {"a": 0.0}).value == 1.0


def test_negative_zero_constant_in_excel():
    """A formula cannot spell -0.0 (it printed as '0': ATAN2(-1,0) = +pi in the spreadsheet,
    math.atan2(-0.0, -1.0) = -pi in Python), so Const normalises it to +0.0."""
    tree = Atan2(Const(-0.0), Const(-1.0))
    assert run_python(tree, {}).value == formulas_value(to_excel(tree, XL_NAMES), {}).value


def test_and_or_propagate_errors():
    """Excel's AND/OR evaluate every argument; to_python printed short-circuit and/or, so
    IF(AND(a>0,SQRT(a)>1),1,2) was 2 in Python where the spreadsheet shows an error."""
    for tree in (If(And(a > 0, Sqrt(a) > 1), 1.0, 2.0), If(Or(a < 0, Sqrt(a) > 1), 1.0, 2.0)):
        env = {"a": -4.0}
        assert not formulas_value(to_excel(tree, XL_NAMES), env).ok       # the spreadsheet
        assert not run_python(tree, env).ok, to_python(tree, PY_NAMES)    # the Python back end
        assert run_python(tree, {"a": 4.0}).value == 1.0


def test_negative_base_fractional_power_is_an_error():
    """Python's ** gave a complex number for (-8)^(1/3); Excel gives #NUM!."""
    tree = Const(-8.0) ** (Const(1.0) / 3)
    assert not run_python(tree, {}).ok
    with pytest.raises((ArithmeticError, ValueError)):
        eval(to_python(tree, PY_NAMES), {"math": math})
    assert run_python(Const(-8.0) ** Const(3.0), {}).value == -512.0
