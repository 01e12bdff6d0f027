"""Tuning the unknowns to a test (the paper's method), from a realistic start and with how
sure it is.

1. a global stage: a scrambled Sobol sample of the free parameters over their bounds (plus
   the start), run as one batch;
2. local least-squares fits from the best K distinct points; the best is kept, and whether
   the others ended at the same place is reported;
3. the uncertainty at the optimum: standard errors, 95 % intervals, correlations, and
   warnings for what the channels cannot tell apart (sheetsim.studies.tune.stats).

The pieces: problem (bounds, window, residuals), fit (the two stages), stats
(uncertainty, agreement, profiles), output (report, JSON, tuned TOML).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ...errors import SheetsimError
from ...params import ParamSet
from ...engine import derived_values
from ..common import announce
from .fit import check_starts, global_stage, local_fit, pick_starts, start_point
from .problem import T_OFFSET, Problem, contact_end, free_parameters
from .stats import CORRELATED_NOISE, agreement, uncertainty
from .stats import profile as profile_of

if TYPE_CHECKING:
    import pandas as pd

ON_BOUND = 1e-3         # a fitted value this close to a bound (unit cube) is flagged


@dataclass
class TuneResult:
    params: ParamSet                        # the base with the fitted values (t_offset is not a parameter)
    fitted: dict[str, float]
    start: dict[str, float]
    residual_rms: dict[str, float]          # per channel, model - measured, in its unit
    cost: float
    evaluations: int                        # model runs, all stages
    success: bool
    message: str
    bounds: dict[str, tuple[float, float]] = field(default_factory=dict)
    bound_notes: dict[str, str] = field(default_factory=dict)
    std_error: dict[str, float | None] = field(default_factory=dict)
    ci95: dict[str, list[float] | None] = field(default_factory=dict)
    correlation: dict[str, dict[str, float | None]] = field(default_factory=dict)
    std_error_independent: dict[str, float | None] = field(default_factory=dict)   # as if errors were independent
    ci95_independent: dict[str, list[float] | None] = field(default_factory=dict)
    widening: dict[str, float | None] = field(default_factory=dict)  # ci95 width / independent width
    correlation_lags: dict[str, int] = field(default_factory=dict)   # lags of residual correlation, per channel
    noise: dict[str, float] = field(default_factory=dict)   # estimated residual sd per channel
    autocorrelation: dict[str, float] = field(default_factory=dict)   # lag-1, of the residuals
    starts: list[dict] = field(default_factory=list)        # one per local fit: start, end, cost, ...
    global_samples: int = 0
    agree: bool | None = None
    spread: dict[str, float] = field(default_factory=dict)  # relative spread of the equally good ends
    on_bound: list[str] = field(default_factory=list)
    window: tuple[float, float] = (0.0, 0.0)
    window_note: str = ""
    channels: list[str] = field(default_factory=list)
    weights: dict[str, float] = field(default_factory=dict)
    units: dict[str, str] = field(default_factory=dict)
    loss: str = "linear"
    profiles: dict[str, dict] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    seconds: dict[str, float] = field(default_factory=dict)  # global, local, uncertainty, profile
    batches: int = 0                        # simulate_batch calls
    test_name: str = "test data"
    known_offset: float = 0.0               # t_offset used when it is not free
    problem: object = field(default=None, repr=False)       # what was fitted (stats.uncertainty can redo it)
    u: object = field(default=None, repr=False)             # the optimum in the unit cube
    log_space: dict[str, bool] = field(default_factory=dict)  # fitted in ln(value)

    @property
    def values(self) -> dict[str, float]:
        """The fitted model parameters (without t_offset): what carries onto another vehicle."""
        return {k: v for k, v in self.fitted.items() if k != T_OFFSET}

    @property
    def t_offset(self) -> float:
        return self.fitted.get(T_OFFSET, self.known_offset)


def tune(base: ParamSet, test: pd.DataFrame, free, bounds: dict | None = None, max_evals: int = 200, *,
         starts: int = 256, local: int = 4, window=None, weights: dict | None = None, loss: str = "linear",
         f_scale: float = 0.1, seed: int = 0, profile=(), t_offset: float = 0.0,
         test_name: str = "test data") -> TuneResult:
    """Fit the ``free`` parameters (and ``t_offset``, if listed) of ``base`` to the measured
    channels of ``test`` (a DataFrame: ``t`` then Simulation column names).

    bounds: name -> (low, high); default start /10 .. x10 (t_offset +-0.05 s).
    starts: Sobol points of the global stage (a power of 2; 0 = one local fit from the start).
    local: local fits from the best distinct points.  window: (t0, t1) model times compared,
    "all" the whole test (default: the measured range, cut at first ground contact).  weights: channel -> factor.
    loss: linear, soft_l1, huber or cauchy (f_scale: where a robust loss turns, in units of a
    channel's spread).  profile: names to profile.  max_evals: per local fit."""
    check_starts(starts, local)
    if max_evals < 1:
        raise SheetsimError(f"max_evals {max_evals}: expected at least 1")
    free = list(free)
    for name in profile:
        if name not in free:
            raise SheetsimError(f"--profile {name}: not a free parameter (--free {','.join(free)})")
    spec = free_parameters(base, free, bounds, t_offset)
    problem = Problem(base, test, spec, window=window, weights=weights, loss=loss, f_scale=f_scale,
                      t_offset=t_offset)
    # tell the engine what lies ahead so it compiles the loop when that pays (a typical fit)
    announce(problem.base, starts + 1 + local * 25 * (len(spec) + 1))
    clock = time.perf_counter()
    seconds = {}
    if starts:
        U, costs = global_stage(problem, starts, seed)
        picks = pick_starts(U, costs, local)
    else:
        picks = [start_point(problem)]
    seconds["global"] = time.perf_counter() - clock
    clock = time.perf_counter()
    fits = [local_fit(problem, u0, max_evals) for u0 in picks]
    best = min(fits, key=lambda f: f.cost)
    for _ in range(3 if window is None else 0):
        # the paper's model stops at first ground contact: so must the comparison, for the fit
        end = _fitted_end(problem, best)
        if end is None or end >= problem.window[1] - problem.base["dt"] / 2:
            break
        problem = problem.cut_window(end)
        fits = [_refit(problem, f, max_evals) for f in fits]
        best = min(fits, key=lambda f: f.cost)
    seconds["local"] = time.perf_counter() - clock
    clock = time.perf_counter()
    unc = uncertainty(problem, best.u)
    seconds["uncertainty"] = time.perf_counter() - clock
    clock = time.perf_counter()
    profiles, notes = {}, []
    for attempt in range(4 if profile else 0):
        # a profile that finds a better fit than the local fits (the objective is rugged at
        # the scale of the interval: events move by whole rows) restarts from it, at most 3 times
        profiles = {name: profile_of(problem, best, unc, name, max_evals=max_evals) for name in profile}
        better = [p["better"] for p in profiles.values() if p["better"] is not None]
        if not better or attempt == 3:
            break
        again = local_fit(problem, min(better, key=lambda f: f.cost).u, max_evals)
        if not again.cost < best.cost:
            break
        notes.append(f"the profile found a better fit than the local fits (cost {best.cost:.6g} -> {again.cost:.6g}) "
                     "and the fit restarted from it: the objective is rugged at the scale of the intervals "
                     "(events move by whole rows), so they are approximate")
        again.u0 = best.u0               # it replaces the fit it improves on
        fits[next(i for i, f in enumerate(fits) if f is best)] = again
        best = again
        unc = uncertainty(problem, best.u)
    if profile:
        seconds["profile"] = time.perf_counter() - clock
    agreed = agreement(problem, fits, best, unc)
    agreed["warnings"] = notes[-1:] + agreed["warnings"]
    return _result(base, problem, spec, best, fits, unc, agreed, profiles, seconds, starts, test_name)


def _fitted_end(problem: Problem, fit) -> float | None:
    ps = problem.params_for(fit.u)
    return None if ps is None else contact_end(ps)


def _refit(problem, fit, max_evals):
    again = local_fit(problem, fit.u, max_evals)
    again.u0 = fit.u0                        # it still came from the same start
    again.nfev += fit.nfev
    return again


def _result(base, problem, spec, best, fits, unc, agreed, profiles, seconds, starts, test_name) -> TuneResult:
    fitted = problem.values(best.u)
    on_bound = [f.name for f, x in zip(spec, best.u) if x <= ON_BOUND or x >= 1 - ON_BOUND]
    warnings = []
    for name in on_bound:
        f = spec[problem.names.index(name)]
        side = "lower" if best.u[problem.names.index(name)] <= ON_BOUND else "upper"
        warnings.append(f"{name} = {fitted[name]:.4g} is on its {side} bound [{f.low:.4g}, {f.high:.4g}]: the best "
                        "fit may lie beyond it (widen --bounds); its interval assumes the bound does not bind")
    warnings += agreed["warnings"] + unc.warnings
    if (derived_values(problem.base)["step_fraction"] == 0
            and any(rho > CORRELATED_NOISE for rho in unc.autocorrelation.values())):
        # measured (tests/test_tune_intervals.py, docs/calibration.md): with correlated
        # residuals and forces switched at whole rows the estimates scatter more than the
        # curvature says (c_t_f about x4.5); white noise, or step_events fraction, do not
        warnings.append("the model switches forces at whole rows (step_events row, the paper's tyre law) and the "
                        "residuals are correlated: the objective is rugged at the scale of one row, and the intervals "
                        "of a parameter acting through those switches (the stops: c_t, k_t) can still be too narrow; "
                        "--profile NAME shows the cost around it, --set tyre_limit=stiff moves the events smoothly")
    for name, prof in profiles.items():
        ci, f = unc.ci95.get(name), spec[problem.names.index(name)]
        if prof["interval"] and ci and _reaches_beyond(f, prof["interval"], ci):
            warnings.append(f"{name}: the profile interval [{prof['interval'][0]:.4g}, {prof['interval'][1]:.4g}] is "
                            f"wider than the Jacobian's [{ci[0]:.4g}, {ci[1]:.4g}]: the objective is not "
                            "quadratic there; trust the profile")
    params = base.copy()
    window = f"{problem.window[0]:.3f}-{problem.window[1]:.3f} s"
    for f in spec:
        if f.name == T_OFFSET:
            continue
        params.set(f.name, fitted[f.name], origin="tune")
        ci = unc.ci95[f.name]
        interval = f"95 % interval [{ci[0]:.4g}, {ci[1]:.4g}]" if ci else "95 % interval: not determined"
        widen = unc.widening.get(f.name)
        if ci and widen is not None and widen > 1.05:
            interval += f" (widened x{widen:.1f} for correlated residuals)"
        params.notes[f.name] = (f"tuned to {test_name} by sheetsim tune: {', '.join(problem.channels)} over "
                                f"{window}, from {f.start:.4g}; {interval}")
    params.validate()
    return TuneResult(
        params=params, fitted=fitted, start={f.name: f.start for f in spec},
        residual_rms=problem.channel_rms(best.r), cost=best.cost, evaluations=problem.runs,
        success=best.success, message=best.message,
        bounds={f.name: (f.low, f.high) for f in spec}, bound_notes={f.name: f.note for f in spec},
        std_error=unc.std_error, ci95=unc.ci95, correlation=unc.correlation,
        std_error_independent=unc.std_error_independent, ci95_independent=unc.ci95_independent,
        widening=unc.widening, correlation_lags=unc.lags, noise=unc.noise, autocorrelation=unc.autocorrelation,
        starts=agreed["fits"], global_samples=starts, agree=agreed["agree"], spread=agreed["spread"],
        on_bound=on_bound, window=problem.window, window_note=problem.window_note, channels=problem.channels,
        weights=problem.weights, units=problem.units, loss=problem.loss, warnings=warnings,
        profiles={n: {k: v for k, v in p.items() if k != "better"} for n, p in profiles.items()},
        seconds=seconds, batches=problem.batches, test_name=test_name, known_offset=problem.t_offset0,
        problem=problem, u=np.array(best.u), log_space={f.name: bool(f.log) for f in spec})


def _reaches_beyond(f, profile_interval, ci, slack=0.25) -> bool:
    """Whether the profile interval reaches beyond the Jacobian's by more than ``slack`` of
    its half-width on either side (in the fit's coordinates)."""
    (a, b), (c, d) = (f.theta(np.array(x)) for x in (profile_interval, ci))
    half = (d - c) / 2
    return bool(a < c - slack * half or b > d + slack * half)


def shifted_test(test: pd.DataFrame, t_offset: float) -> pd.DataFrame:
    """The measurements on the model's time base (model t = measured t + t_offset)."""
    out = test.copy()
    out["t"] = out["t"].to_numpy() + t_offset
    return out


def sample_fitted(result: TuneResult, n: int, seed: int = 0) -> list[dict]:
    """``n`` draws of the fitted parameters from their normal approximation (in the fit's
    coordinates: log for positive parameters), for propagating the fit to a prediction."""
    names = [k for k in result.fitted if k != T_OFFSET and result.std_error.get(k) is not None]
    if not names:
        raise SheetsimError("no fitted parameter has a finite standard error to sample from")
    log = {k: result.bounds[k][0] > 0 for k in names}
    mean = np.array([np.log(result.fitted[k]) if log[k] else result.fitted[k] for k in names])
    se = np.array([result.std_error[k] / (result.fitted[k] if log[k] else 1.0) for k in names])
    corr = np.array([[result.correlation[a][b] for b in names] for a in names])
    cov = corr * np.outer(se, se)
    draws = np.random.default_rng(seed).multivariate_normal(mean, cov, size=n, method="svd")
    return [{k: float(np.exp(x) if log[k] else x) for k, x in zip(names, row)} for row in draws]
