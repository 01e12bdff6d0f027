"""Each headline value carries its timestep part where it is shown (issue 33 A2): `run`'s
lines, its JSON, and the workbook's Summary beside the value, which says "stale" live once a
parameter or table cell differs from those the parts were computed for."""
from __future__ import annotations

import json
import re
import subprocess
from pathlib import Path

import pytest
from helpers import console_script

from sheetsim.params import load_params
from sheetsim.recalc import recalculate
from sheetsim.studies.budget import BUDGET_KEYS, numerical_part
from sheetsim.studies.dt_study import dt_study


def _sheetsim(*args, cwd=None):
    return subprocess.run([console_script(), *args], capture_output=True, text=True, cwd=cwd, timeout=600)


@pytest.fixture(scope="module")
def parts():
    study = dt_study(load_params("convertible"))
    return {k: numerical_part(study, k) for k in BUDGET_KEYS}


def test_run_prints_each_headline_with_its_timestep_part(parts):
    run = _sheetsim("run", "--vehicle", "convertible")
    assert run.returncode == 0, run.stderr
    line = next(x for x in run.stdout.splitlines() if x.strip().startswith("roll at contact"))
    error = float(re.search(r"\(dt ([+-][\d.]+) deg, (\w+)\)", line).group(1))
    assert error == pytest.approx(parts["roll_at_contact_deg"]["error"], abs=0.05)
    assert 25.0 < error < 27.0                       # as run --budget gives it: about +25.9 deg
    assert f"deg, {parts['roll_at_contact_deg']['status']})" in line
    peak = next(x for x in run.stdout.splitlines() if "peak roll rate on the ramp" in x)
    assert re.search(r"\(dt \+9[45]\.\d deg/s, rough\)", peak), peak
    # the same numbers in JSON, and --budget's numerical parts are these
    out = json.loads(_sheetsim("run", "--vehicle", "convertible", "--json").stdout)
    assert out["timestep"]["roll_at_contact_deg"]["error"] == parts["roll_at_contact_deg"]["error"]
    budget = json.loads(_sheetsim("run", "--vehicle", "convertible", "--json", "--budget").stdout)["budget"]
    assert budget["roll_at_contact_deg"]["numerical"]["error"] == parts["roll_at_contact_deg"]["error"]


def test_no_budget_skips_it_and_says_so():
    run = _sheetsim("run", "--vehicle", "convertible", "--no-budget")
    assert run.returncode == 0 and not re.search(r"\(dt [+-]", run.stdout)
    assert "timestep parts not computed (--no-budget)" in run.stdout
    both = _sheetsim("run", "--budget", "--no-budget")
    assert both.returncode == 2 and "give one" in both.stderr and "Traceback" not in both.stderr


def test_the_workbook_shows_them_and_says_stale_after_an_edit(tmp_path, parts):
    book = tmp_path / "c.xlsx"
    made = _sheetsim("workbook", "--vehicle", "convertible", "-o", str(book))
    assert made.returncode == 0, made.stderr

    def summary(overrides=None):
        rows = recalculate(book, overrides, sheets=("Summary",))["Summary"]
        return rows[1][4], {r[0]: (r[4], r[5]) for r in rows[3:] if r and isinstance(r[0], str)}

    note, cells = summary()
    assert note.startswith("Timestep parts: the value at dt -> 0 less the value, computed by sheetsim")
    shown = {k: (f"+-, {p['status']}" if p["two_sided"] else p["status"]) for k, p in parts.items()}
    for key in BUDGET_KEYS:
        value, status = cells[key]
        error = parts[key]["error"]
        # an error of unknown sign is its size, "+-" in its status
        assert value == pytest.approx(abs(error) if parts[key]["two_sided"] else error, rel=1e-12), key
        assert status == shown[key], key
    for edit in ({"speed_kmh": 85.0}, {"ramp_profile_height[3]": 0.5}):
        note, cells = summary(edit)
        assert note.startswith("Stale: 1 parameter(s) differ"), (edit, note)
        assert {cells[k][1] for k in BUDGET_KEYS} == {"stale"}, edit
    _, cells = summary({"speed_kmh": 78.9})          # the value it was written with: not stale
    assert {k: cells[k][1] for k in BUDGET_KEYS} == shown


def test_the_readme_quotes_the_numbers_run_prints(parts):
    """The README's figures as the commands print them (issue 33 A3): the budget's roll at
    contact and its timestep error, and the Quick start's line."""
    text = (Path(__file__).resolve().parent.parent / "README.md").read_text(encoding="utf-8")
    value, error = re.search(r"roll at contact is ([\d.]+) deg with a timestep error of ([+-][\d.]+) deg", text).groups()
    part = parts["roll_at_contact_deg"]
    assert value == f"{part['value']:.2f}" and error == f"{part['error']:+.2f}"
    quick = re.search(r"`roll at contact  ([\d.]+) deg  \(dt ([+-][\d.]+) deg,\s+(\w+)\)`", text).groups()
    assert quick == (f"{part['value']:.1f}", f"{part['error']:+.1f}", part["status"])
