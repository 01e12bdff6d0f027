"""The LLVM back end against the Python back end, bit for bit: random trees (the same
builders as the LibreOffice differential tests) as the columns of one compiled row loop,
and the semantics the generated Python has and LLVM would not give by default (Python's
min/max with NaN, unordered ``<>``, lazy IF, negative table indices, the lookup's clamp,
the C library's functions), and the batch kernel's summaries and stops."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from sheetsim.engine.jit import jit_cached, jit_function
from sheetsim.expr import And, Atan2, Col, Const, Cos, If, Max, Min, Not, Or, Param, Pi, Sin, Sqrt, flag
from sheetsim.expr.nodes import Match, TableAt, TableRows
from sheetsim.expr.to_llvm import loop_ir
from sheetsim.expr.to_llvm_lanes import kernel_ir
from sheetsim.expr.to_python import kernel_source, loop_source, python_function

from strategies import PARAMS, random_trees

a, b, c = (Param(p) for p in PARAMS)
NAN = math.nan


@dataclass
class Column:
    name: str
    expr: object
    init: object = None


def _compiled(columns, tables=()):
    order, params = list(range(len(columns))), list(PARAMS)
    source = loop_source(columns, order, params, list(tables))
    fn, compiled_now = jit_function("rows", source, lambda: loop_ir(columns, order, params, list(tables)))
    return python_function(source), fn, compiled_now, source


def _run(rows, env, n_rows, n_cols, T=()):
    out = np.full((n_rows, n_cols), -7.0)
    with np.errstate(all="ignore"):
        rows(np.array([env[p] for p in PARAMS]), T, out)
    return out


def _python_value(rows, env):
    """The generated Python's value, or None where Python raises (a division by zero, a
    square root of a negative: the compiled engine gives inf or NaN there, and a run's
    caller refuses a non-finite value either way)."""
    try:
        with np.errstate(all="ignore"):
            return _run(rows, env, 1, 1)[0, 0]
    except (ArithmeticError, ValueError):
        return None


ENVS = [{"a": 1.7, "b": -2.3, "c": 0.45}, {"a": -0.8, "b": 3.1, "c": 0.45}, {"a": 0.0, "b": 2.0, "c": -1e-3}]


def test_random_trees_compute_what_the_python_loop_computes_to_the_bit(tmp_path, monkeypatch):
    monkeypatch.setenv("SHEETSIM_CACHE", str(tmp_path))
    trees = random_trees(seed=18, n=300)
    columns = [Column(f"k{i}", t) for i, t in enumerate(trees)]
    _, compiled, compiled_now, source = _compiled(columns)
    assert compiled_now and jit_cached("rows", source)                  # compiled, and now on disk
    singles = [python_function(loop_source([Column("x", t)], [0], list(PARAMS), [])) for t in trees]
    checked = 0
    for env in ENVS:
        got = _run(compiled, env, 2, len(columns))
        for k, tree in enumerate(trees):
            want = _python_value(singles[k], env)
            if want is None:
                continue
            checked += 1
            assert got[0, k].tobytes() == got[1, k].tobytes() == np.float64(want).tobytes(), (tree, env)
    assert checked >= 0.8 * len(trees) * len(ENVS)
    # a second build loads the object code: the same numbers, nothing compiled
    _, again, compiled_now, _ = _compiled(columns)
    assert not compiled_now
    assert np.array_equal(_run(again, ENVS[0], 2, len(columns)), _run(compiled, ENVS[0], 2, len(columns)),
                          equal_nan=True)


def test_python_semantics_where_llvm_would_differ(tmp_path, monkeypatch):
    monkeypatch.setenv("SHEETSIM_CACHE", str(tmp_path))
    cases = {
        "min_nan_first": (Min(a, b), NAN),            # env a = NaN, b = 1: Python keeps the NaN
        "min_nan_second": (Min(b, a), 1.0),           # and drops a later NaN
        "max_nan_second": (Max(b, a, c), 3.0),
        "ne_nan": (flag(a.ne(b)), 1.0),               # NaN <> 1 is true, NaN = 1 false
        "eq_nan": (flag(a.eq(b)), 0.0),
        "lt_nan": (flag(Not(a < b)), 1.0),
        "and_or": (flag(Or(And(b > 0.5, c > 2.0), a.eq(a))), 1.0),
        # the untaken branch indexes far outside the table: a select would read it
        "lazy_if": (If(b > 0.0, Const(5.0), TableAt("t", "y", Const(1e12))), 5.0),
        "index_wraps": (TableAt("t", "y", Const(0.0)), 40.0),          # index 0 -> -1 -> the last entry
        "index_truncates": (TableAt("t", "y", Const(2.9)), 20.0),      # int() truncates
        "match_below": (Match("t", "x", Const(-5.0)), 1.0),
        "match_inside": (Match("t", "x", Const(2.5)), 2.0),
        "match_at_key": (Match("t", "x", Const(3.0)), 3.0),
        "match_above": (Match("t", "x", Const(99.0)), 3.0),            # clamped to n - 1
        "match_nan": (Match("t", "x", a), 1.0),
        "rows": (TableRows("t", "x"), 4.0),
        "sqrt_negative": (Sqrt(-c), NAN),                              # numba's numpy error model: NaN
        "divide_by_zero": (b / (c - c), math.inf),
        "pi": (Pi(), math.pi),
        "trig": (Sin(c * 1e6) + Cos(c) * Atan2(b, -c), math.sin(3e6) + math.cos(3.0) * math.atan2(1.0, -3.0)),
        "pow": (b ** c + c ** Const(0.5) + c ** Const(2.0), 1.0 + math.pow(3.0, 0.5) + math.pow(3.0, 2.0)),
        "lag": (Col("lag").prev + 1.0, None),
    }
    columns = [Column(n, e) for n, (e, _) in cases.items() if n != "lag"]
    columns.append(Column("lag", cases["lag"][0], init=Const(10.0)))
    tables = [("t", "x"), ("t", "y")]
    T = (np.array([1.0, 2.0, 3.0, 4.0]), np.array([10.0, 20.0, 30.0, 40.0]))
    _, compiled, _, _ = _compiled(columns, tables)
    env = {"a": NAN, "b": 1.0, "c": 3.0}
    got = _run(compiled, env, 3, len(columns), T)
    for k, column in enumerate(columns):
        want = cases[column.name][1]
        if want is not None and math.isnan(want):
            assert math.isnan(got[0, k]), column.name
        elif want is not None:
            assert got[0, k].tobytes() == np.float64(want).tobytes(), (column.name, got[0, k], want)
    assert got[:, -1].tolist() == [10.0, 11.0, 12.0]                  # init, then the previous row + 1
    # the Python loop gives the same, wherever it does not raise (SQRT, the division)
    python_columns = [col for col in columns if col.name not in ("sqrt_negative", "divide_by_zero")]
    python, compiled, _, _ = _compiled(python_columns, tables)
    want, got = (_run(f, env, 3, len(python_columns), T) for f in (python, compiled))
    assert want.tobytes() == got.tobytes()


def test_the_compiled_loop_refuses_an_array_it_cannot_write_into(tmp_path, monkeypatch):
    monkeypatch.setenv("SHEETSIM_CACHE", str(tmp_path))
    _, compiled, _, _ = _compiled([Column("x", a + 1.0)])
    with pytest.raises(TypeError, match="writeable C-contiguous 2-d float64"):
        compiled(np.zeros(3), (), np.zeros((4, 1), dtype=np.float32))
    out = np.zeros((3, 2))[:, :1]                                     # a view: not contiguous
    with pytest.raises(TypeError, match="rows: out"):
        compiled(np.zeros(3), (), out)


def _kernels(columns, items, stop=None, tables=(), width=4):
    """The Python kernel and the compiled one of ``width`` lanes, for the same columns."""
    args = (columns, list(range(len(columns))), list(PARAMS), list(tables), items)
    source = kernel_source(*args, stop=stop)
    namespace = {"math": math}
    exec(compile(source, "<kernel>", "exec"), namespace)
    compiled, _ = jit_function("summaries", source, lambda: kernel_ir(*args, stop=stop, width=width), lanes=width)
    return namespace["summaries"], compiled


@pytest.mark.parametrize("width", [4, 2, 3])
def test_the_kernel_stops_where_the_python_kernel_does(tmp_path, monkeypatch, width):
    """Summaries at the first row a flag rises, the last row's value, the early stop, and
    the status of a run where a column stops being finite: by a NaN, or by an overflow of
    a column; an overflow of the columns' sum alone (each column finite) is no breakdown,
    as in a single run.
    The five variants share groups of lanes (and the last group is padded), each ending
    at its own row."""
    monkeypatch.setenv("SHEETSIM_CACHE", str(tmp_path))
    t = Col("t")
    columns = [Column("t", t.prev + 1.0, init=Const(0.0)), Column("x", a * t), Column("y", a * t),
               Column("hit", flag(t >= b)), Column("go", flag(t < c))]
    items = [("first_time", "hit", "t"), ("at_first", "hit", "x"), ("last", None, "y")]
    python, compiled = _kernels(columns, items, stop="go", width=width)
    PM = np.array([[2.0, 3.0, 100.0],        # the flag rises at row 3; runs all 10 rows
                   [1e308, 3.0, 100.0],      # x + y overflows at row 1, x itself at row 2: status 3
                   [NAN, 3.0, 100.0],        # NaN from row 0: status 1
                   [2.0, 30.0, 5.0],         # stops at row 5 (go falls), the flag never rose
                   [-1.5, 0.0, 100.0]])      # the flag is up at row 0
    R = np.array([10, 10, 10, 10, 1])
    out = []
    for fn in (python, compiled):
        S, status = np.full((len(PM), len(items)), -1.0), np.full(len(PM), -1)
        with np.errstate(over="ignore"):    # numpy's scalars in the Python kernel: the overflow
            fn(PM, R, (), S, status)
        out.append((S, status))
    (S, status), (S2, status2) = out
    assert status.tolist() == status2.tolist() == [0, 3, 1, 0, 0]
    assert S.tobytes() == S2.tobytes()
    assert S[0].tolist() == [3.0, 6.0, 18.0] and S[3, 2] == 10.0 and math.isnan(S[3, 0])
    assert S[4].tolist() == [0.0, -0.0, -0.0]


def test_random_trees_in_the_kernels_lanes_are_the_python_kernels_to_the_bit(tmp_path, monkeypatch):
    """Every operation in vector form: 300 random trees as the kernel's columns, each
    variant in its own lane (three variants and a padded lane), against the Python kernel
    of each tree alone (where it does not raise)."""
    monkeypatch.setenv("SHEETSIM_CACHE", str(tmp_path))
    trees = random_trees(seed=19, n=300)
    columns = [Column(f"k{i}", t) for i, t in enumerate(trees)]
    _, compiled = _kernels(columns, [("last", None, col.name) for col in columns])
    PM = np.array([[env[p] for p in PARAMS] for env in ENVS])
    S, status = np.empty((len(PM), len(trees))), np.zeros(len(PM), dtype=np.int64)
    compiled(PM, np.full(len(PM), 2), (), S, status)
    checked = 0
    for k, tree in enumerate(trees):
        args = ([Column("x", tree)], [0], list(PARAMS), [], [("last", None, "x")])
        namespace = {"math": math}
        exec(compile(kernel_source(*args), "<kernel>", "exec"), namespace)
        for j in range(len(PM)):
            one = np.empty((1, 1))
            try:
                with np.errstate(all="ignore"):
                    namespace["summaries"](PM[j:j + 1], np.array([2]), (), one, np.zeros(1, dtype=np.int64))
            except (ArithmeticError, ValueError):
                continue
            checked += 1
            assert S[j, k].tobytes() == one[0, 0].tobytes(), (tree, ENVS[j])
    assert checked >= 0.8 * len(trees) * len(PM)


def test_lanes_take_their_own_branch_and_table_row(tmp_path, monkeypatch):
    """Variants in one group of lanes that take different sides of an IF: a side another
    lane takes may index far outside the table for this one (read clamped, thrown away),
    a lookup and the C library's functions lane by lane, and a lane that ends early keeps
    its summary while the others run on."""
    monkeypatch.setenv("SHEETSIM_CACHE", str(tmp_path))
    t = Col("t")
    # each side indexes a row 1e13 out for the lanes that take the other side
    then = TableAt("t", "y", 1.0 + Max(Const(0.0), 0.5 - b) * 1e13) + Sin(a) * Cos(b)
    other = TableAt("t", "y", 2.0 + Max(Const(0.0), b - 0.5) * 1e13) + t
    columns = [Column("t", t.prev + 1.0, init=Const(0.0)), Column("pick", If(b > 0.5, then, other)),
               Column("wrap", TableAt("t", "y", a - 3.0)),               # a <= 3: counts from the end
               Column("seg", Match("t", "x", a * t)), Column("go", flag(t < c))]
    items = [("last", None, "pick"), ("last", None, "wrap"), ("last", None, "t"), ("last", None, "seg")]
    tables = [("t", "x"), ("t", "y")]
    T = (np.array([1.0, 2.0, 3.0, 4.0]), np.array([10.0, 20.0, 30.0, 40.0]))
    python, compiled = _kernels(columns, items, stop="go", tables=tables)
    PM = np.array([[2.5, 1.0, 100.0], [1.0, 1e-9, 2.0], [0.5, 0.5, 7.0], [2.0, 2.0, 4.0], [1.5, 3.0, 9.0]])
    R = np.array([20, 20, 20, 20, 20])
    results = []
    for fn in (python, compiled):
        S, status = np.empty((len(PM), len(items))), np.zeros(len(PM), dtype=np.int64)
        fn(PM, R, T, S, status)
        results.append((S, status))
    (S, status), (S2, status2) = results
    assert status.tolist() == status2.tolist() == [0] * 5
    assert S.tobytes() == S2.tobytes()
    assert S[:, 2].tolist() == [19.0, 2.0, 7.0, 4.0, 9.0]              # each stopped at its own row
    assert S[0, 0] == 10.0 + math.sin(2.5) * math.cos(1.0) and S[1, 0] == 22.0 and S[2, 0] == 27.0
    assert S[:, 1].tolist() == [40.0, 20.0, 20.0, 30.0, 30.0] and S[:, 3].tolist() == [3.0, 2.0, 3.0, 3.0, 3.0]


def test_a_lookup_in_lanes_stops_where_each_lanes_scan_stops(tmp_path, monkeypatch):
    """MATCH scans the key once for a group of lanes: each lane's segment is where its own
    scan stops, on a key that is not sorted (the scan stops at the first key above x, not
    at the last), below the first key, past the last, NaN, and in a table of one row."""
    monkeypatch.setenv("SHEETSIM_CACHE", str(tmp_path))
    columns = [Column("seg", Match("t", "x", a)), Column("one", Match("u", "x", b)), Column("go", Const(1.0))]
    items = [("last", None, "seg"), ("last", None, "one")]
    tables = [("t", "x"), ("u", "x")]
    T = (np.array([1.0, 2.0, 5.0, 3.0, 4.0, 9.0]), np.array([2.0]))
    python, compiled = _kernels(columns, items, tables=tables)
    xs = [0.0, 1.0, 1.5, 2.0, 3.5, 4.5, 5.0, 6.0, 9.0, 1e9, -math.inf, NAN]
    PM = np.array([[x, x, 0.0] for x in xs])
    results = []
    for fn in (python, compiled):
        S, status = np.empty((len(PM), len(items))), np.zeros(len(PM), dtype=np.int64)
        fn(PM, np.ones(len(PM), dtype=np.int64), T, S, status)
        results.append(S)
    assert results[0].tobytes() == results[1].tobytes()
    # 3.5 and 4.5 stop at 2 (5 > x), though the keys 3 and 4 after it are below x
    assert results[1][:, 0].tolist() == [1.0, 1.0, 1.0, 2.0, 2.0, 2.0, 5.0, 5.0, 5.0, 5.0, 1.0, 1.0]
    assert results[1][:, 1].tolist() == [0.0] * len(xs)
