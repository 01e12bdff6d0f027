"""sheetsim animate: the frame-count rule, the drawn body's geometry (level at the start,
rolled at first ground contact, consistent with the model's own point columns), frames past
model_valid marked, and GIF/MP4 files that open with the right frames and timing."""
from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from helpers import REGRESSION_CONTACT_S, console_script
from PIL import Image

import sheetsim
from sheetsim.cli import main
from sheetsim.report.animate import Animation, frame_times
from sheetsim.report.geometry import Body, frame_geometry, tilt_deg, to_ground


@pytest.fixture(scope="module")
def summary(run):
    return sheetsim.summarize(run)


def test_frame_count_is_duration_times_fps_times_slowmo_plus_the_end(run, params, summary):
    contact = summary["ground_contact_time_s"]                 # the animation stops there
    assert contact == REGRESSION_CONTACT_S                     # (a regression value, tests/helpers.py)
    anim = Animation(run, params, "rear", fps=25, slowmo=4)
    assert anim.duration == pytest.approx(contact, abs=1e-12)
    assert anim.n_frames == math.ceil(contact * 25 * 4) + 1 == 107        # 1.056 s x 100 frames/s, and the end
    assert anim.times[0] == 0 and anim.times[-1] == pytest.approx(contact)
    assert np.allclose(np.diff(anim.times)[:-1], 1 / 100)
    assert run["t"].iloc[anim.rows[-1]] == pytest.approx(contact)
    full = Animation(run, params, "rear", fps=10, slowmo=2, to_end=True)   # 1.5 s x 20 = 30 steps
    assert full.n_frames == 31 and full.rows[-1] == len(run) - 1
    assert len(frame_times(2.0, 25, 4)) == 201 and len(frame_times(2.0, 25, 1)) == 51


def test_first_frame_level_last_frame_rolled(run, params, summary):
    anim = Animation(run, params, "rear", fps=10, slowmo=1)
    # rear points 1 and 6 are the left and right lower bumper corners (same x and z, y = +-0.8)
    rear = params.tables["rear_points"]
    assert rear["y"][0] == -rear["y"][5] and rear["z"][0] == rear["z"][5]
    anim.draw(0)
    first = anim.drawn()
    assert tilt_deg(first["rear"], 0, 5) == pytest.approx(0.0, abs=1e-9)
    assert np.ptp(first["rear"][[0, 5], 1]) < 1e-12               # both corners at one height
    anim.draw(anim.n_frames - 1)
    last = anim.drawn()
    roll, pitch = np.radians(summary["roll_at_contact_deg"]), np.radians(summary["pitch_at_contact_deg"])
    # seen from behind, the corners' line turns by the roll (foreshortened by the pitch)
    want = np.degrees(np.arctan2(np.sin(roll) * np.cos(pitch), np.cos(roll)))
    assert tilt_deg(last["rear"], 0, 5) == pytest.approx(want, abs=1e-9)
    assert abs(tilt_deg(last["rear"], 0, 5)) > 150                # upside down: 194 deg of roll
    i = anim.rows[-1]                                              # the model's own columns agree
    model_tilt = np.degrees(np.arctan2(run["rear_z_1"].iloc[i] - run["rear_z_6"].iloc[i],
                                       run["rear_y_1"].iloc[i] - run["rear_y_6"].iloc[i]))
    assert tilt_deg(last["rear"], 0, 5) == pytest.approx(model_tilt, abs=1e-9)
    assert last["stamp"].startswith(f"t = {summary['ground_contact_time_s']:.3f} s")
    assert f"roll {summary['roll_at_contact_deg']:7.1f} deg" in last["stamp"]


def test_drawn_points_are_the_models_points(run, params):
    body = Body.of(params)
    for i in (0, 300, 900):
        row = run.iloc[i]
        state = {k: row[k] for k in ("x", "y", "z", "roll", "pitch")}
        g = to_ground(state, body.rear)
        for k in range(len(body.rear)):
            assert g[k, 1] == pytest.approx(row[f"rear_y_{k + 1}"], abs=1e-12)
            assert g[k, 2] == pytest.approx(row[f"rear_z_{k + 1}"], abs=1e-12)
        geom = frame_geometry(run, i, params, body, "side")
        for c in ("fl", "fr", "rl", "rr"):                      # wheel centres at their travel
            assert geom["centres"][c] == pytest.approx([row[f"wx_{c}"], row[f"wy_{c}"], row[f"wz_{c}"]], abs=1e-12)
            strut = geom["struts"][c]                           # centre to the mount: r - s long
            assert np.hypot(*(strut[1] - strut[0])) <= params["tyre_radius"] - row[f"s_{c}"] + 1e-9


def test_frames_past_model_valid_are_marked(run, params, summary):
    anim = Animation(run, params, "all", fps=10, slowmo=1, to_end=True, dpi=20)
    marked = []
    for k in range(anim.n_frames):
        anim.draw(k)
        marked.append([anim.drawn(v)["beyond"] for v in ("rear", "side", "top")])
    valid = run["model_valid"].to_numpy()[anim.rows] == 1
    assert [all(m) for m in marked] == list(~valid) and [any(m) for m in marked] == list(~valid)
    assert (~valid).sum() > 0 and valid[0]
    assert run["t"].iloc[anim.rows[~valid][0]] > summary["model_valid_until_s"]


def test_gif_opens_with_the_frame_count_and_duration(tmp_path, capsys):
    out = tmp_path / "roll.gif"
    args = ["animate", "-o", str(out), "--set", "t_end=0.3", "--to-end", "--fps", "20", "--slowmo", "2", "--dpi", "30"]
    assert main(args) == 0
    assert f"sheetsim: wrote {out}: 13 frames" in capsys.readouterr().err          # ceil(0.3 x 20 x 2) + 1
    with Image.open(out) as gif:
        assert gif.format == "GIF" and gif.n_frames == 13
        durations = []
        for k in range(gif.n_frames):
            gif.seek(k)
            durations.append(gif.info["duration"])
        assert durations == [50] * 13                     # 1000 / 20 fps, in ms
    assert main(args) == 2                                 # never over an existing file
    assert "exists; use --force" in capsys.readouterr().err
    assert main(args + ["--force"]) == 0


def test_gif_default_timing_and_views(run, params):
    anim = Animation(run, params, "top", dpi=20)
    assert anim.fps == 25 and anim.slowmo == 4 and anim.frame_ms == 40
    short = params.with_values(t_end=0.03)
    one = Animation(sheetsim.simulate(short), short, "side", fps=25, slowmo=4, dpi=20)
    data = one.gif_bytes()
    import io

    with Image.open(io.BytesIO(data)) as gif:                # ceil(0.03 x 25 x 4) + 1
        assert gif.n_frames == one.n_frames == 4 and gif.info["duration"] == 40
    assert one.gif_bytes() == data                         # the same frames, the same bytes


def test_mp4_has_the_frames(tmp_path, capsys):
    import imageio_ffmpeg

    out = tmp_path / "roll.mp4"
    assert main(["animate", "-o", str(out), "--set", "t_end=0.2", "--to-end", "--fps", "25", "--slowmo", "1",
                 "--dpi", "30", "--view", "side"]) == 0
    reader = imageio_ffmpeg.read_frames(str(out))
    meta = next(reader)
    frames = sum(1 for _ in reader)
    assert frames == 6 and meta["fps"] == 25                # ceil(0.2 x 25) + 1


def test_mp4_without_imageio_ffmpeg_is_a_clear_message(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)      # as if not installed
    out = tmp_path / "roll.mp4"
    assert main(["animate", "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "pip install sheetsim[mp4]" in err
    assert not out.exists()


@pytest.mark.parametrize("args, message", [
    (["--view", "front"], "--view 'front': expected one of rear, side, top, all"),
    (["--fps", "0"], "--fps 0: expected a number greater than 0"),
    (["--slowmo", "100"], "--fps 25 x --slowmo 100 asks for 2500 frames per simulated second"),
    (["-o", "roll.avi"], "expected a name ending in .gif or .mp4"),
])
def test_bad_options_are_one_line_errors(args, message, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    full = ["animate", "--set", "t_end=0.05"] + (args if "-o" in args else ["-o", "roll.gif"] + args)
    assert main(full) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err
    assert list(tmp_path.iterdir()) == []


def test_console_script_animates(tmp_path):
    out = tmp_path / "r.gif"
    proc = subprocess.run([console_script(), "animate", "-o", str(out), "--set", "t_end=0.1", "--to-end",
                           "--fps", "10", "--slowmo", "1", "--dpi", "20"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    with Image.open(out) as gif:
        assert gif.n_frames == 2


def test_blitted_frames_are_the_full_drawing(run, params):
    """Each frame is drawn over one still background: the pixels are those of drawing the
    whole figure afresh (a frame inside the model, so no tint)."""
    anim = Animation(run, params, "all", fps=10, slowmo=1, dpi=30)
    k = anim.n_frames // 2
    fast = anim.rgb(k)
    for _, m in anim._moving:
        m.set_animated(False)
    anim._stamp.set_animated(False)
    anim._fig.canvas.draw()
    full = np.asarray(anim._fig.canvas.buffer_rgba())[..., :3]
    assert fast.shape == full.shape and np.array_equal(fast, full)


def _inside(inner, outer, slack=0.5) -> bool:
    return (inner.x0 >= outer.x0 - slack and inner.x1 <= outer.x1 + slack and inner.y0 >= outer.y0 - slack
            and inner.y1 <= outer.y1 + slack)


def test_filmstrip_key_fits_and_covers_no_frame(run, params, summary):
    """One key below the frames, whole (no label cut) and over none of them; each frame's
    own drawing free of any legend (a key in each was wider than its frame, issue 33)."""
    from sheetsim.report.animate import filmstrip

    fig = filmstrip(run, params, summary)
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    legends = [(ax, ax.get_legend()) for ax in fig.axes if ax.get_legend() is not None]
    assert len(legends) == 1
    key_ax, key = legends[0]
    frames = [ax for ax in fig.axes if ax is not key_ax]
    assert len(frames) == 6
    box = key.get_window_extent(r)
    assert _inside(box, key_ax.get_window_extent(r)) and _inside(box, fig.bbox)
    assert [t.get_text() for t in key.get_texts()] == ["body", "wheel", "front wheel (behind)",
                                                       "suspension strut (wheel to body)", "ramp"]
    for t in key.get_texts():
        assert _inside(t.get_window_extent(r), fig.bbox)
    for ax in frames:
        assert not box.overlaps(ax.get_window_extent(r))
        assert ax.get_window_extent(r).width > 90          # px at 70 dpi: the car is seen, not a thumbnail


@pytest.mark.parametrize("view", ["rear", "side", "top", "all"])
def test_animation_key_fits_its_frame(run, params, summary, view):
    anim = Animation(run, params, view, fps=5, slowmo=1, summary=summary)
    anim.rgb(0)
    r = anim._fig.canvas.get_renderer()
    legends = [ax for ax in anim._fig.axes if ax.get_legend() is not None]
    assert legends
    for ax in legends:
        assert _inside(ax.get_legend().get_window_extent(r), ax.get_window_extent(r)), view
