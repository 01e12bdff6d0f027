"""Yaw and drift shown (issue 31 part 6): the summary items at exit and first contact, the
run text (only with yaw_on or friction_on), explain, the lab's yaw-rate channel, the report's
panels and the animation's turned body and c.g. path."""
from __future__ import annotations

import numpy as np
import pytest

import sheetsim
from sheetsim.cli import main
from sheetsim.cli.run import format_summary
from sheetsim.params import load_params
from sheetsim.report.animate import Animation
from sheetsim.report.geometry import Body, frame_geometry, to_ground
from sheetsim.report.plots import plot_run

ON = {"friction_on": 1.0, "yaw_on": 1.0}


@pytest.fixture(scope="module")
def turning():
    ps = load_params("convertible").with_values(**ON)
    return ps, sheetsim.simulate(ps)


def test_yaw_and_drift_items_read_the_row_of_the_event(turning):
    _, df = turning
    s = sheetsim.summarize(df)
    exit_row = int(np.argmax(df.exited.to_numpy() == 1))
    contact = int(np.argmax(df.ground_contact.to_numpy() == 1))
    assert s["yaw_at_exit_deg"] == df.yaw_deg.iloc[exit_row] != 0           # step_events row: the row's value
    assert s["yaw_at_contact_deg"] == df.yaw_deg.iloc[contact] < -10            # nose right, as the reference
    assert s["y_at_contact_m"] == df.y.iloc[contact] < 0                     # drifts right, as the reference


def test_with_step_events_fraction_the_items_are_read_at_the_crossing():
    df = sheetsim.simulate(load_params("convertible").with_values(step_events=1.0, **ON))
    s = sheetsim.summarize(df)
    k = int(np.argmax(df.ground_contact.to_numpy() == 1))
    share = df.contact_share.iloc[k]
    assert 0 < share < 1
    for item, col in (("yaw_at_contact_deg", "yaw_deg"), ("y_at_contact_m", "y")):
        prev, now = df[col].iloc[k - 1], df[col].iloc[k]
        assert s[item] == pytest.approx(prev + share * (now - prev), rel=1e-15)
        assert min(prev, now) <= s[item] <= max(prev, now)


def test_the_paper_configuration_does_not_yaw_and_its_text_stays(convertible):
    s = sheetsim.summarize(sheetsim.simulate(convertible))
    assert s["yaw_at_exit_deg"] == 0 and s["yaw_at_contact_deg"] == 0
    assert "yaw" not in format_summary(s, convertible) and "drift" not in format_summary(s, convertible)


def test_the_run_text_shows_yaw_and_drift_when_the_car_can_turn(turning):
    ps, df = turning
    text = format_summary(sheetsim.summarize(df), ps)
    lines = text.splitlines()
    at = [k for k, line in enumerate(lines) if "yaw at" in line or "drift" in line]
    assert len(at) == 3 and lines[at[0] - 1].startswith("  pitch at contact")
    assert "yaw at contact" in text and " deg" in lines[at[1]] and lines[at[2]].endswith(" m")


def test_explain_names_the_yaw_at_contact(capsys):
    assert main(["explain", "yaw_at_contact_deg"]) == 0
    out = capsys.readouterr().out
    assert "contact_yaw_deg" in out and "ground_contact" in out


def test_the_report_gains_yaw_and_lateral_position_panels(turning, convertible):
    _, df = turning
    titles = [ax.get_title() for ax in plot_run(df).axes]
    assert "Yaw angle" in titles and "Lateral position" in titles
    paper = [ax.get_title() for ax in plot_run(sheetsim.simulate(convertible)).axes]
    assert "Yaw angle" not in paper and "Lateral position" not in paper


def test_drawn_points_are_the_models_points_when_it_yaws(turning):
    ps, df = turning
    body = Body.of(ps)
    for i in (300, 700, 1000):
        row = df.iloc[i]
        assert abs(row.yaw) > 0.01
        g = to_ground({k: row[k] for k in ("x", "y", "z", "roll", "pitch", "yaw")}, body.rear)
        for k in range(len(body.rear)):
            assert g[k, 1] == pytest.approx(row[f"rear_y_{k + 1}"], abs=1e-12)
            assert g[k, 2] == pytest.approx(row[f"rear_z_{k + 1}"], abs=1e-12)
        geom = frame_geometry(df, i, ps, body, "top")
        for c in ("fl", "fr", "rl", "rr"):
            assert geom["centres"][c] == pytest.approx([row[f"wx_{c}"], row[f"wy_{c}"], row[f"wz_{c}"]], abs=1e-12)
        assert np.array_equal(geom["path"], df[["x", "y"]].to_numpy()[: i + 1])     # the drift so far


def test_the_animation_top_view_draws_the_path_and_stamps_the_yaw(turning):
    ps, df = turning
    anim = Animation(df, ps, view="top")
    anim.draw(anim.n_frames - 1)
    assert "yaw" in anim.drawn()["stamp"]
    path = anim._artists["top"]["path"]
    assert path.get_visible() and np.array(path.get_data()).shape[1] > 100
