"""The streaming read-back of the Simulation sheet finds exactly the edits openpyxl's own
reading finds (its translator expands every shared formula, the reader we replaced), in
our package, in the full-formula form other clients save, and in Gnumeric's; formulas are
compared by meaning."""
from __future__ import annotations

import json
import re
import subprocess
import zipfile

import pytest
from hypothesis import given, settings, strategies as st
from openpyxl import load_workbook
from openpyxl.formula.translate import Translator

from sheetsim.cli import main
from sheetsim.errors import SheetsimError
from sheetsim.engine import n_rows
from sheetsim.model import model_of
from sheetsim.workbook import layout as L
from sheetsim.workbook import write_workbook
from sheetsim.workbook.formula_text import canon, same_formula, translate
from sheetsim.workbook.reader import find_edits, read_workbook
from sheetsim.workbook.writer import _templates

SIM = "xl/worksheets/sheet2.xml"


@pytest.fixture(scope="module")
def tiny(convertible):
    return convertible.with_values(t_end=0.06)


@pytest.fixture(scope="module")
def book(tmp_path_factory, tiny):
    return write_workbook(tiny, tmp_path_factory.mktemp("rb") / "book.xlsx")


def _oracle(path, params):
    """The Simulation edits as openpyxl reads them: every cell, shared formulas translated."""
    model = model_of(params)
    lay = L.Layout.plan(model, params, n_rows(params))
    first, later = _templates(model, L.FormulaNames(lay))
    out = []
    ws = load_workbook(path)["Simulation"]           # not read-only: translates shared formulas
    for i, row in enumerate(ws.iter_rows(min_row=3, max_row=2 + lay.n_rows, max_col=len(later))):
        r = 3 + i
        for k, cell in enumerate(row):
            want = (first if i == 0 else later)[k].format(r=r, p=r - 1)
            v = cell.value
            if isinstance(v, str) and v.startswith("="):
                if _norm(v) != _norm(want):
                    out.append((cell.coordinate, "formula"))
            else:
                out.append((cell.coordinate, "value"))
    return out


def _norm(formula):          # the replaced reader's comparison: case, spaces and $ aside
    return re.sub(r"\s+", "", formula.lstrip("=")).upper().replace("$", "")


def _edit(src, dst, fn):
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for info in zin.infolist():
            data = zin.read(info.filename)
            if info.filename == SIM:
                data = fn(data.decode()).encode()
            zout.writestr(info, data)
    return dst


def _sub(pattern, repl):
    def fn(xml):
        new, n = re.subn(pattern, repl, xml, count=1)
        assert n == 1, pattern
        return new
    return fn


EDITS = {
    "child value": _sub(r'<c r="F20"><f t="shared" si="5"/><v>[^<]*</v></c>', '<c r="F20"><v>0.5</v></c>'),
    "child formula": _sub(r'<c r="G21"><f t="shared" si="6"/>', '<c r="G21"><f>G20+1</f>'),
    "master formula": _sub(r'(<c r="H4"><f t="shared" ref="H4:H\d+" si="7">)[^<]*', r"\g<1>H3*2"),
    "cell missing": _sub(r'<c r="J30"><f t="shared" si="9"/><v>[^<]*</v></c>', ""),
    "row missing": _sub(r'<row r="40"[^>]*>.*?</row>', ""),
    "first row": _sub(r'<c r="C3"><f>x_start</f>', '<c r="C3"><f>x_start+0.1</f>'),
    "same meaning": _sub(r'<c r="L22"><f t="shared" si="11"/>', '<c r="L22"><f> sin( $F$22 )</f>'),
}


def test_an_untouched_workbook_has_no_edits(book, tiny):
    assert find_edits(book, tiny) == []


def test_edits_are_those_openpyxl_finds(book, tiny, tmp_path):
    """Every kind of edit at once (one openpyxl reading, the slow part, serves them all)."""
    path = book
    for k, (case, fn) in enumerate(EDITS.items()):
        path = _edit(path, tmp_path / f"step{k}.xlsx", fn)
    found = [(e.cell, e.kind) for e in find_edits(path, tiny) if e.kind != "rows"]
    assert found == _oracle(path, tiny)
    n_cols = len(model_of(tiny).columns)
    want = ({("F20", "value"), ("G21", "formula"), ("J30", "value"), ("C3", "formula")}
            | {(f"H{r}", "formula") for r in range(4, 64) if r != 40}
            | {(f"{_letters(k + 1)}40", "value") for k in range(n_cols)})
    assert set(found) == want and len(found) == len(want)      # L22 means the same: no edit


def test_a_value_edit_reports_what_the_cell_holds(book, tiny, tmp_path):
    path = _edit(book, tmp_path / "v.xlsx", EDITS["child value"])
    (edit,) = find_edits(path, tiny)
    assert (edit.sheet, edit.cell, edit.column, edit.kind, edit.found) == \
        ("Simulation", "F20", model_of(tiny).column_names()[5], "value", 0.5)


def test_openpyxl_full_formulas_read_as_unedited_and_an_edit_is_found(book, tiny, tmp_path):
    wb = load_workbook(book)                   # openpyxl saves every formula in full
    wb["Simulation"]["K33"] = "=K32*2"
    wb.save(tmp_path / "full_edit.xlsx")
    xml = zipfile.ZipFile(tmp_path / "full_edit.xlsx").read(SIM).decode()
    assert 't="shared"' not in xml
    assert [(e.cell, e.kind, e.found) for e in find_edits(tmp_path / "full_edit.xlsx", tiny)] == \
        [("K33", "formula", "=K32*2")]


def test_a_gnumeric_conversion_reads_as_unedited(book, tiny, tmp_path, capsys):
    ssconvert = "/usr/bin/ssconvert"         # scripts/install-gnumeric.sh puts it there
    out = tmp_path / "gnumeric.xlsx"
    subprocess.run([ssconvert, str(book), str(out)], check=True, capture_output=True, timeout=300)
    xml = zipfile.ZipFile(out).read(SIM).decode()
    assert "t=\"shared\"" not in xml and "\n" in xml          # Gnumeric's own form, not ours
    contents = read_workbook(out)
    assert contents.params.values == tiny.values
    assert find_edits(out, contents.params) == []
    assert main(["run", str(out), "--json"]) == 0
    captured = capsys.readouterr()
    assert "default style" not in captured.err
    assert main(["run", "--json", "--set", "t_end=0.06"]) == 0
    from_file = json.loads(captured.out)
    from_file.pop("differs_from_template")          # what a file differs in is said for a file only
    assert json.loads(capsys.readouterr().out) == from_file


@pytest.mark.parametrize("a,b,same", [
    ("=speed_kmh/3.6", "=speed_kmh/3.59999999999999999991", True),
    ("=SIN($F$3)", "= sin( F3 )", True),
    ("=_xlfn.ASINH(A3)", "=ASINH(A3)", True),
    ("=IF(A3>0,\"a\",1E+3)", "=IF(A3>0,\"a\",1000)", True),
    ("=IF(A3>0,\"a\",1)", "=IF(A3>0,\"A\",1)", False),
    ("=speed_kmh/3.6", "=speed_kmh/3.61", False),
    ("=A3+B4", "=A3+B5", False),
    ("=LOG10(A3)", "=LOG1(A3)", False),
])
def test_formulas_compare_by_meaning(a, b, same):
    assert same_formula(a, b) is same
    assert (canon(a) == canon(b)) is same


_col = st.text("ABCDEFGHIJKLMNOPQRSTUVWXYZ", min_size=1, max_size=2)
_ref = st.tuples(st.booleans(), _col, st.booleans(), st.integers(1, 5000)).map(
    lambda t: f"{'$' * t[0]}{t[1]}{'$' * t[2]}{t[3]}")


@settings(derandomize=True, max_examples=200, deadline=None)
@given(st.lists(_ref, min_size=1, max_size=4), st.integers(0, 300), st.integers(0, 20))
def test_translate_moves_references_as_openpyxl_does(refs, d_row, d_col):
    formula = "=" + "+".join(f"SIN({r})*k_t_f" for r in refs)
    want = Translator(formula, origin="A1").translate_formula(
        f"{_letters(1 + d_col)}{1 + d_row}")
    assert translate(formula, d_row, d_col) == want


def _letters(n):
    s = ""
    while n:
        n, rem = divmod(n - 1, 26)
        s = chr(65 + rem) + s
    return s


def test_a_reference_shifted_by_one_row_is_an_edit(book, tiny, tmp_path):
    """C21 = C20 + MA20*dt in the model; reading one row too far back is another formula."""
    path = _edit(book, tmp_path / "shift.xlsx", _sub(r'<c r="C21"><f t="shared" si="2"/>', '<c r="C21"><f>C19+MA19*dt</f>'))
    assert [(e.cell, e.kind, e.found) for e in find_edits(path, tiny)] == [("C21", "formula", "=C19+MA19*dt")]


def test_a_changed_header_is_refused_naming_the_sheet(book, tiny, tmp_path):
    wb = load_workbook(book)
    wb["Simulation"]["D1"] = "not_a_column"
    wb.save(tmp_path / "header.xlsx")
    with pytest.raises(SheetsimError, match=r"the Simulation sheet's columns are not this model's"):
        find_edits(tmp_path / "header.xlsx", tiny)


def test_report_refuses_an_edited_workbook_unless_told(book, tiny, tmp_path, capsys):
    path = _edit(book, tmp_path / "rep.xlsx", EDITS["child value"])
    out = tmp_path / "r.html"
    assert main(["report", str(path), "-o", str(out), "--no-animation"]) == 2
    err = capsys.readouterr().err
    assert "Simulation!F20" in err and "--ignore-edits" in err and err.count("\n") == 1
    assert not out.exists()                                  # nothing written
    assert main(["report", str(path), "-o", str(out), "--no-animation", "--ignore-edits"]) == 0
    assert "rep.xlsx" in out.read_text()                     # the workbook is the report's input
