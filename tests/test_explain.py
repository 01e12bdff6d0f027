"""sheetsim explain: every name's formulas, reads and readers come from the model itself,
the Excel text is the workbook's, the Python text computes the run's values, and the chain
from a summary value reaches the inputs behind it."""
from __future__ import annotations

import json
import subprocess

import numpy as np
import openpyxl
import pytest
from helpers import console_script

import sheetsim
from sheetsim.cli import main
from sheetsim.engine import derived_values
from sheetsim.expr import Col, Match, Param, TableAt, TableRows, walk
from sheetsim.explain import chain, explain, inputs_of, path, python_eval
from sheetsim.workbook.writer import summary_formula

SHORT = {"t_end": 0.12}          # 121 rows: row 100 of the workbook is t = 0.097 s


@pytest.fixture(scope="module")
def short():
    return sheetsim.load_params("convertible", sets=SHORT)


@pytest.fixture(scope="module")
def run(short):
    return sheetsim.simulate(short)


@pytest.fixture(scope="module")
def model(run):
    return run.attrs["model"]


@pytest.fixture(scope="module")
def sample(model):
    """Every 9th column plus ones with lagged reads, tables, lookups and long sums."""
    names = model.column_names()[::9] + ["x", "roll_rate", "seg_fl", "surface_fr", "tyre_fz_rl", "moment_x",
                                         "rear_lowest", "model_valid", "peak_roll_rate_ramp", "roll_acc"]
    return list(dict.fromkeys(names))


def refs_of(expr, derived):
    """The references of an expression, straight from the tree."""
    out = set()
    for n in walk(expr):
        if isinstance(n, Col):
            out.add(("column", n.name, -n.lag))
        elif isinstance(n, Param):
            out.add(("derived" if n.name in derived else "parameter", n.name, None))
        elif isinstance(n, (TableAt, Match, TableRows)):
            out.add(("table", n.table, None))
    return out


def listed(reads_detail):
    return {(r["kind"], r["name"], r.get("offset")) for r in reads_detail}


def test_reads_are_exactly_the_references_of_the_expression(short, model, sample):
    derived = {d.name for d in model.derived}
    for name in sample:
        c = model.column(name)
        e = explain(name, short)
        assert listed(e["reads_detail"]) == refs_of(c.expr, derived), name
        assert e["reads"] == list(dict.fromkeys(r["name"] for r in e["reads_detail"]))
        if c.init is not None:                 # the first row's formula is a state's start
            first = explain(name, short, row=3)
            assert listed(first["reads_detail"]) == refs_of(c.init, derived), name
            assert e["first_row"]["reads"] == first["reads"]


def test_read_by_is_every_formula_that_references_it(short, model):
    for name in ("roll", "s_fl", "ground_contact", "t"):
        want = [c.name for c in model.columns
                if any(isinstance(n, Col) and n.name == name
                       for e in (c.expr, c.init) if e is not None for n in walk(e))]
        want += [s.key for s in model.summary
                 if name in (s.flag, s.value)]             # a first_time item's value is t or an event's time
        assert sorted(explain(name, short)["read_by"]) == sorted(want), name
    users = [c.name for c in model.columns if any(isinstance(n, Param) and n.name == "I_roll_body"
                                                  for n in walk(c.expr))]
    # the paper's roll equation, and Euler's equations with yaw_on (model/yaw.py)
    assert explain("I_roll_body", short)["read_by"] == users == ["alpha_b_x", "alpha_b_y", "alpha_b_z", "roll_acc"]
    assert explain("I_roll", short)["read_by"] == ["I_roll_body"]


def test_excel_text_is_the_workbooks_formula(short, model, tmp_path):
    path_ = tmp_path / "book.xlsx"
    sheetsim.write_workbook(short, path_)
    book = openpyxl.load_workbook(path_)
    ws = book["Simulation"]
    names = model.column_names()
    for name in ("x", "roll_deg", "tyre_fz_fl", "seg_rr", "model_valid_until", "rear_lowest", "sa_fr"):
        col = names.index(name) + 1
        for row in (3, 4, 100):
            assert explain(name, short, row=row)["excel"] == ws.cell(row, col).value, (name, row)
    summary_ws = book["Summary"]
    e = explain("roll_at_contact_deg", short)
    cell = e["cell"].split("!")[1].replace("$", "")
    assert summary_ws[cell].value == e["excel"]
    params_ws = book["Parameters"]
    d = explain("I_roll_body", short)
    assert params_ws[d["cell"].split("!")[1].replace("$", "")].value == d["excel"]


def test_python_text_computes_the_run(short, run, model, sample):
    values = derived_values(short, model)
    tables = {f"{t}_{f}": np.asarray(short.tables[t][f], dtype=float) for t, fs in model.tables.items() for f in fs}
    for name in sample:
        text = explain(name, short)["python"]
        for i in (1, 57, len(run) - 1):
            assert python_eval(text, run, values, tables, i) == run[name].iloc[i], (name, i)


def test_at_gives_the_run_value_and_its_inputs(short, run):
    for name, t in (("roll_rate", 0.05), ("x", 0.1), ("tyre_fz_fl", 0.02), ("roll_deg", 0.0)):
        e = explain(name, short, at=t)
        i = int(round(t / short["dt"]))
        assert e["at"]["t"] == run["t"].iloc[i]
        assert e["at"]["value"] == run[name].iloc[i]
        assert e["at"]["python_value"] == e["at"]["value"]
        assert e["row"] == 3 + i
        for r in e["at"]["reads"]:
            if r["kind"] == "column":
                assert r["value"] == run[r["name"]].iloc[i + r["offset"]]
            elif r["kind"] in ("parameter", "derived"):
                assert r["value"] == derived_values(short)[r["name"]]
    first = explain("x", short, at=0.0)             # the first row: the state's start
    assert first["reads"] == ["x_start"] and first["excel"] == "=x_start"


def test_parameters_give_value_source_and_users():
    suv = sheetsim.load_params("suv", sets={"speed_kmh": 72})
    e = explain("I_roll", suv)
    assert e["kind"] == "parameter" and e["value"] == suv["I_roll"] == 630
    assert e["estimate"] is True and e["source"] == suv.notes["I_roll"]
    assert e["origin"].startswith("suv.toml:")
    set_ = explain("speed_kmh", suv)
    assert set_["value"] == 72 and set_["origin"] == "--set" and set_["estimate"] is False
    assert set_["read_by"] == ["speed_ms"]
    d = explain("speed_ms", suv)
    assert d["kind"] == "derived" and d["value"] == 20.0 and d["reads"] == ["speed_kmh"]
    assert d["excel"] == "=speed_kmh/3.6"


def test_summary_items_are_explained_with_their_row(convertible):
    e = explain("roll_at_contact_deg", convertible)
    model = sheetsim.simulate(convertible).attrs["model"]
    item = next(s for s in model.summary if s.key == "roll_at_contact_deg")
    from sheetsim.model import model_of
    from sheetsim.explain.describe import _layout

    assert e["kind"] == "summary" and e["reads"] == ["ground_contact", "contact_roll_deg"]
    assert e["excel"] == summary_formula(item, _layout(model_of(convertible), convertible), model)
    summary = sheetsim.summarize(sheetsim.simulate(convertible))
    assert e["at"]["value"] == summary["roll_at_contact_deg"]
    assert e["at"]["t"] == summary["ground_contact_time_s"]
    assert explain("ground_contact_time_s", convertible)["reads"] == ["ground_contact", "contact_t"]
    assert explain("rear_exit_time_s", convertible)["reads"] == ["rear_exited", "t"]
    # a last item reads its column at the last row where the model applies
    last = explain("max_wheel_speed_m_s", convertible)
    assert last["reads"] == ["max_wheel_speed", "model_valid"]
    frame = sheetsim.simulate(convertible)
    final = int(frame.index[frame["model_valid"] == 1][-1])
    assert last["at"]["index"] == final and last["at"]["value"] == frame["max_wheel_speed"].iloc[final]


def test_the_chain_from_roll_at_contact_reaches_the_roll_inertia():
    route = path("roll_at_contact_deg", "I_roll")
    assert route[0] == "roll_at_contact_deg" and route[-1] == "I_roll"
    for a, b in zip(route, route[1:]):              # each step is a real read
        e = explain(a)
        assert b in e["reads"] or b in e.get("first_row", {}).get("reads", []), (a, b)
    walked = chain("roll_at_contact_deg")
    names = [w["name"] for w in walked]
    assert walked[0] == {"name": "roll_at_contact_deg", "kind": "summary", "depth": 0, "parent": None}
    assert "I_roll" in names and "I_pitch" in names and len(names) == len(set(names))
    assert {"I_roll", "mass", "ramp_profile", "speed_kmh"} <= set(inputs_of("roll_at_contact_deg"))
    assert path("speed_ms", "I_roll") is None
    assert [w["name"] for w in chain("roll_deg", depth=1)] == ["roll_deg", "roll", "deg_per_rad"]


def test_cli_explain_json(capsys):
    assert main(["explain", "roll_deg", "--json", "--set", "t_end=0.2"]) == 0
    e = json.loads(capsys.readouterr().out)
    for key in ("name", "kind", "unit", "description", "step", "excel", "python", "reads", "read_by"):
        assert key in e
    assert e["kind"] == "column" and e["unit"] == "deg" and e["step"].startswith("6 ")
    assert e["reads"] == ["roll", "deg_per_rad"]
    assert main(["explain", "roll_deg", "--json", "--at", "0.1", "--set", "t_end=0.2"]) == 0
    at = json.loads(capsys.readouterr().out)["at"]
    run = sheetsim.simulate(sheetsim.load_params(sets={"t_end": 0.2}))
    assert at["value"] == run["roll_deg"].iloc[100]


def test_cli_explain_text_and_chain(capsys):
    assert main(["explain", "roll_at_contact_deg", "--to", "I_roll"]) == 0
    assert capsys.readouterr().out.strip() == ("roll_at_contact_deg -> contact_roll_deg -> roll_deg -> roll -> roll_rate -> roll_acc "
                                               "-> I_roll_body -> I_roll")
    assert main(["explain", "roll_rate", "--at", "0.05", "--set", "t_end=0.1"]) == 0
    out = capsys.readouterr().out
    # roll_rate[-1] + roll_acc * dt, in the Simulation sheet's own column letters
    from openpyxl.utils import get_column_letter

    names = sheetsim.simulate(sheetsim.load_params(sets={"t_end": 0.1})).columns.tolist()
    col = {n: get_column_letter(names.index(n) + 1) for n in ("roll_rate", "roll_acc")}
    assert f"Excel, row 53 (t = 0.05 s):  ={col['roll_rate']}52+{col['roll_acc']}53*dt" in out
    assert "equals the run" in out and "roll_acc" in out
    assert main(["explain", "k_t_r", "--vehicle", "midsize"]) == 0
    out = capsys.readouterr().out
    assert "source: Estimate:" in out and "midsize.toml" in out


@pytest.mark.parametrize("args, message", [
    (["rol_deg"], "unknown name 'rol_deg'; did you mean roll_deg?"),
    (["roll_deg", "--at", "9"], "--at 9: expected a time from 0 to t_end = 1.5 s"),
    (["roll_deg", "--row", "2"], "--row 2: expected a Simulation row from 3 (t = 0) to 1503 (t_end = 1.5 s)"),
    (["roll_at_contact_deg", "--to", "I_rol"], "unknown name 'I_rol'; did you mean I_roll?"),
    (["roll_at_contact_deg", "--at", "0.5"], "--at: roll_at_contact_deg is a summary value"),
    (["I_roll", "--set", "I_rol=3"], "unknown parameter 'I_rol'; did you mean I_roll?"),
])
def test_bad_names_are_one_line_errors(args, message, capsys):
    assert main(["explain", *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("sheetsim: error: ") and message in err


def test_unknown_name_from_the_console_script():
    proc = subprocess.run([console_script(), "explain", "rol_deg"], capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr == "sheetsim: error: unknown name 'rol_deg'; did you mean roll_deg?\n"
    assert proc.stdout == ""
