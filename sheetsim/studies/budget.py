"""The error budget of the headline answer: how sure each headline value is, part by part.

- **numerical**: the timestep.  The run at dt, dt/2 and dt/4 (``dt_study``, one call of the
  batch kernel) gives the observed order p and the Richardson value; the error is
  ``extrapolated - value``, a bias with a known sign.  Its status is ``asymptotic`` when p is
  within 0.5 of the scheme's formal order (1: explicit Euler), else ``rough`` (the three
  values are not yet in the asymptotic range, or do not converge monotonically: then the
  error is the largest change seen, its sign unknown).
- **estimates**: the spread of the value over the uncertain inputs (a ``uq`` study).
- **calibration**: the spread from the fitted parameters' joint distribution (the ``[fit]``
  block a tuned file carries), propagated through the model linearly: the value at
  ln(x_j) +- sd_j for each fitted x_j gives the gradient, and var = g^T C g with C the
  fit's (widened) covariance of ln(x).
- **total**: the random parts combine in quadrature (they are independent: the fitted
  values are not among the estimates sampled), as a 95 % half-width 1.96 sd; the bias
  widens the interval on its own side only (both sides when its sign is unknown):

      low  = value + min(0, error) - 1.96 sd,    high = value + max(0, error) + 1.96 sd

  so the interval holds both the run's value and the extrapolated one (docs/uq.md).
"""
from __future__ import annotations

import math

import numpy as np

from ..engine import kernel_summaries
from ..params import ParamSet
from ..params.fit import FitBlock
from .dt_study import DtStudy, dt_study

BUDGET_KEYS = ("ramp_exit_time_s", "roll_at_exit_deg", "pitch_at_exit_deg", "roll_rate_at_exit_deg_s",
               "peak_roll_rate_on_ramp_deg_s",
               "ground_contact_time_s", "roll_at_contact_deg", "pitch_at_contact_deg")
FORMAL_ORDER = 1.0          # explicit (semi-implicit) Euler: first order in dt
ASYMPTOTIC = 0.5            # an observed order this close to the formal one looks asymptotic
Z95 = 1.959963984540054     # the normal distribution's 97.5 % point


def numerical_part(study: DtStudy, key: str) -> dict:
    """``{value, error, extrapolated, order, status, dt_status, note}`` for one key."""
    vals = study.values[key]
    v, order, extra, status = vals[0], study.order[key], study.extrapolated[key], study.status[key]
    out = {"value": v, "error": None, "extrapolated": extra, "order": order, "status": "missing",
           "dt_status": status, "values": list(vals), "dts": list(study.dts), "two_sided": False}
    if v is None or any(x is None for x in vals):
        out["note"] = study.note(key)
        return out
    if status == "ok":
        out["error"] = extra - v
        if abs(order - FORMAL_ORDER) <= ASYMPTOTIC:
            out["status"], out["note"] = "asymptotic", f"observed order {order:.2f}, near the scheme's 1"
        else:
            out["status"] = "rough"
            out["note"] = (f"observed order {order:.2f}, not near the scheme's 1: the values are not yet asymptotic "
                           "and the extrapolation is a rough estimate")
    elif status in ("converged", "quantised"):
        out["error"], out["extrapolated"] = vals[-1] - v, vals[-1]
        out["status"], out["note"] = "converged", study.note(key)
    else:                                   # non-monotone or diverging: the size of the changes, either side
        out["error"] = max((x - v for x in vals[1:]), key=abs)
        out["extrapolated"], out["two_sided"] = None, True
        out["status"], out["note"] = "rough", study.note(key) + ": the error is the largest change seen, either sign"
    return out


def calibration_spread(base: ParamSet, fit: FitBlock, keys=BUDGET_KEYS, engine: str = "auto") -> dict:
    """Per key, the sd of the value over the fit's joint distribution, linearised (2 runs
    per fitted parameter, one kernel call): ``{key: {"sd", "gradient", "names"}}``."""
    names = list(fit.names)
    sd = np.asarray(fit.log_sd)
    step = np.where(sd > 0, sd, 1e-3)           # a fit with no spread still gets a gradient
    rows = []
    for j, name in enumerate(names):
        for sign in (1.0, -1.0):
            rows.append({name: float(base[name] * math.exp(sign * step[j]))})
    table = kernel_summaries(base, rows, engine=engine, on_invalid="refuse", varied=names)
    cov = fit.covariance()
    out = {}
    for key in keys:
        y = table[key].to_numpy(dtype=float)
        if table["refused"].any() or not np.isfinite(y).all():
            out[key] = {"sd": None, "gradient": None, "names": names,
                        "note": "the event did not happen (or a run was refused) within +-1 sd of the fit"}
            continue
        g = (y[0::2] - y[1::2]) / (2 * step)                # per unit of ln(x)
        out[key] = {"sd": float(math.sqrt(max(float(g @ cov @ g), 0.0))), "gradient": dict(zip(names, map(float, g))),
                    "names": names}
    return out


def fit_sampled(fit: FitBlock | None, sampled) -> bool:
    """Whether a uq study sampled the fit's values (``sampled``: the names it varied): then
    the calibration part is inside the estimates part and is not counted twice."""
    return fit is not None and bool(set(fit.names) & set(sampled))


def estimates_part(stats: dict | None, inputs: int | None = None) -> dict | None:
    """A uq study's statistics of one key as the budget's estimates part."""
    if not stats or stats.get("sd") is None:
        return None
    return {"sd": stats["sd"], "p5": stats["p5"], "p95": stats["p95"], "mean": stats["mean"], "n": stats["n"],
            "inputs": inputs}


def total(numerical: dict, estimates: dict | None, calibration: dict | None) -> dict:
    """The combined interval (module docstring)."""
    v = numerical["value"]
    if v is None:
        return {"low": None, "high": None, "sd": None, "half_width": None, "best": None}
    parts = [p["sd"] for p in (estimates, calibration) if p and p.get("sd") is not None]
    sd = math.sqrt(sum(s * s for s in parts)) if parts else 0.0
    err = numerical["error"] or 0.0
    hw = Z95 * sd
    if numerical.get("two_sided"):
        lo, hi = v - abs(err) - hw, v + abs(err) + hw
    else:
        lo, hi = v + min(0.0, err) - hw, v + max(0.0, err) + hw
    best = numerical["extrapolated"] if numerical["status"] in ("asymptotic", "converged") else v
    return {"low": lo, "high": hi, "sd": sd, "half_width": hw, "best": best,
            "parts": [name for name, p in (("numerical", numerical.get("error") is not None), ("estimates", estimates),
                                           ("calibration", calibration)) if p]}


def budget(base: ParamSet, *, keys=BUDGET_KEYS, uq_stats: dict | None = None, uq_inputs: int | None = None,
           fit: FitBlock | None = None, fit_in_estimates: bool = False, study: DtStudy | None = None,
           engine: str = "auto") -> dict:
    """``{KEY: {numerical, estimates, calibration, total}}`` for the headline keys.

    ``uq_stats``: a uq study's statistics (``UQResult.stats``) for the estimates part;
    ``fit``: a tuned file's ``[fit]`` block for the calibration part (``fit_in_estimates``:
    the uq study already sampled it, so it is not counted twice); ``study``: a timestep
    study already run on ``base``."""
    keys = list(keys)
    study = study or dt_study(base, keys=keys, engine=engine)
    calib = calibration_spread(base, fit, keys, engine) if fit is not None and not fit_in_estimates else {}
    out = {}
    for key in keys:
        num = numerical_part(study, key)
        est = estimates_part((uq_stats or {}).get(key), uq_inputs)
        cal = None
        if fit is not None and fit_in_estimates:
            cal = {"sd": None, "note": "sampled with the estimates (the uq study's joint entry)", "names": list(fit.names)}
        elif key in calib:
            cal = calib[key] if calib[key]["sd"] is not None else {**calib[key]}
        out[key] = {"numerical": num, "estimates": est, "calibration": cal,
                    "total": total(num, est, cal if cal and cal.get("sd") is not None else None)}
    return out



# the digits of a budget's numbers in text, per unit: the command line's table and the
# report's print them alike (a 0.4 ms spread of an event time is 0.0004 s, not 0.000)
TEXT_FORMAT = {"s": ".4f", "deg": ".2f", "deg/s": ".1f", "m/s": ".3f", "m": ".3f"}


def budget_text(v, unit: str, signed: bool = False) -> str:
    """A value, error, sd or interval end of the budget as text ("-" for None)."""
    if v is None:
        return "-"
    spec = TEXT_FORMAT.get(unit, ".4g")
    return f"{v:+{spec}}" if signed else f"{v:{spec}}"
