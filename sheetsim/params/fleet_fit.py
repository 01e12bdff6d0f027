"""The fleet's model: inertias and c.g. of a vehicle from its mass, track and wheelbase, learnt
from NHTSA's unloaded measured fleet (``params.fleet.vehicles``; docs/sources.md S3.5).

Two linear models in logarithms, fitted by ordinary least squares (numpy) on the same vehicles:

- the **regression** (c.g. height above the ground and a_cg everywhere; the vans' pitch and yaw):
  ``ln y = b0 + b1 ln(mass) + b2 ln(track) + b3 ln(wheelbase) + e``;
- the **dimensional model** (the inertias, ``DIMENSIONAL``): a radius of gyration a constant
  share of a length, ``I = mass (k L)^2`` with L the track for roll and the wheelbase for pitch
  and yaw: ``ln(I / (mass L^2)) = c + e``.  One parameter instead of four, and it extrapolates
  as the physics says (I proportional to mass); the regression's exponents, from collinear
  predictors, are far from it (the cars' roll: mass^0.60 track^1.96 wheelbase^1.31).

with track the mean of the front and rear tracks.  Each response j has its design X_j (the four
columns, or the constant) and its residuals r_j on the n vehicles, ``df_j = n - p_j`` degrees of
freedom, ``s_j^2 = r_j'r_j / df_j``; the five residual vectors give one covariance
``S_jk = r_j'r_k / sqrt(df_j df_k)`` (positive semi-definite; its correlation is the residuals').
A new vehicle x0's log prediction errors have the covariance

    C_jk = S_jk (1 + h_jk),    h_jk = x0_j' (X_j'X_j)^-1 X_j'X_k (X_k'X_k)^-1 x0_k,

h_jj = h_j the response's own leverage (1/n for a constant, x0'(X'X)^-1 x0 for the regression;
a constant and the regression share 1/n, the constant lying in the regression's span).  The
marginal 95 % interval of y_j is exp(mu_j +- t_{df_j, 0.975} sqrt(C_jj)), each response with its
own model's degrees of freedom; the joint errors carry C's correlation (``uq`` samples them as
one joint lognormal whose marginal 95 % intervals are these t intervals: ``sigma_lognormal``).

The fit is by body group (cars; multipurpose vehicles; pickups) where the group has at least
``MIN_GROUP`` vehicles, otherwise (vans) with its nearest group (``POOL_WITH``: vans with the
multipurpose vehicles), an intercept (a constant) each.  A group takes an inertia from the
dimensional model where, held out (``held_out``: each vehicle left out, the model fitted on the
rest), its RMS log error is within ``COMPARABLE`` of the regression's and its 95 % interval
covers at least 90 %:

    RMS log error held out, dimensional / regression   I_roll          I_pitch         I_yaw
    cars (52)                                          0.0921/0.0862   0.0720/0.0757   0.0711/0.0751
    multipurpose vehicles (34)                         0.1362/0.1349   0.0738/0.0710   0.0634/0.0656
    pickups (34)                                       0.1132/0.1155   0.0644/0.0684   0.0627/0.0608
    vans (13, with the MPVs)                           0.1233/0.1188   0.1396/0.1098   0.1216/0.0999

    95 % interval's coverage held out, %, the same     I_roll          I_pitch         I_yaw
    cars                                               92/92           94/96           92/90
    multipurpose vehicles                              94/94           97/97           94/94
    pickups                                            94/97           91/91           91/94
    vans                                               100/100         69/92           69/92

so every group but the vans takes all three from it; the vans take roll (their pitch and yaw
from the constant are 22-27 % worse and cover 69 %: the regression).  The c.g. height stays
with the regression (cars 0.0289 against the constant share of the track's 0.0412).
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
# the dimensional model of each response: y / (mass^a L^b) is a constant; (a, L, b)
SCALE = {"I_roll": (1, "track", 2), "I_pitch": (1, "wheelbase", 2), "I_yaw": (1, "wheelbase", 2),
         "cg_height": (0, "track", 1), "a_cg": (0, "wheelbase", 1)}
# the responses each group takes from the dimensional model (the module's docstring: held out, it
# predicts them as well as the regression; tests/test_fleet.py checks the rule still picks these)
DIMENSIONAL = {"car": ("I_roll", "I_pitch", "I_yaw"), "mpv": ("I_roll", "I_pitch", "I_yaw"),
               "pickup": ("I_roll", "I_pitch", "I_yaw"), "van": ("I_roll",)}
COMPARABLE = 1.10          # held out, the dimensional model's RMS log error at most 10 % above the regression's
Z95 = 1.959963984540054


def _t_quantile(q: float, df: int) -> float:
    from scipy.stats import t

    return float(t.ppf(q, df))


@dataclass(frozen=True)
class Prediction:
    """A new vehicle's estimates: the median (exp of the fitted log), the sd of the log
    prediction error (the residual sd widened by the leverage), each response's degrees of
    freedom and leverage, and the errors' correlation."""
    names: tuple[str, ...]
    median: tuple[float, ...]
    log_sd: tuple[float, ...]               # sqrt(C_jj) = sqrt(s_j^2 (1 + h_j))
    correlation: tuple[tuple[float, ...], ...]
    dfs: tuple[int, ...]
    leverages: tuple[float, ...]
    fit: "Fit"

    def df(self, name: str) -> int:
        return self.dfs[self.names.index(name)]

    def leverage(self, name: str) -> float:
        return self.leverages[self.names.index(name)]

    def interval(self, name: str, level: float = 0.95) -> tuple[float, float]:
        j = self.names.index(name)
        t = _t_quantile(0.5 + level / 2, self.dfs[j])
        return (self.median[j] * math.exp(-t * self.log_sd[j]), self.median[j] * math.exp(t * self.log_sd[j]))

    def value(self, name: str) -> float:
        return self.median[self.names.index(name)]

    def sigma_lognormal(self, name: str) -> float:
        """The sd of ln(value) a lognormal with this median needs for its 95 % interval to be the
        t prediction interval (the t's heavier tails at the response's degrees of freedom)."""
        j = self.names.index(name)
        return self.log_sd[j] * _t_quantile(0.975, self.dfs[j]) / Z95

    def place(self, name: str, value: float) -> float:
        """Where a value falls in the prediction: the t distribution's probability below it
        (0.025 and 0.975 are the 95 % interval's ends)."""
        from scipy.stats import t

        j = self.names.index(name)
        return float(t.cdf((math.log(value) - math.log(self.median[j])) / self.log_sd[j], self.dfs[j]))


@dataclass(frozen=True)
class Fit:
    group: str                      # the body group asked for
    pooled: bool                    # fitted with the nearest group, an intercept each
    members: tuple[Measured, ...]   # the vehicles it was fitted on
    groups: tuple[str, ...]         # the groups among the members (pooled: the first has no column of its own)
    dimensional: tuple[str, ...]    # the responses from the dimensional model
    designs: dict                   # "regression" / "dimensional" -> n x p design
    coef: tuple[np.ndarray, ...]    # per response
    resid: np.ndarray               # n x k residuals (of the logs)

    @property
    def n(self) -> int:
        return len(self.members)

    def model(self, name: str) -> str:
        return "dimensional" if name in self.dimensional else "regression"

    def _design(self, name: str) -> np.ndarray:
        return self.designs[self.model(name)]

    def df(self, name: str) -> int:
        return self.n - self._design(name).shape[1]

    def residual_sd(self, name: str) -> float:
        r = self.resid[:, RESPONSES.index(name)]
        return float(math.sqrt(r @ r / self.df(name)))

    def covariance(self) -> np.ndarray:
        """S: the residuals' covariance, S_jk = r_j'r_k / sqrt(df_j df_k)."""
        d = np.array([1 / math.sqrt(self.df(name)) for name in RESPONSES])
        return (self.resid.T @ self.resid) * np.outer(d, d)

    def ratio(self, name: str) -> float:
        """The dimensional model's constant for the group asked for: a radius of gyration over
        its length (sqrt of exp c) for an inertia, the share of the length for a c.g. value."""
        a, _, b = SCALE[name]
        c = float(self.coef[RESPONSES.index(name)] @ self._row("dimensional", 1.0, 1.0, 1.0))
        return math.exp(c / b) if a else math.exp(c)

    def describe(self) -> str:
        other = GROUP_WORDS[POOL_WITH[self.group]]
        where = (f"{self.n} unloaded {GROUP_WORDS[self.group]} and {other}, an intercept each (fewer than "
                 f"{MIN_GROUP} {GROUP_WORDS[self.group]})" if self.pooled
                 else f"{self.n} unloaded {GROUP_WORDS[self.group]}")
        return f"NHTSA LVIPD fit on {where}"

    def said(self, name: str) -> str:
        """The response's model in words."""
        if name not in self.dimensional:
            return "regression of ln value on ln mass, ln track, ln wheelbase"
        a, length, _ = SCALE[name]
        k = self.ratio(name)
        if a:
            return (f"dimensional: the {name[2:]} radius of gyration {k:.4f} {length}s, {name} = mass ({k:.4f} "
                    f"{length})^2")
        return f"dimensional: {k:.4f} {length}s"

    def _row(self, model: str, mass: float, track: float, wheelbase: float) -> np.ndarray:
        x = [1.0] if model == "dimensional" else [1.0, math.log(mass), math.log(track), math.log(wheelbase)]
        return np.array(x + [1.0 if self.group == g else 0.0 for g in self.groups[1:]])

    def predict(self, mass: float, track: float, wheelbase: float) -> Prediction:
        size = {"mass": mass, "track": track, "wheelbase": wheelbase}
        rows = [self._row(self.model(name), mass, track, wheelbase) for name in RESPONSES]
        # A_j x0_j with A_j = (X_j'X_j)^-1: then h_jk = (X_j A_j x0_j)' (X_k A_k x0_k)
        inv = {m: np.linalg.inv(X.T @ X) for m, X in self.designs.items()}
        u = np.array([self._design(name) @ (inv[self.model(name)] @ x) for name, x in zip(RESPONSES, rows)])
        h = u @ u.T
        C = self.covariance() * (1 + h)
        mu = []
        for name, x, b in zip(RESPONSES, rows, self.coef):
            a, length, p = SCALE[name]
            offset = a * math.log(mass) + p * math.log(size[length]) if name in self.dimensional else 0.0
            mu.append(float(x @ b) + offset)
        sd = np.sqrt(np.diag(C))
        r = C / np.outer(sd, sd)
        return Prediction(RESPONSES, tuple(math.exp(v) for v in mu), tuple(float(v) for v in sd),
                          tuple(tuple(float(v) for v in row) for row in r),
                          tuple(self.df(name) for name in RESPONSES), tuple(float(v) for v in np.diag(h)), self)

    def ranges(self) -> dict[str, tuple[float, float]]:
        """The predictors' range over the vehicles fitted."""
        return {p: (min(_predictors(v)[i] for v in self.members), max(_predictors(v)[i] for v in self.members))
                for i, p in enumerate(PREDICTORS)}


def _predictors(v: Measured) -> tuple[float, float, float]:
    return v.mass, v.track, v.wheelbase


def _responses(v: Measured) -> tuple[float, ...]:
    return v.I_roll, v.I_pitch, v.I_yaw, v.cg_height, v.a_cg


def _offset(v: Measured, name: str) -> float:
    a, length, b = SCALE[name]
    return a * math.log(v.mass) + b * math.log(getattr(v, length))


def fit_on(members, group: str, pooled: bool, dimensional=None) -> Fit:
    """The model on these vehicles (``pooled``: with an intercept per group beyond the first);
    ``dimensional`` the responses from the dimensional model (default: the group's, ``DIMENSIONAL``)."""
    members = tuple(members)
    dimensional = tuple(DIMENSIONAL[group] if dimensional is None else dimensional)
    groups = tuple(sorted({v.group for v in members})) if pooled else (group,)
    G = np.array([[1.0] + [1.0 if v.group == g else 0.0 for g in groups[1:]] for v in members])
    X = np.hstack([G[:, :1], np.log(np.array([_predictors(v) for v in members])), G[:, 1:]])
    designs = {"regression": X, "dimensional": G}
    n, p = X.shape
    if n <= p + 2:
        raise ParamError(f"the fleet regression needs more than {p + 2} vehicles, got {n}")
    coef, resid = [], []
    for j, name in enumerate(RESPONSES):
        D = G if name in dimensional else X
        y = np.log([_responses(v)[j] for v in members])
        if name in dimensional:
            y = y - np.array([_offset(v, name) for v in members])
        b, *_ = np.linalg.lstsq(D, y, rcond=None)
        coef.append(b)
        resid.append(y - D @ b)
    return Fit(group, pooled, members, groups, dimensional, designs, tuple(coef), np.array(resid).T)


@lru_cache(maxsize=None)
def fleet_fit(group: str) -> Fit:
    """The model for a body group: on the group's vehicles when it has ``MIN_GROUP``, else on
    them and the nearest group's (``POOL_WITH``), with an intercept each."""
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


@dataclass(frozen=True)
class HeldOut:
    """Each of a group's vehicles predicted by the model fitted without it: per response, the
    share inside the prediction interval and the RMS log error."""
    coverage: dict
    rms: dict


def held_out(group: str, level: float = 0.95, dimensional=None) -> HeldOut:
    """Leave-one-out over the group's vehicles, with the group's models or ``dimensional``'s
    (``()``: the regression for all five; ``RESPONSES``: the dimensional model for all five)."""
    fit = fleet_fit(group)
    hits = {name: 0 for name in RESPONSES}
    squares = {name: 0.0 for name in RESPONSES}
    members = [v for v in fit.members if v.group == group]
    for v in members:
        rest = [w for w in fit.members if w is not v]
        pred = fit_on(rest, group, fit.pooled, dimensional).predict(*_predictors(v))
        for name, measured in zip(RESPONSES, _responses(v)):
            low, high = pred.interval(name, level)
            hits[name] += low <= measured <= high
            squares[name] += math.log(measured / pred.value(name)) ** 2
    return HeldOut({name: hits[name] / len(members) for name in RESPONSES},
                   {name: math.sqrt(squares[name] / len(members)) for name in RESPONSES})


def leave_one_out(group: str, level: float = 0.95, dimensional=None) -> dict[str, float]:
    """The fraction of the group's vehicles whose measured value falls in the prediction
    interval of the model fitted without that vehicle, per response (``held_out``)."""
    return held_out(group, level, dimensional).coverage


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
    for name, response, value in (("I_roll", "I_roll", ps["I_roll"]), ("I_pitch", "I_pitch", ps["I_pitch"]),
                                  ("I_yaw", "I_yaw", ps["I_yaw"]),
                                  ("h_cg", "cg_height", ps["h_cg"] + ps["tyre_radius"]), ("a_cg", "a_cg", ps["a_cg"])):
        low, high = pred.interval(response, level)
        said = f"{fit.said(response)}; {fit.describe()}"
        out.append(Placed(name, value, pred.value(response), low, high, pred.place(response, value), UNITS[response],
                          said + (" (h_cg + tyre_radius: the c.g. above the ground)" if name == "h_cg" else "")))
    return out
