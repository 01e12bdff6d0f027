"""The CFC filter (SAE J211-1 / ISO 6487) against independent computations: scipy's
Butterworth design with filtfilt, and the J211 difference equation written out here with
its published coefficients and OpenMatrix's 100-point mirror padding, OpenMatrix's published
output for a 100 Hz sine; gain, phase, DC."""
from __future__ import annotations

import math

import numpy as np
import pytest

from sheetsim.cli import main
from sheetsim.errors import SheetsimError
from sheetsim.lab import cfc_filter, coefficients, gain, pad_length
from sheetsim.lab.cfc import cfc_passes


def j211_reference(x, dt, cfc, factor=2.0775, pad=100, start="openmatrix"):
    """SAE J211-1 written out: wd = 2 pi CFC factor, wa = sin(wd T/2)/cos(wd T/2), the 2-pole
    difference equation forward then backward, mirror padding 2 x0 - x[k]. Each pass starts
    with its first two outputs equal to its first input (``start="openmatrix"``, OpenMatrix's
    hwSAE1995) or at rest on it (``"rest"``: inputs and outputs before the first all equal it)."""
    wd = 2 * math.pi * cfc * factor
    wa = math.sin(wd * dt / 2) / math.cos(wd * dt / 2)
    den = 1 + math.sqrt(2) * wa + wa * wa
    a0 = wa * wa / den
    a1, a2 = 2 * a0, a0
    b1 = -2 * (wa * wa - 1) / den
    b2 = (-1 + math.sqrt(2) * wa - wa * wa) / den
    n = len(x)
    ext = [2 * x[0] - x[pad - i] for i in range(pad)] + list(x) + \
          [2 * x[-1] - x[n - 2 - i] for i in range(pad)]

    def one_pass(v):
        y = [v[0], v[0] if start == "openmatrix" else a0 * v[1] + (a1 + a2) * v[0] + (b1 + b2) * v[0]]
        for i in range(2, len(v)):
            y.append(a0 * v[i] + a1 * v[i - 1] + a2 * v[i - 2] + b1 * y[i - 1] + b2 * y[i - 2])
        return y

    forward = one_pass(ext)
    backward = one_pass(forward[::-1])[::-1]
    return np.array(backward[pad:pad + n]), (a0, a1, a2, b1, b2)


def test_openmatrix_case_100hz_sine_at_10khz_cfc60_to_1e6_of_the_amplitude():
    dt, amplitude = 1e-4, 3.0
    t = np.arange(200) * dt                                  # 20 ms, as OpenMatrix's saefilt95 test
    x = amplitude * np.sin(2 * np.pi * 100 * t)
    got = cfc_filter(x, dt, 60)
    at_rest, _ = j211_reference(list(x), dt, 60, start="rest")
    assert np.max(np.abs(got - at_rest)) < 1e-9 * amplitude
    # OpenMatrix starts each pass by repeating the first point: 100 padded samples later the
    # difference is down to about 1e-6 of the amplitude (docs/lab.md)
    openmatrix, _ = j211_reference(list(x), dt, 60, start="openmatrix")
    assert np.max(np.abs(got - openmatrix)) < 2e-6 * amplitude
    assert np.max(np.abs(got[20:-20] - openmatrix[20:-20])) < 1e-6 * amplitude
    assert np.max(np.abs(got)) > 0.5 * amplitude              # not a trivially small output


# A published input/output pair: OpenMatrix's regression test saefilt95_2 (Tests/toolboxes/omlCAE/
# tests/saefilt95_2.oml and reflogs/saefilt95_2.log, commit b606634 of OpenMatrixLanguage/
# OpenMatrix): saefilt95(sin(2 pi 100 t), 10000 Hz, CFC 60, 100 points of padding, both
# directions), t = 0, 0.1 ms, ... 20 ms; its logged output at every tenth sample, as printed
# (6 significant digits).
OPENMATRIX_SAEFILT95_2 = [1.14762e-03, 4.16475e-01, 6.73004e-01, 6.72745e-01, 4.15696e-01, -5.22901e-05, -4.15760e-01,
                          -6.72668e-01, -6.72654e-01, -4.15720e-01, 4.31342e-07, 4.15726e-01, 6.72673e-01, 6.72705e-01,
                          4.15811e-01, 8.82801e-05, -4.15746e-01, -6.73000e-01, -6.73611e-01, -4.17497e-01, -2.33300e-03]


def test_openmatrix_published_vector():
    t = np.arange(201) * 1e-4
    got = cfc_filter(np.sin(2 * np.pi * 100 * t), 1e-4, 60)[::10]
    # to the printed digits (<= 5e-7 here) and OpenMatrix's start of each pass (it repeats the
    # first point; ~1e-6 of the amplitude, docs/lab.md): 1.3e-6 measured
    assert np.max(np.abs(got - np.array(OPENMATRIX_SAEFILT95_2))) < 2e-6
    # and the vector has power: the unfiltered sine, or CFC 180, misses it by far more
    assert np.max(np.abs(np.sin(2 * np.pi * 100 * t)[::10] - OPENMATRIX_SAEFILT95_2)) > 1e-3
    assert np.max(np.abs(cfc_filter(np.sin(2 * np.pi * 100 * t), 1e-4, 180)[::10] - OPENMATRIX_SAEFILT95_2)) > 1e-3


@pytest.mark.parametrize("dt, cfc", [(1e-4, 60), (1e-4, 180), (5e-5, 60), (1e-3, 60), (1e-4, 1000)])
def test_equals_scipy_filtfilt_with_odd_padding_of_max_100_samples_or_10ms(dt, cfc):
    from scipy.signal import butter, filtfilt

    rng = np.random.default_rng(7)
    x = np.cumsum(rng.normal(0, 1, 3000)) + 5 * np.sin(np.arange(3000) * dt * 2 * np.pi * 40)
    pad = max(100, round(0.010 / dt))
    assert pad_length(dt) == pad
    b, a = butter(2, 2.0775 * cfc, fs=1 / dt)
    ref = filtfilt(b, a, x, padtype="odd", padlen=pad)
    got = cfc_filter(x, dt, cfc)
    assert np.max(np.abs(got - ref)) < 1e-9 * np.max(np.abs(x))


@pytest.mark.parametrize("standard, factor", [("J211", 2.0775), ("ISO6487", 25 / 12)])
def test_coefficients_are_the_published_ones(standard, factor):
    dt = 1e-4
    _, (a0, a1, a2, b1, b2) = j211_reference([0.0] * 300, dt, 60, factor)
    b, a = coefficients(60, dt, standard)
    # scipy: y[i] = b0 x[i] + b1 x[i-1] + b2 x[i-2] - a1 y[i-1] - a2 y[i-2]
    assert b.tolist() == pytest.approx([a0, a1, a2], rel=1e-12)
    assert a.tolist() == pytest.approx([1.0, -b1, -b2], rel=1e-12)


def test_iso6487_is_the_j211_filter_with_a_slightly_higher_design_frequency():
    dt = 1e-4
    j, i = gain(100, 60, dt, "J211"), gain(100, 60, dt, "ISO6487")
    assert 0 < i - j < 0.01
    x = np.sin(2 * np.pi * 150 * np.arange(4000) * dt)
    ref, _ = j211_reference(list(x), dt, 60, 25 / 12, start="rest")
    assert np.max(np.abs(cfc_filter(x, dt, 60, "ISO6487") - ref)) < 1e-9
    assert np.max(np.abs(cfc_filter(x, dt, 60, "ISO6487") - cfc_filter(x, dt, 60))) > 1e-3


def test_gain_at_the_minus_3db_frequency():
    dt, cfc = 1e-4, 60
    from scipy.optimize import brentq

    f3 = brentq(lambda f: gain(f, cfc, dt) - 1 / math.sqrt(2), 10, 400)
    assert f3 == pytest.approx(100.0, abs=0.5)                # J211: CFC 60 is -3 dB at 100 Hz
    t = np.arange(20000) * dt                                 # 2 s: measure in the middle
    y = cfc_filter(np.sin(2 * np.pi * f3 * t), dt, cfc)
    mid = slice(5000, 15000)
    amplitude = math.sqrt(2 * np.mean(y[mid] ** 2))
    assert amplitude == pytest.approx(1 / math.sqrt(2), abs=2e-4)
    y300 = cfc_filter(np.sin(2 * np.pi * 300 * t), dt, cfc)
    assert math.sqrt(2 * np.mean(y300[mid] ** 2)) == pytest.approx(gain(300, cfc, dt), abs=2e-4)
    # by hand: two passes of the bilinear 2-pole Butterworth, |H|^2 = 1 / (1 + (tan(pi f T) / wa)^4),
    # wa = tan(wd T / 2), wd = 2 pi CFC 2.0775: 1 / (1 + (0.094527 / 0.039179)^4) = 0.02867
    wa = math.tan(2 * math.pi * cfc * 2.0775 * dt / 2)
    assert gain(300, cfc, dt) == pytest.approx(1 / (1 + (math.tan(math.pi * 300 * dt) / wa) ** 4), rel=1e-9)
    assert gain(300, cfc, dt) == pytest.approx(0.02867, abs=1e-5)


def test_a_constant_passes_unchanged():
    for dt in (1e-4, 1e-3):
        x = np.full(500, -4.25)
        assert np.max(np.abs(cfc_filter(x, dt, 60) - x)) < 1e-12


def test_the_phase_of_a_slow_sine_is_unchanged():
    dt = 1e-4
    t = np.arange(10000) * dt
    x = np.sin(2 * np.pi * 5 * t + 0.3)
    y = cfc_filter(x, dt, 60)
    mid = slice(2000, 8000)
    s, c = np.sin(2 * np.pi * 5 * t[mid]), np.cos(2 * np.pi * 5 * t[mid])
    phase = math.atan2(np.dot(y[mid], c), np.dot(y[mid], s))
    assert phase == pytest.approx(0.3, abs=1e-6)
    assert np.max(np.abs(y[mid] - x[mid])) < 1e-5             # and its amplitude
    assert np.max(np.abs(y - x)) < 1e-3                       # the reflected ends: curvature only


def test_the_passes_are_the_padded_series_forward_and_backward():
    x = np.linspace(0, 1, 400) ** 2
    ext, fwd, bwd = cfc_passes(x, 1e-3, 60)
    assert ext.size == fwd.size == bwd.size == 400 + 200
    assert ext[0] == 2 * x[0] - x[100] and ext[-1] == 2 * x[-1] - x[-101] and np.array_equal(ext[100:500], x)
    assert fwd[0] == pytest.approx(ext[0]) and bwd[-1] == pytest.approx(fwd[-1])


@pytest.mark.parametrize("args, message", [
    ((np.zeros(500), 1e-3, 600), "CFC 600 cannot filter the data: its design frequency 1246 Hz"),
    ((np.zeros(500), 1e-3, 250), "is not below the Nyquist frequency 500 Hz"),
    ((np.zeros(50), 1e-3, 60), "50 samples are too few"),
    ((np.array([0.0] * 200 + [np.nan]), 1e-3, 60), "missing or non-finite"),
    ((np.zeros(500), 1e-3, -60), "expected a positive channel frequency class"),
    ((np.zeros(500), 1e-3, 60, "SAE"), "expected one of J211, ISO6487"),
])
def test_refusals(args, message):
    with pytest.raises(SheetsimError, match=message.replace("(", r"\(")):
        cfc_filter(*args)
    assert cfc_filter(np.zeros(500), 1e-3, 240).shape == (500,)     # 498.6 Hz: still below 500


def test_cfc_model_above_the_models_nyquist_is_refused_on_the_command_line(tmp_path, capsys):
    from labtests import EXAMPLE

    assert main(["run", "--test-data", str(EXAMPLE), "--cfc-model", "600"]) == 2
    err = capsys.readouterr().err
    assert "CFC 600 cannot filter the model's outputs (dt 1 ms)" in err and "Nyquist frequency 500 Hz" in err
    assert len(err.strip().splitlines()) == 1
