"""The analyst's loop: edit a workbook (openpyxl or LibreOffice), run it from Python or the
CLI, regenerate it, and have every edit accounted for."""
from __future__ import annotations

import json
import zipfile

import pandas as pd
import pytest
from openpyxl import load_workbook

import sheetsim
from sheetsim.cli import main
from sheetsim.recalc import recalculate, save_as
from sheetsim.workbook.verify import RTOL, agrees, compare_frames, compare_summary
from sheetsim.workbook import write_workbook
from sheetsim.workbook.reader import find_edits, read_workbook


@pytest.fixture(scope="module")
def short(convertible):
    return convertible.with_values(t_end=0.4)      # small workbooks: openpyxl saves are slow


def _json(args, capsys):
    """A run's JSON, less what a file differs in from its template (said for a file only)."""
    assert main(args) == 0
    out = json.loads(capsys.readouterr().out)
    out.pop("differs_from_template", None)
    return out


def test_openpyxl_edit_runs_like_set(tmp_path, short, capsys):
    path = write_workbook(short, tmp_path / "book.xlsx")
    wb = load_workbook(path)
    ws = wb["Parameters"]
    cells = {}
    for name, value in (("mass", 1420.0), ("k_t_f", 1.7e6), ("speed_kmh", 76.0)):
        sheet, ref = list(wb.defined_names[name].destinations)[0]
        ws[ref.replace("$", "")] = value
        cells[name] = value
    edited = tmp_path / "edited.xlsx"
    wb.save(edited)
    from_book = _json(["run", str(edited), "--json"], capsys)
    from_set = _json(["run", "--json", "--set", "t_end=0.4"] + [f"--set={k}={v}" for k, v in cells.items()], capsys)
    assert from_book == from_set
    assert sheetsim.read_workbook(edited).params["mass"] == 1420.0


def test_parameters_are_found_by_defined_name_wherever_they_sit(tmp_path, short):
    path = write_workbook(short, tmp_path / "book.xlsx")
    wb = load_workbook(path)
    wb["Parameters"]["H40"] = 1333.0                        # the analyst moved the mass cell
    wb.defined_names["mass"].attr_text = "Parameters!$H$40"
    moved = tmp_path / "moved.xlsx"
    wb.save(moved)
    assert read_workbook(moved).params["mass"] == 1333.0


def test_libreoffice_edit_runs_like_set_and_regen_agrees(tmp_path, short, capsys):
    path = write_workbook(short, tmp_path / "book.xlsx")
    edited = save_as(path, tmp_path / "lo_edited.xlsx", overrides={"I_pitch": 2300.0, "c_t_f": 9500.0})
    assert find_edits(edited, read_workbook(edited).params) == []     # LibreOffice kept every formula
    from_book = _json(["run", str(edited), "--json"], capsys)
    from_set = _json(["run", "--json", "--set", "t_end=0.4", "--set", "I_pitch=2300", "--set", "c_t_f=9500"], capsys)
    assert from_book == from_set
    fresh = tmp_path / "regen.xlsx"
    assert main(["regen", str(edited), "-o", str(fresh)]) == 0
    out = capsys.readouterr().out
    assert "I_pitch: 2150 -> 2300" in out and "c_t_f: 8000 -> 9500" in out and "t_end: 1.5 -> 0.4" in out
    # LibreOffice recalculates the regenerated workbook with the speed changed in it: the values
    # sheetsim cached are for the old speed, so agreeing with a run at the new one proves the
    # formulas, not our cache, made the numbers
    sheets = recalculate(fresh, overrides={"speed_kmh": 74.0})
    ps = read_workbook(fresh).params
    frame = sheetsim.simulate(ps.with_values(speed_kmh=74.0))
    cached = sheetsim.summarize(sheetsim.simulate(ps))
    assert cached["roll_at_exit_deg"] != sheetsim.summarize(frame)["roll_at_exit_deg"]
    diffs = compare_frames(sheets["Simulation"], frame) + compare_summary(sheets["Summary"], sheetsim.summarize(frame))
    assert agrees(diffs, RTOL)


def test_overwritten_simulation_cells_are_named_and_restored(tmp_path, short, capsys):
    path = write_workbook(short, tmp_path / "book.xlsx")
    wb = load_workbook(path)
    ws = wb["Simulation"]
    cols = [c.value for c in ws[1]]
    z_col = cols.index("z") + 1
    ws.cell(row=50, column=z_col).value = 0.75                         # a value pasted over a formula
    ws.cell(row=60, column=cols.index("spring_fl") + 1).value = "=5000"  # another formula
    edited = tmp_path / "tampered.xlsx"
    wb.save(edited)
    edits = find_edits(edited, read_workbook(edited).params)
    from openpyxl.utils import get_column_letter
    assert [(e.cell, e.kind) for e in edits] == [(f"{get_column_letter(z_col)}50", "value"),
                                                (f"{get_column_letter(cols.index('spring_fl') + 1)}60", "formula")]
    assert main(["run", str(edited)]) == 2
    err = capsys.readouterr().err
    assert f"Simulation!{get_column_letter(z_col)}50 (z) holds the value 0.75" in err and "--ignore-edits" in err
    assert main(["run", str(edited), "--ignore-edits", "--json"]) == 0
    capsys.readouterr()
    fresh = tmp_path / "restored.xlsx"
    assert main(["regen", str(edited), "-o", str(fresh)]) == 0
    out = capsys.readouterr().out
    assert "restored 2 cell(s)" in out and f"Simulation!{get_column_letter(z_col)}50 (z, was a value)" in out
    assert find_edits(fresh, read_workbook(fresh).params) == []


def test_notes_and_test_data_survive_regen(tmp_path, short, capsys):
    frame = sheetsim.simulate(short)
    test = pd.DataFrame({"t": frame.t.to_numpy()[::4], "roll_deg": frame.roll_deg.to_numpy()[::4] + 1.0})
    path = write_workbook(short, tmp_path / "book.xlsx", test_data=test)
    wb = load_workbook(path)
    sheet, ref = list(wb.defined_names["I_roll"].destinations)[0]
    note_cell = wb["Parameters"][ref.replace("$", "")].offset(column=3)
    note_cell.value = "measured on our rig, 2026-11-03"
    edited = tmp_path / "noted.xlsx"
    wb.save(edited)
    fresh = tmp_path / "regen.xlsx"
    assert main(["regen", str(edited), "-o", str(fresh)]) == 0
    assert "TestData carried over: roll_deg" in capsys.readouterr().out
    back = read_workbook(fresh)
    assert back.notes["I_roll"] == "measured on our rig, 2026-11-03"
    # xlsxwriter writes numbers with 16 significant digits: equal to the last bit or two
    assert list(back.test_data.columns) == list(test.columns)
    assert back.test_data.to_numpy() == pytest.approx(test.to_numpy(), rel=1e-15, abs=0)


def test_regen_refuses_to_overwrite_its_input(tmp_path, short, capsys):
    path = write_workbook(short, tmp_path / "book.xlsx")
    before = path.read_bytes()
    assert main(["regen", str(path), "-o", str(path), "--force"]) == 2
    assert "never overwrites" in capsys.readouterr().err
    assert path.read_bytes() == before


def test_schema_version_is_checked(tmp_path, short, capsys):
    path = write_workbook(short, tmp_path / "book.xlsx")
    old = tmp_path / "old.xlsx"
    with zipfile.ZipFile(path) as src, zipfile.ZipFile(old, "w") as dst:
        for info in src.infolist():
            data = src.read(info.filename)
            if info.filename == "docProps/custom.xml":
                data = data.replace(b"<vt:lpwstr>1</vt:lpwstr>", b"<vt:lpwstr>0</vt:lpwstr>", 1)
            dst.writestr(info, data)
    assert main(["run", str(old)]) == 2
    assert "older sheetsim (schema 0" in capsys.readouterr().err


def test_same_inputs_give_identical_bytes(tmp_path, short):
    a = write_workbook(short, tmp_path / "a.xlsx").read_bytes()
    b = write_workbook(short, tmp_path / "b.xlsx").read_bytes()
    assert a == b


def test_params_toml_round_trip(tmp_path, capsys):
    assert main(["params", "--vehicle", "midsize", "--toml"]) == 0
    toml_path = tmp_path / "mine.toml"
    toml_path.write_text(capsys.readouterr().out)
    assert _json(["run", "--json", "--params", str(toml_path)], capsys) == _json(["run", "--json", "--vehicle", "midsize"], capsys)
    assert main(["params", "--params", str(toml_path)]) == 0
    out = capsys.readouterr().out
    assert "Estimate:" in out and "77.1" in out
    book = tmp_path / "from_toml.xlsx"
    assert main(["workbook", "--params", str(toml_path), "-o", str(book)]) == 0
    capsys.readouterr()
    assert _json(["run", "--json", "--params", str(book)], capsys) == _json(["run", "--json", "--vehicle", "midsize"], capsys)


def test_text_from_files_is_never_a_formula(tmp_path, convertible, capsys):
    assert main(["params", "--toml"]) == 0
    text = capsys.readouterr().out.replace('source = "Paper: convertible test speed"',
                                           'source = "=HYPERLINK(\\"http://x\\",\\"click\\")"')
    toml_path = tmp_path / "evil.toml"
    toml_path.write_text(text)
    book = tmp_path / "evil.xlsx"
    assert main(["workbook", "--params", str(toml_path), "-o", str(book), "--set", "t_end=0.2"]) == 0
    wb = load_workbook(book)
    cells = [c for row in wb["Parameters"].iter_rows() for c in row if isinstance(c.value, str) and "HYPERLINK" in c.value]
    assert cells and all(c.data_type == "s" for c in cells)       # a string cell, not a formula


def test_edited_derived_and_summary_cells_and_resized_runs_are_reported(tmp_path, short, capsys):
    path = write_workbook(short, tmp_path / "book.xlsx")
    wb = load_workbook(path)
    sheet, ref = list(wb.defined_names["m_body"].destinations)[0]
    wb[sheet][ref.replace("$", "")] = 1234.0                    # a derived cell typed over
    summary = wb["Summary"]
    row = next(r for r in summary.iter_rows() if r[0].value == "roll_at_exit_deg")
    row[1].value = 42.0
    sheet, ref = list(wb.defined_names["t_end"].destinations)[0]
    wb[sheet][ref.replace("$", "")] = 0.5                       # the sheet still holds 0.4 s of rows
    edited = tmp_path / "edited.xlsx"
    wb.save(edited)
    edits = find_edits(edited, read_workbook(edited).params)
    kinds = {(e.sheet, e.column, e.kind) for e in edits}
    assert ("Parameters", "m_body", "value") in kinds
    assert ("Summary", "roll_at_exit_deg", "value") in kinds
    assert any(e.kind == "rows" and "401 timestep rows where dt and t_end now ask for 501" in e.found for e in edits)
    fresh = tmp_path / "fresh.xlsx"
    assert main(["regen", str(edited), "-o", str(fresh)]) == 0
    out = capsys.readouterr().out
    assert "Parameters!" in out and "m_body" in out and "resized the Simulation sheet" in out
    assert find_edits(fresh, read_workbook(fresh).params) == []


def test_workbook_cell_text_and_renamed_test_channel_are_refused(tmp_path, short, capsys):
    frame = sheetsim.simulate(short)
    test = pd.DataFrame({"t": frame.t.to_numpy()[::4], "roll_deg": frame.roll_deg.to_numpy()[::4]})
    path = write_workbook(short, tmp_path / "book.xlsx", test_data=test)
    wb = load_workbook(path)
    wb["TestData"]["B3"] = "roll_dgs"
    renamed = tmp_path / "renamed.xlsx"
    wb.save(renamed)
    assert main(["run", str(renamed)]) == 2
    err = capsys.readouterr().err
    assert "TestData" in err and "'roll_dgs' is not a Simulation column; did you mean roll_deg?" in err
    wb = load_workbook(path)
    sheet, ref = list(wb.defined_names["ramp_side"].destinations)[0]
    wb[sheet][ref.replace("$", "")] = "right"                    # text would break the sheet's formulas
    worded = tmp_path / "worded.xlsx"
    wb.save(worded)
    assert main(["run", str(worded)]) == 2
    assert "ramp_side at Parameters!" in capsys.readouterr().err
    assert main(["run", str(path), "--vehicle", "suv"]) == 2
    assert "not both" in capsys.readouterr().err
