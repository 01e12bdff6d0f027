"""The measured fleet shipped with sheetsim (NHTSA's LVIPD): the table, `sheetsim fleet`, and
the fit `vehicle new` estimates with (the inertias' dimensional model and the c.g. regression,
their prediction intervals' coverage held out)."""
from __future__ import annotations

import json
import math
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


# ------------------------------------------------------------------------ the fit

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
    assert {v.group for v in van.members} == {"van", "mpv"} and van.groups == ("mpv", "van")
    assert van.designs["regression"].shape[1] == 5 and van.designs["dimensional"].shape[1] == 2
    car = fleet_fit.fleet_fit("car")
    assert car.n == 52 and car.df("cg_height") == car.df("a_cg") == 48          # the regression: 4 columns
    assert car.df("I_roll") == car.df("I_pitch") == car.df("I_yaw") == 51       # the dimensional model: 1
    # the cars' roll index: the roll radius of gyration 0.41 tracks, its sd of ln(I_roll) twice
    # the index's relative sd (0.0188 / 0.410)
    cars = [v for v in fleet.vehicles() if v.group == "car"]
    k = [math.sqrt(v.I_roll / v.mass) / v.track for v in cars]
    mean = sum(k) / len(k)
    sd = math.sqrt(sum((x - mean) ** 2 for x in k) / (len(k) - 1))
    assert car.ratio("I_roll") == pytest.approx(0.410, abs=0.001) and mean == pytest.approx(0.410, abs=0.0005)
    assert car.residual_sd("I_roll") == pytest.approx(2 * sd / mean, rel=0.02)
    assert car.ratio("I_yaw") == pytest.approx(0.51, abs=0.005)                 # S3.6's 0.51 wheelbases


def test_a_group_takes_an_inertia_from_the_dimensional_model_where_it_predicts_as_well_held_out():
    """The rule of fleet_fit's docstring and docs/sources.md S3.5: held out, the dimensional
    model's RMS log error within 10 % of the regression's and its 95 % coverage at least 90 %;
    it picks all three inertias for cars, MPVs and pickups, and only roll for the vans."""
    chosen = {}
    for group in fleet.GROUP_WORDS:
        regression = fleet_fit.held_out(group, 0.95, ())
        dimensional = fleet_fit.held_out(group, 0.95, fleet_fit.RESPONSES)
        chosen[group] = tuple(name for name in ("I_roll", "I_pitch", "I_yaw")
                              if dimensional.rms[name] <= fleet_fit.COMPARABLE * regression.rms[name]
                              and dimensional.coverage[name] >= 0.90)
        if group == "car":        # the numbers docs/sources.md S3.5 gives
            assert [round(regression.rms[n], 4) for n in fleet_fit.RESPONSES] == [0.0862, 0.0757, 0.0751, 0.0289,
                                                                                 0.1381]
            assert [round(dimensional.rms[n], 4) for n in fleet_fit.RESPONSES] == [0.0921, 0.0720, 0.0711, 0.0412,
                                                                                  0.1337]
            # the c.g. height: the regression is clearly better held out
            assert regression.rms["cg_height"] < 0.75 * dimensional.rms["cg_height"]
    assert chosen == fleet_fit.DIMENSIONAL


def test_a_fleet_vehicle_predicted_from_the_rest_lies_in_its_interval():
    taurus = next(v for v in fleet.vehicles() if v.name == "1992 Ford Taurus")
    rest = [v for v in fleet_fit.fleet_fit("car").members if v is not taurus]
    pred = fleet_fit.fit_on(rest, "car", False).predict(taurus.mass, taurus.track, taurus.wheelbase)
    for name, measured in (("I_roll", taurus.I_roll), ("I_pitch", taurus.I_pitch), ("I_yaw", taurus.I_yaw),
                           ("cg_height", taurus.cg_height)):
        low, high = pred.interval(name)
        assert low <= measured <= high, (name, low, measured, high)


def test_the_prediction_is_the_fit_widened_by_each_responses_leverage():
    import numpy as np

    fit = fleet_fit.fleet_fit("car")
    middle = fit.predict(1300, 1.45, 2.55)
    edge = fit.predict(1514, 1.494, 2.51)
    assert middle.leverage("cg_height") < edge.leverage("cg_height")            # the regression's x0'(X'X)^-1 x0
    assert middle.leverage("I_roll") == edge.leverage("I_roll") == pytest.approx(1 / 52)   # a constant's 1/n
    S = fit.covariance()
    for j, name in enumerate(fleet_fit.RESPONSES):
        assert middle.log_sd[j] == pytest.approx(fit.residual_sd(name) * (1 + middle.leverage(name)) ** 0.5)
        assert S[j, j] == pytest.approx(fit.residual_sd(name) ** 2)
        low, high = middle.interval(name)
        assert low < middle.median[j] < high
        assert middle.place(name, high) == pytest.approx(0.975)
        assert middle.df(name) == (51 if name.startswith("I_") else 48)
    # a constant and the regression share the constant's leverage 1/n in their errors' covariance
    roll, cg, pitch = (fleet_fit.RESPONSES.index(n) for n in ("I_roll", "cg_height", "I_pitch"))
    sd = edge.log_sd
    assert edge.correlation[roll][cg] * sd[roll] * sd[cg] == pytest.approx(S[roll, cg] * (1 + 1 / 52))
    assert edge.correlation[roll][pitch] * sd[roll] * sd[pitch] == pytest.approx(S[roll, pitch] * (1 + 1 / 52))
    assert min(np.linalg.eigvalsh(np.array(edge.correlation))) > 0
    # the dimensional model is I = mass (k L)^2: twice the mass, twice the inertia
    heavy = fit.predict(2 * 1300, 1.45, 2.55)
    assert heavy.value("I_roll") == pytest.approx(2 * middle.value("I_roll"))
    assert middle.value("I_roll") == pytest.approx(1300 * (fit.ratio("I_roll") * 1.45) ** 2)
    assert middle.value("I_pitch") == pytest.approx(1300 * (fit.ratio("I_pitch") * 2.55) ** 2)


# ------------------------------------------------------------------------ vehicle new

BEETLE = ("--mass", "1514", "--track", "1.494", "--wheelbase", "2.51", "--cg-height", "0.523", "--body", "convertible")


@pytest.fixture(scope="module")
def beetle(tmp_path_factory):
    folder = tmp_path_factory.mktemp("beetle")
    proc = sheetsim("vehicle", "new", *BEETLE, "-o", "beetle.toml", cwd=folder)
    assert proc.returncode == 0, proc.stderr
    return folder / "beetle.toml", proc


def test_vehicle_new_writes_a_partial_file_over_the_nearest_template_that_runs(beetle):
    from sheetsim.params.files import load_toml_params
    from sheetsim.params.fit import check_correlation

    path, proc = beetle
    assert f"wrote {path.name}" in proc.stderr
    ps = load_toml_params(path)
    assert ps.vehicle == "convertible"
    assert ps["mass"] == 1514 and ps["track_f"] == ps["track_r"] == 1.494 and ps["wheelbase"] == 2.51
    assert ps["h_cg"] == pytest.approx(0.523 - ps["tyre_radius"])      # published: above the ground
    # I_roll from the cars' roll index: mass (0.410 track)^2 = 568, sd about 9 %
    pred = fleet_fit.fleet_fit("car").predict(1514, 1.494, 2.51)
    assert ps["I_roll"] == pytest.approx(pred.value("I_roll"), rel=1e-6)
    assert ps["I_roll"] == pytest.approx(1514 * (0.410 * 1.494) ** 2, rel=0.05)
    assert 0.08 < ps.spreads["I_roll"] < 0.11                                # the roll index's 9 %
    assert "n 52" in ps.notes["I_roll"] and "residual sd" in ps.notes["I_roll"]
    assert "roll radius of gyration 0.4094 tracks" in ps.notes["I_roll"]
    assert "regression of ln value on ln mass" in ps.notes["a_cg"]
    # h_cg was given; I_yaw is a parameter since the yaw degree of freedom (issue 31)
    assert set(ps.correlated["fleet"]["names"]) == {"I_roll", "I_pitch", "I_yaw", "a_cg"}
    assert ps["I_yaw"] == pytest.approx(pred.value("I_yaw"), rel=1e-6)
    check_correlation(ps.correlated["fleet"]["correlation"], 4, "test")
    # the five nearest vehicles and where the car sits among them
    assert proc.stdout.count(" kg  track ") == 5 and "percentile" in proc.stdout and "leverage" in proc.stdout
    assert "I_yaw" in proc.stdout and "I_yaw" in path.read_text()
    run = sheetsim("run", "--params", str(path), "--json", "--no-budget")
    assert run.returncode == 0, run.stderr
    assert json.loads(run.stdout)["roll_at_contact_deg"] is not None


def test_the_new_cars_hull_is_scaled_to_it_and_inside_its_outline(beetle):
    from sheetsim.params import load_params
    from sheetsim.params.files import load_toml_params

    ps, template = load_toml_params(beetle[0]), load_params("convertible")
    assert ps.tables["body_points"] != template.tables["body_points"]
    assert ps["body_length"] != template["body_length"] and ps["body_width"] != template["body_width"]
    ground = -(ps["tyre_radius"] + ps["h_cg"])
    front = ps["a_cg"] + ps["front_overhang"]
    rear = front - ps["body_length"]
    for name in ("body_points", "rear_points"):
        t = ps.tables[name]
        for x, y, z in zip(t["x"], t["y"], t["z"]):
            assert z > ground + 0.15 and rear - 1e-3 <= x <= front + 1e-3 and abs(y) <= ps["body_width"] / 2
    hull = ps.tables["body_points"]
    assert {f: v[-6:] for f, v in hull.items()} == ps.tables["rear_points"]
    assert max(z for z in hull["z"]) - ground == pytest.approx(1.39, abs=0.01)   # the nearest cars' roof


def test_uq_init_takes_the_fleets_spreads_as_one_joint_entry(beetle, tmp_path):
    import tomllib

    proc = sheetsim("uq", "--init", "--params", str(beetle[0]), "-o", str(tmp_path / "u.toml"))
    assert proc.returncode == 0, proc.stderr
    u = tomllib.loads((tmp_path / "u.toml").read_text())["uncertain"]
    joint = u["fleet"]
    assert joint["dist"] == "joint_lognormal" and set(joint["names"]) == {"I_roll", "I_pitch", "I_yaw", "a_cg"}
    from sheetsim.params.files import load_toml_params

    ps = load_toml_params(beetle[0])
    for n, median, sigma in zip(joint["names"], joint["median"], joint["sigma"]):
        assert median == ps[n] and sigma == ps.spreads[n]
    assert not any(k in u for k in ("I_roll", "I_pitch", "a_cg"))          # no generic percentage for them
    assert "pct" in u["k_s_f"]                                               # the template's own estimates keep theirs


def test_the_2004_new_beetle_convertible_from_its_static_stability_figures(beetle, tmp_path):
    """Issue 34's acceptance: 1514 kg, c.g. 0.523 m above the ground, track 1.494 m, wheelbase
    2.51 m give a file that runs, h_cg from the wheel centres, I_roll near the cars' roll index
    (mass (0.410 track)^2 = 568 kg m^2, sd about 9 %) and the fleet's spreads as one joint entry."""
    import tomllib

    from sheetsim.params.files import load_toml_params

    path, _ = beetle
    ps = load_toml_params(path)
    assert ps["h_cg"] == pytest.approx(0.523 - ps["tyre_radius"]) and ps["h_cg"] < 0.3
    assert abs(ps["I_roll"] / 568 - 1) < 0.05
    run = sheetsim("run", "--params", str(path), "--json", "--no-budget")
    assert run.returncode == 0, run.stderr
    summary = json.loads(run.stdout)
    assert summary["roll_at_contact_deg"] is not None and math.isfinite(summary["roll_at_contact_deg"])
    proc = sheetsim("uq", "--init", "--params", str(path), "-o", str(tmp_path / "u.toml"))
    assert proc.returncode == 0, proc.stderr
    joint = tomllib.loads((tmp_path / "u.toml").read_text())["uncertain"]["fleet"]
    assert joint["dist"] == "joint_lognormal"
    sigma = dict(zip(joint["names"], joint["sigma"]))
    median = dict(zip(joint["names"], joint["median"]))
    assert 0.08 <= sigma["I_roll"] <= 0.11 and abs(median["I_roll"] / 568 - 1) < 0.05
    assert set(sigma) == {"I_roll", "I_pitch", "I_yaw", "a_cg"}             # h_cg was given


def test_vehicle_new_for_a_fleet_car_recovers_its_measured_inertias(tmp_path):
    from sheetsim.params.files import load_toml_params

    mustang = next(v for v in fleet.vehicles() if v.name == "1988 Ford Mustang GL")
    proc = sheetsim("vehicle", "new", "--mass", str(mustang.mass), "--track-f", str(mustang.track_f), "--track-r",
                    str(mustang.track_r), "--wheelbase", str(mustang.wheelbase), "--body", "2S", "-o", "m.toml",
                    cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    ps = load_toml_params(tmp_path / "m.toml")
    assert ps.vehicle == "midsize"
    for name, measured in (("I_roll", mustang.I_roll), ("I_pitch", mustang.I_pitch), ("I_yaw", mustang.I_yaw),
                           ("a_cg", mustang.a_cg),
                           ("h_cg", mustang.cg_height - ps["tyre_radius"])):
        low, high = ps[name] * math.exp(-2.0 * ps.spreads[name]), ps[name] * math.exp(2.0 * ps.spreads[name])
        assert low <= measured <= high, (name, low, measured, high)
    assert set(ps.correlated["fleet"]["names"]) == {"I_roll", "I_pitch", "I_yaw", "h_cg", "a_cg"}


@pytest.mark.parametrize("args, expected", [
    (("--mass", "3500"), "--mass 3500 kg is outside the measured fleet"),
    (("--mass", "-3"), "--mass"),
    (("--body", "boat"), "--body 'boat'"),
    (("--track", "x"), "--track"),
])
def test_vehicle_new_refuses_bad_values_in_one_line(tmp_path, args, expected):
    given = dict(zip(BEETLE[::2], BEETLE[1::2]))
    given.update(dict(zip(args[::2], args[1::2])))
    proc = sheetsim("vehicle", "new", *[x for kv in given.items() for x in kv], "-o", "x.toml", cwd=tmp_path)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    assert proc.stderr.count("\n") == 1 and expected in proc.stderr, proc.stderr
    assert not (tmp_path / "x.toml").exists()


def test_vehicle_new_never_overwrites_without_force(tmp_path):
    (tmp_path / "b.toml").write_text("keep")
    proc = sheetsim("vehicle", "new", *BEETLE, "-o", "b.toml", cwd=tmp_path)
    assert proc.returncode == 2 and "exists" in proc.stderr and (tmp_path / "b.toml").read_text() == "keep"
    assert sheetsim("vehicle", "new", *BEETLE, "-o", "b.toml", "--force", cwd=tmp_path).returncode == 0
    widened = sheetsim("vehicle", "new", *BEETLE[:-4], "--mass", "2600", "--body", "sedan", "--widen", "-o", "w.toml",
                       cwd=tmp_path)
    assert widened.returncode == 0 and "warning: --mass 2600 kg is outside the measured fleet" in widened.stderr


def test_a_spread_beside_a_value_and_a_bad_one(tmp_path):
    from sheetsim.errors import ParamError
    from sheetsim.params.files import load_toml_params, to_toml

    good = tmp_path / "g.toml"
    good.write_text('vehicle = "midsize"\n[params]\nI_roll = { value = 500, estimate = true, log_sd = 0.1 }\n'
                    'I_pitch = { value = 2400, estimate = true, log_sd = 0.08 }\n'
                    '[correlation.fleet]\nnames = ["I_roll", "I_pitch"]\ncorrelation = [[1, 0.3], [0.3, 1]]\n')
    ps = load_toml_params(good)
    assert ps.spreads == {"I_roll": 0.1, "I_pitch": 0.08} and ps.correlated["fleet"]["names"] == ["I_roll", "I_pitch"]
    again = tmp_path / "again.toml"
    again.write_text(to_toml(ps))
    back = load_toml_params(again)
    assert back.spreads == ps.spreads and back.correlated == ps.correlated
    assert "I_roll" not in ps.with_values(I_roll=510).spreads            # a new value has no old spread
    for text, said in (('I_roll = { value = 500, log_sd = -1 }', "log_sd = -1"),
                       ('I_roll = { value = 500, log_sd = 0.1 }\n[correlation.x]\nnames = ["I_roll", "mass"]\n'
                        'correlation = [[1, 0], [0, 1]]', "mass has no log_sd"),
                       ('I_roll = { value = 500, log_sd = 0.1 }\nmass = { value = 1300, log_sd = 0.1 }\n'
                        '[correlation.x]\nnames = ["I_roll", "mass"]\ncorrelation = [[1, 2], [2, 1]]', "between -1 and 1")):
        bad = tmp_path / "bad.toml"
        bad.write_text('vehicle = "midsize"\n[params]\n' + text + "\n")
        with pytest.raises(ParamError, match=said):
            load_toml_params(bad)


# ------------------------------------------------------------------------ the templates held against the fleet

@pytest.mark.parametrize("vehicle", ["convertible", "midsize", "suv"])
def test_params_fleet_places_each_template_estimate_in_the_fleets_interval(vehicle):
    from sheetsim.params import load_params
    from sheetsim.params.fleet_fit import TEMPLATE_GROUP, against_fleet

    proc = sheetsim("params", "--vehicle", vehicle, "--fleet")
    assert proc.returncode == 0, proc.stderr
    placed = against_fleet(load_params(vehicle), TEMPLATE_GROUP[vehicle])
    assert [p.name for p in placed] == ["mass", "I_roll", "I_pitch", "I_yaw", "h_cg", "a_cg"]
    for p in placed:
        assert p.low < p.median < p.high and (p.low <= p.value <= p.high) == p.inside
        line = next(line for line in proc.stdout.splitlines() if line.split()[:1] == [p.name])
        assert f"{100 * p.place:.0f}%" in line
    # docs/sources.md S3.5 carries the same placements
    doc = (fleet.DATA.parents[3] / "docs" / "sources.md").read_text(encoding="utf-8")
    for p in placed:
        assert f"| {vehicle} | `{p.name}` | {p.value:.4g} | {p.median:.4g} | {p.low:.4g}–{p.high:.4g} | {100 * p.place:.0f} % |" in doc
