"""The measured fleet shipped with sheetsim (NHTSA's LVIPD): the table, `sheetsim fleet`, and
the regression `vehicle new` estimates with (its prediction interval's coverage held out)."""
from __future__ import annotations

import json
import subprocess

import pytest
from helpers import console_script

from sheetsim.params import fleet, fleet_fit


def sheetsim(*args, cwd=None):
    return subprocess.run([console_script(), *args], capture_output=True, text=True, cwd=cwd, timeout=300)


# ------------------------------------------------------------------------ the table

def test_the_table_is_the_databases_495_rows_with_its_provenance_beside_it():
    rows = fleet.rows()
    assert len(rows) == 495
    assert sum(r.has_inertias for r in rows) == 410
    assert all(abs(r.mass_kg - r.weight_n / 9.80665) <= 0.1 for r in rows if r.mass_kg and r.weight_n)
    readme = (fleet.DATA.parent / "README.md").read_text(encoding="utf-8")
    assert "MIT License" in readme and "renecano/Crash_reconstruction_visualization_system" in readme
    assert "work of the United States government" in readme


def test_the_unloaded_fleet_is_one_entry_per_vehicle():
    vs = fleet.vehicles()
    assert len({v.vin for v in vs}) == len(vs) == 133
    assert sum(v.group == "car" for v in vs) == 52
    electra = [v for v in vs if "Electra" in v.name]
    assert len(electra) == 1 and electra[0].n_rows == 7          # seven measurements of one car, averaged


def test_sheetsim_fleet_finds_the_mustangs_with_their_measured_values():
    proc = sheetsim("fleet", "mustang")
    assert proc.returncode == 0, proc.stderr
    lines = [line for line in proc.stdout.splitlines() if "Mustang" in line]
    assert len(lines) == 2
    gl = next(line for line in lines if "Mustang GL" in line).split()
    assert gl[0] == "1988" and "2S" in gl and "1256" in gl and "408" in gl and "2150" in gl and "2225" in gl
    listed = json.loads(sheetsim("fleet", "mustang", "--json").stdout)
    assert [r["vehicle"] for r in listed] == ["Ford Mustang GL", "Ford Mustang GT"]
    assert listed[0]["mass_kg"] == 1256.5 and listed[0]["roll_kg_m2"] == 408.0 and listed[1]["yaw_kg_m2"] == 2620.0
    assert listed[0]["load"] == "unloaded" and listed[0]["body"] == "two-door sedan"


def test_fleet_by_body_in_codes_and_words():
    coded = json.loads(sheetsim("fleet", "--body", "4S", "--json").stdout)
    worded = json.loads(sheetsim("fleet", "--body", "sedan", "--json").stdout)
    assert coded == worded and coded and {r["body_type"] for r in coded} == {"4S"}
    cars = json.loads(sheetsim("fleet", "--body", "convertible", "--unloaded", "--json").stdout)
    assert {r["body_type"] for r in cars} <= {"2S", "4S", "2C", "3H", "5H", "SW"} and all(r["load"] == "unloaded" for r in cars)
    proc = sheetsim("fleet", "new beetle")
    assert proc.returncode == 0 and "no measured configuration matches" in proc.stdout
    assert json.loads(sheetsim("fleet", "new beetle", "--json").stdout) == []


def test_a_wrong_body_names_itself_and_what_was_expected():
    proc = sheetsim("fleet", "--body", "boat")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr.count("\n") == 1 and "--body 'boat'" in proc.stderr and "4S" in proc.stderr


# ------------------------------------------------------------------------ the regression

def test_the_prediction_interval_covers_held_out_vehicles_at_its_nominal_rate():
    """Leave one vehicle out, fit on the rest, ask whether its measured value is in the 95 %
    (and 50 %) interval: over the whole fleet, each response at about the nominal rate.  a_cg's
    residuals are heavy-tailed (the mid- and rear-engined cars: MR2, Fiero, Beetle), so its 50 %
    interval covers more than half (docs/sources.md S3.5): conservative, not too narrow."""
    for level, low, high in ((0.95, 0.90, 0.99), (0.50, 0.38, 0.62)):
        hits = {name: [] for name in fleet_fit.RESPONSES}
        for group in fleet.GROUP_WORDS:
            n = sum(v.group == group for v in fleet.vehicles())
            for name, rate in fleet_fit.leave_one_out(group, level).items():
                hits[name].append((rate, n))
        for name, parts in hits.items():
            rate = sum(r * n for r, n in parts) / sum(n for _, n in parts)
            if level == 0.50 and name == "a_cg":
                assert low <= rate <= 0.70, rate
            else:
                assert low <= rate <= high, (level, name, rate)


def test_groups_large_enough_have_their_own_fit_and_vans_pool_with_the_mpvs():
    assert [fleet_fit.fleet_fit(g).pooled for g in ("car", "mpv", "pickup", "van")] == [False, False, False, True]
    van = fleet_fit.fleet_fit("van")
    assert {v.group for v in van.members} == {"van", "mpv"} and van.columns[-1] == "van"
    car = fleet_fit.fleet_fit("car")
    assert car.n == 52 and car.df == 48
    assert 0.06 < car.residual_sd("I_roll") < 0.10                      # about the roll index's 9 %


def test_a_fleet_vehicle_predicted_from_the_rest_lies_in_its_interval():
    taurus = next(v for v in fleet.vehicles() if v.name == "1992 Ford Taurus")
    rest = [v for v in fleet_fit.fleet_fit("car").members if v is not taurus]
    pred = fleet_fit.fit_on(rest, "car", False).predict(taurus.mass, taurus.track, taurus.wheelbase)
    for name, measured in (("I_roll", taurus.I_roll), ("I_pitch", taurus.I_pitch), ("I_yaw", taurus.I_yaw),
                           ("cg_height", taurus.cg_height)):
        low, high = pred.interval(name)
        assert low <= measured <= high, (name, low, measured, high)


def test_the_prediction_is_the_fit_widened_by_the_leverage():
    fit = fleet_fit.fleet_fit("car")
    middle = fit.predict(1300, 1.45, 2.55)
    edge = fit.predict(1514, 1.494, 2.51)
    assert middle.leverage < edge.leverage
    for j, name in enumerate(fleet_fit.RESPONSES):
        assert middle.log_sd[j] == pytest.approx(fit.residual_sd(name) * (1 + middle.leverage) ** 0.5)
        low, high = middle.interval(name)
        assert low < middle.median[j] < high
        assert middle.place(name, high) == pytest.approx(0.975)
