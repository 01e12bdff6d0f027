"""Coverage of tune's 95 % intervals, with power: 200 synthetic tests per noise level, fresh
seeds for each level, the fits and intervals of tests/tune_trials.py (tune's own intervals at
each test's least-squares optimum; a test below checks that optimum against ``tune``).

The band: with a true coverage of 95 %, the number of 200 intervals that contain the truth
lies in 181..197 with probability 99 % (binomial).
- White noise: two-sided, so intervals too narrow and too wide both fail; at half the noise
  (fresh seeds) again, and the intervals halve.
- Noise correlated over ~15 ms (as filtered or oversampled lab channels are): the widened
  intervals are conservative by design, so at least 181, and no more than 1.5x as wide on
  average as the intervals the true noise correlation gives; the independent-error ones,
  kept beside them, would not cover.
- The power: the same intervals stretched by 0.7 or by 1.5 fail these checks.

The model runs with tyre_limit = stiff (so step_events fraction: every force and event moves
smoothly with the parameters) and an elastic rim (rim_damping_ratio 0: the damped rim's damper
stops where its force would pull, a kink in the cost the trials' Gauss-Newton fits do not settle
through in 8 iterations).  Under the paper's law forces switch at whole rows and the cost
is rugged at the scale of one row, so the linearised interval holds less well: the
Gauss-Newton fits of tune_trials do not converge there (steps of ~1 standard error go on), and
tune's own c_t_f scatters by ~1.25 of its standard errors with white noise (measured on this
issue), ~4.5 with correlated noise, which tune warns about (tests/test_tune.py).  What is
checked here is the intervals' construction, where the linearisation applies.  The window,
0..0.5 s, is the ramp phase the three values act in, short to keep 3 x 200 fits cheap
(~30 s of CPU in all)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from sheetsim.params import load_params
from sheetsim.studies import tune
from sheetsim.studies.tune.stats import residual_correlation

from tune_trials import band, clean_test, covered, run_trials

FREE = ["c_t_f", "k_t_f", "k_t_r"]
NOISE = {"roll_rate_deg": 3.0, "pitch_rate_deg": 2.0, "s_fl": 0.003, "s_rr": 0.003}
TRUTH = {"c_t_f": 5000.0, "k_t_f": 3e6, "k_t_r": 4e5}
T_END = 0.5              # ramp exit 0.28 s, the rear wheel off the ramp at 0.41 s
TRIALS = 200
LOW, HIGH = band(TRIALS)  # 181, 197
SEEDS = {"white": 1000, "half": 3000, "correlated": 5000}      # fresh seeds for each noise level
SIGMA_MS = 7.5           # Gaussian smoothing of white noise: correlation exp(-(k dt)^2 / (4 sigma^2)), 0.37 at 15 ms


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
def setting():
    truth = load_params("convertible").with_values(t_end=T_END, tyre_limit=1.0, rim_damping_ratio=0.0, **TRUTH)
    start = truth.with_values(**{n: 1.15 * v for n, v in TRUTH.items()})    # tune's bounds: /10..x10 around it
    return truth, start, clean_test(truth, list(NOISE))


def noisy_tests(clean, seed0, noise):
    tests = []
    for k in range(TRIALS):
        rng = np.random.default_rng(seed0 + k)
        test = clean.copy()
        for ch, sd in NOISE.items():
            test[ch] = clean[ch] + noise(rng, len(test), sd)
        tests.append(test)
    return tests


@pytest.fixture(scope="module")
def white(setting):
    truth, start, clean = setting
    out = {}
    for level, scale in (("white", 1.0), ("half", 0.5)):
        tests = noisy_tests(clean, SEEDS[level], lambda rng, n, sd, s=scale: rng.normal(0.0, s * sd, n))
        out[level] = (tests, run_trials(truth, start, FREE, tests))
    return out


@pytest.fixture(scope="module")
def correlated(setting):
    truth, start, clean = setting
    dt = truth["dt"]
    tests = noisy_tests(clean, SEEDS["correlated"], lambda rng, n, sd: smooth_noise(rng, n, sd, dt))
    return run_trials(truth, start, FREE, tests, noise_correlation={ch: true_correlation(dt) for ch in NOISE})


# -- white noise: two-sided ---------------------------------------------------------------

def white_misses(white, stretch=1.0) -> list:
    """(level, parameter, covered) for each count outside the 99 % band."""
    out = []
    for level, (_, trials) in white.items():
        for n in FREE:
            k = covered([t.unc.ci95[n] for t in trials], TRUTH[n], stretch)
            if not LOW <= k <= HIGH:
                out.append((level, n, k))
    return out


def test_white_noise_intervals_cover_within_the_binomial_band(white):
    assert white_misses(white) == []


def test_the_band_fails_intervals_too_narrow_or_too_wide(white):
    # 0.7x: about 83 % coverage, every count far below 181; 1.5x: 99.7 %, above 197 at each level
    narrow, wide = white_misses(white, 0.7), white_misses(white, 1.5)
    assert len(narrow) == 2 * len(FREE) and all(k < LOW for *_, k in narrow), narrow
    assert {level for level, *_ in wide} == {"white", "half"} and all(k > HIGH for *_, k in wide), wide


def test_the_intervals_halve_with_the_noise_and_the_noise_is_estimated(white):
    width = {level: {n: np.mean([math.log(t.unc.ci95[n][1] / t.unc.ci95[n][0]) for t in trials]) for n in FREE}
             for level, (_, trials) in white.items()}
    for n in FREE:
        assert width["half"][n] / width["white"][n] == pytest.approx(0.5, abs=0.03), width
    for level, scale in (("white", 1.0), ("half", 0.5)):
        _, trials = white[level]
        for ch, sd in NOISE.items():
            estimates = [t.unc.noise[ch] for t in trials]
            assert np.mean(estimates) == pytest.approx(scale * sd, rel=0.01), (ch, level)
            assert max(abs(t.unc.autocorrelation[ch]) for t in trials) < 0.2
        assert all(t.unc.warnings == [] for t in trials)


def test_tune_itself_reaches_the_trials_optimum_and_intervals(setting, white):
    """The trials' fits are the least-squares optimum tune finds from its start (15 % off):
    the same cost to 1e-3 on the chi-square scale (a few hundredths of a standard error apart,
    the two optimisers' tolerances), the same intervals."""
    _, start, _ = setting
    tests, trials = white["white"]
    for k in (0, 1):
        r = tune(start, tests[k], FREE, starts=0)
        t = trials[k]
        assert abs(2 * (t.problem.cost(t.problem.evaluate([t.u])[0]) - r.cost) / t.unc.s2) < 1e-3
        for n in FREE:
            assert abs(math.log(r.fitted[n] / t.fitted[n])) < 0.1 * t.unc.std_error[n] / t.fitted[n], n
            assert r.ci95[n] == pytest.approx(t.unc.ci95[n], rel=0.1 * t.unc.std_error[n] / t.fitted[n]), n


# -- correlated noise: at least nominal, at most 1.5x as wide as the truth's ---------------

def correlated_misses(trials, stretch=1.0) -> list:
    out = []
    for n in FREE:
        k = covered([t.unc.ci95[n] for t in trials], TRUTH[n], stretch)
        if k < LOW:
            out.append((n, "covered", k))
        ratio = [stretch * math.log(t.unc.ci95[n][1] / t.unc.ci95[n][0]) / math.log(t.known.ci95[n][1] / t.known.ci95[n][0])
                 for t in trials]
        if not 0.85 <= np.mean(ratio) <= 1.5:
            out.append((n, "mean width", np.mean(ratio)))
        if np.percentile(ratio, 95) > 1.5:
            out.append((n, "95th percentile width", np.percentile(ratio, 95)))
    return out


def test_widened_intervals_cover_at_least_nominally_at_most_1_5x_as_wide(correlated):
    assert correlated_misses(correlated) == []


def test_correlated_checks_fail_intervals_too_narrow_or_too_wide(correlated):
    assert {(n, what) for n, what, _ in correlated_misses(correlated, 0.7)} >= {(n, "covered") for n in FREE}
    assert {n for n, what, _ in correlated_misses(correlated, 1.5) if "width" in what} == set(FREE)


def test_independent_error_intervals_would_not_cover(correlated):
    # the power of the check above: the intervals that assume independent errors miss often
    for n in FREE:
        k = covered([t.unc.ci95_independent[n] for t in correlated], TRUTH[n])
        assert k < 0.8 * TRIALS, (n, k)
        assert np.median([t.unc.widening[n] for t in correlated]) > 2.0


def test_the_residual_correlation_is_estimated_to_the_band_of_independent_noise():
    rng = np.random.default_rng(5)
    dt = 1e-3
    rho = residual_correlation(smooth_noise(rng, 20000, 1.0, dt))
    want = true_correlation(dt, len(rho) - 1)
    assert 15 <= len(rho) - 1 <= 40                            # kept until it fades into the band
    assert np.abs(rho - want).max() < 0.05
    white = residual_correlation(rng.normal(0.0, 1.0, 20000))
    assert len(white) <= 3                                     # independent noise: (nearly) nothing kept
