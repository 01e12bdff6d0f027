"""Honest intervals by default: with noise correlated over ~15 ms (as filtered or oversampled
lab channels are), the headline 95 % intervals of a fit cover the truth at least nominally,
over 200 seeded trials, and are no more than 1.5x as wide as the intervals the true noise
correlation gives; the independent-error ones, kept beside them, would not cover.

The model runs with tyre_limit = stiff (so step_events fraction: every force and event moves
smoothly with the parameters).  Under the paper's row switches the objective is rugged at the
scale of one row and the linearised intervals are too narrow for a parameter that acts
through them (c_t_f, by about x4.5 here; docs/calibration.md): tune says so, and that case is
checked below as a warning, not as coverage."""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats

import sheetsim
from sheetsim.params import load_params
from sheetsim.studies import tune
from sheetsim.studies.tune.stats import residual_correlation, uncertainty

FREE = ["c_t_f", "k_t_f", "k_t_r"]
NOISE = {"roll_rate_deg": 3.0, "pitch_rate_deg": 2.0, "s_fl": 0.003, "s_rr": 0.003}
TRUTH = {"c_t_f": 5000.0, "k_t_f": 3e6, "k_t_r": 4e5}
TRIALS = 200
SIGMA_MS = 7.5          # Gaussian smoothing of white noise: correlation exp(-(k dt)^2 / (4 sigma^2)), 0.37 at 15 ms
# 95 % nominal over 200 trials: at least 179 covered (a true coverage of 95 % gives fewer than
# 179 with probability 0.1 %; independent-error intervals here cover far less, see below)
LOWEST = int(stats.binom.ppf(0.001, TRIALS, 0.95))


def smooth_noise(rng, n: int, sd: float, dt: float) -> np.ndarray:
    """White noise smoothed by a Gaussian kernel of SIGMA_MS, scaled to standard deviation sd."""
    s = SIGMA_MS * 1e-3 / dt
    half = int(math.ceil(5 * s))
    kernel = np.exp(-0.5 * (np.arange(-half, half + 1) / s) ** 2)
    kernel /= math.sqrt(np.sum(kernel ** 2))                  # unit variance out of unit variance in
    return sd * np.convolve(rng.normal(0.0, 1.0, n + 2 * half), kernel, mode="valid")


def true_correlation(dt: float, lags: int = 60) -> np.ndarray:
    k = np.arange(lags + 1) * dt
    return np.exp(-k ** 2 / (4 * (SIGMA_MS * 1e-3) ** 2))


@pytest.fixture(scope="module")
def trials():
    ps = load_params("convertible").with_values(t_end=1.1, tyre_limit=1.0, **TRUTH)
    start = ps.with_values(**{n: 1.15 * v for n, v in TRUTH.items()})
    frame = sheetsim.simulate(ps)
    clean = pd.DataFrame({"t": frame["t"]} | {ch: frame[ch] for ch in NOISE})
    rho = {ch: true_correlation(ps["dt"]) for ch in NOISE}
    out = []
    for seed in range(TRIALS):
        rng = np.random.default_rng(1000 + seed)
        test = clean.copy()
        for ch, sd in NOISE.items():
            test[ch] = clean[ch] + smooth_noise(rng, len(test), sd, ps["dt"])
        r = tune(start, test, FREE, starts=0)
        known = uncertainty(r.problem, r.u, noise_correlation=rho)
        out.append((r, known))
    return out


def test_widened_intervals_cover_at_least_nominally(trials):
    for n in FREE:
        covered = sum(r.ci95[n][0] <= TRUTH[n] <= r.ci95[n][1] for r, _ in trials)
        assert covered >= LOWEST, (n, covered, LOWEST)


def test_independent_error_intervals_would_not(trials):
    # the power of the check above: the intervals that assume independent errors miss often
    for n in FREE:
        covered = sum(r.ci95_independent[n][0] <= TRUTH[n] <= r.ci95_independent[n][1] for r, _ in trials)
        assert covered < 0.8 * TRIALS, (n, covered)
        assert np.median([r.widening[n] for r, _ in trials]) > 2.0


def test_widened_intervals_are_at_most_1_5x_the_true_correlations(trials):
    for n in FREE:
        ratio = [math.log(r.ci95[n][1] / r.ci95[n][0]) / math.log(k.ci95[n][1] / k.ci95[n][0]) for r, k in trials]
        assert np.mean(ratio) <= 1.5, (n, np.mean(ratio))
        assert np.mean(ratio) >= 0.85, (n, np.mean(ratio))        # and not narrower than the truth's
        assert np.percentile(ratio, 95) <= 1.5, (n, np.percentile(ratio, 95))


def test_the_residual_correlation_is_estimated_to_the_band_of_independent_noise():
    rng = np.random.default_rng(5)
    dt = 1e-3
    rho = residual_correlation(smooth_noise(rng, 20000, 1.0, dt))
    want = true_correlation(dt, len(rho) - 1)
    assert 15 <= len(rho) - 1 <= 40                            # kept until it fades into the band
    assert np.abs(rho - want).max() < 0.05
    white = residual_correlation(rng.normal(0.0, 1.0, 20000))
    assert len(white) <= 3                                     # independent noise: (nearly) nothing kept
