"""Malformed and hostile workbooks: each a one-line error, exit 2, nothing written."""
from __future__ import annotations

import zipfile

import pytest
from openpyxl import load_workbook

from sheetsim.cli import main
from sheetsim.params import PARAMS
from sheetsim.workbook import layout as L
from sheetsim.workbook import write_workbook
from sheetsim.workbook.reader import read_workbook


@pytest.fixture(scope="module")
def good(tmp_path_factory, convertible):
    return write_workbook(convertible.with_values(t_end=0.2), tmp_path_factory.mktemp("good") / "good.xlsx")


def rewrite(src, dst, member, change):
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for info in zin.infolist():
            data = zin.read(info.filename)
            if info.filename == member:
                data = change(data)
            zout.writestr(info, data)
    return dst


def edit_cell(src, dst, name, value):
    wb = load_workbook(src)
    sheet, ref = list(wb.defined_names[name].destinations)[0]
    wb[sheet][ref.replace("$", "")] = value
    wb.save(dst)
    return dst


LAUGHS = (b'<?xml version="1.0"?><!DOCTYPE lolz [<!ENTITY lol "lol">'
          + b"".join(b'<!ENTITY lol%d "%s">' % (i, b"&lol%d;" % (i - 1) * 10 if i > 1 else b"&lol;" * 10)
                     for i in range(1, 10)) + b"]>")


def _bomb(path):
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("[Content_Types].xml", "<Types/>")
        z.writestr("xl/workbook.xml", "<workbook/>")
        z.writestr("xl/worksheets/sheet1.xml", b"\0" * 60_000_000)
    return path


CASES = {
    "truncated": (lambda g, d: (d.write_bytes(g.read_bytes()[: len(g.read_bytes()) // 2]), d)[1],
                  "not an .xlsx workbook"),
    "not_xlsx": (lambda g, d: (d.write_text("name,value\nmass,1300\n"), d)[1], "not an .xlsx workbook"),
    "zip_bomb": (lambda g, d: _bomb(d), "zip bomb"),
    "entity_workbook": (lambda g, d: rewrite(g, d, "xl/workbook.xml",
                                             lambda x: LAUGHS + x.split(b"?>", 1)[1]), "XML entities"),
    "entity_strings": (lambda g, d: rewrite(g, d, "xl/sharedStrings.xml",
                                            lambda x: LAUGHS + x.split(b"?>", 1)[1].replace(b"<t>t</t>", b"<t>&lol9;</t>", 1)),
                       "cannot read the workbook"),
    "no_parameters_sheet": (lambda g, d: rewrite(g, d, "xl/workbook.xml",
                                                 lambda x: x.replace(b'name="Parameters"', b'name="Inputs"')),
                            "no Parameters sheet"),
    "deleted_name": (lambda g, d: rewrite(g, d, "xl/workbook.xml",
                                          lambda x: x.replace(b'<definedName name="mass">Parameters!$B$8</definedName>', b"")),
                     "the defined name mass is missing"),
    "text_in_number": (lambda g, d: edit_cell(g, d, "mass", "heavy"), "mass at Parameters!B8 = 'heavy'; expected a number"),
    "formula_in_param": (lambda g, d: edit_cell(g, d, "k_s_f", "=A1*2"),
                         f"k_s_f at Parameters!B{L.PARAM_FIRST_ROW + 1 + [p.name for p in PARAMS].index('k_s_f')} "
                         "holds the formula =A1*2"),
    "not_sheetsim": (lambda g, d: rewrite(g, d, "docProps/custom.xml", lambda x: x.replace(b"sheetsim_schema", b"other")),
                     "not a sheetsim workbook"),
}


@pytest.mark.parametrize("case", sorted(CASES))
@pytest.mark.parametrize("command", ["run", "regen"])
def test_hostile_input_is_refused_and_nothing_written(case, command, good, tmp_path, capsys):
    make, expect = CASES[case]
    bad = make(good, tmp_path / f"{case}.xlsx")
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    args = (["run", str(bad), "--csv", str(out_dir / "run.csv")] if command == "run"
            else ["regen", str(bad), "-o", str(out_dir / "new.xlsx")])
    assert main(args) == 2
    _, err = capsys.readouterr()
    assert expect in err, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert list(out_dir.iterdir()) == []


def test_deleted_name_fixture_really_named_mass(good):
    with zipfile.ZipFile(good) as z:
        assert b'<definedName name="mass">Parameters!$B$8</definedName>' in z.read("xl/workbook.xml")


def test_constant_arithmetic_in_a_parameter_cell_is_accepted(good, tmp_path):
    edited = edit_cell(good, tmp_path / "arith.xlsx", "mass", "=1300*1.1")
    assert read_workbook(edited).params["mass"] == 1300 * 1.1
