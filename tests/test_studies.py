"""Studies: batches equal single runs, and each study answers with numbers that can be checked."""
from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

import sheetsim
from sheetsim.report.plots import column_label, series_label, tick_words
from sheetsim.engine import simulate_batch
from sheetsim.cli import main
from sheetsim.params import load_params
from sheetsim.studies import corridor, parse_vary, sensitivity, speed_for_roll, sweep
from sheetsim.workbook.charts import chart_specs


def test_batch_equals_single_runs(convertible):
    rng = np.random.default_rng(7)
    overrides = [{"I_pitch": float(rng.uniform(1800, 2500)), "speed_kmh": float(rng.uniform(65, 90)),
                  "k_t_r": float(rng.uniform(2e5, 6e5))} for _ in range(12)]
    result = simulate_batch(overrides, convertible, series=True)
    for i, o in enumerate(overrides):
        single = sheetsim.simulate(convertible.with_values(**o))
        assert np.array_equal(result.series[i].to_numpy(), single.to_numpy())
        s = sheetsim.summarize(single)
        assert result.summaries.loc[i, "roll_at_contact_deg"] == s["roll_at_contact_deg"]
        assert result.summaries.loc[i, "I_pitch"] == o["I_pitch"]


def test_batch_from_a_dataframe_of_overrides_is_silent_off_a_terminal(convertible, capsys):
    table = pd.DataFrame({"speed_kmh": [70.0, 75.0, 80.0], "I_roll": [430.0, 450.0, 470.0]})
    result = simulate_batch(table, convertible)
    assert list(result.summaries["speed_kmh"]) == [70.0, 75.0, 80.0]
    assert result.series is None
    assert capsys.readouterr().err == ""


def test_batch_rejects_a_bad_variant(convertible):
    with pytest.raises(sheetsim.SheetsimError, match=r"mass = -1 \(variant 1\)"):
        simulate_batch([{"mass": 1300.0}, {"mass": -1.0}], convertible)


def test_sweep_matches_single_runs(convertible):
    table = sweep(convertible, "speed_kmh", [70.0, 80.0])
    for speed, roll in zip(table.speed_kmh, table.roll_at_contact_deg):
        assert roll == sheetsim.summarize(sheetsim.simulate(convertible.with_values(speed_kmh=speed)))["roll_at_contact_deg"]


def test_speed_for_roll_hits_the_target(convertible):
    ps = convertible.with_values(t_end=2.5)
    r = speed_for_roll(ps, 180.0, 50, 110)
    check = _roll_at(ps, r.speed_kmh)
    assert check == r.roll_at_contact_deg
    assert _brackets(ps, r.speed_kmh, 180.0)
    assert r.bracket[0] <= r.speed_kmh <= r.bracket[1]


ROOT_TOL = 1e-3 * (1 + 1e-9)      # speed_for_roll's tol_kmh (brentq's xtol), and rounding


def _roll_at(ps, speed):
    return sheetsim.summarize(sheetsim.simulate(ps.with_values(speed_kmh=speed)))["roll_at_contact_deg"]


def _brackets(ps, speed, target):
    """The root to its own tolerance: the target lies between the rolls 1e-3 km/h either side."""
    a, b = _roll_at(ps, speed - ROOT_TOL), _roll_at(ps, speed + ROOT_TOL)
    return min(a, b) <= target <= max(a, b) and abs(b - a) < 0.05       # and the roll moves smoothly there


def test_speed_for_roll_cli_json_and_unreachable(capsys):
    assert main(["speed-for-roll", "--roll", "170", "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    ps = load_params().with_values(t_end=2.5)                  # the command's t_end for a slow run
    assert got["roll_at_contact_deg"] == _roll_at(ps, got["speed_kmh"]) and 50 < got["speed_kmh"] < 110
    assert _brackets(ps, got["speed_kmh"], 170.0)
    assert main(["speed-for-roll", "--roll", "720"]) == 2
    err = capsys.readouterr().err
    assert "not reached between 50 and 110 km/h" in err and len(err.strip().splitlines()) == 1


def test_corridor_envelope_contains_nominal_and_samples(convertible, tmp_path, capsys):
    env, runs = corridor(convertible, [parse_vary("I_pitch=-15%,+15%")], samples=3)
    assert len(runs) == 3
    for ch in ("roll_deg", "pitch_rate_deg"):
        assert (env[f"{ch}_min"] <= env[ch] + 1e-12).all() and (env[ch] <= env[f"{ch}_max"] + 1e-12).all()
    low = sheetsim.simulate(convertible.with_values(I_pitch=convertible["I_pitch"] * 0.85))
    assert (env["roll_deg_min"] <= low["roll_deg"]).all() and (low["roll_deg"] <= env["roll_deg_max"]).all()
    csv, png, book = tmp_path / "c.csv", tmp_path / "c.png", tmp_path / "c.xlsx"
    assert main(["corridor", "--vary", "I_pitch=-15%,+15%", "--csv", str(csv), "--plot", str(png),
                 "--workbook", str(book)]) == 0
    assert "3 runs" in capsys.readouterr().out
    back = pd.read_csv(csv)
    assert {"t", "roll_deg", "roll_deg_min", "roll_deg_max"} <= set(back.columns) and len(back) == 1501
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    import zipfile
    assert "Corridor" in zipfile.ZipFile(book).read("xl/workbook.xml").decode()


def test_corridor_bad_vary_is_one_line(capsys):
    assert main(["corridor", "--vary", "I_pich=-15%,+15%"]) == 2
    assert "did you mean I_pitch" in capsys.readouterr().err
    assert main(["corridor", "--vary", "I_pitch=-15%"]) == 2
    assert "expected NAME=LOW,HIGH" in capsys.readouterr().err


@pytest.fixture
def saved(monkeypatch):
    """The figures the commands save, kept to read what they plot."""
    from sheetsim.report import plots

    figures, real = [], plots.save

    def keep(fig, path, force=False):
        figures.append(fig)
        return real(fig, path, force)

    monkeypatch.setattr(plots, "save", keep)
    return figures


def test_sensitivity_tornado(convertible, tmp_path, capsys, saved):
    table = sensitivity(convertible, ["I_pitch", "mass"], 10)
    row = table.set_index("parameter").loc["I_pitch"]
    low = sheetsim.summarize(sheetsim.simulate(convertible.with_values(I_pitch=convertible["I_pitch"] * 0.9)))
    assert row["roll_at_contact_deg_low"] == low["roll_at_contact_deg"]
    assert row["roll_at_contact_deg_low"] > row["roll_at_contact_deg_high"]     # the paper's I_pitch effect
    png = tmp_path / "t.png"
    assert main(["sensitivity", "--param", "I_pitch", "--param", "h_cg", "--plot", str(png)]) == 0
    assert "I_pitch" in capsys.readouterr().out and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # the drawn bars: from the nominal roll to each single run's at -10 % and +10 %
    (fig,) = saved
    ax = fig.axes[0]
    nominal = sheetsim.summarize(sheetsim.simulate(convertible))["roll_at_contact_deg"]
    bars = [v for p in ax.patches for v in (p.get_x(), p.get_width())]
    want = []
    for name in ("I_pitch", "h_cg"):
        for factor in (0.9, 1.1):
            roll = sheetsim.summarize(sheetsim.simulate(convertible.with_values(**{name: convertible[name] * factor})))
            want += [nominal, roll["roll_at_contact_deg"] - nominal]
    assert bars == pytest.approx(want, rel=1e-12)
    assert [t.get_text() for t in ax.get_yticklabels()] == [tick_words("I_pitch"), tick_words("h_cg")]     # in words


# tuning: tests/test_tune.py


def test_plot_writes_the_figure_set(tmp_path, capsys, saved):
    png = tmp_path / "run.png"
    assert main(["plot", "--vehicle", "suv", "-o", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # what is drawn: every series of the paper's figure set is the suv's own run, to the row
    (fig,) = saved
    frame = sheetsim.simulate(load_params("suv"))
    t = frame["t"].to_numpy()
    lines = {line.get_label(): line for ax in fig.axes for line in ax.get_lines()}
    specs = chart_specs(frame.attrs["model"])
    valid = frame["model_valid"].to_numpy() == 1
    n = len(t) if valid.all() else int(np.argmin(valid))      # the lines stop where the paper's model does
    assert n < len(t)                                          # (the suv lands before t_end)
    drawn = 0
    for _, _, series in specs:
        for column, name in series:
            line = lines[series_label(column, name, frame)]              # in words ("Roll angle", not "roll")
            assert np.array_equal(line.get_xdata(), t[:n])
            assert np.array_equal(line.get_ydata(), frame[column].to_numpy()[:n]), column
            drawn += 1
    assert drawn >= 8 and len([ax for ax in fig.axes if ax.get_visible()]) == len(specs) + 1
    assert main(["plot", "-o", str(png)]) == 2                 # never overwrites without --force
    assert "--force" in capsys.readouterr().err


def test_sweep_cli_takes_the_range_as_a_set(tmp_path, capsys, saved):
    csv, png = tmp_path / "s.csv", tmp_path / "s.png"
    assert main(["sweep", "--set", "speed_kmh=70:80:3", "--set", "I_pitch=2200", "--csv", str(csv), "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    table = pd.read_csv(csv)
    assert list(table.speed_kmh) == [70.0, 75.0, 80.0]
    ps = load_params().with_values(I_pitch=2200.0, speed_kmh=75.0)
    assert table.roll_at_contact_deg[1] == sheetsim.summarize(sheetsim.simulate(ps))["roll_at_contact_deg"]
    assert "75" in out
    (fig,) = saved                                             # the plot draws the table's values
    lines = {line.get_label(): line for line in fig.axes[0].get_lines()}
    for col in ("roll_at_contact_deg", "pitch_at_contact_deg"):
        line = lines[column_label(col)]                        # labelled in words (issue 21)
        assert list(line.get_xdata()) == [70.0, 75.0, 80.0]
        assert np.array_equal(line.get_ydata(), table[col].to_numpy(dtype=float))
    assert main(["sweep", "--set", "speed_kmh=70"]) == 2
    assert "exactly one range" in capsys.readouterr().err


def test_batch_series_of_chosen_columns_equal_the_full_series(convertible):
    variants = [{"I_pitch": 2000.0}, {"I_pitch": 2400.0}]
    full = sheetsim.simulate_batch(variants, convertible, series=True).series
    some = sheetsim.simulate_batch(variants, convertible, series=["roll_rate_deg", "s_fl"]).series
    for a, b in zip(full, some):
        assert list(b.columns) == ["t", "roll_rate_deg", "s_fl"]
        assert b.equals(a[["t", "roll_rate_deg", "s_fl"]])
    with pytest.raises(sheetsim.SheetsimError, match="unknown Simulation column 'rol_deg'; did you mean roll_deg"):
        sheetsim.simulate_batch(variants, convertible, series=["rol_deg"])
