"""What a tuning hands back: the printed report, the JSON, and the tuned parameter file.

The tuned file is a partial TOML (the tuning base's vehicle and ramp, then only the tuned
values, each with its 95 % interval in its source note), so ``sheetsim run --params
tuned.toml --vehicle midsize`` carries the tuned values onto another vehicle as the paper
did; a base that is not bundled gets the complete set instead.
"""
from __future__ import annotations

import json
import math

from ...params import PARAM_BY_NAME, PARAMS, ParamSet
from ...params.files import to_toml
from ...params.fit import FitBlock, check_correlation, fit_toml
from ...params.templates import is_template, template_params
from .problem import T_OFFSET
from .study import TuneResult


def unit(name: str) -> str:
    return "s" if name == T_OFFSET else PARAM_BY_NAME[name].unit


def to_json(r: TuneResult) -> dict:
    """Plain data (null where a quantity is undetermined)."""
    return {
        "fitted": r.fitted, "start": r.start, "std_error": r.std_error, "ci95": r.ci95,
        "std_error_independent": r.std_error_independent, "ci95_independent": r.ci95_independent,
        "widening": r.widening, "correlation_lags": r.correlation_lags,
        "correlation": r.correlation, "residual_rms": r.residual_rms, "starts": r.starts, "agree": r.agree,
        "evaluations": r.evaluations, "global_samples": r.global_samples, "spread": r.spread,
        "bounds": {k: list(v) for k, v in r.bounds.items()}, "on_bound": r.on_bound,
        "window": list(r.window), "channels": r.channels, "weights": r.weights, "loss": r.loss,
        "noise": r.noise, "autocorrelation": r.autocorrelation, "cost": r.cost, "success": r.success, "message": r.message,
        "profiles": r.profiles, "warnings": r.warnings, "seconds": r.seconds, "test": r.test_name,
    }


def dumps(r: TuneResult) -> str:
    return json.dumps(to_json(r), allow_nan=False)


def _g(x, digits=5) -> str:
    return "-" if x is None else f"{x:.{digits}g}"


def report(r: TuneResult) -> str:
    names = list(r.fitted)
    lines = [f"tuned {', '.join(names)} to {r.test_name}: {', '.join(r.channels)}",
             f"  window {r.window[0]:.3f}-{r.window[1]:.3f} s ({r.window_note}); loss {r.loss}"
             + (f"; t_offset {r.known_offset:g} s (given)" if T_OFFSET not in r.fitted and r.known_offset else "")
             + ("" if all(w == 1 for w in r.weights.values()) else
                "; weights " + ", ".join(f"{c}={w:g}" for c, w in r.weights.items()))]
    lines.append("bounds:")
    for n in names:
        lo, hi = r.bounds[n]
        lines.append(f"  {n:<12} {_g(lo):>11} .. {_g(hi):<11} {unit(n):<8} ({r.bound_notes[n]})")
    if r.global_samples:
        lines.append(f"global stage: {r.global_samples} Sobol points and the start in one batch; "
                     f"local fits from the best {len(r.starts)} distinct points")
    else:
        lines.append("global stage skipped (--starts 0): one local fit from the start")
    lines.append(f"  {'':<12} {'start':>11} {'fitted':>11} {'std error':>11}   95 % interval"
                 "   (if errors were independent)")
    for n in names:
        ci, ci_ind = r.ci95.get(n), r.ci95_independent.get(n)
        interval = f"[{_g(ci[0])}, {_g(ci[1])}]" if ci else "not determined"
        plain = f"   ([{_g(ci_ind[0])}, {_g(ci_ind[1])}], x{r.widening[n]:.2g} narrower)" if (
            ci_ind and r.widening.get(n) and r.widening[n] > 1.05) else ""
        flag = "  ON BOUND" if n in r.on_bound else ""
        lines.append(f"  {n:<12} {_g(r.start[n]):>11} {_g(r.fitted[n]):>11} {_g(r.std_error.get(n), 3):>11}   "
                     f"{interval} {unit(n)}{flag}{plain}")
    if len(names) > 1:
        lines.append("correlation:")
        lines.append("  " + " " * 12 + "".join(f"{n[:9]:>10}" for n in names))
        for a in names:
            row = "".join(f"{'-' if r.correlation[a][b] is None else format(r.correlation[a][b], '+.3f'):>10}"
                          for b in names)
            lines.append(f"  {a:<12}{row}")
    lines.append("residual RMS (noise estimate, lag-1 correlation of the residuals):")
    for c in r.channels:
        lines.append(f"  {c:<16} {_g(r.residual_rms[c], 4):>10} {r.units[c]:<6} ({_g(r.noise.get(c), 3)}, "
                     f"{r.autocorrelation.get(c, 0.0):+.2f})")
    if len(r.starts) > 1:
        same = sum(s["same_place"] for s in r.starts)
        good = sum(s["equally_good"] for s in r.starts)
        verdict = "agree" if r.agree else "DO NOT agree"
        lines.append(f"local fits: {same} of {len(r.starts)} ended at the best fit's place, {good} fit as well; "
                     f"they {verdict} (spread of the equally good: "
                     + ", ".join(f"{n} {_spread(n, v)}" for n, v in r.spread.items()) + ")")
        for k, s in enumerate(r.starts, 1):
            ends = ", ".join(f"{n}={_g(v, 4)}" for n, v in s["end"].items())
            lines.append(f"  {k}: cost {s['cost']:.4g}  {ends}"
                         + ("" if s["equally_good"] else f"  (worse: chi-square +{s['delta_chi2']:.3g})"))
    for name, p in r.profiles.items():
        interval = f"[{_g(p['interval'][0])}, {_g(p['interval'][1])}]" if p["interval"] else "none on the grid"
        lines.append(f"profile of {name}: 95 % interval {interval}{' (open: reaches the grid edge)' if p['open'] else ''}")
        for v, d in zip(p["values"], p["delta_chi2"]):
            lines.append(f"  {name} = {_g(v):>11}: chi-square +{d:.3g}")
    seconds = sum(r.seconds.values())
    lines.append(f"{r.evaluations} model runs in {seconds:.2f} s (" +
                 ", ".join(f"{k} {v:.2f} s" for k, v in r.seconds.items()) + f"); {r.message}")
    lines += [f"warning: {w}" for w in r.warnings]
    return "\n".join(lines)


def _spread(name, value) -> str:
    return f"{value * 1000:.3g} ms" if name == T_OFFSET else f"{100 * value:.2g} %"


def _differences(ps: ParamSet) -> list[str]:
    """Values of the tuning base that differ from its bundled templates."""
    template = template_params(ps.vehicle, ps.ramp)
    out = []
    for spec in PARAMS:
        a, b = ps.values[spec.name], template.values.get(spec.name)
        if b is None or not (a == b or (math.isnan(a) and math.isnan(b))):
            out.append(f"{spec.name} = {a:g} ({ps.where(spec.name)})")
    out += [f"table {t}" for t in ps.tables if ps.tables[t] != template.tables.get(t)]
    return out


def tuned_toml(r: TuneResult, base: ParamSet) -> str:
    q = json.dumps
    tuned = r.values
    names = ", ".join(tuned)
    head = [(f"# sheetsim tune: {names} tuned to {r.test_name} ({', '.join(r.channels)} over "
            f"{r.window[0]:.3f}-{r.window[1]:.3f} s) on the {base.vehicle} on {base.ramp}.")]
    if T_OFFSET in r.fitted or r.t_offset:
        ci = r.ci95.get(T_OFFSET)
        interval = f", 95 % interval [{ci[0]:.5g}, {ci[1]:.5g}]" if ci else (" (given)" if T_OFFSET not in r.fitted
                                                                              else "")
        head.append(f"# The test's time base was shifted by t_offset = {r.t_offset:.5g} s{interval} "
                    "(model t = measured t + t_offset); it is not a parameter.")
    head += [f"# warning: {w}" for w in r.warnings]
    bundled = is_template("vehicles", base.vehicle) and is_template("ramps", base.ramp)
    if not bundled:                      # no bundled base to name: the complete set
        head.append(f"# The base ({base.vehicle} on {base.ramp}) is not bundled, so every value is listed; the "
                    f"tuned ones ({names}) carry their interval in their source.")
        block = fit_block(r)
        return ("\n".join(head) + "\n" + to_toml(r.params)
                + ("\n" + "\n".join(fit_toml(block)) + "\n" if block is not None else ""))
    head += ["# Only the tuned values are listed; everything else comes from the base named below, so",
             "#   sheetsim run --params THIS.toml                       the tuned vehicle",
             "#   sheetsim run --params THIS.toml --vehicle midsize     the tuned values on another vehicle"]
    differ = [d for d in _differences(base) if d.split(" ")[0] not in tuned]
    if differ:
        head.append("# The tuning base also differed from its templates in (not carried over): " + "; ".join(differ))
    lines = head + [f"vehicle = {q(base.vehicle)}", f"ramp = {q(base.ramp)}", "", "[params]"]
    for name, value in tuned.items():
        lines.append(f"{name} = {{ value = {float(value)!r}, source = {q(r.params.notes[name], ensure_ascii=False)} }}"
                     f"   # {unit(name)}")
    block = fit_block(r)
    if block is not None:
        lines += [""] + fit_toml(block)
    return "\n".join(lines) + "\n"


def fit_block(r: TuneResult) -> FitBlock | None:
    """The fitted values' joint distribution (normal in ln(value), the headline widened
    standard errors and their correlation), for uq and the error budget; None when no
    fitted value has a finite standard error."""
    names = [n for n in r.values if r.std_error.get(n) is not None and r.log_space.get(n, True)
             and all(r.correlation[n].get(m) is not None for m in r.values if r.std_error.get(m) is not None)]
    if not names:
        return None
    value = tuple(float(r.fitted[n]) for n in names)
    log_sd = tuple(float(r.std_error[n] / r.fitted[n]) for n in names)
    ind = tuple(float(r.std_error_independent[n] / r.fitted[n]) for n in names)
    corr = check_correlation([[r.correlation[a][b] for b in names] for a in names], len(names), "tune")
    where = f"{', '.join(r.channels)} over {r.window[0]:.3f}-{r.window[1]:.3f} s"
    return FitBlock(tuple(names), value, log_sd, tuple(map(tuple, corr.tolist())), ind,
                    tuple(a / b if b > 0 else 1.0 for a, b in zip(log_sd, ind)), f"sheetsim tune to {r.test_name}: {where}")
