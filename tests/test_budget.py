"""The answer with its error budget: the timestep part equals the Richardson error of single
runs, the report shows it with no options, the workbook's Budget sheet is values with keys
of its own that verify and the reader know, and the parts combine by the written rule."""
from __future__ import annotations

import json
import math
import re
import subprocess

import pytest
from openpyxl import load_workbook

import sheetsim
from sheetsim.params import load_params
from sheetsim.studies.budget import Z95, budget, numerical_part, total
from sheetsim.studies.dt_study import dt_study
from sheetsim.workbook.budget_sheet import SHEET, flat, read_budget
from sheetsim.workbook.reader import budget_rows, find_edits, read_workbook
from sheetsim.workbook.verify import agrees, compare_budget

from helpers import console_script

KEY = "roll_at_contact_deg"


def _cli(*args, cwd=None):
    return subprocess.run([console_script(), *map(str, args)], capture_output=True, text=True, cwd=cwd, timeout=900)


def _richardson(ps, key):
    """The Richardson error from three single runs (simulate + summarize), by hand."""
    v = [sheetsim.summarize(sheetsim.simulate(ps.with_values(dt=ps["dt"] / 2 ** k)))[key] for k in range(3)]
    ratio = (v[0] - v[1]) / (v[1] - v[2])
    extrapolated = v[2] + (v[2] - v[1]) / (ratio - 1)
    return extrapolated - v[0], math.log2(ratio), v


@pytest.fixture(scope="module")
def convertible():
    return load_params("convertible")


def test_run_budget_json_numerical_error_is_the_richardson_error_of_single_runs(convertible, tmp_path):
    done = _cli("run", "--budget", "--json", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    b = json.loads(done.stdout)["budget"]
    error, order, values = _richardson(convertible, KEY)
    num = b[KEY]["numerical"]
    assert num["error"] == pytest.approx(error, rel=0.10)          # the acceptance: within 10 %
    assert num["error"] == pytest.approx(error, rel=1e-9)          # in fact the same runs, to rounding
    assert num["order"] == pytest.approx(order, rel=1e-9) and num["status"] == "asymptotic"
    assert num["values"] == pytest.approx(values, rel=1e-12) and num["value"] == values[0]
    assert error > 20                                                # the timestep moves roll at contact by > 20 deg
    t = b[KEY]["total"]
    assert t["low"] == pytest.approx(values[0]) and t["high"] == pytest.approx(values[0] + error)
    assert b[KEY]["estimates"] is None and b[KEY]["calibration"] is None
    assert set(b) == {"ramp_exit_time_s", "roll_at_exit_deg", "pitch_at_exit_deg", "roll_rate_at_exit_deg_s",
                      "peak_roll_rate_on_ramp_deg_s", "ground_contact_time_s", KEY, "pitch_at_contact_deg"}


def test_run_budget_text_names_every_part_and_the_rule(tmp_path):
    done = _cli("run", "--budget", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    line = next(l for l in done.stdout.splitlines() if l.strip().startswith(f"{KEY} [deg]"))
    assert re.search(r"193\.85\s+\+25\.9\d asymptotic p=0\.81", line), line
    assert "[193.85, 219.80]" in line
    assert "the timestep is a bias with a sign, not a spread" in done.stdout
    bad = _cli("run", "--uncertain", "U.toml", cwd=tmp_path)
    assert bad.returncode == 2 and "--uncertain goes with --budget" in bad.stderr and "Traceback" not in bad.stderr


def test_the_total_widens_on_the_side_of_the_bias_and_adds_spreads_in_quadrature():
    num = {"value": 10.0, "error": 3.0, "extrapolated": 13.0, "status": "asymptotic", "two_sided": False}
    t = total(num, {"sd": 1.0}, {"sd": 2.0})
    sd = math.sqrt(5.0)
    assert t["sd"] == pytest.approx(sd) and t["low"] == pytest.approx(10 - Z95 * sd)
    assert t["high"] == pytest.approx(13 + Z95 * sd) and t["best"] == 13.0
    down = total({**num, "error": -3.0, "extrapolated": 7.0}, None, None)
    assert (down["low"], down["high"]) == (7.0, 10.0)
    either = total({**num, "error": -2.0, "two_sided": True, "status": "rough"}, {"sd": 0.5}, None)
    assert either["low"] == pytest.approx(8 - Z95 * 0.5) and either["high"] == pytest.approx(12 + Z95 * 0.5)
    assert either["best"] == 10.0                       # a rough estimate does not move the best value


def test_numerical_status_follows_the_observed_order(convertible):
    study = dt_study(convertible)
    parts = {k: numerical_part(study, k) for k in study.keys}
    assert parts[KEY]["status"] == "asymptotic"                      # order 0.81
    assert parts["peak_roll_rate_on_ramp_deg_s"]["status"] == "rough"   # order 0.44: not near 1
    assert parts["ground_contact_time_s"]["status"] == "rough" and parts["ground_contact_time_s"]["two_sided"]
    assert parts["ramp_exit_time_s"]["status"] == "converged"


def test_the_report_shows_the_timestep_error_with_no_options(convertible, tmp_path):
    out = tmp_path / "r.html"
    done = _cli("report", "-o", out, "--no-animation", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    html = out.read_text()
    cell = re.search(rf'data-budget-key="{KEY}" data-error="([^"]+)"', html)
    error, _, _ = _richardson(convertible, KEY)
    assert cell and float(cell.group(1)) == pytest.approx(error, rel=1e-9)
    assert "How sure each headline value is" in html and "asymptotic (order 0.81)" in html


def test_workbook_budget_sheet_is_values_with_keys_of_its_own(convertible, tmp_path):
    path = tmp_path / "b.xlsx"
    done = _cli("workbook", "--budget", "-o", path, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    wb = load_workbook(path)
    rows = list(wb[SHEET].iter_rows(values_only=True))
    summary_keys = {r[0] for r in wb["Summary"].iter_rows(values_only=True) if r and isinstance(r[0], str)}
    got, _ = read_budget(rows)
    assert len({k for k in got if not k.endswith(".numerical.value")}) == 8 * 7 and not set(got) & summary_keys
    assert not any(isinstance(c, str) and c.startswith("=") for r in rows for c in r)      # values only
    # one row per headline value, in words and units, the keys in hidden column A
    header = next(r for r in rows if r and r[0] == "key")
    assert header[1:6] == ("Headline value", "Unit", "Value (run at dt)", "Timestep error", "Timestep status")
    assert wb[SHEET].column_dimensions["A"].hidden
    line = next(r for r in rows if r and r[0] == KEY)
    assert line[2] in ("s", "deg", "deg/s") and isinstance(line[3], float)
    # every interval obeys the printed rule, two-sided errors included
    for r in rows:
        if r and isinstance(r[0], str) and r[0] in {k.split(".")[1] for k in got}:
            value, error, sd_e, sd_c, low, high = r[3], r[4], r[8], r[9], r[10], r[11]
            if not isinstance(value, float):
                continue
            sd = math.hypot(*(x for x in (sd_e, sd_c) if isinstance(x, float))) if any(
                isinstance(x, float) for x in (sd_e, sd_c)) else 0.0
            e = error if isinstance(error, float) else 0.0
            lo_e, hi_e = (-abs(e), abs(e)) if "sign unknown" in r[5] else (min(0.0, e), max(0.0, e))
            assert low == pytest.approx(value + lo_e - 1.959963984540054 * sd, abs=1e-12)
            assert high == pytest.approx(value + hi_e + 1.959963984540054 * sd, abs=1e-12)
    error, _, _ = _richardson(convertible, KEY)
    assert got[f"budget.{KEY}.numerical.error"] == pytest.approx(error, rel=1e-9)
    # the reader and verify know it: no edits flagged, the block current, agreement
    assert find_edits(path, convertible) == []
    assert read_workbook(path).budget == "current"
    want = {k: v for k, v in flat(budget(convertible)).items() if ".numerical." in k}
    assert agrees(compare_budget(budget_rows(path), want))
    # a value typed over, or parameters edited since: found
    ws = wb[SHEET]
    for row in ws.iter_rows():
        if row[0].value == KEY:
            row[4].value = 1.0                                  # the timestep error
    ws2 = wb["Parameters"]
    speed = next(row for row in ws2.iter_rows() if row[0].value == "speed_kmh")
    speed[1].value = 75.0
    edited = tmp_path / "edited.xlsx"
    wb.save(edited)
    assert not agrees(compare_budget(budget_rows(edited), want))
    assert read_workbook(edited).budget == "stale"
    ran = _cli("run", edited, "--json", cwd=tmp_path)
    assert ran.returncode == 0, ran.stderr
    assert "Budget sheet was computed for other parameters" in ran.stderr


def test_a_plain_workbook_has_no_budget_sheet(convertible, tmp_path):
    path = sheetsim.write_workbook(convertible, tmp_path / "plain.xlsx")
    assert SHEET not in load_workbook(path, read_only=True).sheetnames
    assert read_workbook(path).budget is None and budget_rows(path) is None
