"""The design and the marginals without scipy.stats (issue 35) are scipy.stats' own, to the
bit: the scrambled Sobol' points against ``qmc.Sobol(d, scramble=True, seed=seed).random(n)``
and each quantile function against the frozen distribution it stands for."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats
from scipy.stats import qmc

from sheetsim.errors import SheetsimError
from sheetsim.studies import marginals
from sheetsim.studies.sobol_points import scrambled_sobol
from sheetsim.studies.uncertain import load_uncertain, sample


@pytest.mark.parametrize("d", [1, 2, 3, 10, 27, 61])
def test_sobol_points_are_scipys_to_the_bit(d):
    for n in (1, 2, 8, 1024):
        for seed in (0, 1, 123456789):
            assert np.array_equal(scrambled_sobol(d, n, seed), qmc.Sobol(d, scramble=True, seed=seed).random(n)), (n, seed)


def test_a_large_sobol_design_is_scipys_and_balanced():
    u = scrambled_sobol(27, 32768, 5)
    assert np.array_equal(u, qmc.Sobol(27, scramble=True, seed=5).random(32768))
    # a (0, m, d)-net's balance: each half of each axis holds exactly half the points
    assert ((u < 0.5).sum(axis=0) == 16384).all() and 0 <= u.min() and u.max() < 1


def test_sobol_limits_name_themselves():
    with pytest.raises(SheetsimError, match="at most 21201"):
        scrambled_sobol(21202, 2)
    with pytest.raises(SheetsimError, match=r"at most 2\*\*30"):
        scrambled_sobol(2, (1 << 30) + 1)


LAWS = [marginals.uniform(-3.0, 7.5), marginals.triangular(0.22, 0.25, 0.30), marginals.triangular(1.0, 1.0, 2.0),
        marginals.triangular(1.0, 2.0, 2.0), marginals.normal(1380.0, 20.0), marginals.lognormal(2e6, 0.4),
        marginals.normal(1380.0, 20.0, 1250.0, math.inf), marginals.normal(0.1, 0.02, 0.05, 0.12)]


@pytest.mark.parametrize("law", LAWS, ids=lambda m: f"{m.kind}{m.shape}")
def test_each_quantile_is_scipys_to_the_bit(law):
    q = np.concatenate([np.random.default_rng(3).random(20000), scrambled_sobol(1, 1024, 2)[:, 0],
                        [0.0, 1.0, 1e-12, 1e-9, 0.5, 1 - 1e-12, -0.1, 1.1, math.nan]])
    ours, theirs = law.ppf(q), law.scipy().ppf(q)
    assert np.array_equal(ours, theirs, equal_nan=True)
    assert np.array_equal(np.signbit(ours), np.signbit(theirs))
    assert law.ppf(1e-9) == theirs[-6] and isinstance(law.ppf(0.3), float)


def test_a_default_study_draws_scipys_samples_without_importing_scipy_stats(tmp_path):
    import subprocess
    import sys

    (tmp_path / "u.toml").write_text('[uncertain]\nmass = { pct = 5 }\nh_cg = { dist = "triangular", low = 0.22, '
                                     'mode = 0.25, high = 0.30 }\nc_t_f = { dist = "uniform", low = 5000, high = 12000 }\n')
    code = ("import sys, numpy as np, sheetsim\n"
            "from sheetsim.studies.uncertain import load_uncertain, sample\n"
            "rows = sample(load_uncertain('u.toml', sheetsim.load_params('convertible')), 256, 'sobol', 4)\n"
            "np.save('cols.npy', np.array([rows.columns[n] for n in ('mass', 'h_cg', 'c_t_f')]))\n"
            "print(sorted(m for m in sys.modules if m.startswith('scipy')))\n")
    done = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    assert done.stdout.strip() == "[]"
    import sheetsim

    entries = load_uncertain(tmp_path / "u.toml", sheetsim.load_params("convertible"))
    u = qmc.Sobol(3, scramble=True, seed=4).random(256)
    mass = sheetsim.load_params("convertible")["mass"]
    expected = [stats.uniform(mass * 0.95, mass * 1.05 - mass * 0.95).ppf(u[:, 0]),
                stats.triang(c=(0.25 - 0.22) / (0.30 - 0.22), loc=0.22, scale=0.30 - 0.22).ppf(u[:, 1]),
                stats.uniform(loc=5000, scale=7000).ppf(u[:, 2])]
    assert np.array_equal(np.load(tmp_path / "cols.npy"), np.array(expected))
    assert sample(entries, 256, "sobol", 4) == sample(entries, 256, "sobol", 4)
