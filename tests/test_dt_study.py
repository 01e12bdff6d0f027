"""The timestep study (`run --dt-study`, `sheetsim.studies.dt_study`): values at dt, dt/2,
dt/4, the observed order, the Richardson-extrapolated value and the degenerate cases."""
from __future__ import annotations

import json
import math
import subprocess

import pytest

from sheetsim import simulate, summarize
from sheetsim.cli import main
from sheetsim.errors import SheetsimError
from sheetsim.studies import dt_study, richardson
from sheetsim.studies.dt_study import DT_KEYS, STATUS_TEXT

from helpers import console_script

T_END = 1.2          # first ground contact of the convertible is at about 1.05 s
# Regression values, not the paper's: roll at first ground contact of the convertible template
# (t_end 1.2 s) at dt = 1, 0.5, 0.25 ms, as `sheetsim run --dt-study` printed them when the study
# was written (commit 48febe9) and still at 69f49b2.  A model change that moves them must say so.
REGRESSION_ROLL_AT_CONTACT = [193.85, 205.04, 211.40]


def run(args, capsys):
    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def study(convertible):
    return dt_study(convertible.with_values(t_end=T_END))


# --- the arithmetic, on known sequences -------------------------------------------------

@pytest.mark.parametrize("h", [1.0, 0.1, 0.004])
def test_richardson_recovers_a_second_order_sequence(h):
    v = [1 + 2 * (h / 2 ** k) ** 2 for k in range(3)]          # v(h) = 1 + 2 h^2
    r = richardson(*v)
    assert r.status == "ok"
    assert r.order == pytest.approx(2, abs=1e-9)
    assert r.extrapolated == pytest.approx(1, abs=1e-12)


def test_richardson_recovers_a_first_order_sequence_from_below():
    r = richardson(*[3 - 0.5 * 0.01 / 2 ** k for k in range(3)])   # v(h) = 3 - h/2, rising to 3
    assert r.order == pytest.approx(1, abs=1e-9)
    assert r.extrapolated == pytest.approx(3, abs=1e-12)


@pytest.mark.parametrize("values, quantum, status, order, extrapolated", [
    ((1.0, None, 2.0), None, "missing", None, None),
    ((None, None, None), None, "missing", None, None),
    ((1.0, 2.0, float("nan")), None, "missing", None, None),
    ((1.0, 2.0, 1.5), None, "non-monotone", None, None),          # differences of different sign
    ((1.0, 1.0, 1.5), None, "non-monotone", None, None),          # no change, then a change
    ((2.0, 2.0, 2.0), None, "converged", None, 2.0),
    ((2.5, 2.0, 2.0), None, "converged", None, 2.0),              # the two finest agree
    ((0.281, 0.2815, 0.28175), 0.0005, "quantised", None, 0.28175),
    ((1.0, 1.1, 1.3), None, "diverging", -1.0, None),             # the change doubles as dt halves
])
def test_richardson_degenerate_cases_give_nulls(values, quantum, status, order, extrapolated):
    r = richardson(*values, quantum=quantum)
    assert r.status == status
    assert r.order == (None if order is None else pytest.approx(order))
    assert r.extrapolated == extrapolated


def test_a_time_change_beyond_the_quantum_is_not_quantisation():
    assert richardson(0.280, 0.282, 0.283, quantum=0.0005).status == "ok"


# --- the study on the convertible ------------------------------------------------------

def test_roll_at_contact_converges_upward_and_extrapolates_beyond_the_finest_run(study):
    assert study.dts == [0.001, 0.0005, 0.00025]
    assert study.t_end == T_END and study.t_last == pytest.approx([T_END] * 3)     # t_end unchanged
    v = study.values["roll_at_contact_deg"]
    assert v == pytest.approx(REGRESSION_ROLL_AT_CONTACT, abs=0.01)
    assert study.status["roll_at_contact_deg"] == "ok"
    p = study.order["roll_at_contact_deg"]
    assert p == pytest.approx(math.log2((v[0] - v[1]) / (v[1] - v[2])))
    assert 0.5 < p < 1.5                                       # about first order
    assert study.extrapolated["roll_at_contact_deg"] > v[2]   # beyond dt/4, on the rising side
    assert study.extrapolated["roll_at_contact_deg"] == pytest.approx(v[2] + (v[2] - v[1]) / (2 ** p - 1))
    assert "roll_at_contact_deg" in study.dominated()          # 205 -> 211 is 3 %
    assert "ramp_exit_time_s" not in study.dominated()


def test_every_headline_value_is_there_and_event_times_are_multiples_of_dt(study):
    assert study.keys == list(DT_KEYS)
    assert set(study.time_keys) == {"ramp_exit_time_s", "rear_exit_time_s", "ground_contact_time_s"}
    for key in study.time_keys:
        for dt, t in zip(study.dts, study.values[key]):
            assert t / dt == pytest.approx(round(t / dt), abs=1e-6)


def test_ground_contact_time_is_not_monotone(study):
    # 1.056 -> 1.0525 -> 1.055 s: the changes have different signs
    v = study.values["ground_contact_time_s"]
    assert (v[0] - v[1]) * (v[1] - v[2]) < 0
    assert study.status["ground_contact_time_s"] == "non-monotone"
    assert study.order["ground_contact_time_s"] is None and study.extrapolated["ground_contact_time_s"] is None
    assert study.note("ground_contact_time_s") == "not converging monotonically"


def test_an_event_missing_in_some_runs_gives_nulls(convertible):
    # contact at 1.056 s (dt), 1.0525 s (dt/2), 1.055 s (dt/4): by 1.054 s only dt/2 has it
    s = dt_study(convertible.with_values(t_end=1.054), keys=["ground_contact_time_s", "roll_at_contact_deg"])
    for key in s.keys:
        assert s.values[key][0] is None and s.values[key][1] is not None and s.values[key][2] is None
        assert s.status[key] == "missing" and s.order[key] is None and s.extrapolated[key] is None
        assert s.note(key) == "event not reached at dt, dt/4"
    assert s.dominated() == ["ground_contact_time_s", "roll_at_contact_deg"]
    assert json.loads(s.to_json())["roll_at_contact_deg"]["order"] is None


def test_an_event_missing_in_every_run(convertible):
    s = dt_study(convertible.with_values(t_end=0.2), keys=["ramp_exit_time_s"])
    assert s.values["ramp_exit_time_s"] == [None, None, None]
    assert s.note("ramp_exit_time_s") == "event not reached in any run"
    assert s.dominated() == []


def test_a_dt_near_the_stability_limit_runs_and_its_halves_pass_the_check(convertible):
    # the convertible's front wheel: c_t_f limits dt to 4.4 ms, the springs to 5.1 ms; a smaller dt is
    # always more stable
    base = convertible.with_values(dt=0.004, t_end=0.3)
    s = dt_study(base, keys=["roll_at_exit_deg"])
    assert s.dts == [0.004, 0.002, 0.001]
    # each value is its own single run's (the generic loop, not the study's batch kernel)
    singles = [summarize(simulate(base.with_values(dt=dt)))["roll_at_exit_deg"] for dt in s.dts]
    assert s.values["roll_at_exit_deg"] == pytest.approx(singles, rel=1e-12)
    assert all(math.isfinite(v) for v in singles) and singles[0] != singles[2]
    beyond = convertible.copy()
    beyond.values["dt"] = 0.0052                               # not validated yet: the study checks dt itself
    with pytest.raises(SheetsimError, match=r"dt = 0.0052 s .* beyond explicit stability .* need dt < 0.005"):
        dt_study(beyond)


def test_t_end_not_a_multiple_of_every_dt_is_reported(convertible, capsys):
    s = dt_study(convertible.with_values(t_end=0.3004), keys=["roll_at_exit_deg"])
    assert s.t_end == 0.3004 and s.t_last == pytest.approx([0.3, 0.3, 0.30025])
    from sheetsim.cli.run import format_dt_study

    assert "the runs end at 0.3, 0.3, 0.30025 s" in format_dt_study(s, convertible)


def test_bad_arguments(convertible):
    with pytest.raises(SheetsimError, match="did you mean roll_at_contact_deg"):
        dt_study(convertible, keys=["roll_at_contct_deg"])
    with pytest.raises(SheetsimError, match="not a quantity"):
        dt_study(convertible, keys=["contact_point"])
    with pytest.raises(SheetsimError, match="at least 2"):
        dt_study(convertible, halvings=1)
    # 300 s is 300,000 rows at 1 ms, but 1.2 million at dt/4: the worksheet row limit, before any run
    with pytest.raises(SheetsimError, match=r"the dt/4 run: t_end/dt = 1200000 rows"):
        dt_study(convertible.with_values(t_end=300))


# --- the command line ------------------------------------------------------------------

def test_json_keys_and_shape(capsys):
    code, out, _ = run(["run", "--dt-study", "--json", "--set", f"t_end={T_END}"], capsys)
    assert code == 0
    data = json.loads(out)
    assert list(data) == list(DT_KEYS)
    for entry in data.values():
        assert set(entry) == {"values", "order", "extrapolated", "status"}
        assert len(entry["values"]) == 3 and entry["status"] in STATUS_TEXT
    roll = data["roll_at_contact_deg"]
    assert roll["values"] == pytest.approx(REGRESSION_ROLL_AT_CONTACT, abs=0.01)
    assert roll["extrapolated"] > roll["values"][2] and roll["order"] > 0
    assert data["ground_contact_time_s"]["order"] is None            # non-monotone: null, not a number


def test_json_gives_null_for_an_event_that_does_not_happen(capsys):
    code, out, _ = run(["run", "--dt-study", "--json", "--vehicle", "suv", "--set", "t_end=0.5"], capsys)
    assert code == 0
    entry = json.loads(out)["roll_at_contact_deg"]
    assert entry == {"values": [None, None, None], "order": None, "extrapolated": None, "status": "missing"}


def test_readable_table_says_what_the_timestep_dominates(capsys):
    code, out, _ = run(["run", "--dt-study", "--set", f"t_end={T_END}"], capsys)
    assert code == 0
    assert "dt = 1, 0.5, 0.25 ms (t_end 1.2 s in every run)" in out
    header = next(line for line in out.splitlines() if "extrapolated" in line and "order" in line)
    assert all(word in header for word in ("dt", "dt/2", "dt/4"))
    roll = next(line for line in out.splitlines() if line.strip().startswith("roll_at_contact_deg"))
    assert all(f"{v:.2f}" in roll for v in REGRESSION_ROLL_AT_CONTACT)
    assert "not converging monotonically" in out                     # ground contact time
    dominated = next(line for line in out.splitlines() if "dominated by the timestep" in line)
    assert "roll_at_contact_deg (3.0 %)" in dominated and "ramp_exit_time_s" not in dominated
    assert "multiples of each run's dt" in out


def test_dt_study_runs_a_workbook(tmp_path, convertible, capsys):
    from sheetsim.workbook import write_workbook

    path = write_workbook(convertible.with_values(t_end=0.4, speed_kmh=75), tmp_path / "short.xlsx")
    code, out, err = run(["run", str(path), "--dt-study", "--json"], capsys)
    assert code == 0, err
    data = json.loads(out)
    # the workbook's own parameters (75 km/h, t_end 0.4), each timestep run on its own
    book = convertible.with_values(t_end=0.4, speed_kmh=75)
    singles = [summarize(simulate(book.with_values(dt=dt)))["ramp_exit_time_s"] for dt in (0.001, 0.0005, 0.00025)]
    assert data["ramp_exit_time_s"]["values"] == pytest.approx(singles, rel=1e-12)
    # and not the template's speed
    assert singles[0] != summarize(simulate(convertible.with_values(t_end=0.4)))["ramp_exit_time_s"]
    assert data["ground_contact_time_s"]["status"] == "missing"      # 0.4 s is before contact
    code, out, _ = run(["run", str(path), "--dt-study"], capsys)
    assert code == 0 and "at 75 km/h" in out and "t_end 0.4 s" in out


@pytest.mark.parametrize("args, expect", [
    (["run", "--dt-study", "--csv", "rows.csv"], "--csv belongs to a single run"),
    (["run", "--dt-study", "--test-data", "test.csv"], "--test-data belongs to a single run"),
    (["run", "--dt-study", "--set", "dt=0.02"], "explicit stability"),
    (["run", "--dt-study", "--set", "t_end=300"], "the dt/4 run"),
    (["run", "--dt-study", "--set", "mas=1"], "did you mean mass"),
])
def test_bad_input_is_one_line_exit_2(args, expect, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = run(args, capsys)
    assert code == 2
    assert expect in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert out == "" and not (tmp_path / "rows.csv").exists()


def test_console_script_refuses_csv_with_dt_study(tmp_path):
    proc = subprocess.run([console_script(), "run", "--dt-study", "--csv", str(tmp_path / "x.csv")],
                          capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.count("\n") == 1 and "--csv belongs to a single run" in proc.stderr


def test_more_halvings_estimate_from_the_three_finest_runs(convertible):
    s = dt_study(convertible.with_values(t_end=0.4), keys=["roll_at_exit_deg"], halvings=3)
    assert s.dts == [0.001, 0.0005, 0.00025, 0.000125]
    v = s.values["roll_at_exit_deg"]
    assert len(v) == 4 and s.order["roll_at_exit_deg"] == pytest.approx(math.log2((v[1] - v[2]) / (v[2] - v[3])))
    assert list(json.loads(s.to_json())["roll_at_exit_deg"]) == ["values", "order", "extrapolated", "status"]
