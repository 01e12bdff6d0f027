"""End to end: a synthetic rollover test (the model's run with known truth, as lab data: 10 kHz,
noise, J211 signs, lab units; sheetsim.lab.synthetic) written as an NHTSA EV5 test (%12.5E,
tests/nhtsa_files.py), compared (run --test-data) and tuned as the ISO-MME example is. The
same signals as read back, written as ISO-MME, give the same comparison and fit (1e-9
relative); against the original signals they differ by the %12.5E rounding only."""
from __future__ import annotations

import json

import numpy as np
import pytest

import sheetsim
from nhtsa_files import Curve, write_ev5
from sheetsim.cli import main
from sheetsim.compare import load_test
from sheetsim.lab import ChannelData, read_test, write_isomme
from sheetsim.lab.synthetic import lab_channels
from sheetsim.params import load_params

T0, SEED, T_END = 0.0417, 9, 0.35
# ISO code -> NHTSA (sensor type, attachment, axis, unit code): the same sensors, NHTSA's names
NHTSA = {"10VEHCCG0000AVX0": ("AV", "VECG", "XG", "DPS"), "10VEHCCG0000AVY0": ("AV", "VECG", "YG", "DPS"),
         "10VEHCCG0000ACZ0": ("AC", "VECG", "ZG", "G'S"), "11WARC000000DSZ0": ("DS", "SULF", "ZG", "MM"),
         "13WARC000000DSZ0": ("DS", "SURF", "ZG", "MM"), "17WARC000000DSZ0": ("DS", "SULR", "ZG", "MM"),
         "19WARC000000DSZ0": ("DS", "SURR", "ZG", "MM"), "10ZERO000000EV00": ("ET", "TOES", "NA", "VOL")}
EV5_T0, ISO_T0 = "ET NA TOES NA:2.5", "10ZERO000000EV00:2.5"


@pytest.fixture(scope="module")
def tests(tmp_path_factory):
    """(params, the EV5 test, ISO-MME of its values as read back, ISO-MME of the original values)."""
    root = tmp_path_factory.mktemp("nhtsa_e2e")
    ps = load_params("convertible").with_values(t_end=T_END)
    channels = lab_channels(sheetsim.simulate(ps), t0=T0, seed=SEED)
    curves = [Curve(*NHTSA[c.code][:3], NHTSA[c.code][3], c.values, nfp=int(round(c.t_first / c.dt)),
                    delt_us=c.dt * 1e6) for c in channels]
    write_ev5(root / "v09999", "v09999", curves)
    back = read_test(root / "v09999")
    again = [ChannelData(c.code, c.name, c.unit, b.values, b.dt, b.t_first) for c, b in zip(channels, back.channels)]
    write_isomme(root / "back", "BACK", again, value_format="%.17E")
    write_isomme(root / "orig", "ORIG", channels, value_format="%.17E")
    return ps, root / "v09999", root / "back", root / "orig"


def test_the_ev5_test_compares_as_the_same_signals_written_as_iso_mme(tests):
    ps, ev5, back, orig = tests
    a = load_test(ev5, ps, t0_from=EV5_T0, cfc=60)
    b = load_test(back, ps, t0_from=ISO_T0, cfc=60)
    c = load_test(orig, ps, t0_from=ISO_T0, cfc=60)
    assert list(a.columns) == list(b.columns) == ["t", "roll_rate_deg", "pitch_rate_deg", "az_g", "s_fl", "s_fr",
                                                  "s_rl", "s_rr"]
    assert a.attrs["t0"] == pytest.approx(b.attrs["t0"], rel=1e-12) and a.attrs["kind"] == "EV5"
    for column in a.columns:
        np.testing.assert_allclose(a[column], b[column], rtol=1e-9, atol=1e-12 * np.abs(b[column]).max())
        # against the original signals: the %12.5E rounding (half a unit in the 6th digit) and no more
        scale = np.abs(c[column]).max()
        assert np.max(np.abs(a[column] - c[column])) <= 1e-5 * scale, column
    assert a.attrs["notes"][0].startswith("warning: an NHTSA dolly rollover test")
    assert [p["sign"] for p in a.attrs["provenance"]] == [p["sign"] for p in b.attrs["provenance"]]


def _run(capsys, test, t0_from):
    assert main(["run", "--json", "--set", f"t_end={T_END}", "--test-data", str(test), "--t0-from", t0_from,
                 "--cfc", "60"]) == 0
    captured = capsys.readouterr()
    return json.loads(captured.out), captured.err


def test_run_compares_an_ev5_test_and_says_it_is_a_dolly_test_in_one_line(tests, capsys):
    ps, ev5, back, _ = tests
    got, err = _run(capsys, ev5, EV5_T0)
    want, _ = _run(capsys, back, ISO_T0)
    errors = {k: v for k, v in got.items() if k.startswith("test_")}
    assert errors.keys() == {k for k in want if k.startswith("test_")}
    assert len([k for k in errors if k.startswith("test_rms_")]) == 7
    for key, value in errors.items():
        if isinstance(value, float):
            assert value == pytest.approx(want[key], rel=1e-9, abs=1e-12), key
    assert sum("not corkscrew ramps" in line for line in err.splitlines()) == 1


def test_tune_fits_an_ev5_test_as_the_iso_mme_one(tests, capsys):
    ps, ev5, back, _ = tests
    fits = []
    for test, t0_from in ((ev5, EV5_T0), (back, ISO_T0)):
        assert main(["tune", "--test-data", str(test), "--t0-from", t0_from, "--cfc", "60", "--set", f"t_end={T_END}",
                     "--set", "k_t_r=180000", "--free", "k_t_r", "--json"]) == 0
        captured = capsys.readouterr()
        fits.append(json.loads(captured.out))
    assert sum("not corkscrew ramps" in line for line in captured.err.splitlines()) == 0     # the ISO-MME one
    ev5_fit, iso_fit = fits
    assert ev5_fit["success"] and ev5_fit["fitted"]["k_t_r"] == pytest.approx(iso_fit["fitted"]["k_t_r"], rel=1e-9)
    assert ev5_fit["fitted"]["k_t_r"] == pytest.approx(ps["k_t_r"], rel=0.05)               # the truth


def test_the_workbook_takes_an_ev5_test(tests, tmp_path, capsys):
    ps, ev5, _, _ = tests
    out = tmp_path / "with_test.xlsx"
    assert main(["workbook", "--set", f"t_end={T_END}", "--test-data", str(ev5), "--t0-from", EV5_T0, "--cfc", "60",
                 "-o", str(out)]) == 0
    assert out.is_file() and "not corkscrew ramps" in capsys.readouterr().err
