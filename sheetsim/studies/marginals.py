"""The uncertain inputs' marginal distributions as quantile functions, each the same bits as
the scipy.stats frozen distribution it stands for (``scipy()`` gives that distribution;
tests/test_sobol_points.py holds the two to the bit).

Why not the frozen distributions themselves: importing scipy.stats takes 0.8-1.0 s, on the
critical path of every ``uq`` (see ``sobol_points``).  The uniform and triangular quantiles
are closed forms; the normal and lognormal use ``scipy.special.ndtri`` (0.2 s to import,
only when a file has one); a truncated normal is scipy's ``truncnorm`` itself.  Each applies
scipy's ``rv_continuous.ppf`` arithmetic: the standard quantile times scale plus loc, the
support's ends at q = 0 and 1, NaN outside [0, 1].
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Marginal:
    """One distribution: ``kind`` (uniform, triangular, normal, lognormal, truncnorm) and
    scipy's shape, loc and scale."""

    kind: str
    loc: float
    scale: float
    shape: tuple = ()

    def ppf(self, q):
        q = np.asarray(q, dtype=float)
        if self.kind == "truncnorm":
            return self.scipy().ppf(q)
        inner = (q > 0) & (q < 1)
        out = np.where(inner, self._standard_ppf(np.where(inner, q, 0.5)) * self.scale + self.loc, np.nan)
        low, high = self._support()
        out = np.where(q == 0, low * self.scale + self.loc, out)
        out = np.where(q == 1, high * self.scale + self.loc, out)
        return out if out.ndim else float(out)

    def _standard_ppf(self, q):
        if self.kind == "uniform":
            return q
        if self.kind == "triangular":
            (c,) = self.shape
            return np.where(q < c, np.sqrt(c * q), 1 - np.sqrt((1 - c) * (1 - q)))
        from scipy.special import ndtri

        if self.kind == "normal":
            return ndtri(q)
        (s,) = self.shape                          # lognormal: exp(s z), scale the median
        return np.exp(s * ndtri(q))

    def _support(self):
        return {"uniform": (0.0, 1.0), "triangular": (0.0, 1.0), "normal": (-math.inf, math.inf),
                "lognormal": (0.0, math.inf)}[self.kind]

    def scipy(self):
        """scipy.stats' frozen distribution of the same law."""
        from scipy import stats

        law = {"uniform": stats.uniform, "triangular": stats.triang, "normal": stats.norm,
               "lognormal": stats.lognorm, "truncnorm": stats.truncnorm}[self.kind]
        return law(*self.shape, loc=self.loc, scale=self.scale)


def uniform(low: float, high: float) -> Marginal:
    return Marginal("uniform", low, high - low)


def triangular(low: float, mode: float, high: float) -> Marginal:
    return Marginal("triangular", low, high - low, ((mode - low) / (high - low),))


def normal(mean: float, sd: float, low: float = -math.inf, high: float = math.inf) -> Marginal:
    if math.isinf(low) and math.isinf(high):
        return Marginal("normal", mean, sd)
    return Marginal("truncnorm", mean, sd, ((low - mean) / sd, (high - mean) / sd))


def lognormal(median: float, sigma: float) -> Marginal:
    return Marginal("lognormal", 0.0, median, (sigma,))
