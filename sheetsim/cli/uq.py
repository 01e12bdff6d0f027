"""The uq command: every estimate's spread in the headline answer (and `--init` to write a
starting file of uncertain inputs)."""
from __future__ import annotations

import os
import shutil
from pathlib import Path

from ..errors import SheetsimError
from ..outputs import atomic_write, leftovers, wrote
from ..studies.parts_lock import owned
from .budget import budget_lines
from .common import add_params_args, fit_from, json_text, outputs_free, params_from
from .options import (ROLL, SEED_MAX, Number, address_problem, max_samples, samples_type,
                      scheduler_address)


def add_executor_args(p):
    p.add_argument("--workers", type=Number(1, 1024, integer=True), default=None,
                   help=f"processes running the study: this one and K-1 more (default: all cores, {os.cpu_count()} "
                        "here; 1 = this process alone)")
    p.add_argument("--scheduler", metavar="ADDRESS", type=scheduler_address,
                   help="run on this Dask scheduler (or set DASK_SCHEDULER_ADDRESS); needs sheetsim[dask]")
    p.add_argument("--chunk", type=Number(1, 10 ** 7, integer=True), default=None,
                   help="variants a task, every task (default 1000, or fewer so that a study has 16 tasks, at "
                        "least 64 each, the last ones a quarter of that)")


def uq_arguments(p):
    add_params_args(p)
    p.add_argument("--init", action="store_true", help="write a starting [uncertain] file from the template to -o")
    p.add_argument("--uncertain", type=Path, metavar="U.toml", help="the uncertain inputs ([uncertain] section)")
    p.add_argument("--samples", type=samples_type(), default=256, help="samples (a power of 2 for sobol; default 256)")
    p.add_argument("--method", default="sobol", choices=("sobol", "lhs", "random"), help="sampling (default sobol)")
    p.add_argument("--seed", type=Number(0, SEED_MAX, integer=True), default=0, help="sampling seed (default 0)")
    p.add_argument("-o", "--output", type=Path, help="RESULTS.csv or .parquet (with .bands.csv and .meta.json "
                                                      "beside it); with --init the U.toml to write")
    p.add_argument("--json", action="store_true", help="print the statistics as JSON")
    p.add_argument("--plot", type=Path, help="histograms and bands figure (.png, .svg, .pdf)")
    p.add_argument("--workbook", type=Path, help="the nominal workbook with a Bands sheet")
    p.add_argument("--band-samples", type=Number(0, max_samples, integer=True), default=256,
                   help="samples whose series make the bands (default 256; 0: no bands)")
    p.add_argument("--speed-for-roll", type=Number(**ROLL), metavar="ROLL",
                   help="also: the distribution of the entry speed giving ROLL deg at first contact")
    p.add_argument("--resume", action="store_true", help="continue an interrupted study (-o RESULTS)")
    p.add_argument("--force", action="store_true", help="overwrite outputs (and start an interrupted study over)")
    add_executor_args(p)
    p.set_defaults(func=cmd_uq)


def executor_options(args) -> dict:
    from ..studies.executors import dask_connecting

    if args.workers is not None and args.workers < 1:
        raise SheetsimError(f"--workers {args.workers}: expected at least 1")
    address = args.scheduler or os.environ.get("DASK_SCHEDULER_ADDRESS")
    problem = address and address_problem(address)
    if problem:                          # --scheduler was checked while parsing; the variable is checked here
        raise SheetsimError(f"DASK_SCHEDULER_ADDRESS {address!r}: not a Dask scheduler address; {problem}")
    client = dask_connecting(address)          # connects once the study is sampled, beside its first runs
    return {"executor": client, "workers": args.workers or os.cpu_count() or 1, "chunk": args.chunk}


def cmd_uq(args):
    ps = params_from(args)
    if args.init:
        return _init(args, ps)
    if args.uncertain is None:
        raise SheetsimError("uq needs --uncertain U.toml (write a starting one with 'sheetsim uq --init -o U.toml')")
    from ..studies.uncertain import load_uncertain
    from ..studies.uq import check_results, run_uq, speed_for_roll_spread, write_results

    entries = load_uncertain(args.uncertain, ps)
    outputs_free(args, "plot", "workbook")             # every output checked before the first sample
    if args.workbook and args.band_samples == 0:
        raise SheetsimError("--workbook needs bands: --band-samples must be at least 1")
    parts = None
    if args.output is not None:
        written = check_results(args.output, args.force or args.resume)
        parts = args.output.with_name(args.output.name + ".parts")
    elif args.resume:
        raise SheetsimError("--resume needs -o RESULTS (the interrupted study's output)")
    run = executor_options(args) | {"parts": parts, "resume": args.resume}
    with owned(parts, start_over=args.force and not args.resume):      # a running study's chunks are its own
        if args.resume:                                  # what a kill during the last write left
            for tmp in (t for p in written for t in leftovers(p)):
                tmp.unlink()
        result = run_uq(ps, entries, args.samples, method=args.method, seed=args.seed,
                        band_samples=args.band_samples,
                        results_csv=args.output is not None and args.output.suffix.lower() == ".csv", **run)
        if args.output is not None:
            for path in write_results(result, args.output, force=args.force or args.resume):
                wrote(path)
            shutil.rmtree(parts, ignore_errors=True)        # finished: nothing left to resume
    budget = _budget(args, ps, entries, result)
    extra = {}
    if args.speed_for_roll is not None:
        base = ps if any(s.startswith("t_end") for s in args.sets) else ps.with_values(t_end=max(ps["t_end"], 2.5))
        extra = speed_for_roll_spread(base, entries, args.samples, args.speed_for_roll, method=args.method,
                                      seed=args.seed)
    if args.json:
        out = result.to_json()
        out["budget"] = budget[0]
        if extra:
            out["speed_for_roll"] = extra
        print(json_text(out, indent=2))
    else:
        _print(result, ps, args, extra)
        print("\n".join(budget_lines(*budget)))
    if args.plot:
        from ..report.plots import save
        from ..report.plots_uq import plot_uq

        wrote(save(plot_uq(result), args.plot, args.force))
    if args.workbook:
        from ..workbook import write_workbook

        if result.bands is None:
            raise SheetsimError("--workbook needs bands: --band-samples must be at least 1")
        wrote(write_workbook(ps, args.workbook, force=args.force,
                             bands=(result.bands, f"{len(entries)} uncertain inputs, {result.meta['band_samples']} runs")))
    return 0


def _budget(args, ps, entries, result):
    """The study's statistics as the estimates part of each headline value's error budget,
    beside the timestep (and the fit's covariance, when --params is a tuned file and the
    study did not sample it already)."""
    from ..model import model_of
    from ..studies.budget import BUDGET_KEYS, budget, fit_sampled
    from ..studies.uncertain import columns_of, input_count

    fit = fit_from(args)
    in_estimates = fit_sampled(fit, columns_of(entries))
    keys = [k for k in BUDGET_KEYS if k in result.stats]
    b = budget(ps, keys=keys, uq_stats=result.stats, uq_inputs=input_count(entries), fit=fit,
               fit_in_estimates=in_estimates)
    how = {"estimates": f"this study ({len(result.results)} samples)"}
    if fit is not None:
        how["calibration"] = (f"the fit's covariance ({args.params.name})"
                              + (", sampled in this study" if in_estimates else ", linearised"))
    units = {item.key: item.unit for item in model_of(ps).summary}
    return b, {k: units[k] for k in b}, how


def _print(result, ps, args, extra):
    n = len(result.results)
    print(f"{ps.vehicle} on {ps.ramp}: {n} samples ({args.method}, seed {args.seed}) of "
          f"{len(result.meta['uncertain'])} uncertain inputs; {result.refused} refused")
    if result.refused:
        reasons = result.results.loc[result.results.refused == 1, "refused_reason"]
        print(f"  refused, e.g.: {reasons.iloc[0]}")
    from ..model import model_of

    units = {item.key: item.unit for item in model_of(ps).summary}
    print(f"  {'output':<30} {'n':>6} {'mean':>10} {'sd':>9} {'p5':>10} {'p50':>10} {'p95':>10}  unit")
    for key, s in result.stats.items():
        if s["n"] == 0:
            print(f"  {key:<30} {0:>6} {'(never happened)':>10}")
            continue
        print(f"  {key:<30} {s['n']:>6} {s['mean']:>10.4g} {s['sd']:>9.3g} {s['p5']:>10.4g} {s['p50']:>10.4g} "
              f"{s['p95']:>10.4g}  {units.get(key, '')}")
    if extra:
        s = extra["speed_kmh"]
        where = f"; out of reach in {extra['out_of_reach']} samples" if extra["out_of_reach"] else ""
        if s["n"]:
            print(f"  speed for {extra['target_deg']:g} deg at contact: p5 {s['p5']:.2f}, p50 {s['p50']:.2f}, "
                  f"p95 {s['p95']:.2f} km/h (mean {s['mean']:.2f}, sd {s['sd']:.2f}){where}")
        else:
            print(f"  speed for {extra['target_deg']:g} deg at contact: out of reach in every sample")


def _init(args, ps):
    from ..studies.uncertain_init import init_text

    if args.output is None:
        raise SheetsimError("uq --init needs -o U.toml")
    outputs_free(args, "output", suffixes=(".toml",))     # read back by --uncertain
    fit = fit_from(args)
    text = init_text(ps, fit, args.params.name if fit is not None else "")
    count = sum(1 for line in text.split("[uncertain.")[0].splitlines() if line and not line.startswith(("#", "[")))
    joint = f", and the fitted {', '.join(fit.names)} as one joint entry (the fit's correlation)" if fit else ""
    atomic_write(args.output, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))
    wrote(args.output, f"{count} uncertain inputs of {ps.vehicle} on {ps.ramp}{joint}")
    return 0
