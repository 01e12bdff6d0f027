"""Exports as labs write them: every line ending in the separator (LabVIEW's tab files, some
spreadsheets) is an empty trailing column, read past in every dialect, by both CSV readers and
on the command line; a trailing column that holds a value somewhere is still an error."""
from __future__ import annotations

import subprocess

import numpy as np
import pandas as pd
import pytest
from helpers import console_script

from sheetsim.compare import load_test
from sheetsim.lab import load_test_data
from sheetsim.errors import SheetsimError
from sheetsim.lab import read_test
from sheetsim.model import model_of
from sheetsim.params import load_params

PS = load_params("convertible")
UNITS = {c.name: c.unit for c in model_of(PS).columns}
N = 200                                    # rows at 1 ms: enough for the lab path's CFC padding

# name: (separator, decimal mark, time column and its scale to s, text encoding)
DIALECTS = {
    "comma": (",", ".", "t", 1.0, "utf-8"),
    "semicolon, decimal comma": (";", ",", "Time [s]", 1.0, "utf-8"),
    "tab (LabVIEW: cp1252, ms, units row)": ("\t", ".", "Time [ms]", 1e3, "cp1252"),
    "tab, decimal comma": ("\t", ",", "Zeit [ms]", 1e3, "cp1252"),
}


def _write(path, dialect, names, units, trailing: bool, lines_end="\r\n"):
    sep, mark, time_name, scale, encoding = DIALECTS[dialect]
    t = np.arange(N) * 1e-3
    data = [t * scale, 5 * np.sin(7 * t), -0.25 + 0 * t, 2e-3 * np.cos(3 * t)]
    tail = sep if trailing else ""
    lines = [sep.join([time_name, *names]) + tail, sep.join(units) + tail]
    for row in zip(*data):
        lines.append(sep.join(f"{v:.6g}".replace(".", mark) for v in row) + tail)
    path.write_bytes((lines_end.join(lines) + lines_end).encode(encoding))
    return path


SIM = (["roll_rate_deg", "az_g", "s_fl"], ["", "deg/s", "g", "m"])
LAB = (["10VEHCCG0000AVX0", "10VEHCCG0000ACZ0", "11WARC000000DSZ0"], ["", "\u00b0/s", "g", "mm"])


@pytest.mark.parametrize("dialect", DIALECTS)
def test_a_trailing_separator_reads_as_without_it(tmp_path, dialect):
    for kind, (names, units) in (("sim", SIM), ("lab", LAB)):
        units = [("ms" if DIALECTS[dialect][3] == 1e3 else "s"), *units[1:]]
        plain = _write(tmp_path / f"{kind}_plain.csv", dialect, names, units, trailing=False)
        tailed = _write(tmp_path / f"{kind}_tailed.csv", dialect, names, units, trailing=True)
        if kind == "sim":
            a, b = load_test_data(plain, None, UNITS), load_test_data(tailed, None, UNITS)
            pd.testing.assert_frame_equal(a, b)
            assert list(a.columns) == ["t", *names]
        else:
            a, b = read_test(plain), read_test(tailed)
            assert [c.code for c in a.channels] == [c.code for c in b.channels] == names
            for x, y in zip(a.channels, b.channels):
                np.testing.assert_array_equal(x.values, y.values)
                np.testing.assert_array_equal(x.t(), y.t())
                assert x.unit == y.unit
        a, b = load_test(plain, PS, t0=0.0), load_test(tailed, PS, t0=0.0)
        pd.testing.assert_frame_equal(a, b)
        assert len(a.columns) == 4, list(a.columns)


def _run(path):
    proc = subprocess.run([console_script(), "run", "--test-data", str(path), "--t0", "0"], capture_output=True,
                          text=True, timeout=300, check=False)
    return proc.returncode, proc.stdout, proc.stderr


@pytest.mark.parametrize("dialect", ["comma", "tab (LabVIEW: cp1252, ms, units row)"])
def test_the_command_line_reads_a_trailing_separator(tmp_path, dialect):
    for kind, (names, units) in (("sim", SIM), ("lab", LAB)):
        units = [("ms" if DIALECTS[dialect][3] == 1e3 else "s"), *units[1:]]
        plain = _write(tmp_path / f"{kind}_plain.csv", dialect, names, units, trailing=False)
        tailed = _write(tmp_path / f"{kind}_tailed.csv", dialect, names, units, trailing=True)
        code_a, out_a, err_a = _run(plain)
        code_b, out_b, err_b = _run(tailed)
        assert code_a == code_b == 0, err_b
        assert out_a == out_b and "test roll_rate_deg" in out_b
        assert err_a.replace("plain", "tailed") == err_b


@pytest.mark.parametrize("dialect", DIALECTS)
def test_a_value_under_the_empty_name_is_still_an_error(tmp_path, dialect):
    for kind, (names, units) in (("sim", SIM), ("lab", LAB)):
        units = [("ms" if DIALECTS[dialect][3] == 1e3 else "s"), *units[1:]]
        path = _write(tmp_path / f"{kind}.csv", dialect, names, units, trailing=True)
        lines = path.read_bytes().split(b"\r\n")
        lines[7] += b"9"                                 # line 8: a value in the nameless column
        path.write_bytes(b"\r\n".join(lines))
        for read in (lambda p: load_test(p, PS, t0=0.0), read_test):
            with pytest.raises(SheetsimError, match=rf"{kind}.csv:8: column 5 has no name in the header \(line 1\) "
                                                    r"but holds '9'"):
                read(path)
        code, _, err = _run(path)
        assert code == 2 and err.strip().splitlines()[-1].endswith("name the column") and "Traceback" not in err


def test_a_named_trailing_column_is_not_dropped(tmp_path):
    path = tmp_path / "named.csv"
    path.write_text("t,roll_rate_deg,extra,\n0,1,2,\n0.001,2,3,\n")
    with pytest.raises(SheetsimError, match=r"column 3 'extra' is not a Simulation column"):
        load_test(path, PS)
