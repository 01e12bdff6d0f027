"""The error budget as text, for run, uq and workbook (the numbers: studies.budget)."""
from __future__ import annotations

from pathlib import Path

from ..errors import SheetsimError
from .common import fit_from
from .options import samples_type

Z95 = 1.959963984540054     # as studies.budget (not imported here: the command line starts quickly)


def add_budget_args(p, what: str):
    p.add_argument("--budget", action="store_true",
                   help=f"{what}: the timestep (dt, dt/2, dt/4), the estimates (with --uncertain) and the "
                        "calibration (a --params file from tune), and the total")
    p.add_argument("--uncertain", type=Path, metavar="U.toml",
                   help="with --budget: the uncertain inputs whose spread is the estimates part (a uq study)")
    p.add_argument("--samples", type=samples_type(), default=64,
                   help="with --budget --uncertain: uq samples (a power of 2; default 64)")


def add_no_budget_arg(p):
    p.add_argument("--no-budget", action="store_true",
                   help="skip each headline value's timestep part (the runs at dt/2 and dt/4, 0.2-1 s)")


def check_budget_args(args):
    if args.budget and getattr(args, "no_budget", False):
        raise SheetsimError("--budget and --no-budget: give one (--no-budget skips the timestep part of each "
                            "headline value, --budget adds the rest of its error budget)")
    if not args.budget and args.uncertain is not None:
        raise SheetsimError("--uncertain goes with --budget (the estimates part of the error budget); for the "
                            "uncertainty study itself use 'sheetsim uq --uncertain ...'")


def _num(v, unit, signed=False):
    # here, not at the top: only a computed budget is printed, so studies is loaded by then
    from ..studies.budget import budget_text

    return budget_text(v, unit, signed)


def budget_lines(b: dict, units: dict, how: dict) -> list[str]:
    """A table: each headline value, its numerical error (with status and order), the
    estimates' and calibration's sd, and the total 95 % interval."""
    lines = ["error budget (95 %; docs/uq.md): numerical = Richardson value - value from dt, dt/2, dt/4"
             + (f"; estimates: {how['estimates']}" if how.get("estimates") else "; estimates: none given (--uncertain)")
             + (f"; calibration: {how['calibration']}" if how.get("calibration") else "")]
    width = max(len(f"{k} [{units[k]}]") for k in b) + 2
    lines.append(f"  {'value':<{width}}{'run':>10}  {'numerical (dt)':<26}{'estimates':>13}{'calibration':>15}"
                 f"   total interval")
    for k, e in b.items():
        u, num = units[k], e["numerical"]
        if num["error"] is None:
            numerical = num["status"]
        else:
            sign = "+-" if num["two_sided"] else ""
            order = "" if num["order"] is None else f" p={num['order']:.2f}"
            numerical = f"{sign}{_num(abs(num['error']) if sign else num['error'], u, not sign)} {num['status']}{order}"
        est = "-" if not e["estimates"] else f"sd {_num(e['estimates']['sd'], u)}"
        cal = e["calibration"]
        cal = "-" if not cal else ("in estimates" if cal.get("sd") is None and "sampled" in cal.get("note", "")
                                   else "-" if cal.get("sd") is None else f"sd {_num(cal['sd'], u)}")
        t = e["total"]
        interval = "-" if t["low"] is None else f"[{_num(t['low'], u)}, {_num(t['high'], u)}]"
        lines.append(f"  {f'{k} [{u}]':<{width}}{_num(num['value'], u):>10}  {numerical:<26}{est:>13}{cal:>15}"
                     f"   {interval}")
    rough = [k for k, e in b.items() if e["numerical"]["status"] == "rough"]
    if rough:
        lines.append("  rough: the three timesteps are not in the asymptotic range (order far from 1, or not "
                     "monotone); take the numerical error as an order of magnitude: " + ", ".join(rough))
    lines.append(f"  total: value + min(0, error) - {Z95:.2f} sd .. value + max(0, error) + {Z95:.2f} sd, "
                 "sd = sqrt(sd_estimates^2 + sd_calibration^2); the timestep is a bias with a sign, not a spread; "
                 f"its sign unknown (+-): value - |error| - {Z95:.2f} sd .. value + |error| + {Z95:.2f} sd")
    return lines


def budget_for(args, ps):
    """(budget, units, how) for --budget: the dt study always, a quick uq over --uncertain,
    and the [fit] block of a tuned --params file."""
    from ..model import model_of
    from ..studies.budget import budget, fit_sampled
    from ..studies.uncertain import columns_of, input_count, load_uncertain
    from ..studies.uq import run_uq

    if args.samples < 2:
        raise SheetsimError(f"--samples {args.samples}: expected at least 2")
    fit = fit_from(args)
    stats, inputs, how, in_estimates = None, None, {}, False
    if args.uncertain is not None:
        entries = load_uncertain(args.uncertain, ps)
        result = run_uq(ps, entries, args.samples, band_samples=0)
        stats, inputs = result.stats, input_count(entries)
        in_estimates = fit_sampled(fit, columns_of(entries))
        how["estimates"] = f"{args.samples} Sobol samples of {inputs} uncertain inputs ({args.uncertain.name})"
    if fit is not None:
        how["calibration"] = (f"the fit's covariance of {', '.join(fit.names)} ({args.params.name})"
                              + (", sampled with the estimates" if in_estimates else ", linearised"))
    b = budget(ps, uq_stats=stats, uq_inputs=inputs, fit=fit, fit_in_estimates=in_estimates)
    units = {item.key: item.unit for item in model_of(ps).summary}
    return b, {k: units[k] for k in b}, how


def timestep_parts(ps) -> dict:
    """Each headline value's timestep part (studies.budget.numerical_part over a dt study:
    one batch-kernel call at dt, dt/2, dt/4), or ``{"error": why}`` if it cannot be had."""
    from ..studies.budget import BUDGET_KEYS, numerical_part       # (the command line starts quickly)
    from ..studies.dt_study import dt_study

    try:
        study = dt_study(ps)
    except SheetsimError as exc:
        return {"error": str(exc)}
    return {k: numerical_part(study, k) for k in BUDGET_KEYS}
