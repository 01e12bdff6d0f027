"""The command line: outputs, exit codes, and bad input as one-line errors that lose nothing."""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

import sheetsim
from sheetsim.cli import main
from sheetsim.params import load_params

from helpers import console_script

ROOT = Path(__file__).resolve().parents[1]


def run(args, capsys):
    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


def test_templates_lists_vehicles_and_ramps(capsys):
    code, out, _ = run(["templates"], capsys)
    assert code == 0
    for name in ("convertible", "midsize", "suv", "adac"):
        assert name in out


def test_params_prints_every_parameter_with_unit_and_note(capsys):
    code, out, _ = run(["params", "--vehicle", "suv"], capsys)
    assert code == 0
    lines = {line.split()[0]: line for line in out.splitlines() if line and not line.startswith(("#", " "))}
    for name in ("speed_kmh", "I_pitch", "k_t_r", "ramp_width"):
        assert name in lines
    assert "80" in lines["speed_kmh"] and "km/h" in lines["speed_kmh"]
    assert "Estimate" in lines["I_pitch"]


def test_run_json_is_the_summary(capsys):
    code, out, _ = run(["run", "--json", "--set", "speed_kmh=70"], capsys)
    assert code == 0
    got = json.loads(out)
    want = sheetsim.summarize(sheetsim.simulate({"speed_kmh": 70}))
    assert got["roll_at_contact_deg"] == want["roll_at_contact_deg"]
    assert got["stops_reached"] == want["stops_reached"]
    assert set(got) >= {"ramp_exit_time_s", "rear_exit_time_s", "roll_at_exit_deg", "roll_rate_at_exit_deg_s",
                        "peak_roll_rate_on_ramp_deg_s", "ground_contact_time_s", "contact_point",
                        "roll_at_contact_deg", "pitch_at_contact_deg", "max_wheel_speed_m_s", "stops_reached"}


def test_run_json_gives_null_for_events_that_do_not_happen(capsys):
    code, out, _ = run(["run", "--json", "--set", "t_end=0.1"], capsys)
    got = json.loads(out)
    assert code == 0 and got["ramp_exit_time_s"] is None and got["ground_contact_time_s"] is None


def test_run_says_where_the_papers_model_stops(capsys):
    code, out, _ = run(["run"], capsys)
    contact = sheetsim.summarize(sheetsim.simulate(load_params("convertible")))["ground_contact_time_s"]
    assert code == 0
    assert (f"model valid until {contact:.3f} s (first ground contact; past it the paper's model has no ground "
            "forces, see --set slide_on=1)") in out
    _, out, _ = run(["run", "--set", "slide_on=1"], capsys)
    assert "model valid throughout (the sliding phase" in out and "valid until" not in out
    _, out, _ = run(["run", "--set", "t_end=0.5"], capsys)
    assert "model valid throughout (no ground contact by t_end = 0.5 s)" in out


def test_run_json_gives_where_the_model_stops(capsys):
    _, out, _ = run(["run", "--json"], capsys)
    got = json.loads(out)
    assert got["model_valid_until_s"] == got["ground_contact_time_s"]
    _, out, _ = run(["run", "--json", "--set", "slide_on=1"], capsys)
    assert json.loads(out)["model_valid_until_s"] == 1.5       # t_end


def test_run_csv_has_every_column_of_every_row(tmp_path, capsys):
    out_csv = tmp_path / "run.csv"
    code, out, err = run(["run", "--vehicle", "midsize", "--csv", str(out_csv)], capsys)
    assert code == 0 and f"sheetsim: wrote {out_csv}" in err and "wrote" not in out
    frame = pd.read_csv(out_csv)
    want = sheetsim.simulate(load_params("midsize"))
    assert list(frame.columns) == list(want.columns) and frame.columns[0] == "t"
    assert frame.shape == want.shape
    assert (frame.to_numpy() == want.to_numpy()).all()        # the shortest text round-trips exactly


def test_ramp_side_right_mirrors(capsys):
    _, left, _ = run(["run", "--json"], capsys)
    _, right, _ = run(["run", "--json", "--set", "ramp_side=right"], capsys)
    assert json.loads(right)["roll_at_contact_deg"] == pytest.approx(-json.loads(left)["roll_at_contact_deg"], abs=1e-6)


@pytest.mark.parametrize("args, expect", [
    (["run", "--set", "mas=1300"], "did you mean mass"),
    (["run", "--set", "k_ts_f=1"], "did you mean k_t_f"),
    (["run", "--vehicle", "convertable"], "did you mean convertible"),
    (["run", "--ramp", "adc"], "did you mean adac"),
    (["run", "--set", "speed_kmh"], "expected NAME=VALUE"),
    (["run", "--set", "=3"], "name is empty"),
    (["run", "--set", "mass="], "value of mass is empty"),
    (["run", "--set", "mass=heavy"], "mass = 'heavy'"),
    (["run", "--set", "mass=nan"], "finite"),
    (["run", "--set", "I_roll=inf"], "finite"),
    (["run", "--set", "mass=-5"], "mass = -5"),
    (["run", "--set", "mass=0"], "greater than 0"),
    (["run", "--set", "I_pitch=0"], "I_pitch"),
    (["run", "--set", "k_s_f=-1"], "k_s_f"),
    (["run", "--set", "tyre_radius=0"], "tyre_radius"),
    (["run", "--set", "track_r=-1.4"], "track_r"),
    (["run", "--set", "wheelbase=0"], "wheelbase"),
    (["run", "--set", "ramp_width=0"], "ramp_width"),
    (["run", "--set", "dt=0"], "dt"),
    (["run", "--set", "t_end=-1"], "t_end"),
    (["run", "--set", "ramp_side=up"], "left, right"),
    (["run", "--set", "k_e_f=1e9"], "k_e_f"),
    (["run", "--set", "dt=0.02"], "explicit stability"),
    (["run", "--set", "mass=100"], "four wheels"),
    (["run", "--set", "ramp_profile=1"], "is a table"),
    (["run", "--csv", "/no/such/folder/x.csv"], "does not exist"),
    (["workbook", "-o", "/no/such/folder/x.xlsx"], "does not exist"),
    (["verify", "/no/such/file.xlsx"], "no such file"),
])
def test_bad_input_is_one_line_exit_2(args, expect, capsys):
    code, out, err = run(args, capsys)
    assert code == 2
    assert expect in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert out == ""


def test_stability_message_names_parameter_and_limit(capsys):
    _, _, err = run(["run", "--set", "k_e_f=1e9"], capsys)
    assert "k_e_f = 1e+09" in err and "need dt <" in err and "m_wheel_f" in err


def test_ramp_table_not_increasing_names_file_and_line(tmp_path, monkeypatch, capsys):
    shutil.copytree(ROOT / "templates", tmp_path / "templates")
    ramp = tmp_path / "templates" / "ramps" / "adac.toml"
    ramp.write_text(ramp.read_text().replace("distance = [0.0, 0.1, 4.2, 6.0]", "distance = [0.0, 4.2, 0.1, 6.0]"))
    monkeypatch.setenv("SHEETSIM_TEMPLATES", str(tmp_path / "templates"))
    code, _, err = run(["run"], capsys)
    assert code == 2 and "ramp_profile" in err and "adac.toml:" in err and "increase" in err


def test_template_with_unknown_parameter_names_file_and_line(tmp_path, monkeypatch, capsys):
    shutil.copytree(ROOT / "templates", tmp_path / "templates")
    suv = tmp_path / "templates" / "vehicles" / "suv.toml"
    suv.write_text(suv.read_text().replace("I_roll =", "I_rol ="))
    monkeypatch.setenv("SHEETSIM_TEMPLATES", str(tmp_path / "templates"))
    code, _, err = run(["run", "--vehicle", "suv"], capsys)
    lineno = next(i for i, l in enumerate(suv.read_text().splitlines(), 1) if l.startswith("I_rol ="))
    assert code == 2 and f"suv.toml:{lineno}" in err and "did you mean I_roll" in err


def test_workbook_never_overwrites_without_force(tmp_path, capsys):
    target = tmp_path / "analyst.xlsx"
    target.write_bytes(b"the analyst's own work")
    code, _, err = run(["workbook", "-o", str(target)], capsys)
    assert code == 2 and "--force" in err
    assert target.read_bytes() == b"the analyst's own work"
    code, out, _ = run(["workbook", "-o", str(target), "--force"], capsys)
    assert code == 0 and target.read_bytes()[:2] == b"PK"
    assert [p.name for p in tmp_path.iterdir()] == ["analyst.xlsx"]        # no temporary left behind


def test_bad_input_writes_nothing(tmp_path, capsys):
    code, _, _ = run(["workbook", "-o", str(tmp_path / "x.xlsx"), "--set", "mass=-1"], capsys)
    code2, _, _ = run(["run", "--csv", str(tmp_path / "x.csv"), "--set", "dt=0.5"], capsys)
    assert code == code2 == 2
    assert list(tmp_path.iterdir()) == []


def test_console_script_and_module_entry_points(tmp_path):
    # the console script next to the interpreter, and a PATH without it: nothing here may
    # depend on what else is installed on the machine
    env = dict(os.environ, PATH=os.defpath)
    for cmd in ([sys.executable, "-m", "sheetsim", "run", "--set", "mas=1"], [console_script(), "run", "--set", "mas=1"]):
        proc = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp_path, env=env)
        assert proc.returncode == 2
        assert proc.stderr.strip() == "sheetsim: error: unknown parameter 'mas'; did you mean mass? (--set)"
    proc = subprocess.run([sys.executable, "-m", "sheetsim", "frobnicate"], capture_output=True, text=True)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr


def test_written_files_get_the_usual_permissions(tmp_path, capsys):
    """Outputs are written through a private temporary file, but end up as any new file would."""
    umask = os.umask(0o022)
    try:
        assert main(["run", "--set", "t_end=0.05", "--csv", str(tmp_path / "run.csv")]) == 0
    finally:
        os.umask(umask)
    assert (tmp_path / "run.csv").stat().st_mode & 0o777 == 0o644
