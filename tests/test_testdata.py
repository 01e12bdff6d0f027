"""Test data: the CSV is checked line by line, and the model's error against it is the same
number from the evaluator and from the workbook recalculated by LibreOffice."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

import sheetsim
from sheetsim.cli import main
from sheetsim.recalc import recalculate
from sheetsim.compare import errors
from sheetsim.lab import load_test_data
from sheetsim.workbook import write_workbook


def write_csv(path, header, rows):
    path.write_text(",".join(header) + "\n" + "".join(",".join(map(str, r)) + "\n" for r in rows))
    return path


@pytest.mark.parametrize("header, rows, expect", [
    (["t", "roll_rat"], [[0, 1], [0.1, 2]], "1: column 2 'roll_rat' is not a Simulation column; did you mean roll_rate"),
    (["x", "roll_deg"], [[0, 1], [0.1, 2]], "1: the first column must be 't'"),       # (time, Time [ms] are read)
    (["t", "roll_deg"], [[0, 1], [0.2, 2], [0.1, 3]], "4: t = 0.1 goes back from the previous time 0.2"),
    (["t", "roll_deg"], [[0, 1], [0.1, 2], [0.1, 3]], "4: t = 0.1 repeats the previous time 0.1"),
    (["t", "roll_deg"], [[0, 1], [0.1, "n/a"]], "3: column roll_deg = 'n/a'; expected a finite number"),
    (["t", "roll_deg"], [[0, 1], [0.1]], "3: 1 values, expected 2"),
    (["t", "roll_deg", "roll_deg"], [[0, 1, 1], [0.1, 2, 2]], "1: column 'roll_deg' appears twice"),
    (["t", "roll_deg"], [[0, 1]], "2: needs at least two measurement rows"),
])
def test_bad_test_data_names_file_line_and_column(tmp_path, header, rows, expect, capsys):
    csv_path = write_csv(tmp_path / "meas.csv", header, rows)
    out = tmp_path / "out.xlsx"
    assert main(["workbook", "--test-data", str(csv_path), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"{csv_path}:{expect}" in err
    assert len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_known_offset_gives_exactly_that_rms_in_evaluator_and_libreoffice(tmp_path, convertible, capsys):
    ps = convertible.with_values(t_end=0.5)
    frame = sheetsim.simulate(ps)
    offset_roll, offset_travel = 2.5, -0.004
    rows = [[repr(float(t)), repr(float(r - offset_roll)), repr(float(s - offset_travel))]
            for t, r, s in zip(frame.t, frame.roll_rate_deg, frame.s_fl)]
    csv_path = write_csv(tmp_path / "meas.csv", ["t", "roll_rate_deg", "s_fl"], rows)
    test = load_test_data(csv_path, frame.columns)
    got = errors(frame, test)
    assert got["roll_rate_deg"]["rms"] == pytest.approx(offset_roll, rel=1e-12)
    assert got["roll_rate_deg"]["peak"] == pytest.approx(offset_roll, rel=1e-12)
    assert got["s_fl"]["rms"] == pytest.approx(abs(offset_travel), rel=1e-9)
    # the CLI reports the same numbers
    assert main(["run", "--json", "--set", "t_end=0.5", "--test-data", str(csv_path)]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["test_rms_roll_rate_deg"] == got["roll_rate_deg"]["rms"]
    # and the workbook's formulas, recalculated by LibreOffice (cached values are sentinels)
    book = write_workbook(ps, tmp_path / "with_test.xlsx", test_data=test, sentinel=-7777.25)
    sheet = {row[0]: row[1] for row in recalculate(book, sheets=("Summary",))["Summary"] if row and row[0]}
    for ch in ("roll_rate_deg", "s_fl"):
        for kind in ("rms", "peak"):
            assert sheet[f"test_{kind}_{ch}"] == pytest.approx(got[ch][kind], rel=1e-12)


def test_interpolated_test_data_agrees_with_libreoffice(tmp_path, convertible):
    """Measurements on their own time base (every 7 ms, starting at 3.5 ms): the workbook's
    interpolation and the evaluator's agree, and model rows outside the range are ignored."""
    ps = convertible.with_values(t_end=0.4)
    frame = sheetsim.simulate(ps)
    t = np.arange(0.0035, 0.33, 0.007)
    test_rows = [[repr(float(x)), repr(math.sin(40 * x) * 50 + 100)] for x in t]
    csv_path = write_csv(tmp_path / "meas.csv", ["t", "roll_rate_deg"], test_rows)
    test = load_test_data(csv_path, frame.columns)
    want = errors(frame, test)["roll_rate_deg"]
    book = write_workbook(ps, tmp_path / "interp.xlsx", test_data=test, sentinel=-7777.25)
    sheets = recalculate(book, sheets=("Summary", "TestData"))
    summary = {row[0]: row[1] for row in sheets["Summary"] if row and row[0]}
    assert summary["test_rms_roll_rate_deg"] == pytest.approx(want["rms"], rel=1e-9)
    assert summary["test_peak_roll_rate_deg"] == pytest.approx(want["peak"], rel=1e-9)
    measured_col = sheets["TestData"][2].index("roll_rate_deg measured")
    blank = [r[measured_col] for r in sheets["TestData"][3:3 + len(frame)]]
    assert blank[0] == "" and blank[-1] == ""                 # before 3.5 ms and after 0.33 s
    assert sum(isinstance(v, float) for v in blank) == int(np.sum((frame.t >= t[0]) & (frame.t <= t[-1])))


def test_errors_are_over_the_rows_where_the_model_applies_in_evaluator_and_libreoffice(tmp_path, convertible):
    """Past first ground contact the test is 40 deg/s off, before it 2.5: the errors are 2.5
    (model_valid = 1 rows only) from the evaluator and from LibreOffice, and follow a
    parameter edited in the workbook (the mask is a formula of model_valid)."""
    ps = convertible.with_values(t_end=1.3)
    frame = sheetsim.simulate(ps)
    valid = frame.model_valid.to_numpy() == 1
    assert 0 < (~valid).sum() < len(frame)                  # the run goes past first ground contact
    off = np.where(valid, 2.5, 40.0)
    rows = [[repr(float(t)), repr(float(r - o))] for t, r, o in zip(frame.t, frame.roll_rate_deg, off)]
    test = load_test_data(write_csv(tmp_path / "meas.csv", ["t", "roll_rate_deg"], rows), frame.columns)
    got = errors(frame, test)["roll_rate_deg"]
    assert got["rms"] == pytest.approx(2.5, rel=1e-12) and got["peak"] == pytest.approx(2.5, rel=1e-12)
    whole = errors(frame, test, "all")["roll_rate_deg"]
    n_in, n_out = valid.sum(), (~valid).sum()
    assert whole["rms"] == pytest.approx(math.sqrt((n_in * 2.5 ** 2 + n_out * 40.0 ** 2) / len(frame)), rel=1e-12)
    assert whole["peak"] == pytest.approx(40.0, rel=1e-12)
    book = write_workbook(ps, tmp_path / "valid.xlsx", test_data=test, sentinel=-7777.25)
    sheets = recalculate(book, sheets=("Summary", "TestData"))
    summary = {row[0]: row[1] for row in sheets["Summary"] if row and row[0]}
    assert summary["test_rms_roll_rate_deg"] == pytest.approx(2.5, rel=1e-9)
    assert summary["test_peak_roll_rate_deg"] == pytest.approx(2.5, rel=1e-9)
    col = sheets["TestData"][2].index("compared")
    assert [r[col] for r in sheets["TestData"][3:3 + len(frame)]] == [float(v) for v in valid]
    # an edit in the workbook moves first ground contact; the errors' rows move with it
    faster = ps.with_values(speed_kmh=85.0)
    frame2 = sheetsim.simulate(faster)
    assert (frame2.model_valid == 1).sum() != valid.sum()
    want = errors(frame2, test)["roll_rate_deg"]
    summary = {row[0]: row[1] for row in recalculate(book, {"speed_kmh": 85.0}, sheets=("Summary",))["Summary"]
               if row and row[0]}
    assert summary["test_rms_roll_rate_deg"] == pytest.approx(want["rms"], rel=1e-9)
    assert summary["test_peak_roll_rate_deg"] == pytest.approx(want["peak"], rel=1e-9)
