"""The batch kernel's finiteness test: the compiled kernel looks only at the columns no
other column carries (``expr.finite``), the Python kernel at every column; both must name
the same first row where a column is not finite, and the same summaries."""
from __future__ import annotations

import math
import random
from dataclasses import dataclass

import numpy as np

from sheetsim.engine.jit import jit_function
from sheetsim.expr import Abs, Atan2, Col, Const, Cos, If, Max, Min, Param, Sin, Sqrt, walk
from sheetsim.expr.finite import carried, checked_columns
from sheetsim.expr.to_llvm_lanes import kernel_ir
from sheetsim.expr.to_python import kernel_source

PARAMS = ("a", "b", "c")
a, b, c = (Param(p) for p in PARAMS)


@dataclass
class Column:
    name: str
    expr: object
    init: object = None


def test_what_carries_a_non_finite_value():
    x, y = Col("x"), Col("y")
    assert carried(x * 2.0 + Sqrt(Abs(-y))) == {"x", "y"}
    assert carried(Sin(x) - Cos(y) / a) == {"x", "y"}
    assert carried(a / x) == set()                      # x / inf is 0
    assert carried(Max(x, y)) == carried(Min(x, 1.0)) == set()
    assert carried(Atan2(x, 1.0)) == carried(x ** 0.0) == set()
    assert carried(If(a > 0.0, x + y, x * 3.0)) == {"x"}   # y only on one side
    assert carried(If(x > 0.0, a, b)) == set()          # a condition carries nothing
    assert carried(x.prev + 1.0) == set()               # tested in its own row


def test_the_columns_tested_are_those_nothing_carries():
    columns = [Column("t", Col("t").prev + 1.0, init=Const(0.0)), Column("f", a / (Col("t") + 1.0)),
               Column("g", Col("f") * 2.0), Column("h", Max(Col("g"), 0.0)), Column("k", Col("h") - Col("t"))]
    assert checked_columns(columns) == {"g", "k"}        # t and h in k, f in g
    assert checked_columns(columns, first=True) == {"g", "k"}
    # k carries h alone (t is in f's denominator only), and not at all in the first row
    columns[4] = Column("k", Col("h"), init=Const(1.0))
    assert checked_columns(columns) == {"g", "k", "t"}
    assert checked_columns(columns, first=True) == {"g", "h", "k", "t"}


def _random_columns(rng: random.Random, n: int):
    """Columns each combining a parameter or constant with earlier columns (this row's or
    the previous row's: those have a first-row value) by an operation that carries a
    non-finite value or one that does not, none of which raises in Python on inf or NaN."""
    columns = []

    def operand():
        k = rng.random()
        if columns and k < 0.6:
            col = Col(rng.choice(columns).name)
            return col.prev if rng.random() < 0.2 else col
        return rng.choice([a, b, c, Const(rng.choice([0.0, 1.0, -2.5, 1e300, 3.0]))])

    for i in range(n):
        x, y = operand(), operand()
        op = rng.choice(["+", "-", "*", "/", "den", "max", "min", "if", "abs", "sqrt", "sin", "atan2", "neg"])
        expr = {"+": lambda x, y: x + y, "-": lambda x, y: x - y, "*": lambda x, y: x * y,
                "/": lambda x, y: x / (1.0 + Abs(y)), "den": lambda x, y: 1.0 / (1.0 + Abs(y)),
                "max": lambda x, y: Max(x, y), "min": lambda x, y: Min(x, y),
                "if": lambda x, y: If(x > y, x * 2.0, y + x), "abs": lambda x, y: Abs(x), "sqrt": lambda x, y: Sqrt(Abs(x)),
                "sin": lambda x, y: Sin(Min(Max(x, -1e6), 1e6)), "atan2": lambda x, y: Atan2(x, y), "neg": lambda x, y: -x}[op](x, y)
        lagged = any(isinstance(n, Col) and n.lag for n in walk(expr))
        columns.append(Column(f"k{i}", expr, init=Const(0.5) if lagged or rng.random() < 0.3 else None))
    return columns


def test_the_compiled_test_finds_the_first_non_finite_row_the_python_kernel_finds(tmp_path, monkeypatch):
    """40 random sets of 30 columns, each over 12 variants (parameters finite, huge, inf
    or NaN: a value stops being finite at one row or another, in a carried column or
    not), run 6 rows in groups of 4 lanes: every status and summary the same, and runs
    that break down at the first row, at a later one, and not at all.  The summaries of
    the runs that did not break down are the same to the bit."""
    monkeypatch.setenv("SHEETSIM_CACHE", str(tmp_path))
    rng = random.Random(7)
    values = [0.0, 1.0, -1.0, 2.0, 1e300, -1e300, 1e308, math.inf, -math.inf, math.nan]
    seen = set()
    for trial in range(40):
        columns = _random_columns(rng, 30)
        items = [("last", None, col.name) for col in columns[-5:]]
        args = (columns, list(range(len(columns))), list(PARAMS), [], items)
        source = kernel_source(*args)
        namespace = {"math": math}
        exec(compile(source, "<kernel>", "exec"), namespace)
        compiled, _ = jit_function("summaries", source, lambda: kernel_ir(*args), lanes=4)
        PM = np.array([[rng.choice(values) for _ in PARAMS] for _ in range(12)])
        R = np.full(len(PM), 6)
        out = []
        for fn in (namespace["summaries"], compiled):
            S, status = np.full((len(PM), len(items)), -7.0), np.full(len(PM), -1)
            with np.errstate(all="ignore"):
                fn(PM, R, (), S, status)
            out.append((S, status))
        (S, status), (S2, status2) = out
        assert status.tolist() == status2.tolist(), (trial, columns)
        ran = status == 0                # a broken run's summary is refused (a NaN's sign may differ)
        assert S[ran].tobytes() == S2[ran].tobytes(), trial
        seen |= {min(int(s), 2) for s in status}
    assert seen == {0, 1, 2}
