"""The fleet's regression: inertias and c.g. of a vehicle from its mass, track and wheelbase,
learnt from NHTSA's unloaded measured fleet (``params.fleet.vehicles``; docs/sources.md S3.5).

One multivariate linear regression in logarithms, fitted by ordinary least squares (numpy):

    ln y_j = b_j0 + b_j1 ln(mass) + b_j2 ln(track) + b_j3 ln(wheelbase) + e_j

for the responses y = (I_roll, I_pitch, I_yaw, c.g. height above the ground, a_cg), with
track the mean of the front and rear tracks.  All responses share the design X, so the
residuals e = (e_1..e_5) of one vehicle have one covariance S (estimated from the residual
matrix, n - p degrees of freedom).  A new vehicle x0's prediction errors are jointly

    e0 ~ t_{n-p}(0, S (1 + h0)),    h0 = x0' (X'X)^-1 x0 (its leverage),

so the 100(1-alpha) % prediction interval of y_j is exp(x0 b_j +- t_{n-p,1-alpha/2} sqrt(S_jj (1 + h0)))
and the correlation of the errors is S's.  It is fitted by body group (cars; multipurpose
vehicles; pickups) where the group has at least ``MIN_GROUP`` vehicles, otherwise (vans) together
with its nearest group (``POOL_WITH``: vans with the multipurpose vehicles), one intercept each.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..errors import ParamError
from .fleet import GROUP_WORDS, Measured, vehicles

MIN_GROUP = 30
POOL_WITH = {"car": "mpv", "mpv": "van", "pickup": "mpv", "van": "mpv"}     # a small group's nearest
RESPONSES = ("I_roll", "I_pitch", "I_yaw", "cg_height", "a_cg")
PREDICTORS = ("mass", "track", "wheelbase")
UNITS = {"I_roll": "kg m^2", "I_pitch": "kg m^2", "I_yaw": "kg m^2", "cg_height": "m", "a_cg": "m",
         "mass": "kg", "track": "m", "wheelbase": "m"}
Z95 = 1.959963984540054


def _t_quantile(q: float, df: int) -> float:
    from scipy.stats import t

    return float(t.ppf(q, df))


@dataclass(frozen=True)
class Prediction:
    """A new vehicle's estimates: the median (exp of the fitted log), the sd of the log
    prediction error (the residual sd widened by the leverage), its t quantile and the errors'
    correlation."""
    names: tuple[str, ...]
    median: tuple[float, ...]
    log_sd: tuple[float, ...]               # sqrt(S_jj (1 + h0))
    correlation: tuple[tuple[float, ...], ...]
    df: int
    leverage: float
    fit: "Fit"

    def interval(self, name: str, level: float = 0.95) -> tuple[float, float]:
        j = self.names.index(name)
        t = _t_quantile(0.5 + level / 2, self.df)
        return (self.median[j] * math.exp(-t * self.log_sd[j]), self.median[j] * math.exp(t * self.log_sd[j]))

    def value(self, name: str) -> float:
        return self.median[self.names.index(name)]

    def sigma_lognormal(self, name: str) -> float:
        """The sd of ln(value) a lognormal with this median needs for its 95 % interval to be the
        t prediction interval (the t's heavier tails at n - p degrees of freedom)."""
        j = self.names.index(name)
        return self.log_sd[j] * _t_quantile(0.975, self.df) / Z95

    def place(self, name: str, value: float) -> float:
        """Where a value falls in the prediction: the t distribution's probability below it
        (0.025 and 0.975 are the 95 % interval's ends)."""
        from scipy.stats import t

        j = self.names.index(name)
        return float(t.cdf((math.log(value) - math.log(self.median[j])) / self.log_sd[j], self.df))


@dataclass(frozen=True)
class Fit:
    group: str                      # the body group asked for
    pooled: bool                    # fitted on the whole fleet with group intercepts
    members: tuple[Measured, ...]   # the vehicles it was fitted on
    columns: tuple[str, ...]        # the design's columns
    coef: np.ndarray                # p x k
    cov: np.ndarray                 # k x k residual covariance (of the logs)
    xtx_inv: np.ndarray             # p x p

    @property
    def n(self) -> int:
        return len(self.members)

    @property
    def df(self) -> int:
        return self.n - len(self.columns)

    def residual_sd(self, name: str) -> float:
        j = RESPONSES.index(name)
        return float(math.sqrt(self.cov[j, j]))

    def describe(self) -> str:
        other = GROUP_WORDS[POOL_WITH[self.group]]
        where = (f"{self.n} unloaded {GROUP_WORDS[self.group]} and {other}, an intercept each (fewer than "
                 f"{MIN_GROUP} {GROUP_WORDS[self.group]})" if self.pooled
                 else f"{self.n} unloaded {GROUP_WORDS[self.group]}")
        return f"NHTSA LVIPD regression on {where}"

    def row(self, mass: float, track: float, wheelbase: float) -> np.ndarray:
        x = [1.0, math.log(mass), math.log(track), math.log(wheelbase)]
        if self.pooled:
            x += [1.0 if self.group == g else 0.0 for g in self.columns[4:]]
        return np.array(x)

    def predict(self, mass: float, track: float, wheelbase: float) -> Prediction:
        x = self.row(mass, track, wheelbase)
        h0 = float(x @ self.xtx_inv @ x)
        mu = x @ self.coef
        sd = np.sqrt(np.diag(self.cov) * (1 + h0))
        r = self.cov / np.sqrt(np.outer(np.diag(self.cov), np.diag(self.cov)))
        return Prediction(RESPONSES, tuple(float(v) for v in np.exp(mu)), tuple(float(v) for v in sd),
                          tuple(tuple(float(v) for v in row) for row in r), self.df, h0, self)

    def ranges(self) -> dict[str, tuple[float, float]]:
        """The predictors' range over the vehicles fitted."""
        return {p: (min(_predictors(v)[i] for v in self.members), max(_predictors(v)[i] for v in self.members))
                for i, p in enumerate(PREDICTORS)}


def _predictors(v: Measured) -> tuple[float, float, float]:
    return v.mass, v.track, v.wheelbase


def _responses(v: Measured) -> tuple[float, ...]:
    return v.I_roll, v.I_pitch, v.I_yaw, v.cg_height, v.a_cg


def fit_on(members, group: str, pooled: bool) -> Fit:
    """The regression on these vehicles (``pooled``: with an intercept per group beyond the first)."""
    members = tuple(members)
    groups = sorted({v.group for v in members}) if pooled else []
    columns = ("1", "ln mass", "ln track", "ln wheelbase") + tuple(groups[1:])
    X = np.array([[1.0, *(math.log(p) for p in _predictors(v))] + [1.0 if v.group == g else 0.0 for g in groups[1:]]
                  for v in members])
    Y = np.log(np.array([_responses(v) for v in members]))
    n, p = X.shape
    if n <= p + 2:
        raise ParamError(f"the fleet regression needs more than {p + 2} vehicles, got {n}")
    coef, *_ = np.linalg.lstsq(X, Y, rcond=None)
    resid = Y - X @ coef
    cov = resid.T @ resid / (n - p)
    return Fit(group, pooled, members, columns, coef, cov, np.linalg.inv(X.T @ X))


@lru_cache(maxsize=None)
def fleet_fit(group: str) -> Fit:
    """The regression for a body group: on the group's vehicles when it has ``MIN_GROUP``, else
    on them and the nearest group's (``POOL_WITH``), with an intercept each."""
    if group not in GROUP_WORDS:
        raise ParamError(f"unknown body group {group!r}; expected {', '.join(GROUP_WORDS)}")
    members = [v for v in vehicles() if v.group == group]
    if len(members) >= MIN_GROUP:
        return fit_on(members, group, pooled=False)
    return fit_on([v for v in vehicles() if v.group in (group, POOL_WITH[group])], group, pooled=True)


def fleet_range() -> dict[str, tuple[float, float]]:
    """The predictors' range over the whole unloaded fleet."""
    values = [_predictors(v) for v in vehicles()]
    return {p: (min(x[i] for x in values), max(x[i] for x in values)) for i, p in enumerate(PREDICTORS)}


def leave_one_out(group: str, level: float = 0.95) -> dict[str, float]:
    """The fraction of the group's vehicles whose measured value falls in the prediction
    interval of the regression fitted without that vehicle, per response."""
    fit = fleet_fit(group)
    hits = {name: 0 for name in RESPONSES}
    members = [v for v in fit.members if v.group == group]
    for v in members:
        rest = [w for w in fit.members if w is not v]
        pred = fit_on(rest, group, fit.pooled).predict(*_predictors(v))
        for name, measured in zip(RESPONSES, _responses(v)):
            low, high = pred.interval(name, level)
            hits[name] += low <= measured <= high
    return {name: hits[name] / len(members) for name in RESPONSES}


def nearest(mass: float, track: float, wheelbase: float, group: str | None = None, k: int = 5) -> list[Measured]:
    """The ``k`` measured vehicles nearest in ln(mass), ln(track), ln(wheelbase), each scaled by
    its sd over the fleet (of the group, if given and it has any)."""
    pool = [v for v in vehicles() if group is None or v.group == group] or list(vehicles())
    logs = np.log(np.array([_predictors(v) for v in vehicles()]))
    scale = logs.std(axis=0)
    target = np.log(np.array([mass, track, wheelbase]))
    d = [float(np.sqrt((((np.log(np.array(_predictors(v))) - target) / scale) ** 2).sum())) for v in pool]
    order = np.argsort(d, kind="stable")[:k]
    return [pool[i] for i in order]


# the regression group of each bundled vehicle
TEMPLATE_GROUP = {"convertible": "car", "midsize": "car", "suv": "mpv"}


@dataclass(frozen=True)
class Placed:
    """A parameter set's value beside the fleet's prediction for it."""
    name: str
    value: float                  # in the fleet's definition (a c.g. height above the ground)
    median: float
    low: float
    high: float
    place: float                  # the t distribution's probability below the value
    unit: str
    said: str                     # what was predicted from what

    @property
    def inside(self) -> bool:
        return self.low <= self.value <= self.high


def mass_prediction(group: str, track: float, wheelbase: float) -> tuple[float, float, int]:
    """ln mass on ln track and ln wheelbase over the group's fitted vehicles: (median, sd of the
    log prediction error with its leverage, degrees of freedom)."""
    members = fleet_fit(group).members
    X = np.array([[1.0, math.log(v.track), math.log(v.wheelbase)] for v in members])
    y = np.log([v.mass for v in members])
    coef, *_ = np.linalg.lstsq(X, y, rcond=None)
    df = len(y) - 3
    s2 = float(((y - X @ coef) ** 2).sum() / df)
    x0 = np.array([1.0, math.log(track), math.log(wheelbase)])
    h0 = float(x0 @ np.linalg.inv(X.T @ X) @ x0)
    return float(math.exp(x0 @ coef)), math.sqrt(s2 * (1 + h0)), df


def against_fleet(ps, group: str, level: float = 0.95) -> list[Placed]:
    """Each mass, inertia and c.g. value of ``ps`` in the fleet's prediction interval for a
    vehicle of its mass, track and wheelbase (its mass: for its track and wheelbase)."""
    from scipy.stats import t

    track = (ps["track_f"] + ps["track_r"]) / 2
    fit = fleet_fit(group)
    pred = fit.predict(ps["mass"], track, ps["wheelbase"])
    out = []
    median, sd, df = mass_prediction(group, track, ps["wheelbase"])
    q = _t_quantile(0.5 + level / 2, df)
    out.append(Placed("mass", ps["mass"], median, median * math.exp(-q * sd), median * math.exp(q * sd),
                      float(t.cdf(math.log(ps["mass"] / median) / sd, df)), "kg",
                      f"ln mass on ln track, ln wheelbase; {fit.describe()}"))
    said = f"from mass, track, wheelbase; {fit.describe()}"
    for name, response, value in (("I_roll", "I_roll", ps["I_roll"]), ("I_pitch", "I_pitch", ps["I_pitch"]),
                                  ("h_cg", "cg_height", ps["h_cg"] + ps["tyre_radius"]), ("a_cg", "a_cg", ps["a_cg"])):
        low, high = pred.interval(response, level)
        out.append(Placed(name, value, pred.value(response), low, high, pred.place(response, value), UNITS[response],
                          said + (" (h_cg + tyre_radius: the c.g. above the ground)" if name == "h_cg" else "")))
    return out
