"""Tests for the headless-LibreOffice recalculation harness (sheetsim.recalc).

These need LibreOffice (scripts/install-libreoffice.sh) and deliberately do not
skip without it.  Each LibreOffice call costs ~1.5 s, so every call checks
several things and the error cases run in parallel (which also checks that
concurrent calls do not collide on pipe names, profiles or lock files).
"""

import hashlib
import math
from concurrent.futures import ThreadPoolExecutor

import openpyxl
import pytest
import xlsxwriter

from sheetsim.recalc import RecalcError, is_error, libreoffice_available, recalculate, save_as

SENTINEL = -7777.25  # wrong cached value written into every formula cell

# Simulation!row 2: (column, formula, expected value after recalculation with k_s = 1.5)
SIMULATION = [
    ("A", "=k_s*2", 3.0),
    ("B", "=ATAN2(1,2)", math.atan2(2, 1)),           # ATAN2(x, y) = atan2(y, x)
    ("C", "=0.1+0.2-0.3", 0.0),                        # LibreOffice's approxSub: exactly 0
    ("D", '=IF(k_s>2,"big","small")', "small"),        # string result
    ("E", "=SQRT(-1)", "#ERR:502"),
    ("F", "=1/0", "#ERR:532"),                         # #DIV/0!
    ("G", "=NA()", "#ERR:32767"),                      # #N/A
    ("H", "=g_acc*K_S", 0.981 * 1.5),                  # constant name; names are case-insensitive
    ("I", "=SQRT(2)^2", 2.0000000000000004),
    ("J", '=""', ""),                                  # empty-string result is not an empty cell
    # K2 left empty
    ("L", "=A2+Parameters!B3", 3.0 + 15.0),
]


def _workbook(path):
    wb = xlsxwriter.Workbook(str(path))
    params = wb.add_worksheet("Parameters")
    sim = wb.add_worksheet("Simulation")
    summary = wb.add_worksheet("Summary")
    params.write_row("A1", ["name", "value"])
    params.write_row("A2", ["k_s", 1.5])
    params.write("A3", "k_derived")
    params.write_formula("B3", "=k_s*10", None, SENTINEL)
    # define_name warns and returns -1 (no exception) on a bad name.
    assert wb.define_name("k_s", "=Parameters!$B$2") != -1
    assert wb.define_name("k_derived", "=Parameters!$B$3") != -1
    assert wb.define_name("g_acc", "=0.981") != -1
    for col, formula, _ in SIMULATION:
        sim.write(col + "1", col.lower())
        sim.write_formula(col + "2", formula, None, SENTINEL)
    sim.write("B4", "note")  # makes row 3 and the rest of row 4 empty gaps
    summary.write("A1", "max")
    summary.write_formula("B1", "=MAX(Simulation!A2,Simulation!L2)", None, SENTINEL)
    wb.close()


def _digest(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.fixture(scope="module")
def book(tmp_path_factory):
    path = tmp_path_factory.mktemp("recalc") / "book.xlsx"
    _workbook(path)
    return path


@pytest.fixture(scope="module")
def baseline(book):
    """One default recalculation of all three sheets, shared by several tests."""
    before = _digest(book)
    timings = {}
    values = recalculate(book, sheets=("Parameters", "Simulation", "Summary"), timings=timings)
    return {"values": values, "timings": timings, "digest_before": before}


def test_libreoffice_is_installed():
    assert libreoffice_available(), "LibreOffice missing: run scripts/install-libreoffice.sh"


def test_no_cached_value_survives(baseline):
    cells = [v for rows in baseline["values"].values() for row in rows for v in row]
    assert cells and SENTINEL not in cells


def test_values_are_libreoffice_results(baseline):
    sim = baseline["values"]["Simulation"]
    assert len(sim) == 4 and all(len(row) == 12 for row in sim)  # used area A1:L4
    assert sim[0][0] == "a"
    for col, formula, expected in SIMULATION:
        got = sim[1][ord(col) - ord("A")]
        assert type(got) is type(expected) and got == expected, (formula, got)  # bit for bit
    assert sim[1][10] is None                              # K2: empty
    assert sim[2] == [None] * 12                           # empty row
    assert sim[3] == [None, "note"] + [None] * 10
    assert all(is_error(sim[1][c]) for c in (4, 5, 6)) and not is_error(sim[1][3])
    assert baseline["values"]["Parameters"] == [["name", "value"], ["k_s", 1.5],
                                                ["k_derived", 15.0]]
    assert baseline["values"]["Summary"] == [["max", 18.0]]


def test_input_untouched_and_timings(book, baseline):
    assert _digest(book) == baseline["digest_before"]
    assert sorted(p.name for p in book.parent.iterdir()) == ["book.xlsx"]  # no lock file
    t = baseline["timings"]
    assert {"start", "load", "set", "recalc", "dump", "total"} <= t.keys()
    assert t["total"] >= t["start"] + t["load"] + t["recalc"] + t["dump"]


def test_override_through_defined_name(book):
    # Upper case on purpose: defined names are case-insensitive.
    values = recalculate(book, {"K_S": 3.25}, sheets=("Simulation", "Parameters"))
    sim = values["Simulation"][1]
    assert sim[0] == 6.5 and sim[3] == "big" and sim[7] == 0.981 * 3.25
    assert sim[11] == 6.5 + 32.5                           # through Parameters!B3 too
    assert values["Parameters"][1] == ["k_s", 3.25]


def test_errors_are_one_line_recalc_errors(book):
    cases = {
        "unknown name": (lambda: recalculate(book, {"no_such_name": 1.0}), "no_such_name"),
        "missing sheet": (lambda: recalculate(book, sheets=("Simulation", "Nope")), "'Nope'"),
        "formula cell": (lambda: recalculate(book, {"k_derived": 2.0}), "formula cell"),
        "constant name": (lambda: recalculate(book, {"g_acc": 2.0}), "not a cell reference"),
    }
    with ThreadPoolExecutor(len(cases)) as pool:
        futures = {what: pool.submit(_raised, call) for what, (call, _) in cases.items()}
    for what, (_, needle) in cases.items():
        message = futures[what].result()
        assert needle in message and "\n" not in message, (what, message)
    assert "missing.xlsx" in _raised(lambda: recalculate(book.parent / "missing.xlsx"))


def _raised(call):
    with pytest.raises(RecalcError) as info:
        call()
    return str(info.value)


def test_save_as_round_trips(book, tmp_path):
    out = save_as(book, tmp_path / "edited.xlsx", {"k_s": 4.0})
    assert out.is_file() and _digest(book) != _digest(out)
    formulas = openpyxl.load_workbook(out)
    assert formulas["Parameters"]["B2"].value == 4.0
    assert formulas["Simulation"]["A2"].value.lower() == "=k_s*2"  # still a live formula
    assert "k_s" in {n.lower() for n in formulas.defined_names}
    cached = openpyxl.load_workbook(out, data_only=True)
    assert cached["Simulation"]["A2"].value == 8.0         # LibreOffice's recalculated value
    # ...and the saved file recalculates in LibreOffice with the new parameter.
    again = recalculate(out, sheets=("Simulation",))["Simulation"][1]
    assert again[0] == 8.0 and again[3] == "big"
