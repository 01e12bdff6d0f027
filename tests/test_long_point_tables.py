"""Point tables of up to 1000 points (issue 36): the sums, the lowest point and its number
over them are built without deep nesting (model/reductions.py), and give the one formula's
values to the bit; both engines run such a table, the workbook's formulas stay within Excel's
limits and LibreOffice recalculates them to the evaluator; 1001 points are refused."""
from __future__ import annotations

import functools
import html
import re
import sys
import time
import warnings
import zipfile
from dataclasses import dataclass

import numpy as np
import pytest

import sheetsim
from sheetsim.engine import derived_values, n_rows
from sheetsim.engine import jit
from sheetsim.engine.batch import simulate_batch
from sheetsim.engine.jit import jit_function
from sheetsim.engine.loops import _summary_closure, loops_for, loops_of, switches_of
from sheetsim.engine.run import loop_inputs
from sheetsim.expr import Col, Const, If, Max, Min, Param, to_excel, to_python, walk
from sheetsim.expr.finite import carried
from sheetsim.expr.fold import fold
from sheetsim.expr.to_llvm import loop_ir
from sheetsim.expr.to_llvm_lanes import kernel_ir
from sheetsim.expr.to_numpy import compile_vector_loop, to_numpy, vector_loop_source
from sheetsim.expr.to_python import kernel_source, loop_source, python_function
from sheetsim.model import model_for, model_of
from sheetsim.model.columns import ModelBuilder
from sheetsim.model.reductions import PART, extreme, first_at, total
from sheetsim.params.paramset import MAX_ROWS
from sheetsim.recalc import recalculate
from sheetsim.workbook import layout as L
from sheetsim.workbook import write_workbook
from sheetsim.workbook.verify import RTOL, compare_frames, compare_summary
from sheetsim.workbook.charts import POINT_SERIES, chart_specs
from sheetsim.workbook.simscan import sheet_member
from sheetsim.workbook.writer import _templates

from faults import one_line, sheetsim as console

N = 1000
SENTINEL = -7777.25
# Excel's limits (Microsoft, "Excel specifications and limits"): a formula's length, its
# levels of nested functions, a function's arguments, a sheet's columns
EXCEL_FORMULA_CHARS, EXCEL_NESTING, EXCEL_ARGS, EXCEL_COLUMNS = 8192, 64, 255, 16384


@dataclass
class _Column:
    name: str
    expr: object
    init: object = None


# -- the reductions alone, against the one formula and against numpy --------------------

def _values(rng, n):
    """Values over many magnitudes (so the order of a sum shows), with ties at the minimum
    and the maximum in different parts of PART points, and signed zeros."""
    v = [float(x) for x in rng.normal(size=n) * 10.0 ** rng.integers(-8, 8, size=n)]
    low, high = min(v) - 1.0, max(v) + 1.0
    for k in (n // 2 + 7, n // 3, n - 1):            # the first of them is n // 3
        v[k] = low
    for k in (PART + 3, 2 * PART + 9):
        v[k] = high
    v[5], v[PART + 1] = 0.0, -0.0
    return v


def _reduced(n, rng):
    """A model of n value columns and their reductions (and the one formula of each)."""
    v = _values(rng, n)
    m = ModelBuilder()
    cols = [m.col(f"v_{k}", -Const(0.0) if (x == 0 and np.signbit(x)) else Const(x), "-", "a value")
            for k, x in enumerate(v, 1)]
    low = extreme(m, "low", Min, cols, "-", "the lowest")
    high = extreme(m, "high", Max, cols, "-", "the highest")
    first_at(m, "first_low", cols, low, lambda a, b: a <= b, "the first lowest")
    first_at(m, "first_high", cols, high, lambda a, b: a >= b, "the first highest")
    s = total(m, "sum", cols, "-", "the sum")
    m.col("sum_out", s + 0.0, "-", "the sum, read")
    chain = {}
    for name, at, op in (("first_low", Col("low"), "<="), ("first_high", Col("high"), ">=")):
        e = Const(float(n))
        for k in range(n - 1, 0, -1):
            e = If(cols[k - 1] <= at if op == "<=" else cols[k - 1] >= at, float(k), e)
        chain[name] = e
    one = {"low": Min(*cols), "high": Max(*cols), "first_low": chain["first_low"], "first_high": chain["first_high"],
           "sum": functools.reduce(lambda a, b: a + b, cols)}
    return v, m.build(), one


def _rows(model):
    """The model's one row in the Python loop and the compiled one: {name: value} each."""
    columns = [_Column(c.name, c.expr) for c in model.columns]
    source = loop_source(columns, model.order, [], [])
    out = []
    for fn in (python_function(source), jit_function("rows", source, lambda: loop_ir(columns, model.order, [], []))[0]):
        row = np.full((1, len(columns)), np.nan)
        fn(np.zeros(0), (), row)
        out.append(dict(zip(model.column_names(), row[0])))
    return out


def test_the_reductions_of_150_points_are_the_one_formulas_to_the_bit(tmp_path, monkeypatch):
    # 150 points: three parts; the one formula (149 nested IFs) is still within Python's reach
    monkeypatch.setenv("SHEETSIM_CACHE", str(tmp_path))
    v, model, one = _reduced(150, np.random.default_rng(3))
    names = model.column_names()
    assert {"low_part_3", "first_low_part_3", "sum_part_2"} <= set(names) and "sum_part_3" not in names
    env = {f"v_v_{k}": x for k, x in enumerate(v, 1)}
    want = {}
    for key, expr in one.items():
        env.update({f"v_{name}": want[name] for name in ("low", "high") if name in want})
        want[key] = eval(to_python(expr, _LoopNames()), {"math": __import__("math")}, env)
    for row in _rows(model):
        for key, value in want.items():
            assert np.float64(row[key]).tobytes() == np.float64(value).tobytes(), key
    assert want["first_low"] == 150 // 3 + 1 and want["first_high"] == PART + 4       # the first of the ties
    assert want["sum"] != float(np.sum(v))                                           # the order shows


class _LoopNames:
    def param(self, name):
        return f"p_{name}"

    def column(self, name, lag):
        return f"v_{name}"

    def table(self, table, field):
        return f"t_{table}_{field}"


def test_the_reductions_of_1000_points_are_numpys(tmp_path, monkeypatch):
    monkeypatch.setenv("SHEETSIM_CACHE", str(tmp_path))
    v, model, _ = _reduced(N, np.random.default_rng(4))
    a = np.array(v)
    for row in _rows(model):
        assert row["low"] == a.min() and row["high"] == a.max()
        assert row["first_low"] == np.argmin(a) + 1 == N // 3 + 1           # numpy: the first on ties
        assert row["first_high"] == np.argmax(a) + 1 == PART + 4
        assert row["sum"] == functools.reduce(lambda x, y: x + y, v) == row["sum_out"]   # left to right


def test_the_kernel_and_the_batch_loop_test_many_columns_without_deep_nesting():
    # the kernel's finiteness test adds every column (12,500 at 1000 points): Python's compiler
    # refused one such expression of 3000 terms
    columns = [_Column(f"c{k}", Param("a") + float(k)) for k in range(6000)]
    items = [("last", None, "c5999")]
    fn = python_function(kernel_source(columns, list(range(6000)), ["a"], [], items), "summaries")
    S, status = np.zeros((2, 1)), np.zeros(2, dtype=np.int64)
    fn(np.array([[1.0], [np.inf]]), np.array([3, 3]), (), S, status)
    assert S[0, 0] == 6000.0 and status.tolist() == [0, 1]
    source = vector_loop_source(columns, list(range(6000)), ["a"], [], keep=[5999], check=range(6000))
    out, bad = np.zeros((2, 1, 2)), np.full(2, -1)
    compile_vector_loop(source)(np.array([[1.0, np.nan]]), (), out, bad)
    assert out[:, 0, 0].tolist() == [6000.0, 6000.0] and bad.tolist() == [-1, 0]


def test_a_loop_generated_at_code_generation_level_0_gives_the_same_bits(convertible, tmp_path, monkeypatch):
    # a function of more than BIG_IR_LINES lines of IR (a long point table's) is generated at
    # level 0, which compiles in seconds where level 3 took minutes: here the convertible's
    monkeypatch.setenv("SHEETSIM_CACHE", str(tmp_path))
    monkeypatch.setattr(jit, "BIG_IR_LINES", 0)
    ps = convertible.with_values(slide_on=1.0, friction_on=1.0, yaw_on=1.0)
    loops = loops_of(ps)
    args = (loops.columns, loops.model.order, list(loops.param_names), list(loops.tables))
    level0, compiled_now = jit.jit_function("rows", loops.source, lambda: loop_ir(*args))
    assert compiled_now
    p_vec, tables = loop_inputs(ps, loops.model)
    want, got = (np.zeros((n_rows(ps), len(loops.columns))) for _ in range(2))
    loops.run(loops.python, p_vec, tables, want)
    level0(p_vec, tables, got)
    assert want.tobytes() == got.tobytes()


def test_the_bundled_cars_loops_are_generated_at_level_3(convertible):
    # their row loop and batch kernel, specialised on the paper's switches and generic (a study
    # varying a switch), stay below BIG_IR_LINES: their code is generated for speed
    model = model_of(convertible)
    for switches in (switches_of(convertible, model), ()):
        loops = loops_for(model, switches)
        rows = loop_ir(loops.columns, model.order, list(loops.param_names), list(loops.tables))
        columns, order = _summary_closure(loops.columns, model, ("roll_deg", "pitch_deg"))
        kernel = kernel_ir(columns, order, list(loops.input_names), list(loops.tables),
                           [(it.kind, it.flag, it.value) for it in model.summary], stop=model.summary_final_when_zero,
                           derived=[(d.name, d.expr) for d in model.derived], record=["roll_deg", "pitch_deg"])
        assert max(rows.count("\n"), kernel.count("\n")) < jit.BIG_IR_LINES * 0.8


# -- the model over 1000 points ---------------------------------------------------------

def _tree_depth(expr) -> int:
    best, stack = 0, [(expr, 1)]
    while stack:
        node, d = stack.pop()
        best = max(best, d)
        stack.extend((c, d + 1) for c in node.children())
    return best


def test_no_expression_of_1000_points_is_deep_and_no_back_end_recurses_deeply(long_tables):
    model = model_of(long_tables)
    exprs = [e for c in model.columns for e in (c.expr, c.init) if e is not None]
    assert max(map(_tree_depth, exprs)) <= 64
    assert max(len(e.args) for x in exprs for e in walk(x) if hasattr(e, "args")) <= PART
    # every printer and walker within a small margin of stack: none is deeper than the tree
    names = L.FormulaNames(L.Layout.plan(model, long_tables, 10))
    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(len(_stack()) + 300)
    try:
        for e in exprs:
            to_python(e, _LoopNames()), to_numpy(e), to_excel(e, names), fold(e, {"slide_on": 1.0}), carried(e)
    finally:
        sys.setrecursionlimit(limit)


def _stack():
    frame, out = sys._getframe(), []
    while frame:
        out.append(frame)
        frame = frame.f_back
    return out


def _points(rng, z_low):
    """1000 points in the car's outline, the four lowest corners at indices 100, 300, 500, 700
    and again (the same points) at 900, 950, 980 and 1000: ties in every row."""
    x, y, z = rng.uniform(-2.2, 1.8, N), rng.uniform(-0.75, 0.75, N), rng.uniform(z_low + 0.05, 0.8, N)
    for i, (cx, cy) in enumerate(((-2.3, 0.8), (-2.3, -0.8), (1.85, 0.8), (1.85, -0.8))):
        for k in ((100, 300, 500, 700)[i], (900, 950, 980, 1000)[i]):
            x[k - 1], y[k - 1], z[k - 1] = cx, cy, z_low
    return {"x": [float(v) for v in x], "y": [float(v) for v in y], "z": [float(v) for v in z]}


@pytest.fixture(scope="module")
def long_tables(convertible):
    """The convertible with 1000 rear points and 1000 hull points, the sliding phase on and
    the hull's lowest corners 1 cm into the ground at the start (so its sums are forces)."""
    ps = convertible.with_values(t_end=0.1, slide_on=1.0)
    z0 = derived_values(ps)["z_start"]
    rng = np.random.default_rng(36)
    ps.tables["rear_points"] = _points(rng, -0.15)
    ps.tables["body_points"] = _points(rng, -z0 - 0.01)
    return ps.validate()


@pytest.fixture(scope="module")
def frames(long_tables):
    return {engine: sheetsim.simulate(long_tables, engine=engine) for engine in ("python", "compiled")}


def test_both_engines_run_1000_points_to_the_bit(frames):
    python, compiled = frames["python"], frames["compiled"]
    assert python.shape == (101, len(python.attrs["model"].columns)) and python.shape[1] > 12_000
    assert np.array_equal(python.to_numpy(), compiled.to_numpy())


@pytest.mark.parametrize("engine", ["python", "compiled"])
def test_the_lowest_points_and_their_numbers_are_numpys(frames, engine):
    frame = frames[engine]
    for prefix, column, lowest, number, sign in (("rear_z_", "rear_min_z", np.min, "rear_lowest", 1.0),
                                                 ("bp_pen_", "body_max_pen", np.max, "body_lowest", -1.0)):
        values = frame[[f"{prefix}{k}" for k in range(1, N + 1)]].to_numpy()
        assert np.array_equal(frame[column].to_numpy(), lowest(values, axis=1))
        first = np.argmin(sign * values, axis=1) + 1                   # numpy: the first on ties
        assert np.array_equal(frame[number].to_numpy(), first)
        assert set(first) <= {100, 300, 500, 700} and len(set(first)) >= 2     # never a later copy
        ties = (values == lowest(values, axis=1)[:, None]).sum(axis=1)
        assert ties.min() >= 2 and ties[0] == 8                        # row 0: the four corners level


@pytest.mark.parametrize("engine", ["python", "compiled"])
def test_the_hull_sums_add_the_points_left_to_right(frames, engine):
    frame = frames[engine]
    col = {f: [frame[f"bp_{f}_{k}"].to_numpy() for k in range(1, N + 1)] for f in ("fx", "fy", "n", "rx", "ry", "rz")}
    add = functools.partial(functools.reduce, np.add)
    want = {"bp_fx_sum": add(col["fx"]), "bp_fy_sum": add(col["fy"]), "bp_n_sum": add(col["n"]),
            "bp_mx_sum": add([ry * n - rz * fy for ry, n, rz, fy in zip(col["ry"], col["n"], col["rz"], col["fy"])]),
            "bp_my_sum": add([rz * fx - rx * n for rz, fx, rx, n in zip(col["rz"], col["fx"], col["rx"], col["n"])]),
            "bp_mz_sum": add([rx * fy - ry * fx for rx, fy, ry, fx in zip(col["rx"], col["fy"], col["ry"], col["fx"])])}
    for name, values in want.items():
        assert np.array_equal(frame[name].to_numpy(), values), name
    assert frame["bp_n_sum"].iloc[0] > 0 and (frame["bp_n_sum"] > 0).sum() > 1      # the hull bears on the ground


def test_a_long_rear_table_is_charted_by_its_lowest_point():
    # a chart's event markers are a MIN and a MAX over its series: 50 points' ranges fit a formula
    each = chart_specs(model_for(POINT_SERIES, 12))[-1]
    assert each == ("Rear point heights", "Height (m)", [(f"rear_z_{k}", f"point {k}") for k in range(1, POINT_SERIES + 1)])
    assert chart_specs(model_for(POINT_SERIES + 1, 12))[-1] == ("Lowest rear point height", "Height (m)",
                                                              [("rear_min_z", "lowest rear point")])


@pytest.mark.parametrize("engine", ["numpy", "python"])
def test_a_batch_of_1000_points_gives_the_runs_summary(long_tables, frames, engine):
    # numpy: every variant in arrays (expr.to_numpy); python: the batch kernel (to_python)
    got = simulate_batch([{}], base=long_tables, engine=engine).summaries.iloc[0]
    want = sheetsim.summarize(frames["python"])
    assert want["first_body_contact_point"] == 100 and want["first_body_contact_time_s"] == 0.0
    numbers = {k: v for k, v in want.items() if v is None or isinstance(v, float)}    # not the stops' list
    assert len(numbers) > 20
    for key, value in numbers.items():
        assert (got[key] == value) or (value is None and got[key] != got[key]), key


def test_1000_points_make_formulas_within_excels_limits(long_tables):
    model = model_of(long_tables)
    assert len(model.columns) <= EXCEL_COLUMNS
    lay = L.Layout.plan(model, long_tables, n_rows(long_tables))
    first, later = _templates(model, L.FormulaNames(lay))
    worst = [_measure(f.format(r=1048576, p=1048575)) for f in first + later]    # at the sheet's last row
    assert max(w[0] for w in worst) <= EXCEL_FORMULA_CHARS
    assert max(w[1] for w in worst) <= EXCEL_NESTING and max(w[2] for w in worst) <= EXCEL_ARGS


def _measure(formula: str) -> tuple[int, int, int]:
    """(length, levels of nested functions, most arguments of one call) of a formula."""
    depth, deepest, most, stack = 0, 0, 0, []
    for tok in re.findall(r'"(?:[^"]|"")*"|[A-Za-z_][A-Za-z0-9_.]*\(|[(),]', formula):
        if tok.startswith('"'):
            continue
        if tok == ",":
            if stack:
                stack[-1][1] += 1
        elif tok == ")":
            function, n = stack.pop()
            if function:
                depth -= 1
                most = max(most, n)
        else:
            stack.append([tok != "(", 1])
            if tok != "(":
                depth += 1
                deepest = max(deepest, depth)
    return len(formula), deepest, most


def test_a_workbook_of_1000_points_recalculates_to_the_evaluator(long_tables, frames, tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("error")          # xlsxwriter warns of a chart of more than 255 series
        path = write_workbook(long_tables, tmp_path / "long.xlsx", sentinel=SENTINEL)
    with zipfile.ZipFile(path) as z:
        simulation = sheet_member(z, "Simulation", path)
        sheets = {name: z.read(name).decode() for name in z.namelist()
                  if name.startswith("xl/worksheets/") and name.endswith(".xml")}
    formulas = {name: [html.unescape(f) for f in re.findall(r"<f(?: [^>]*)?>([^<]*)</f>", xml)]
                for name, xml in sheets.items()}
    # every cell a formula: the first two rows' text, then shared by the rows below
    assert sheets[simulation].count("<f") == 101 * frames["python"].shape[1]
    assert len(formulas[simulation]) == 2 * frames["python"].shape[1]
    assert max(len(f) for fs in formulas.values() for f in fs) <= EXCEL_FORMULA_CHARS
    # the Simulation sheet's formulas are its columns' (measured above at the sheet's last row)
    measured = [_measure(f) for name, fs in formulas.items() if name != simulation for f in fs]
    assert len(measured) > 16_000                  # ChartData's filmstrip: 8 frames of 1001 points
    assert max(m[1] for m in measured) <= EXCEL_NESTING and max(m[2] for m in measured) <= EXCEL_ARGS
    sheets = recalculate(path)
    frame = frames["python"]
    diffs = compare_frames(sheets["Simulation"], frame) + compare_summary(sheets["Summary"], sheetsim.summarize(frame))
    bad = [d for d in diffs if not d.worst <= RTOL or d.problem]
    assert not bad, [(d.name, d.worst, d.problem) for d in bad[:5]]
    assert len(diffs) == frame.shape[1] + len(frame.attrs["model"].summary)
    cells = [v for row in sheets["Simulation"][2:] for v in row]
    assert SENTINEL not in cells and len(cells) == frame.size


# -- the limit -------------------------------------------------------------------------

@pytest.mark.parametrize("table", ["rear_points", "body_points"])
def test_1001_points_are_refused_in_one_line_before_anything_is_built(tmp_path, table):
    assert MAX_ROWS[table] == N
    xs = ", ".join(f"{-0.5 - i * 0.001:.4f}" for i in range(N + 1))
    same = ", ".join("0.5" for _ in range(N + 1))
    (tmp_path / "p.toml").write_text(f'vehicle = "convertible"\n[tables.{table}]\nx = [{xs}]\ny = [{same}]\n'
                                     f'z = [{same}]\n', encoding="utf-8")
    started = time.monotonic()
    code, out, err = console("run", "--params", "p.toml", cwd=tmp_path, timeout=120)
    assert time.monotonic() - started < 20
    assert code == 2 and out == ""
    assert one_line(err) == f"sheetsim: error: table {table} (p.toml:2): 1001 rows; at most 1000 are allowed"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.toml"]
