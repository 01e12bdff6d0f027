"""End to end: the model's own run written as an ISO-MME test (10 kHz, t0 offset, noise,
J211 signs, lab units), read back through the command line. With the right t0 and CFC 60 the
errors are the noise left after the filter on every channel; the same test feeds the
workbook (TestData, provenance, --cfc-model as formulas, checked by LibreOffice), plot and tune."""
from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest

import sheetsim
from labtests import EXAMPLE
from sheetsim.cli import main
from sheetsim.compare import load_test
from sheetsim.lab import cfc_filter
from sheetsim.lab.synthetic import SENSORS, lab_channels, write_model_as_test
from sheetsim.params import load_params
from sheetsim.workbook.charts import chart_specs
from sheetsim.compare import errors

T0, SEED = 0.0417, 5
T_END = 0.9                                   # ramp and flight, before first ground contact


@pytest.fixture(scope="module")
def lab_run(tmp_path_factory):
    ps = load_params("convertible").with_values(t_end=T_END)
    frame = sheetsim.simulate(ps)
    folder = write_model_as_test(frame, tmp_path_factory.mktemp("e2e") / "E2E", "E2E", t0=T0, seed=SEED)
    return ps, frame, folder


def noise_level(frame, test, t0, cfc):
    """RMS of the very noise in the test (same seed, a silent model), processed like the test:
    in the column's unit, CFC filtered if asked, on the model's time base."""
    silent = frame.copy()
    for s in SENSORS:
        silent[s.column] = 0.0
    out = {}
    for s, ch in zip(SENSORS, lab_channels(silent, t0=T0, seed=SEED, switch=False)):
        y = ch.values / s.factor
        if cfc:
            y = cfc_filter(y, ch.dt, cfc)
        tau = ch.t_first + np.arange(y.size) * ch.dt - t0
        out[s.column] = float(np.sqrt(np.mean(np.interp(test["t"], tau, y) ** 2)))
    return out


def run_json(capsys, *args):
    assert main(["run", "--json", "--set", f"t_end={T_END}", *args]) == 0
    captured = capsys.readouterr()
    return json.loads(captured.out), captured.err


def test_read_back_with_t0_and_cfc60_gives_the_noise_level_on_every_channel(lab_run, capsys):
    ps, frame, folder = lab_run
    summary, err = run_json(capsys, "--test-data", str(folder), "--t0", str(T0), "--cfc", "60", "--cfc-model", "60")
    test = load_test(folder, ps, t0=T0, cfc=60, cfc_model=60)
    level = noise_level(frame, test, T0, 60)
    raw = noise_level(frame, test, T0, None)
    assert set(level) == {"roll_rate_deg", "pitch_rate_deg", "az_g", "s_fl", "s_fr", "s_rl", "s_rr"}
    for ch, lvl in level.items():
        rms = summary[f"test_rms_{ch}"]
        assert 0.9 * lvl < rms < 1.1 * lvl, (ch, rms, lvl)          # the filtered noise, nothing else
        assert lvl < 0.25 * raw[ch]                                  # and CFC 60 took most of it out
    assert "t0 = 0.0417 s (--t0 0.0417)" in err and "CFC 60 (SAE J211-1) by sheetsim" in err
    assert "model outputs filtered CFC 60" in err


def test_unfiltered_read_back_is_the_raw_noise_and_cfc_on_the_test_alone_is_close(lab_run, capsys):
    ps, frame, folder = lab_run
    summary, _ = run_json(capsys, "--test-data", str(folder), "--t0", str(T0))
    test = load_test(folder, ps, t0=T0)
    for ch, lvl in noise_level(frame, test, T0, None).items():
        assert summary[f"test_rms_{ch}"] == pytest.approx(lvl, rel=1e-3)   # the 1 ms rows are exact
    summary, _ = run_json(capsys, "--test-data", str(folder), "--t0", str(T0), "--cfc", "60")
    for ch, lvl in noise_level(frame, test, T0, 60).items():
        assert summary[f"test_rms_{ch}"] < 4 * lvl        # plus what CFC 60 takes from the model's own peaks


def test_wrong_time_zero_is_far_from_the_noise_level(lab_run, capsys):
    ps, frame, folder = lab_run
    summary, err = run_json(capsys, "--test-data", str(folder), "--cfc", "60")
    assert "t0 not given" in err
    test = load_test(folder, ps, cfc=60)
    for ch, lvl in noise_level(frame, test, 0.0, 60).items():
        assert summary[f"test_rms_{ch}"] > 20 * lvl


def test_t0_from_the_tape_switch_and_from_the_roll_rate(lab_run):
    from sheetsim.lab import first_crossing

    ps, frame, folder = lab_run
    switch = load_test(folder, ps, cfc=60, t0_from="10ZERO000000EV00:2.5")
    assert abs(switch.attrs["t0"] - T0) < 2e-5
    assert "first crossing of 2.5 V on channel 10ZERO000000EV00" in switch.attrs["t0_how"]
    leaves = first_crossing(frame["t"].to_numpy(), frame["roll_rate_deg"].to_numpy(), 20.0)   # model time
    for spec in ("10VEHCCG0000AVX0:20deg/s", "10VEHCCG0000AVX0:0.3490659rad/s", "roll_rate_deg:20"):
        t0 = load_test(folder, ps, cfc=60, t0_from=spec).attrs["t0"]
        assert abs(t0 - (T0 + leaves)) < 5e-4, spec        # the roll rate reaches 20 deg/s that much later
    with pytest.raises(sheetsim.SheetsimError, match="never crosses 400 deg/s"):
        load_test(folder, ps, cfc=60, t0_from="10VEHCCG0000AVX0:400")
    with pytest.raises(sheetsim.SheetsimError, match="'NOPE' is neither a channel"):
        load_test(folder, ps, t0_from="NOPE:1")


def test_the_shipped_example_reads_back_at_the_noise_level(capsys):
    # the example's truth is examples/corkscrew_truth.toml (the template with the stops off)
    summary, err = run_json(capsys, "--params", str(EXAMPLE.parent / "corkscrew_truth.toml"), "--set", "t_end=1.5",
                            "--test-data", str(EXAMPLE), "--cfc", "60", "--t0-from", "10ZERO000000EV00:2.5")
    assert "10VEHCCG0000ANX0: left out, Data status 'channel failed'" in err
    assert "10ZERO000000EV00: not mapped to a model column" in err
    limits = {"roll_rate_deg": 0.6, "pitch_rate_deg": 0.6, "az_g": 0.05, "s_fl": 1e-4, "s_fr": 1e-4,
              "s_rl": 1e-4, "s_rr": 1e-4}                      # about 1/5 of each sensor's raw noise
    for ch, limit in limits.items():
        assert summary[f"test_rms_{ch}"] < limit, (ch, summary[f"test_rms_{ch}"])
    assert "test_rms_roll_deg" not in summary


def test_workbook_testdata_provenance_and_cfc_model_formulas_agree_with_libreoffice(lab_run, tmp_path):
    from openpyxl import load_workbook

    from sheetsim.recalc import recalculate
    from sheetsim.workbook import write_workbook

    ps, _, folder = lab_run
    ps = ps.with_values(t_end=0.5)
    frame = sheetsim.simulate(ps)
    test = load_test(folder, ps, t0=T0, cfc=60, cfc_model=60)
    want = errors(frame, test)
    book = write_workbook(ps, tmp_path / "lab.xlsx", test_data=test, sentinel=-7777.25)
    summary = {r[0]: r[1] for r in recalculate(book, sheets=("Summary",))["Summary"] if r and r[0]}
    for ch in ("roll_rate_deg", "az_g", "s_fl"):
        for kind in ("rms", "peak"):
            assert summary[f"test_{kind}_{ch}"] == pytest.approx(want[ch][kind], rel=1e-9)
    # the filtered model differs from the unfiltered one: the formulas did something
    plain = errors(frame, _without_model_filter(test))
    assert abs(plain["az_g"]["rms"] - want["az_g"]["rms"]) > 0.1 * want["az_g"]["rms"]
    ws = load_workbook(book, read_only=True)["TestData"]
    rows = [list(r) for r in ws.iter_rows(min_row=3, max_row=12, values_only=True)]
    col = rows[0].index("provenance: column")
    prov = {r[col]: r[col:col + 15] for r in rows[1:8]}
    assert set(prov) == {"roll_rate_deg", "pitch_rate_deg", "az_g", "s_fl", "s_fr", "s_rl", "s_rr"}
    s_fl = dict(zip(rows[0][col:col + 15], prov["s_fl"]))
    assert (s_fl["channel code"], s_fl["unit in the test"], s_fl["unit"], s_fl["sign"]) == ("11WARC000000DSZ0", "mm", "m", -1)
    assert s_fl["t0 (s)"] == T0 and s_fl["filter"].startswith("CFC 60 (SAE J211-1) by sheetsim")
    assert str(folder) in s_fl["test file"]
    with zipfile.ZipFile(book) as z:                          # the charts overlay the test channels
        charts = "".join(z.read(n).decode() for n in z.namelist() if n.startswith("xl/charts/chart"))
    assert "TestData!$B$4" in charts and "TestData!$A$4" in charts
    # and the provenance and the model filter survive regen
    assert main(["regen", str(book), "-o", str(tmp_path / "regen.xlsx")]) == 0
    back = sheetsim.read_workbook(tmp_path / "regen.xlsx").test_data
    assert back.attrs["cfc_model"] == 60 and back.attrs["t0"] == T0
    assert [p["code"] for p in back.attrs["provenance"]][:2] == ["10VEHCCG0000AVX0", "10VEHCCG0000AVY0"]
    assert errors(frame, back)["az_g"]["rms"] == pytest.approx(want["az_g"]["rms"], rel=1e-9)


def _without_model_filter(test):
    plain = test.copy()
    plain.attrs = {**test.attrs, "cfc_model": None}
    return plain


def test_workbook_and_plot_commands_take_the_lab_options(lab_run, tmp_path, capsys, monkeypatch):
    _, _, folder = lab_run
    out = tmp_path / "w.xlsx"
    opts = ["--test-data", str(folder), "--t0", str(T0), "--cfc", "60", "--set", "t_end=0.3"]
    assert main(["workbook", *opts, "-o", str(out)]) == 0
    contents = sheetsim.read_workbook(out)
    assert list(contents.test_data.columns)[:3] == ["t", "roll_rate_deg", "pitch_rate_deg"]
    assert contents.test_data["t"].iloc[0] == 0.0 and contents.test_data["t"].iloc[1] == pytest.approx(0.001)
    png = tmp_path / "p.png"
    from sheetsim.report import plots

    figures, real = [], plots.save
    monkeypatch.setattr(plots, "save", lambda fig, path, force=False: figures.append(fig) or real(fig, path, force))
    assert main(["plot", *opts, "--cfc-model", "60", "-o", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # it drew the model run to 0.3 s filtered CFC 60 (--cfc-model), beside the test read with --t0
    (fig,) = figures
    lines = {line.get_label(): line for ax in fig.axes for line in ax.get_lines()}
    frame = sheetsim.simulate(lab_run[0].with_values(t_end=0.3))
    want = cfc_filter(frame["roll_rate_deg"].to_numpy(), 0.001, 60)
    model_line = next(v for k, v in lines.items() if k.endswith("(CFC 60)") and "roll rate" in k.lower())
    assert np.allclose(model_line.get_ydata(), want, rtol=0, atol=1e-12)
    test_line = next(v for k, v in lines.items() if k.endswith("(CFC 60) (test)") and "roll rate" in k.lower())
    assert np.allclose(test_line.get_ydata(), contents.test_data["roll_rate_deg"].to_numpy(), rtol=1e-12, atol=1e-12)
    code = main(["plot", "--cfc", "60", "-o", str(tmp_path / "q.png")])      # argparse's own exit, returned
    assert code == 2 and "--cfc goes with --test-data" in capsys.readouterr().err


def test_plot_draws_the_filtered_model_with_cfc_model(lab_run):
    from sheetsim.report.plots import plot_run, series_label

    ps, frame, folder = lab_run
    test = load_test(folder, ps, t0=T0, cfc=60, cfc_model=60)
    fig = plot_run(frame, test)
    labels = {line.get_label(): line for ax in fig.axes for line in ax.get_lines()}
    t = frame["t"].to_numpy()
    drawn = 0
    for _, _, series in chart_specs(frame.attrs["model"]):
        for column, name in series:
            name = series_label(column, name, frame)                  # the legend's words
            if column not in test.columns:
                assert f"{name} (CFC 60)" not in labels           # only the measured channels are filtered
                continue
            # the drawn model line is the model's column filtered CFC 60 on its own 1 ms grid
            line = labels[f"{name} (CFC 60)"]
            want = cfc_filter(frame[column].to_numpy(), float(t[1] - t[0]), 60)
            assert np.array_equal(line.get_xdata(), t) and np.allclose(line.get_ydata(), want, rtol=0, atol=1e-12)
            assert not np.allclose(want, frame[column].to_numpy(), atol=1e-6)      # the filter changed it
            # and beside it the test as loaded
            dotted = labels[f"{name} (CFC 60) (test)"]
            assert np.array_equal(dotted.get_ydata(), test[column].to_numpy())
            drawn += 1
    assert drawn >= 4 and drawn == len([k for k in labels if k.endswith("(CFC 60)")])


def test_tune_fits_to_an_iso_mme_test(tmp_path, capsys):
    ps = load_params("convertible").with_values(t_end=0.35)
    folder = write_model_as_test(sheetsim.simulate(ps), tmp_path / "T", "T", t0=T0, seed=9)
    assert main(["tune", "--test-data", str(folder), "--t0-from", "10ZERO000000EV00:2.5", "--cfc", "60",
                 "--set", "t_end=0.35", "--set", "k_t_r=180000", "--free", "k_t_r", "--json"]) == 0
    captured = capsys.readouterr()
    result = json.loads(captured.out)
    assert "model outputs filtered CFC 60 (J211) for the comparison as the test" in captured.err
    assert result["success"] and result["fitted"]["k_t_r"] == pytest.approx(ps["k_t_r"], rel=0.05)
    assert result["start"]["k_t_r"] == 180000
    # like for like is the default: the model filtered the way the test was; unfiltered
    # (--cfc-model none) it fits no better, and the model's filter reached the fit
    assert main(["tune", "--test-data", str(folder), "--t0-from", "10ZERO000000EV00:2.5", "--cfc", "60",
                 "--cfc-model", "none", "--set", "t_end=0.35", "--set", "k_t_r=180000", "--free", "k_t_r",
                 "--json"]) == 0
    captured = capsys.readouterr()
    plain = json.loads(captured.out)
    assert "model outputs compared unfiltered (--cfc-model none)" in captured.err
    assert plain["fitted"]["k_t_r"] == pytest.approx(ps["k_t_r"], rel=0.05)
    assert plain["fitted"]["k_t_r"] != result["fitted"]["k_t_r"]            # the filter reached the fit
    assert sum(result["residual_rms"].values()) <= sum(plain["residual_rms"].values()) * 1.02
    assert main(["tune", "--test-data", str(folder), "--t0-from", "10ZERO000000EV00:2.5", "--cfc", "60",
                 "--cfc-model", "60", "--set", "t_end=0.35", "--set", "k_t_r=180000", "--free", "k_t_r",
                 "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["fitted"] == result["fitted"]     # 60 is what the default took
