"""The window the errors against a test are over: by default the rows where the paper's model
applies (model_valid = 1), --window all for the whole test, --window T0:T1; one parser for
run, report and tune, whose bad values are one-line errors."""
from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

import sheetsim
from sheetsim.cli import main
from sheetsim.compare import ALL, compared, errors, load_test, parse_window

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "corkscrew_test"
LAB = ["--test-data", str(EXAMPLE), "--cfc", "60", "--t0-from", "10ZERO000000EV00:2.5"]


@pytest.fixture(scope="module")
def example():
    ps = sheetsim.load_params("convertible")
    return sheetsim.simulate(ps), load_test(EXAMPLE, ps, cfc=60, t0_from="10ZERO000000EV00:2.5")


def test_parse_window():
    assert parse_window(None) is None
    assert parse_window("all") == ALL and parse_window(" ALL ") == ALL
    assert parse_window("0:1.05") == (0.0, 1.05) and parse_window("-0.1:0.5") == (-0.1, 0.5)
    for bad in ("2:1", "1:1", "abc", "1:2:3", "0:", "nan:1", "0:inf", ""):
        with pytest.raises(sheetsim.SheetsimError, match=r"--window .*: expected T0:T1 with T0 < T1"):
            parse_window(bad)


def test_example_errors_are_over_the_rows_where_the_model_applies(example):
    frame, test = example
    rows, window = compared(frame, test)
    valid = frame["model_valid"].to_numpy() == 1
    assert (rows == valid[:len(rows)]).all() and window.rows == int(valid.sum())
    assert (window.from_s, window.to_s) == (0.0, pytest.approx(1.056)) and window.left_out == 291
    assert window.words() == "over 0-1.056 s, while the model applies"
    roll = errors(frame, test)["roll_rate_deg"]
    assert roll["rms"] == pytest.approx(4.78, abs=0.005) and roll["peak"] == pytest.approx(7.77, abs=0.005)
    whole = errors(frame, test, "all")["roll_rate_deg"]
    assert whole["rms"] == pytest.approx(15.20, abs=0.005) and whole["peak"] == pytest.approx(63.72, abs=0.005)
    _, w = compared(frame, test, "all")
    assert (w.to_s, w.left_out, w.why) == (pytest.approx(1.347), 0, "the whole test")
    given = errors(frame, test, (0.2, 0.8))["roll_rate_deg"]
    assert given["rms"] == pytest.approx(5.13, abs=0.005)


def test_run_reports_the_window_in_words_and_json(capsys):
    assert main(["run", *LAB]) == 0
    out = capsys.readouterr().out
    assert ("test errors over 0-1.056 s, while the model applies (the test's 291 rows past it left out; "
            "--window all compares the whole test)") in out
    assert "test roll_rate_deg                RMS error 4.78 deg/s, peak error 7.77 deg/s" in out
    assert main(["run", "--json", *LAB]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["test_rms_roll_rate_deg"] == pytest.approx(4.78, abs=0.005)
    assert summary["window"] == {"from_s": 0.0, "to_s": pytest.approx(1.056), "why": "while the model applies",
                                 "rows": 1057, "rows_left_out": 291}
    assert main(["run", "--json", *LAB, "--window", "all"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["test_rms_roll_rate_deg"] == pytest.approx(15.20, abs=0.005)
    assert summary["test_peak_roll_rate_deg"] == pytest.approx(63.72, abs=0.005)
    assert summary["window"]["why"] == "the whole test" and summary["window"]["rows_left_out"] == 0
    assert main(["run", *LAB, "--window", "0.2:0.8"]) == 0
    assert "test errors over 0.2-0.8 s, as --window asked" in capsys.readouterr().out


@pytest.mark.parametrize("command", ["run", "report", "tune"])
@pytest.mark.parametrize("value", ["2:1", "abc", "1:2:3", "nan:1"])
def test_a_malformed_window_is_one_line_naming_the_option(command, value, tmp_path, capsys):
    argv = {"run": ["run"], "report": ["report", "-o", str(tmp_path / "r.html")],
            "tune": ["tune", "--free", "c_t_f"]}[command]
    assert main([*argv, *LAB, "--window", value]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"sheetsim: error: --window {value}: expected T0:T1 with T0 < T1, in model seconds "
                          "(e.g. 0:1.05), or all (the whole test)")
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not (tmp_path / "r.html").exists()


def test_window_without_test_data_is_refused(capsys):
    assert main(["run", "--window", "all"]) == 2
    err = capsys.readouterr().err
    assert "--window: applies to the comparison with test data" in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("window, words, rms", [
    (None, "over 0-1.056 s, while the model applies", 4.78),
    ("all", "over 0-1.347 s, the whole test", 15.20),
])
def test_report_table_and_residuals_over_the_window(window, words, rms, tmp_path, capsys):
    out = tmp_path / "r.html"
    argv = ["report", "-o", str(out), "--date", "2024-01-01", "--no-animation", *LAB]
    assert main([*argv, *(["--window", window] if window else [])]) == 0
    capsys.readouterr()
    html = out.read_text()
    span = re.search(r'<span id="test-window" data-from="([^"]*)" data-to="([^"]*)">([^<]*)</span>', html)
    assert span.group(3) == words and float(span.group(1)) == 0.0
    assert ("291 model rows inside the measured range are left out" in html) == (window is None)
    table = float(re.search(r'data-key="rms_roll_rate_deg" data-value="([^"]+)"', html).group(1))
    drawn = float(re.search(r'data-residual-rms-roll-rate-deg="([^"]+)"', html).group(1))
    assert table == pytest.approx(rms, abs=0.005) and drawn == pytest.approx(table, rel=1e-12)
