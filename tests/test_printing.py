"""What the commands print for a reader: switches by name, units on every result line, event
times free of float noise, verify's verdict first."""
from __future__ import annotations

import json
import sys

import pytest
from openpyxl import load_workbook

from sheetsim.cli import main
from sheetsim.model import model_of
from sheetsim.model.labels import dt_decimals, event_times, fmt, label, value_text
from sheetsim.params import load_params
from sheetsim.workbook.writer import write_workbook


def test_labels_and_precision_come_from_the_schema():
    model = model_of(load_params("convertible"))
    assert label("roll_rate_deg", model) == "Roll rate (deg/s)"
    assert label("s_fl", model) == "Suspension travel front left (m)"
    assert label("az_g", model) == "c.g. vertical acceleration (g)"
    assert label("I_pitch") == "Moment of inertia in pitch about the c.g., whole vehicle (kg m^2)"
    assert label("not_a_name", model) == "not_a_name"
    assert fmt(193.85084, "deg") == "193.9 deg" and fmt(0.051000000000000004, "s") == "0.051 s"
    assert fmt(None, "s") == "not reached"


def test_switches_print_by_name():
    assert value_text("tyre_limit", 1.0) == "stiff (1)" and value_text("step_events", 2.0) == "auto (2)"
    assert value_text("slide_on", 0.0) == "off (0)" and value_text("ramp_side", -1.0) == "right (-1)"
    assert value_text("mass", 1412.0) == "1412"


def test_params_shows_switch_names(capsys):
    assert main(["params"]) == 0
    rows = {line.split()[0]: line.split()[1:3] for line in capsys.readouterr().out.splitlines()[2:] if line.strip()
            and not line.startswith(("#", " "))}
    assert rows["tyre_limit"] == ["paper", "(0)"] and rows["step_events"] == ["auto", "(2)"]
    assert rows["slide_on"] == ["off", "(0)"]


def test_event_times_lose_their_float_noise():
    model = model_of(load_params("convertible"))
    summary = {"rear_exit_time_s": 0.405, "stop_time_fl_s": 51 * 0.001, "ramp_exit_time_s": 0.2813724,
               "stops_reached": [{"corner": "fl", "time_s": 51 * 0.001}]}
    assert 51 * 0.001 != 0.051                                         # the noise this removes
    rows = event_times(summary, model, 0.001, row_events=False)
    assert rows["stop_time_fl_s"] == 0.051 and rows["stops_reached"][0]["time_s"] == 0.051
    assert rows["ramp_exit_time_s"] == 0.2813724                       # an interpolated instant keeps its digits
    assert event_times(summary, model, 0.001, row_events=True)["ramp_exit_time_s"] == 0.281
    assert dt_decimals(0.00025) == 5 and dt_decimals(0.001) == 3


def test_run_json_event_times_are_clean(capsys):
    assert main(["run", "--json", "--set", "t_end=0.2"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [x["time_s"] for x in out["stops_reached"]] == [0.051, 0.148]


@pytest.fixture(scope="module")
def short_book(tmp_path_factory):
    ps = load_params("convertible").with_values(t_end=0.05)
    return write_workbook(ps, tmp_path_factory.mktemp("verify") / "short.xlsx")


def _as_recalculated(path, sheets):
    """The workbook's cached values as LibreOffice hands them back (numbers as floats)."""
    wb = load_workbook(path, read_only=True, data_only=True)
    out = {}
    for name in sheets:
        rows = [list(r) for r in wb[name].iter_rows(values_only=True)]
        out[name] = [[float(v) if isinstance(v, int) and not isinstance(v, bool) else v for v in r] for r in rows]
    return out


def test_verify_prints_its_verdict_first_and_rows_only_with_verbose(short_book, capsys, monkeypatch):
    import sheetsim.recalc

    monkeypatch.setattr(sheetsim.recalc, "recalculate", _as_recalculated)
    assert main(["verify", str(short_book)]) == 0
    quiet = capsys.readouterr().out.splitlines()
    assert quiet[0].startswith("AGREE: ") and len(quiet) == 2 and "--verbose" in quiet[1]
    assert main(["verify", str(short_book), "--verbose"]) == 0
    loud = capsys.readouterr().out.splitlines()
    assert loud[0] == quiet[0] and len(loud) > 400 and any(line.startswith("roll_deg ") for line in loud)


def test_a_wait_is_said_on_a_terminal_only(tmp_path, capsys, monkeypatch):
    """A step that can take more than 2 s says so first, on a terminal; piped, it stays quiet."""
    args = ["sweep", "--set", "speed_kmh=70:80:3", "--set", "t_end=0.3", "--csv", str(tmp_path / "a.csv")]
    assert main(args) == 0
    assert "sheetsim: running" not in capsys.readouterr().err
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    assert main(args[:-1] + [str(tmp_path / "b.csv")]) == 0
    assert "sheetsim: running 3 runs of speed_kmh ..." in capsys.readouterr().err
