"""Damaged workbooks and parameter files (issue 36): each refused in one line naming the
file, the cell or the limit, before anything is built; none loops, recurses or overflows."""
from __future__ import annotations

import re
import time
import zipfile

import pytest

from faults import one_line, sheetsim
from sheetsim.cli import main
from sheetsim.workbook import write_workbook
from sheetsim.workbook.simscan import sheet_member


@pytest.fixture(scope="module")
def book(tmp_path_factory, convertible):
    return write_workbook(convertible.with_values(t_end=0.1), tmp_path_factory.mktemp("faults") / "book.xlsx")


def _rewrite(src, dst, member_of, fn):
    with zipfile.ZipFile(src) as z, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as out:
        member = member_of(z)
        for info in z.infolist():
            data = z.read(info.filename)
            out.writestr(info, fn(data) if info.filename == member else data)
    return dst


def _sheet(name):
    return lambda z: sheet_member(z, name, "book")


def _mass_cell(book) -> str:
    xml = zipfile.ZipFile(book).read("xl/workbook.xml")
    col, row = re.search(rb'<definedName name="mass">[^!]*!\$([A-Z]+)\$(\d+)<', xml).groups()
    return (col + row).decode()


def _run(capsys, *args) -> tuple[int, str]:
    code = main([str(a) for a in args])
    return code, one_line(capsys.readouterr().err)


@pytest.mark.parametrize("value", ["NaN", "inf", "-inf", "abc", "1e999"])
def test_a_parameter_cell_that_is_no_number_is_named(tmp_path, book, capsys, value):
    cell = _mass_cell(book)
    bad = _rewrite(book, tmp_path / "bad.xlsx", _sheet("Parameters"), lambda d: re.sub(
        rb'(<c r="' + cell.encode() + rb'"[^>]*>)(?:<f>[^<]*</f>)?<v>[^<]*</v>', rb"\g<1><v>" + value.encode() + b"</v>",
        d, count=1))
    for command in (["run", "--params", bad], ["regen", bad, "-o", tmp_path / "new.xlsx"]):
        code, line = _run(capsys, *command)
        assert code == 2 and "mass" in line and f"Parameters!{cell}" in line, line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.xlsx"]


def test_a_parameter_cell_holding_text_or_an_error_is_named(tmp_path, book, capsys):
    cell = _mass_cell(book)
    for kind, xml in (("text", f'<c r="{cell}" t="inlineStr"><is><t>heavy</t></is></c>'),
                      ("error", f'<c r="{cell}" t="e"><v>#DIV/0!</v></c>')):
        bad = _rewrite(book, tmp_path / f"{kind}.xlsx", _sheet("Parameters"), lambda d: re.sub(
            rb'<c r="' + cell.encode() + rb'"[^>]*>.*?</c>', xml.encode(), d, count=1))
        code, line = _run(capsys, "run", "--params", bad)
        assert code == 2 and "mass" in line and f"Parameters!{cell}" in line, line


@pytest.mark.parametrize("sheet", ["Simulation", "Parameters", "Summary"])
def test_a_sheet_cut_short_is_named_within_seconds(tmp_path, book, sheet):
    bad = _rewrite(book, tmp_path / "cut.xlsx", _sheet(sheet), lambda d: d[:len(d) // 2])
    started = time.monotonic()
    code, _, err = sheetsim("regen", bad, "-o", tmp_path / "new.xlsx", cwd=tmp_path, timeout=60)
    assert time.monotonic() - started < 10
    assert code == 2 and f"the {sheet} sheet is cut short at byte" in one_line(err)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cut.xlsx"]


def test_a_defined_name_given_twice_is_refused_naming_both(tmp_path, book, capsys):
    def twice(xml):
        m = re.search(rb'<definedName name="mass">[^<]*</definedName>', xml)
        return xml.replace(m.group(0), m.group(0) + b'<definedName name="MASS">Parameters!$B$2</definedName>', 1)

    bad = _rewrite(book, tmp_path / "twice.xlsx", lambda z: "xl/workbook.xml", twice)
    code, line = _run(capsys, "run", "--params", bad)
    assert code == 2 and "the defined name" in line and "given twice" in line
    assert f"Parameters!$B${_mass_cell(book)[1:]}" in line and "Parameters!$B$2" in line


def _toml(tmp_path, text, name="p.toml"):
    path = tmp_path / name
    path.write_text('vehicle = "convertible"\nramp = "adac"\n' + text, encoding="utf-8")
    return path


def _points(n):
    xs = ", ".join(f"{-0.5 - i * 0.001:.4f}" for i in range(n))
    same = ", ".join("0.5" for _ in range(n))
    return f"[tables.rear_points]\nx = [{xs}]\ny = [{same}]\nz = [{same}]\n"


@pytest.mark.parametrize("text, said", [
    (_points(1001), "table rear_points (p.toml:3): 1001 rows; at most 1000"),
    (_points(2000).replace("rear_points", "body_points"), "table body_points (p.toml:3): 2000 rows; at most 1000"),
    (_points(5000), "table rear_points (p.toml:3): 5000 rows; at most 1000"),
    ("x = " + "[" * 3000 + "]" * 3000 + "\n", "p.toml:3: arrays or tables nested more than 50 levels deep"),
    ("[tables.ramp_profile]\ndistance = [0, 1" + "0" * 400 + "]\nheight = [0, 1]\n", "row 2 distance = 1000"),
    ("mass = 1400\n[params]\nmass = 1500\n", "mass is given twice (p.toml:3 at the top level and p.toml:5 under"),
    ('speed_kmh = "٧٨.٩"\n', "speed_kmh = '٧٨.٩' (p.toml:3): expected a number"),
    ("speed_kmh = 1e308\n", "speed_kmh = 1e+308 (p.toml:3): expected a number from 0 to 1000"),
])
def test_a_parameter_file_beyond_the_limits_is_one_line(tmp_path, capsys, monkeypatch, text, said):
    monkeypatch.chdir(tmp_path)
    _toml(tmp_path, text)
    started = time.monotonic()
    code, line = _run(capsys, "run", "--params", "p.toml")
    assert code == 2 and said in line, line
    assert time.monotonic() - started < 10


@pytest.mark.parametrize("command", ["run", "workbook"])
@pytest.mark.parametrize("value, said", [("5e-324", "t_end/dt = inf rows"), ("1e-300", "t_end/dt = "),
                                         ("2", "expected a number from 0 to 1")])
def test_a_timestep_that_overflows_is_refused(tmp_path, capsys, command, value, said):
    extra = ["-o", tmp_path / "w.xlsx"] if command == "workbook" else []
    code, line = _run(capsys, command, "--set", f"dt={value}", *extra)
    assert code == 2 and said in line, line
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("args", [["--vehicle", "/some/dir/suvcopy"], ["--vehicle", "../../x"], ["--ramp", "a/b"]])
def test_a_template_name_that_is_a_path_is_refused(capsys, args):
    code, line = _run(capsys, "run", *args)
    assert code == 2 and "is not a template name" in line and "--params FILE" in line


def test_a_file_naming_a_path_as_its_vehicle_is_refused(tmp_path, capsys):
    other = tmp_path / "elsewhere.toml"
    other.write_text("mass = 1\n")
    path = tmp_path / "p.toml"
    path.write_text(f'vehicle = "{other.with_suffix("")}"\n')
    code, line = _run(capsys, "run", "--params", path)
    assert code == 2 and "is not a template name" in line and f"vehicle ({path}:1)" in line


def test_an_empty_cache_home_is_unset(tmp_path, monkeypatch):
    from sheetsim.expr.to_python import cache_dir

    monkeypatch.delenv("SHEETSIM_CACHE", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", "")
    monkeypatch.setenv("HOME", str(tmp_path))
    monkeypatch.chdir(tmp_path)
    assert cache_dir() == tmp_path / ".cache" / "sheetsim"


def test_a_parameter_cell_holding_a_date_is_named(tmp_path, book, capsys):
    import datetime

    from openpyxl import load_workbook

    wb = load_workbook(book)
    cell = _mass_cell(book)
    wb["Parameters"][cell] = datetime.datetime(2024, 5, 1)
    wb.save(tmp_path / "date.xlsx")
    code, line = _run(capsys, "run", "--params", tmp_path / "date.xlsx")
    assert code == 2 and "mass" in line and f"Parameters!{cell}" in line and "expected a number" in line, line


@pytest.mark.parametrize("sheet, cells, said", [
    ("Simulation", b'<row r="1048576"><c r="XFD1048576"><v>1</v></c></row>', "has cells at row 1048576, far outside"),
    ("Summary", b'<row r="30"><c r="XFD30"><v>1</v></c></row>', "has cells at column XFD, far outside"),
    ("Summary", b'<row r="5000"><c r="C5000"><f>WEBSERVICE("http://10.255.255.1/")</f><v>0</v></c></row>',
     "Summary!C5000 calls WEBSERVICE"),
])
def test_verify_refuses_what_would_keep_libreoffice_for_minutes(tmp_path, book, sheet, cells, said):
    bad = _rewrite(book, tmp_path / "far.xlsx", _sheet(sheet), lambda d: d.replace(b"</sheetData>",
                                                                                 cells + b"</sheetData>"))
    started = time.monotonic()
    code, _, err = sheetsim("verify", bad, cwd=tmp_path, timeout=120)
    assert code == 2 and said in one_line(err)
    assert time.monotonic() - started < 30              # refused before LibreOffice starts (11 s for a normal one)


@pytest.mark.parametrize("error, said", [(OverflowError("int too large to convert to float"), "a number too large"),
                                         (RecursionError("maximum recursion depth exceeded"), "nesting too deep")])
def test_an_overflow_or_recursion_the_checks_missed_is_still_one_line(capsys, monkeypatch, error, said):
    from sheetsim.cli import run

    def broken(args):
        raise error

    monkeypatch.setattr(run, "cmd_run", broken)
    code, line = _run(capsys, "run")
    assert code == 2 and said in line and "Traceback" not in line


def test_an_os_error_outside_a_write_is_one_line(tmp_path, capsys, monkeypatch):
    from sheetsim.cli import run

    def broken(args):
        raise PermissionError(13, "Permission denied", str(tmp_path / "locked.toml"))

    monkeypatch.setattr(run, "cmd_run", broken)
    code, line = _run(capsys, "run")
    assert code == 2 and line == f"sheetsim: cannot open {tmp_path / 'locked.toml'}: permission denied"
