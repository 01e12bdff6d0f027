"""Model fidelity (issue 13): spring and damper curves as tables, a hull per vehicle, the
first body contact, and a tyre limit that converges with dt.  Every switch is off in the
bundled templates; each test checks numbers and invariants, with the switch on."""
from __future__ import annotations

import hashlib
import json
import math

import numpy as np
import pandas as pd
import pytest

import sheetsim
from sheetsim.cli import main
from sheetsim.cli.run import format_summary
from sheetsim.errors import ParamError
from sheetsim.engine import derived_values
from sheetsim.model.suspension_tables import linear_damper_table, trilinear_table
from sheetsim.params import load_params
from sheetsim.params.files import load_toml_params
from sheetsim.recalc import recalculate
from sheetsim.engine import as_summary, kernel_summaries
from sheetsim.workbook.verify import RTOL, compare_frames, compare_summary
from sheetsim.workbook import write_workbook

VEHICLES = ("convertible", "midsize", "suv")
CORNERS = ("fl", "fr", "rl", "rr")


@pytest.fixture(scope="module")
def paper_runs():
    return {v: sheetsim.simulate(load_params(v)) for v in VEHICLES}


# ------------------------------------------------------------------------ spring tables

@pytest.mark.parametrize("vehicle", VEHICLES)
def test_templates_hold_their_trilinear_springs_and_linear_dampers_as_tables(vehicle):
    ps = load_params(vehicle)
    for axle in "fr":
        assert ps.tables[f"spring_table_{axle}"] == trilinear_table(ps.values, axle)
        assert ps.tables[f"damper_table_{axle}"] == linear_damper_table(ps.values, axle)
    assert ps["spring_tables_on"] == ps["damper_tables_on"] == ps["tyre_limit"] == 0


@pytest.mark.parametrize("vehicle", VEHICLES)
@pytest.mark.parametrize("switches", [{"spring_tables_on": 1}, {"damper_tables_on": 1},
                                      {"spring_tables_on": 1, "damper_tables_on": 1}])
def test_a_table_equal_to_the_trilinear_curve_gives_bit_identical_columns(vehicle, switches, paper_runs):
    ps = load_params(vehicle)
    on = sheetsim.simulate(ps.with_values(**switches))
    off = paper_runs[vehicle]
    assert list(on.columns) == list(off.columns)
    # every column of every row, to the bit, but the report of the run leaving the damper
    # table's range, which only a table has (the templates' tables stop at 1 m/s)
    report = ["damper_beyond", "damper_table_left"]
    same = [c for c in off.columns if c not in report]
    assert np.array_equal(on[same].to_numpy(), off[same].to_numpy())
    assert (on[report].to_numpy() > 0).any() == ("damper_tables_on" in switches)
    # and the table really was read: its lookup went through every segment of the curve
    segments = set(on.spring_seg_fl) | set(on.spring_seg_rr)
    assert {1.0, 4.0} <= segments                              # beyond full extension and on the stop


def test_the_lookup_is_the_trilinear_curve_on_every_segment():
    """At any deflection (the run's own, and beyond the table's ends) the hinge-form lookup
    of the template's table equals the trilinear formula exactly."""
    ps = load_params("convertible")
    df = sheetsim.simulate(ps)
    p = derived_values(ps)
    for c in CORNERS:
        a = c[0]
        k_s = p["k_s_f"] if a == "f" else p["k_s_r_eff"]
        s = df[f"s_{c}"].to_numpy()
        tri = (p[f"preload_{a}"] + k_s * s + (p[f"k_e_{a}"] - k_s) * np.minimum(s + p[f"d_e_{a}"], 0)
               + (p[f"k_t_{a}"] - k_s) * np.maximum(s - p[f"d_t_{a}"], 0))
        assert np.array_equal(df[f"spring_curve_{c}"].to_numpy(), tri)
    assert p["spring_zero_f"] == 0.0 and p["spring_ride_k_f"] == ps["k_s_f"] and p["spring_ride_seg_f"] == 3.0
    assert p["spring_ride_k_r"] == ps["k_s_r"] * ps["arb_factor_r"]       # the table is the wheel's force


FOUR_SEGMENTS = {"deflection": [-0.04, -0.02, 0.0, 0.07, 0.09], "force": [-1300.0, -500.0, 0.0, 1700.0, 20000.0]}
DAMPER = {"velocity": [-1.0, -0.3, 0.0, 0.25, 1.0], "force": [-3900.0, -1800.0, 0.0, 500.0, 1100.0]}


def _edited(ps):
    """The convertible with a four-segment front spring and a digressive front damper with
    stiffer rebound than bump (the shape manufacturers deliver), both switched on."""
    out = ps.copy()
    out.tables["spring_table_f"] = {k: list(v) for k, v in FOUR_SEGMENTS.items()}
    out.tables["damper_table_f"] = {k: list(v) for k, v in DAMPER.items()}
    return out.with_values(spring_tables_on=1, damper_tables_on=1)


def test_a_four_segment_spring_is_interpolated_and_extended_linearly(convertible):
    ps = _edited(convertible)
    df = sheetsim.simulate(ps)
    p = derived_values(ps)
    x, f = np.array(FOUR_SEGMENTS["deflection"]), np.array(FOUR_SEGMENTS["force"])
    s = df.s_fl.to_numpy()
    slope = np.diff(f) / np.diff(x)
    seg = np.clip(np.searchsorted(x, s, side="right"), 1, len(x) - 1) - 1
    want = p["preload_f"] + f[seg] + slope[seg] * (s - x[seg])         # interpolation; beyond the ends, extension
    assert np.allclose(df.spring_fl.to_numpy(), want, rtol=1e-12, atol=1e-9)
    assert (s > x[-1]).any() and (s < x[0]).any()                       # both extrapolations were used
    assert set(df.spring_seg_fl) == {1.0, 2.0, 3.0, 4.0}
    # the damper: interpolated inside its range, extended linearly beyond it
    v = df.damper_v_fl.to_numpy()
    assert np.array_equal(v[1:], df.sv_fl.to_numpy()[:-1])                 # linear: the speed as it is
    vx, vf = np.array(DAMPER["velocity"]), np.array(DAMPER["force"])
    vs = np.diff(vf) / np.diff(vx)
    j = np.clip(np.searchsorted(vx, v, side="right"), 1, len(vx) - 1) - 1
    assert np.allclose(df.damper_curve_fl.to_numpy(), vf[j] + vs[j] * (v - vx[j]), rtol=1e-12, atol=1e-9)
    assert (v > 1.0).any() and (v < -1.0).any()


def test_a_table_with_the_static_load_included_gives_the_same_car(convertible):
    """The table's own force at ride height is taken off (spring_zero) and the preload added:
    a delivered curve that includes the static load sits the car at the same ride height."""
    ps = _edited(convertible)
    shifted = ps.copy()
    shifted.tables["spring_table_f"]["force"] = [f + 3000.0 for f in FOUR_SEGMENTS["force"]]
    shifted.validate()
    assert derived_values(shifted)["spring_zero_f"] == 3000.0
    a, b = sheetsim.simulate(ps), sheetsim.simulate(shifted)
    assert np.allclose(a.spring_fl, b.spring_fl, rtol=1e-9, atol=1e-6)
    assert abs(sheetsim.summarize(a)["roll_at_contact_deg"] - sheetsim.summarize(b)["roll_at_contact_deg"]) < 1e-6
    parked = sheetsim.simulate(shifted.with_values(ramp_offset_y=50.0, speed_kmh=0.0, t_end=0.5))
    assert parked[["z", "s_fl", "s_rr"]].sub(parked[["z", "s_fl", "s_rr"]].iloc[0]).abs().to_numpy().max() < 1e-9


def test_edited_tables_agree_with_libreoffice_through_the_named_ranges(workbook_dir, convertible):
    """Edit the tables the way an analyst does, cell by cell in the named ranges on the
    Parameters sheet, switch them on, recalculate, and compare with the evaluator."""
    base = convertible.copy()                  # a five-row damper table in the workbook: the length is data
    base.tables["damper_table_f"] = {"velocity": [-1.0, -0.5, 0.0, 0.5, 1.0],
                                     "force": [-1700.0, -850.0, 0.0, 850.0, 1700.0]}
    path = write_workbook(base.validate(), workbook_dir / "tables.xlsx", sentinel=-7777.25)
    overrides = {"spring_tables_on": 1.0, "damper_tables_on": 1.0}
    for field, values in FOUR_SEGMENTS.items():
        overrides.update({f"spring_table_f_{field}[{i}]": v for i, v in enumerate(values, 1)})
    for field, values in DAMPER.items():
        overrides.update({f"damper_table_f_{field}[{i}]": v for i, v in enumerate(values, 1)})
    sheets = recalculate(path, overrides=overrides)
    ps = _edited(convertible)
    frame = sheetsim.simulate(ps)
    diffs = compare_frames(sheets["Simulation"], frame) + compare_summary(sheets["Summary"], sheetsim.summarize(frame))
    bad = [d for d in diffs if not d.worst <= RTOL or d.problem]     # a NaN is bad too
    assert not bad, [(d.name, d.worst, d.problem) for d in bad[:5]]
    header = sheets["Simulation"][0]
    segs = {row[header.index("spring_seg_fl")] for row in sheets["Simulation"][2:]}
    assert segs == {1.0, 2.0, 3.0, 4.0}                                   # LibreOffice read every segment
    assert sheetsim.summarize(frame)["roll_at_contact_deg"] != sheetsim.summarize(
        sheetsim.simulate(convertible))["roll_at_contact_deg"]


def test_the_stability_check_names_the_steepest_segment(convertible, capsys):
    ps = convertible.copy()
    ps.tables["spring_table_f"] = {"deflection": [-0.1, 0.0, 0.1, 0.12], "force": [-2000.0, 0.0, 2000.0, 4.0e6]}
    with pytest.raises(ParamError) as err:
        ps.with_values(spring_tables_on=1)
    text = str(err.value)
    k, m, c = (4.0e6 - 2000.0) / (0.12 - 0.1), convertible["m_wheel_f"], convertible["c_t_f"]
    k_total = k + convertible["k_tyre_f"]
    limit = 4 * m / (c + math.sqrt(c * c + 4 * m * k_total))
    assert "spring_table_f segment 3 (rows 3-4, convertible.toml:" in text
    assert f"= {k:g} N/m" in text and f"need dt < {limit:.4g} s" in text and text.endswith("(lower dt or spring_table_f segment 3)")
    assert ps.with_values(spring_tables_on=0)["spring_tables_on"] == 0             # off: the trilinear curve is checked
    # a damper table's steepest segment, plus the front stop's extra c_t_f - c_n_f
    ps = convertible.copy()
    ps.tables["damper_table_r"] = {"velocity": [-1.0, 0.0, 0.001, 1.0], "force": [-1000.0, 0.0, 40.0, 1500.0]}
    with pytest.raises(ParamError, match=r"damper_table_r segment 2 \(rows 2-3, convertible.toml:\d+\) = 40000 N s/m .* "
                                         r"reverses the travel speed"):
        ps.with_values(damper_tables_on=1)
    assert main(["run", "--set", "spring_tables_on=1", "--set", "dt=0.006"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "dt = 0.006 s (--set)" in err
    assert "spring_table_f segment 4 (rows 4-5, convertible.toml:" in err


@pytest.mark.parametrize("table, rows, expect", [
    ("spring_table_f", {"deflection": [-0.1, 0.1, 0.05], "force": [-1.0, 1.0, 2.0]}, r"row 3 deflection = 0.05: the deflection must increase"),
    ("spring_table_r", {"deflection": [-0.1, 0.0, 0.1], "force": [0.0, 10.0, 5.0]}, r"row 3 force = 5: the force must not fall"),
    ("damper_table_f", {"velocity": [0.1, 1.0], "force": [0.0, 10.0]}, r"its velocity runs from 0.1 to 1; it must include zero speed"),
    ("damper_table_r", {"velocity": [0.0], "force": [0.0]}, r"needs at least 2 rows"),
])
def test_bad_tables_are_one_line_errors_naming_file_and_line(tmp_path, table, rows, expect, capsys):
    key = next(iter(rows))
    path = tmp_path / "mine.toml"
    path.write_text(f'vehicle = "suv"\n\n[tables.{table}]\n{key} = {rows[key]}\nforce = {rows["force"]}\n')
    with pytest.raises(ParamError, match=rf"table {table} \({path}:3\).*{expect}"):
        load_toml_params(path)
    assert main(["run", "--params", str(path)]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


# ------------------------------------------------------------------------ damper tables

def test_leaving_the_damper_table_is_reported(capsys):
    ps = load_params("suv", sets={"damper_tables_on": 1})
    s = sheetsim.summarize(sheetsim.simulate(ps))
    assert s["damper_table_left_time_s"] is not None and s["damper_table_left_time_s"] < s["ground_contact_time_s"]
    # the templates' tables end at +-1 m/s: the excursion is the largest speed less 1 m/s
    assert s["damper_speed_beyond_table_m_s"] == pytest.approx(s["max_wheel_speed_m_s"] - 1.0, rel=0, abs=1e-12)
    assert s["max_wheel_speed_m_s"] > 4.0                                  # the paper's 'over 4 m/s'
    line = next(l for l in format_summary(s, ps).splitlines() if "damper tables" in l)
    assert f"left their velocity range at {s['damper_table_left_time_s']:.3f} s" in line
    assert f"largest suspension speed {s['max_wheel_speed_m_s']:.2f} m/s against -1 to 1 m/s (front)" in line
    assert main(["run", "--vehicle", "suv", "--set", "damper_tables_on=1"]) == 0
    assert "left their velocity range" in capsys.readouterr().out
    off = sheetsim.summarize(sheetsim.simulate(load_params("suv")))
    assert off["damper_table_left_time_s"] is None and off["damper_speed_beyond_table_m_s"] == 0.0
    assert "damper tables" not in format_summary(off, load_params("suv"))
    # a table that covers the run's speeds is not left
    wide = ps.copy()
    for a in "fr":
        wide.tables[f"damper_table_{a}"] = linear_damper_table(wide.values, a, v_max=10.0)
    s = sheetsim.summarize(sheetsim.simulate(wide.validate()))
    assert s["damper_table_left_time_s"] is None and s["damper_speed_beyond_table_m_s"] == 0.0
    assert "stayed within them" in format_summary(s, wide)


def test_hold_and_linear_differ_only_beyond_the_last_point():
    ps = load_params("suv", sets={"damper_tables_on": 1})
    linear = sheetsim.simulate(ps)
    hold = sheetsim.simulate(ps.with_values(damper_extrapolate="hold"))
    sv_prev = np.vstack([np.zeros(4), linear[[f"sv_{c}" for c in CORNERS]].to_numpy()[:-1]])
    outside = (np.abs(sv_prev) > 1.0).any(axis=1)
    first_out = int(np.flatnonzero(outside)[0])
    differ = np.flatnonzero((linear.to_numpy() != hold.to_numpy()).any(axis=1))
    assert differ[0] == first_out                                         # identical up to the first speed beyond it
    assert np.array_equal(linear.iloc[:first_out].to_numpy(), hold.iloc[:first_out].to_numpy())
    # in the hold run, beyond the table the damper gives its end force exactly; inside, the table
    for c in CORNERS:
        c_n = ps["c_n_f"] if c[0] == "f" else ps["c_n_r"]
        v = np.concatenate([[0.0], hold[f"sv_{c}"].to_numpy()[:-1]])
        curve = hold[f"damper_curve_{c}"].to_numpy()
        assert np.array_equal(curve[v > 1.0], np.full((v > 1.0).sum(), c_n))
        assert np.array_equal(curve[v < -1.0], np.full((v < -1.0).sum(), -c_n))
        inside = np.abs(v) <= 1.0
        assert np.allclose(curve[inside], c_n * v[inside], rtol=1e-12, atol=1e-12)
    assert (np.abs(sv_prev[:, 0]) > 1.0).any()
    assert sheetsim.summarize(hold)["roll_at_contact_deg"] != sheetsim.summarize(linear)["roll_at_contact_deg"]


# ------------------------------------------------------------------------ a hull per vehicle

@pytest.mark.parametrize("vehicle", VEHICLES)
def test_every_hull_is_above_the_ground_and_inside_the_body_outline(vehicle):
    ps = load_params(vehicle)
    p = derived_values(ps)
    ground = -(ps["tyre_radius"] + ps["h_cg"])                            # ride height: the ground, from the c.g.
    front = ps["a_cg"] + ps["front_overhang"]
    rear = front - ps["body_length"]
    half = ps["body_width"] / 2
    for name in ("body_points", "rear_points"):
        t = ps.tables[name]
        for k, (x, y, z) in enumerate(zip(t["x"], t["y"], t["z"]), 1):
            assert z > ground + 0.15, f"{name} {k}: {z + p['z_start']:.3f} m above the ground"
            assert rear <= x <= front and abs(y) <= half, f"{name} {k} ({x}, {y}) outside the outline"
    hull = ps.tables["body_points"]
    assert len(hull["x"]) == 12                                            # the same count in every template
    assert {f: v[-6:] for f, v in hull.items()} == ps.tables["rear_points"]  # the rear points are on the hull
    assert ps.tables["rear_points"]["x"][0] - rear < 0.1                  # the rear points are at the rear
    assert front - max(hull["x"]) < 0.1                                   # and the hull reaches the front


def test_the_suv_has_its_own_hull_not_a_cars():
    suv, car = (load_params(v).tables["body_points"] for v in ("suv", "convertible"))
    assert suv != car
    lowest = min(suv["z"]) + load_params("suv")["tyre_radius"] + load_params("suv")["h_cg"]
    assert lowest > 0.45                                                  # an SUV's bumpers, not a car's sills


# ------------------------------------------------------------------------ first body contact

def _first_contacts(df, n):
    pen = df[[f"bp_pen_{k}" for k in range(1, n + 1)]].to_numpy()
    rows = [int(np.flatnonzero(pen[:, k] >= 0)[0]) if (pen[:, k] >= 0).any() else None for k in range(n)]
    return rows


@pytest.mark.parametrize("speed", [78.9, 100.0])
def test_with_the_sliding_phase_on_the_first_body_contact_is_the_earliest_of_any_hull_point(speed):
    ps = load_params("convertible", sets={"speed_kmh": speed, "slide_on": 1})
    df = sheetsim.simulate(ps)
    s = sheetsim.summarize(df)
    n = len(ps.tables["body_points"]["x"])
    rows = _first_contacts(df, n)
    first = min(r for r in rows if r is not None)
    assert s["first_body_contact_time_s"] == df.t.iloc[first]
    assert s["first_body_contact_point"] == rows.index(first) + 1
    assert s["roll_at_first_body_contact_deg"] == df.roll_deg.iloc[first]
    assert s["pitch_at_first_body_contact_deg"] == df.pitch_deg.iloc[first]
    assert s["first_body_contact_time_s"] <= s["ground_contact_time_s"]
    assert df[[f"bp_n_{k}" for k in range(1, n + 1)]].iloc[first:first + 2].to_numpy().max() > 0   # a force
    if speed == 100.0:
        # the lower rear-right bumper corner grazes the floor at launch, a wheel still down
        assert s["first_body_contact_point"] == 12 and s["first_body_contact_time_s"] < s["ramp_exit_time_s"] + 0.05
        assert s["first_body_contact_time_s"] < s["ground_contact_time_s"] - 0.5
        # it does not start the sliding phase: that begins at first ground contact
        contact = int(round(s["ground_contact_time_s"] / ps["dt"]))
        assert int(np.flatnonzero(df.sliding.to_numpy() == 1)[0]) == contact      # the landing, not the graze
        assert df.x_slide_start.iloc[-1] == df.x.iloc[contact]


@pytest.mark.parametrize("vehicle, speed", [("convertible", 100.0), ("midsize", 100.0), ("suv", 80.0)])
def test_the_first_body_contact_means_the_same_with_the_sliding_phase_on_as_off(vehicle, speed):
    off = sheetsim.summarize(sheetsim.simulate(load_params(vehicle, sets={"speed_kmh": speed})))
    on = sheetsim.summarize(sheetsim.simulate(load_params(vehicle, sets={"speed_kmh": speed, "slide_on": 1})))
    keys = ("first_body_contact_time_s", "first_body_contact_point", "roll_at_first_body_contact_deg",
            "pitch_at_first_body_contact_deg")
    # the time and the point exactly; the angles to round-off (with an extension on, the force
    # sums add left and right first, docs/model.md §10)
    assert [off[k] for k in keys[:2]] == [on[k] for k in keys[:2]] and off[keys[0]] is not None
    assert [on[k] for k in keys[2:]] == pytest.approx([off[k] for k in keys[2:]], rel=1e-12)
    if vehicle == "suv":      # no hull point touches before the landing: the first contact is the landing
        assert off["first_body_contact_time_s"] == off["ground_contact_time_s"] == on["ground_contact_time_s"]
        assert on["roll_at_contact_deg"] == pytest.approx(off["roll_at_contact_deg"], rel=1e-12)


# sha256 of the summary values (JSON, sorted keys) of the keys that existed before this work,
# recorded from the code before it: with slide_on off nothing the summary said has changed
SUMMARY_BEFORE = {
    "convertible": "f5b43c793d7de0eeaa1b66a7ff8dcf19629260c26dcebb0db8e1b0b2b021a2b8",
    "midsize": "2775247182da2627a47a03cce484e4dfbda4ad82d316377e745e206076872ccb",
    "suv": "fe2f5f6724e10f9228e32606d7bdcbbe187f015c56820e58543936c045f4fb2c",
}
KEYS_BEFORE = ("contact_point", "final_roll_deg", "ground_contact_time_s", "max_wheel_speed_m_s", "model_valid_until_s",
               "off_ramp_sideways_time_s", "peak_roll_rate_on_ramp_deg_s", "pitch_at_contact_deg", "ramp_exit_time_s",
               "rear_exit_time_s", "rest_time_s", "rest_x_m", "rest_y_m", "roll_at_contact_deg", "roll_at_exit_deg",
               "roll_rate_at_exit_deg_s", "sliding_distance_m", "stop_time_fl_s", "stop_time_fr_s", "stop_time_rl_s",
               "stop_time_rr_s", "stops_reached")


@pytest.mark.parametrize("vehicle", VEHICLES)
def test_with_the_sliding_phase_off_the_summary_is_unchanged(vehicle, paper_runs):
    s = sheetsim.summarize(paper_runs[vehicle])
    before = {k: s[k] for k in KEYS_BEFORE}
    assert hashlib.sha256(json.dumps(before, sort_keys=True).encode()).hexdigest() == SUMMARY_BEFORE[vehicle]
    # the bundled hulls do not touch the ground before the landing at the test speeds
    assert s["first_body_contact_time_s"] == s["ground_contact_time_s"]


def test_the_readable_summary_says_when_the_body_touched_first(capsys):
    assert main(["run", "--set", "speed_kmh=100"]) == 0
    line = next(l for l in capsys.readouterr().out.splitlines() if "first body contact" in l)
    assert "(hull point 12)" in line and "before the first ground contact" in line


@pytest.mark.parametrize("sets", [{}, {"slide_on": 1, "t_end": 2.0},
                                  {"spring_tables_on": 1, "damper_tables_on": 1, "damper_extrapolate": 1},
                                  {"tyre_limit": 1}])
def test_the_batch_kernel_ending_runs_early_gives_every_new_item_as_the_full_run(sets):
    """model_valid's claim: after it falls to 0 no summary item changes (the kernel stops)."""
    ps = load_params("convertible", sets=sets)
    rows = [{"speed_kmh": v} for v in (75.0, 90.0, 100.0)]
    table = kernel_summaries(ps, rows, engine="python")
    model = sheetsim.simulate(ps.with_values(t_end=0.01)).attrs["model"]
    for row, got in zip(rows, table.to_dict("records")):
        want = sheetsim.summarize(sheetsim.simulate(ps.with_values(**row)))
        assert as_summary(got, model) == want
        assert want["first_body_contact_time_s"] is not None


# ------------------------------------------------------------------------ the stiff tyre limit

def test_beyond_p_max_the_stiff_tyre_is_k_tyre_then_the_damped_rim(convertible):
    ps = convertible.with_values(tyre_limit="stiff")
    df = sheetsim.simulate(ps)
    for c in CORNERS:
        a = c[0]
        pen, fz = df[f"pen_{c}"].to_numpy(), df[f"tyre_fz_{c}"].to_numpy()
        k, pmax, k_rim, mw = ps[f"k_tyre_{a}"], ps[f"p_max_{a}"], ps[f"k_rim_{a}"], ps[f"m_wheel_{a}"]
        approach = df[f"slope_{c}"].to_numpy() * df[f"vwx_{c}"].to_numpy() - df[f"vwz_{c}"].to_numpy()
        rim = k_rim * (pen - pmax) + 2 * ps["rim_damping_ratio"] * np.sqrt(k_rim * mw) * approach
        want = np.where(pen <= 0, 0.0, np.where(pen < pmax, k * pen, k * pmax + np.maximum(0, rim)))
        # (times the part of the step before the lip: step_events auto is fraction with this law)
        assert np.array_equal(fz, want * df[f"lip_share_{c}"].to_numpy())
        beyond = pen >= pmax
        assert (fz[beyond] >= k * pmax * df[f"lip_share_{c}"].to_numpy()[beyond] - 1e-9).all()     # never pulls
    assert (df.pen_fl > ps["p_max_f"]).sum() > 10                         # the rim was reached
    assert ps["k_rim_f"] == 10 * ps["k_tyre_f"] and ps["rim_damping_ratio"] == 1.0


def test_the_damped_rim_takes_the_approach_speed_the_elastic_one_returns_it(convertible):
    """The front-left wheel's rim strike on the ramp's second stage: the wheel's speed into the
    surface when the rim is reached and when it leaves it (pen back through p_max), as a
    coefficient of restitution: about 0 critically damped, large undamped."""
    def restitution(zeta):
        df = sheetsim.simulate(convertible.with_values(tyre_limit="stiff", rim_damping_ratio=zeta, t_end=0.3))
        on = (df.pen_fl >= convertible["p_max_f"]).to_numpy()
        start = int(np.argmax(on))
        end = start + int(np.argmax(~on[start:]))
        approach = (df.slope_fl * df.vwx_fl - df.vwz_fl).to_numpy()
        return -approach[end] / approach[start]
    assert restitution(1.0) < 0.2 < 0.5 < restitution(0.0)


def _roll(vehicle, law, dt):
    return sheetsim.summarize(sheetsim.simulate(load_params(vehicle, sets={"tyre_limit": law, "dt": dt})))[
        "roll_at_contact_deg"]


@pytest.mark.parametrize("vehicle", VEHICLES)
def test_the_stiff_tyre_limit_converges_as_dt_halves(vehicle):
    stiff = [_roll(vehicle, "stiff", dt) for dt in (0.001, 0.0005, 0.00025)]
    d1, d2 = abs(stiff[1] - stiff[0]), abs(stiff[2] - stiff[1])
    # with the damped rim, 1 -> 0.5 -> 0.25 ms moves roll at contact by 0.01-0.3 degrees
    # (226.26, 226.39, 226.46; 217.13, 217.44, 217.44; 188.13, 188.38, 188.49)
    assert d1 < 0.5 and d2 < 0.5
    paper = [_roll(vehicle, "paper", dt) for dt in (0.001, 0.0005, 0.00025)]
    if vehicle != "suv":                                                  # the paper's law: 11-14, then 6-7 degrees
        assert abs(paper[1] - paper[0]) > 10 and abs(paper[2] - paper[1]) > 5
        assert max(d1, d2) < abs(paper[2] - paper[1]) / 10


def test_k_rim_beyond_the_stability_limit_is_refused_naming_it(capsys):
    assert main(["run", "--set", "tyre_limit=stiff", "--set", "rim_damping_ratio=0", "--set", "k_rim_f=2e8"]) == 2
    err = capsys.readouterr().err.strip()
    m, c, k = 35.0, 8000.0, 2.0e6 + 2.0e8
    limit = 4 * m / (c + math.sqrt(c * c + 4 * m * k))
    assert len(err.splitlines()) == 1
    assert "k_rim_f = 2e+08 N/m (tyre_limit stiff)" in err and f"need dt < {limit:.4g} s" in err
    assert err.endswith("(lower dt or k_rim_f)")
    # critically damped, the same rim's damper (2 sqrt(k_rim m_wheel)) is what fails first
    assert main(["run", "--set", "tyre_limit=stiff", "--set", "k_rim_f=2e8"]) == 2
    err = capsys.readouterr().err.strip()
    c = 8000.0 + 2 * math.sqrt(2.0e8 * m)
    limit = 4 * m / (c + math.sqrt(c * c + 4 * m * k))
    assert f"need dt < {limit:.4g} s" in err and err.endswith("(lower dt or rim_damping_ratio)")
    assert "plus the rim's 1.673e+05 N s/m (rim_damping_ratio = 1 (simulation.toml:" in err
    assert main(["run", "--set", "k_rim_f=2e8"]) == 0                    # the paper's limit does not use it
    capsys.readouterr()
    assert main(["run", "--set", "tyre_limit=soft"]) == 2
    assert "tyre_limit = 'soft' (--set): expected paper (0) or stiff (1)" in capsys.readouterr().err
    assert load_params(sets={"tyre_limit": "STIFF", "damper_extrapolate": "hold"}).values["damper_extrapolate"] == 1.0


def test_dt_study_under_the_stiff_law_finds_nothing_the_timestep_dominates(capsys):
    assert main(["run", "--dt-study", "--json", "--vehicle", "midsize", "--set", "tyre_limit=stiff"]) == 0
    study = json.loads(capsys.readouterr().out)
    roll = study["roll_at_contact_deg"]["values"]
    assert abs(roll[2] - roll[1]) < abs(roll[1] - roll[0]) < 1.0
    assert pd.notna(study["roll_at_contact_deg"]["extrapolated"])
