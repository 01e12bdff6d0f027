"""Extensions beyond the paper: off, the paper configuration to the bit; on, each with its
own invariant and workbook/evaluator agreement after a LibreOffice recalculation."""
from __future__ import annotations

import hashlib
import re

import numpy as np
import pytest

import sheetsim
from sheetsim.engine import derived_values
from sheetsim.params import load_params
from sheetsim.recalc import recalculate
from sheetsim.workbook.verify import RTOL, compare_frames, compare_summary
from sheetsim.workbook import write_workbook

from helpers import flat_ground, symmetric

# sha256 of the paper configuration's columns, recorded before the extensions existed
PAPER_HASHES = {
    "convertible": "5a85efb395b537a961300e3f1a48e496f02fc9e2df313faffe5d540f450b5a63",
    "midsize": "69dfc9f42839287f868b62fb62d39fa58cc87aa500de82f88dfc24dde2e32769",
    "suv": "d88dc609187dd40b47ede94efc86d293228cbd5f416601f2636a08aa70fb2172",
}
# columns added since (extensions, and our own events and outputs): not among the recorded ones
EXTENSION_COLUMN = re.compile(r"^(arch_|rolling_fx_|aero_|vwy_|fric_|omega_|yaw|sin_yaw|cos_yaw|euler_[pqr]|e[xy]_[xyz]$|(moment|alpha)_b_|off_ramp_sideways|arm_|bp_|at_rest|sliding|"
                              r"[xy]_slide_start|slide_distance|f_[xyz]_total|moment_[xyz]_total|ext_fa_|body_ext_fa|f_axial_total|"
                              r"front_on_strip_seen|model_valid|spring_(seg|rate|at|curve)_|damper_(seg|rate|at|v|curve)_|"
                              r"damper_beyond|damper_table_left|body_(max_pen|lowest|contact)|"
                              r"lip_share_|stop_share_|(exit|contact|touch)_(share|t|roll_deg|pitch_deg|roll_rate_deg|yaw_deg|y)$)")


@pytest.mark.parametrize("vehicle", sorted(PAPER_HASHES))
def test_every_switch_off_is_the_paper_configuration_to_the_bit(vehicle):
    frame = sheetsim.simulate(load_params(vehicle))
    paper = [c for c in frame.columns if not EXTENSION_COLUMN.match(c)]
    assert len(paper) == 167
    assert hashlib.sha256(frame[paper].to_numpy().tobytes()).hexdigest() == PAPER_HASHES[vehicle]


def test_drag_alone_decelerates_a_free_body_at_half_rho_cd_a_v2_over_m(convertible):
    ps = symmetric(flat_ground(convertible, initial_height=5.0, t_end=0.5, aero_on=1.0))
    df = sheetsim.simulate(ps)
    p = derived_values(ps)
    assert df.pitch.abs().max() < 1e-12                       # level: the drag acts through the c.g.
    cd0 = ps.tables["aero"]["cd"][ps.tables["aero"]["pitch_deg"].index(0.0)]
    v_prev = df.vx.to_numpy()[:-1]
    expected = -0.5 * ps["air_density"] * cd0 * ps["frontal_area"] * v_prev ** 2 / p["mass"]
    assert np.allclose(df.ax.to_numpy()[1:], expected, rtol=1e-12, atol=0)
    assert df.vx.iloc[-1] < df.vx.iloc[0] - 0.05


def test_aero_lowers_pitch_rate_in_flight(convertible):
    """The paper: air resistance would reduce the upward pitching velocity while airborne."""
    off = sheetsim.simulate(convertible)
    on = sheetsim.simulate(convertible.with_values(aero_on=1.0))
    flight = (off.airborne == 1) & (off.ground_contact == 0)
    late = flight & (off.t > off.t[flight].min() + 0.3)
    assert (on.pitch_rate_deg[late] < off.pitch_rate_deg[late]).all()
    assert on.vx.iloc[-1] < off.vx.iloc[-1]


def test_rolling_resistance_alone_slows_the_car_at_mu_g(convertible):
    mu = 0.015
    df = sheetsim.simulate(flat_ground(convertible, t_end=1.0, rr_coefficient=mu))
    assert df.ax.iloc[0] == pytest.approx(-mu * convertible["g"], rel=1e-12)
    dv = df.vx.iloc[0] - df.vx.iloc[-1]
    assert dv / df.t.iloc[-1] == pytest.approx(mu * convertible["g"], rel=0.01)


def test_arch_contact_acts_only_past_its_clearance(convertible):
    ps = convertible.with_values(arch_on=1.0, arch_clearance_f=0.105)
    on = sheetsim.simulate(ps)
    off = sheetsim.simulate(convertible)
    s, sv_prev = on.s_fl.to_numpy(), np.concatenate([[0.0], on.sv_fl.to_numpy()[:-1]])
    want = np.where(s > 0.105, np.maximum(0.0, ps["k_arch"] * (s - 0.105) + ps["c_arch"] * sv_prev), 0.0)
    assert np.allclose(on.arch_fl.to_numpy()[1:], want[1:], rtol=1e-12, atol=1e-9)
    assert (on.arch_fl > 0).any() and (on.arch_fr == 0).all()
    assert on.s_fl.max() < off.s_fl.max()                     # the arch limits the travel


# the normal force of every contact (tyre, wheel/arch, arm/ramp, body/ground); their
# components along ground axes (tyre_fa_c, arm_fx_c, bp_fx_k, ...) are signed
CONTACT_FORCE = re.compile(r"^(tyre_fz_|arch_|arm_fz_|bp_n_)")


@pytest.mark.parametrize("vehicle", sorted(PAPER_HASHES))
def test_contacts_only_push(vehicle):
    """With every contact switched on (arch, arm, body/ground) no contact force is below 0
    in any row; the arch's damping term, k_arch*over + c_arch*sv[-1], goes negative as the
    wheel pulls away (the SUV's front left reached -1425 N), and MAX(0, ...) holds it at 0."""
    ps = load_params(vehicle).with_values(arch_on=1.0, arm_on=1.0, slide_on=1.0)
    df = sheetsim.simulate(ps)
    forces = [c for c in df.columns if CONTACT_FORCE.match(c)]
    assert len(forces) == 4 + 4 + 2 + len(ps.tables["body_points"]["x"])
    assert (df[forces].to_numpy() >= 0).all()
    assert (df[[f"tyre_fz_{c}" for c in ("fl", "fr", "rl", "rr")]].to_numpy() > 0).any()
    assert (df[[c for c in forces if c.startswith("bp_n_")]].to_numpy() > 0).any()     # the landing
    held = 0
    for c in ("fl", "fr", "rl", "rr"):
        over = df[f"s_{c}"].to_numpy() - ps[f"arch_clearance_{c[0]}"]
        sv_prev = np.concatenate([[0.0], df[f"sv_{c}"].to_numpy()[:-1]])
        pulling = (over > 0) & (ps["k_arch"] * over + ps["c_arch"] * sv_prev < 0)
        assert (df[f"arch_{c}"].to_numpy()[pulling] == 0).all()
        held += pulling.sum()
        assert (df[f"arch_{c}"].to_numpy()[(over > 0) & ~pulling] > 0).all()
    assert held > 0                                   # the clamp binds: without it a force pulls


def test_extension_forces_go_through_the_parts_they_act_on(convertible):
    """Along the suspension path a force at a wheel (rolling resistance, friction) or through its
    arm is that wheel's, and one on the body (aero, ground) the body's alone: the body's
    forces have no other part along e_z than f_axial_total, its acceleration along e_z is
    f_axial_total/m_body, and each wheel's equation carries its part (docs/model.md §10)."""
    ps = convertible.with_values(friction_on=1.0, rr_coefficient=0.012, arm_on=1.0, aero_on=1.0, slide_on=1.0)
    df = sheetsim.simulate(ps)
    p = derived_values(ps)
    ez = df[["ez_x", "ez_y", "ez_z"]].to_numpy()
    force = df[["f_x_total", "f_y_total", "f_z_total"]].to_numpy()
    acc = df[["ax", "ay", "az"]].to_numpy() + [0.0, 0.0, ps["g"]]
    f_axial, scale = df.f_axial_total.to_numpy(), np.abs(force).max()
    assert np.allclose((force * ez).sum(axis=1), f_axial, rtol=0, atol=1e-9 * scale)
    assert np.allclose((acc * ez).sum(axis=1), f_axial / p["m_body"], rtol=0, atol=1e-9 * scale / p["m_body"])
    body = df.aero_fx * df.ez_x + df.aero_fz * df.ez_z
    for k in range(1, len(ps.tables["body_points"]["x"]) + 1):
        body += df[f"bp_fx_{k}"] * df.ez_x + df[f"bp_fy_{k}"] * df.ez_y + df[f"bp_n_{k}"] * df.ez_z
    assert np.allclose(f_axial - df.f_axial, body, rtol=0, atol=1e-9 * scale)
    for c in ("fl", "fr", "rl", "rr"):
        along = ((df[f"rolling_fx_{c}"] + df[f"fric_fx_{c}"]) * df.ez_x + df[f"fric_fy_{c}"] * df.ez_y
                 + df[f"fric_fz_{c}"] * df.ez_z)
        if c in ("fl", "fr"):
            along += df[f"arm_fx_{c}"] * df.ez_x + df[f"arm_fz_{c}"] * df.ez_z
            assert np.allclose(df[f"ext_fa_{c}"] + df[f"arm_fa_{c}"], along, rtol=0, atol=1e-9 * scale)
        else:
            assert np.allclose(df[f"ext_fa_{c}"], along, rtol=0, atol=1e-9 * scale)
        m_w = ps[f"m_wheel_{c[0]}"]
        inertia = m_w * (df[f"sa_{c}"] + df.body_axial_acc + df[f"rot_acc_{c}"])
        assert np.allclose(inertia, df[f"tyre_fa_{c}"] + along - df[f"susp_{c}"], rtol=0, atol=1e-9 * scale)
    assert np.abs(df.ext_fa_rr).max() > 1000.0          # the friction's part along the path, once the car rolls
    assert np.abs(body).max() > 1000.0                  # the landing's, on the body


def test_tyre_friction_is_regularised_coulomb_on_the_lateral_slip(convertible):
    ps = convertible.with_values(friction_on=1.0)
    df = sheetsim.simulate(ps)
    mu, eps = ps["mu_tyre"], ps["tyre_v_eps"]
    for c in ("fl", "fr", "rl", "rr"):
        n = df[f"tyre_fz_{c}"].to_numpy() * np.sqrt(1 + df[f"slope_{c}"].to_numpy() ** 2)
        f, v = df[f"fric_f_{c}"].to_numpy(), df[f"fric_v_{c}"].to_numpy()
        assert (np.abs(f) <= mu * n * (1 + 1e-12) + 1e-9).all()              # never beyond Coulomb
        assert np.allclose(f, -mu * n * v / np.maximum(np.abs(v), eps), rtol=1e-12, atol=1e-9)
        sliding = np.abs(v) > eps
        assert np.allclose(np.abs(f[sliding]), mu * n[sliding], rtol=1e-12) and sliding.any()
        # in the contact plane (l . n = 0) and at right angles to the wheel's rolling line
        # e_y x n (l . (e_y x n) = 0), on the axle's side (l . e_y > 0)
        lx, ly, lz = (df[f"fric_l{a}_{c}"].to_numpy() for a in "xyz")
        assert np.allclose(lx * lx + ly * ly + lz * lz, 1.0, rtol=1e-12)
        slope = df[f"slope_{c}"].to_numpy()
        assert np.allclose(-slope * lx + lz, 0.0, atol=1e-12)
        ey = np.stack([df[f"ey_{a}"].to_numpy() for a in "xyz"], axis=1)
        n = np.stack([-slope, np.zeros_like(slope), np.ones_like(slope)], axis=1)
        rolling = np.cross(ey, n)
        l_ = np.stack([lx, ly, lz], axis=1)
        assert np.allclose((l_ * rolling).sum(axis=1), 0.0, atol=1e-12)
        assert ((l_ * ey).sum(axis=1) > 0).all()
    assert (df.fric_f_fr != 0).any()


@pytest.mark.parametrize("vehicle", sorted(PAPER_HASHES))
def test_bundled_vehicles_stay_on_the_ramp_strip(vehicle):
    df = sheetsim.simulate(load_params(vehicle))
    assert sheetsim.summarize(df)["off_ramp_sideways_time_s"] is None
    assert (df.front_on_strip_seen == 1).all()         # on the strip from t = 0 (the wheel starts at the toe)


def test_ramp_side_wheel_sliding_off_sideways_is_reported(convertible):
    # the ramp offset so the front-left wheel runs 50 mm inside the strip's inner edge
    df = sheetsim.simulate(convertible.with_values(ramp_offset_y=0.2))
    moved = sheetsim.summarize(df)
    assert moved["off_ramp_sideways_time_s"] is not None
    assert 0 < moved["off_ramp_sideways_time_s"] < moved["ramp_exit_time_s"]
    row = int(round(moved["off_ramp_sideways_time_s"] / convertible["dt"]))
    assert df.on_ramp_fl.iloc[row - 1] == 1 and df.on_ramp_fl.iloc[row] == 0    # it was on, and left
    assert (df.front_on_strip_seen == 1).all()


@pytest.mark.parametrize("offset", [100.0, -0.3])
def test_a_car_that_misses_the_ramp_never_slides_off_it(convertible, offset):
    """The front wheel is beside the strip from t = 0 (far outside, or inboard of it): it has
    never been on the strip, so it cannot leave it sideways."""
    df = sheetsim.simulate(convertible.with_values(ramp_offset_y=offset))
    assert (df.on_ramp_fl == 0).all() and (df.front_on_strip_seen == 0).all()
    assert (df.off_ramp_sideways == 0).all()
    assert sheetsim.summarize(df)["off_ramp_sideways_time_s"] is None


def test_arm_contact_pushes_along_the_ramp_normal_only_when_inside(convertible):
    ps = convertible.with_values(arm_on=1.0)
    df = sheetsim.simulate(ps)
    for c in ("fl", "fr"):
        inside = (df[f"arm_on_ramp_{c}"] > 0) & (df[f"arm_pen_{c}"] > 0)
        assert np.allclose(df[f"arm_fz_{c}"][inside], ps["k_arm"] * df[f"arm_pen_{c}"][inside], rtol=1e-12)
        assert (df[f"arm_fz_{c}"][~inside] == 0).all()
        assert np.allclose(df[f"arm_fx_{c}"], -df[f"arm_slope_{c}"] * df[f"arm_fz_{c}"], rtol=0, atol=1e-9)
    assert (df.arm_fz_fl > 0).any() and (df.arm_fz_fr == 0).all()    # only the ramp-side arm meets the ramp
    # a second load path into the body: the car rolls further (the paper's argument)
    assert (sheetsim.summarize(df)["roll_at_contact_deg"]
            > sheetsim.summarize(sheetsim.simulate(convertible))["roll_at_contact_deg"])


def _flat_roof(ps):
    """The convertible's hull with its four highest points (windscreen header, roll-over bar)
    replaced by a flat roof 0.85 m above the c.g., at x = 1.0 and -1.4: a car that rests
    level on four points straddling its c.g. (the template's hull tips onto the bonnet)."""
    hull = {f: list(v) for f, v in ps.tables["body_points"].items()}
    top = sorted(range(len(hull["z"])), key=lambda k: -hull["z"][k])[:4]
    for k, (x, y) in zip(sorted(top), [(1.0, 0.65), (1.0, -0.65), (-1.4, 0.65), (-1.4, -0.65)]):
        hull["x"][k], hull["y"][k], hull["z"][k] = x, y, 0.85
    out = ps.copy()
    out.tables["body_points"] = hull
    return out.validate(), sorted(top)


@pytest.mark.parametrize("mu", [0.3, 0.5])
def test_a_car_sliding_on_its_roof_stops_after_v2_over_2_mu_g_and_rests_on_its_weight(convertible, mu):
    v0 = 5.0
    base, roof = _flat_roof(convertible)
    assert max(z for k, z in enumerate(base.tables["body_points"]["z"]) if k not in roof) < 0.85
    ps = flat_ground(base, slide_on=1.0, initial_roll=180.0, initial_height=0.33, speed_kmh=v0 * 3.6,
                     t_end=3.0, mu_slide=mu)
    df = sheetsim.simulate(ps)
    s = sheetsim.summarize(df)
    p = derived_values(ps)
    assert s["final_roll_deg"] == pytest.approx(180.0, abs=1e-6)
    assert s["sliding_distance_m"] == pytest.approx(v0 ** 2 / (2 * mu * ps["g"]), rel=0.01)
    assert s["rest_x_m"] - df.x_slide_start.iloc[-1] == pytest.approx(s["sliding_distance_m"], rel=1e-9)
    rest = int(round(s["rest_time_s"] / ps["dt"]))
    n = len(ps.tables["body_points"]["x"])
    normal = df[[f"bp_n_{k}" for k in range(1, n + 1)]].sum(axis=1).to_numpy()
    assert normal[-1] == pytest.approx(p["mass"] * ps["g"], rel=1e-9)          # the roof carries the car
    assert np.abs(df.vx.to_numpy()[rest:]).max() < ps["rest_speed"]
    # and on its four roof points (x = 1.0 and -1.4) in moment balance about the c.g. with the
    # body's weight there and each wheel's at its axle: the wheels hang from their suspensions
    front = sum(df[f"bp_n_{k + 1}"].iloc[-1] for k in roof if ps.tables["body_points"]["x"][k] > 0)
    rear = sum(df[f"bp_n_{k + 1}"].iloc[-1] for k in roof if ps.tables["body_points"]["x"][k] < 0)
    wheels = 2 * ps["m_wheel_f"] * ps["g"] * ps["a_cg"] - 2 * ps["m_wheel_r"] * ps["g"] * p["b_cg"]
    assert front * 1.0 - rear * 1.4 == pytest.approx(wheels, rel=0.02)
    assert normal[-1] == pytest.approx(front + rear, rel=1e-12)                 # and on nothing else


@pytest.mark.parametrize("switches", [{"aero_on": 1.0}, {"rr_coefficient": 0.012}, {"friction_on": 1.0}, {"arm_on": 1.0},
                                      {"slide_on": 1.0},
                                      {"arch_on": 1.0, "arch_clearance_f": 0.105, "arch_clearance_r": 0.09},
                                      {"tyre_limit": 1.0}, {"damper_tables_on": 1.0, "damper_extrapolate": 1.0},
                                      {"step_events": 1.0, "damper_tables_on": 1.0},
                                      {"yaw_on": 1.0}, {"friction_on": 1.0, "yaw_on": 1.0},
                                      {"friction_on": 1.0, "yaw_on": 1.0, "step_events": 1.0, "tyre_limit": 1.0}])
def test_switches_on_agree_with_libreoffice(switches, workbook_dir, convertible):
    path = workbook_dir / "extensions.xlsx"
    if not path.exists():
        write_workbook(convertible, path, sentinel=-7777.25)
    sheets = recalculate(path, overrides=switches)
    ps = convertible.with_values(**switches)
    frame = sheetsim.simulate(ps)
    diffs = compare_frames(sheets["Simulation"], frame) + compare_summary(sheets["Summary"], sheetsim.summarize(frame))
    bad = [d for d in diffs if not d.worst <= RTOL or d.problem]     # a NaN is bad too
    assert not bad, [(d.name, d.worst, d.problem) for d in bad[:5]]
    if "arch_on" in switches:
        # the arch's MAX(0, ...) binds in LibreOffice too: rows past the clearance with no force
        past = [(frame[f"s_{c}"] > ps[f"arch_clearance_{c[0]}"]) & (frame[f"arch_{c}"] == 0) for c in ("fl", "rr")]
        assert all(p.any() for p in past)
    paper = sheetsim.simulate(convertible)
    if "slide_on" in switches:
        # no hull point touches before the landing (docs/model.md §5.8): the sliding phase
        # changes the run from the landing on, where the body no longer passes through the floor
        # (to round-off: with an extension on the force sums add left and right first, §10)
        assert sheetsim.summarize(frame)["roll_at_contact_deg"] == pytest.approx(
            sheetsim.summarize(paper)["roll_at_contact_deg"], rel=1e-12)
        after = frame.t > sheetsim.summarize(frame)["ground_contact_time_s"] + 0.05
        assert frame.rear_min_z[after].min() > -0.1 > paper.rear_min_z[after].min()
    else:
        changed = sheetsim.summarize(frame)["roll_at_contact_deg"]
        assert changed != sheetsim.summarize(paper)["roll_at_contact_deg"]
