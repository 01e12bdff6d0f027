"""The workbook, recalculated by headless LibreOffice, equals the evaluator in every cell of
Simulation and Summary.  Every cached value is written as a sentinel first, so nothing we
wrote ourselves can pass for a recalculated value."""
from __future__ import annotations

import zipfile

import numpy as np
import pytest

import sheetsim
from sheetsim.cli import main
from sheetsim.params import load_params
from sheetsim.recalc import recalculate
from sheetsim.workbook.verify import RTOL, agrees, compare_frames, compare_summary
from sheetsim.workbook import write_workbook

SENTINEL = -7777.25


def _check(sheets, ps):
    frame = sheetsim.simulate(ps)
    diffs = compare_frames(sheets["Simulation"], frame)
    diffs += compare_summary(sheets["Summary"], sheetsim.summarize(frame))
    bad = [d for d in diffs if not d.worst <= RTOL or d.problem]     # a NaN is bad too
    assert not bad, "; ".join(f"{d.name}: {d.worst:.3g} {d.problem}" for d in bad[:5])
    assert len(diffs) == frame.shape[1] + len(frame.attrs["model"].summary)
    cells = [v for row in sheets["Simulation"][2:] for v in row]
    assert SENTINEL not in cells and len(cells) == frame.size
    return diffs


@pytest.mark.parametrize("vehicle", ["convertible", "midsize", "suv"])
def test_libreoffice_recalculation_equals_evaluator(vehicle, workbook_dir):
    ps = load_params(vehicle)
    path = write_workbook(ps, workbook_dir / f"{vehicle}_sentinel.xlsx", sentinel=SENTINEL)
    diffs = _check(recalculate(path), ps)
    # the events the summary reports did happen, so the comparison covers real numbers
    summary = {d.name: d for d in diffs}
    assert summary["ground_contact_time_s"].worst <= RTOL
    happened = sheetsim.summarize(sheetsim.simulate(ps))
    for key in ("ramp_exit_time_s", "ground_contact_time_s", "roll_at_contact_deg", "roll_at_exit_deg"):
        assert happened[key] is not None, key          # compare_summary alone passes when both sides are empty
    # where the paper's model stops: the workbook's flag is the evaluator's, row for row
    # (it falls to 0 after the contact row, so the comparison sees both values)
    frame = sheetsim.simulate(ps)
    assert (frame.model_valid == 0).any() and (frame.model_valid == 1).any()
    assert summary["model_valid"].worst == 0 and summary["model_valid_until_s"].worst == 0


def test_parameters_changed_through_defined_names(workbook_dir, convertible):
    """Edit inputs the way an analyst does (the defined-name cells), recalculate, and
    compare with the evaluator run on the same values."""
    path = write_workbook(convertible, workbook_dir / "edited.xlsx", sentinel=SENTINEL)
    edits = {"speed_kmh": 72.5, "I_pitch": 2400.0, "k_t_f": 1.5e6, "ramp_side": -1.0, "ramp_offset_y": 0.04,
             "c_t_f": 9000.0, "h_cg": 0.25}
    sheets = recalculate(path, overrides=edits)
    diffs = _check(sheets, convertible.with_values(**edits))
    # the edit really changed the run: a mirrored ramp rolls the other way
    roll_col = sheets["Simulation"][0].index("roll_deg")
    assert sheets["Simulation"][-1][roll_col] < -90
    assert agrees(diffs)


def test_cached_values_are_the_evaluators(workbook_dir, convertible):
    """Viewers that do not recalculate show the evaluator's numbers (never zeros)."""
    from openpyxl import load_workbook

    path = write_workbook(convertible, workbook_dir / "cached.xlsx")
    frame = sheetsim.simulate(convertible)
    wb = load_workbook(path, read_only=True, data_only=True)
    rows = list(wb["Simulation"].iter_rows(min_row=3, max_row=1503, values_only=True))
    got = np.array(rows, dtype=float)
    assert got.shape == frame.shape
    assert np.array_equal(got, frame.to_numpy())
    summary = {r[0]: r[1] for r in wb["Summary"].iter_rows(min_row=4, values_only=True)}
    assert summary["ramp_exit_time_s"] == sheetsim.summarize(frame)["ramp_exit_time_s"]


def test_verify_command_agrees_and_catches_a_wrong_formula(workbook_dir, convertible, capsys):
    good = write_workbook(convertible, workbook_dir / "verify_good.xlsx")
    assert main(["verify", str(good)]) == 0
    assert "AGREE" in capsys.readouterr().out
    # corrupt one column's formula (z advanced with twice the velocity) and verify must fail
    bad = workbook_dir / "verify_bad.xlsx"
    with zipfile.ZipFile(good) as src, zipfile.ZipFile(bad, "w", zipfile.ZIP_DEFLATED) as dst:
        for info in src.infolist():
            data = src.read(info.filename)
            if info.filename == "xl/worksheets/sheet2.xml":
                text = data.decode()
                letters = _letters(convertible)
                old = f'>{letters["z"]}3+{letters["vz"]}3*dt</f>'
                assert old in text
                data = text.replace(old, f'>{letters["z"]}3+2*{letters["vz"]}3*dt</f>').encode()
            dst.writestr(info, data)
    assert main(["verify", str(bad)]) == 1
    out = capsys.readouterr().out
    assert "DIFFER" in out and "z " in out


def _letters(ps):
    from xlsxwriter.utility import xl_col_to_name

    names = sheetsim.simulate(ps.with_values(t_end=0.002)).columns
    return {n: xl_col_to_name(i) for i, n in enumerate(names)}


@pytest.mark.parametrize("column", ["roll_deg", "contact_roll_deg", "z"])
def test_a_planted_nan_in_the_evaluator_makes_the_agreement_check_fail(column, tmp_path, monkeypatch):
    """The helper every agreement test here uses (_check), given sheets that equal the run
    (the workbook's own values, read back), fails once one evaluator cell is NaN."""
    from openpyxl import load_workbook

    ps = load_params("convertible").with_values(t_end=0.3)
    path = write_workbook(ps, tmp_path / "cached.xlsx")
    wb = load_workbook(path, read_only=True, data_only=True)          # the values we cached, as read back
    sheets = {name: [list(r) for r in wb[name].iter_rows(values_only=True)] for name in ("Simulation", "Summary")}
    wb.close()
    for row in sheets["Simulation"][2:]:                 # the cells as floats, as LibreOffice returns them
        row[:] = [float(v) if isinstance(v, (int, float)) else v for v in row]
    _check(sheets, ps)                                   # equal: passes
    real = sheetsim.simulate

    def planted(params, **kw):
        frame = real(params, **kw)
        frame.loc[len(frame) // 2, column] = np.nan
        return frame

    monkeypatch.setattr(sheetsim, "simulate", planted)
    with pytest.raises(AssertionError, match=column):
        _check(sheets, ps)
