"""The tune command: fit free parameters to a test, globally then locally, with intervals."""
from __future__ import annotations

import sys
from pathlib import Path

from ..errors import SheetsimError
from ..outputs import atomic_write, check_output, wrote
from .common import add_params_args, json_text, outputs_free, params_from, progress, test_data_from
from .options import SEED_MAX, Number, add_window_arg


def tune_arguments(p):
    add_params_args(p)
    p.add_test_data_args(required=True)           # --test-data TEST and the lab options (cli/common.py)
    p.add_argument("--free", required=True,
                   help="comma-separated parameters to fit, e.g. c_t_f,k_t_f,k_t_r; t_offset fits a shift of the "
                        "measured time base")
    p.add_argument("--bounds", action="append", default=[], metavar="NAME=LOW,HIGH",
                   help="search range (repeatable; LOW,HIGH or -50%%,+200%%); default start /10 .. x10, "
                        "t_offset +-0.05 s")
    p.add_argument("--starts", type=Number(0, 2 ** 16, integer=True), default=256, metavar="N",
                   help="Sobol points of the global stage, a power of 2 (default 256; 0 = one local fit from the start)")
    p.add_argument("--local", type=Number(1, 2 ** 16 + 1, integer=True), default=4, metavar="K", help="local fits from the best K distinct points (default 4)")
    add_window_arg(p, "model times compared: T0:T1 (s), or all for the whole test; default the measured range, "
                      "cut at first ground contact (while the model applies)")
    p.add_argument("--weight", action="append", default=[], metavar="CHANNEL=W",
                   help="weight of a channel (default 1 each, after scaling by its own spread; 0 leaves it out)")
    p.add_argument("--loss", default="linear", choices=("linear", "soft_l1", "huber", "cauchy"),
                   help="linear, or a robust loss for spiky measurements (default linear)")
    p.add_argument("--f-scale", type=Number(0, 1e6, lo_open=True), default=0.1, metavar="F",
                   help="where a robust loss turns, in units of a channel's spread (default 0.1)")
    p.add_argument("--t-offset", type=Number(-10, 10, why="seconds"), default=0.0, metavar="S",
                   help="shift of the measured time base, model t = measured t + S (default 0; the start when "
                        "t_offset is free)")
    p.add_argument("--profile", action="append", default=[], metavar="NAME",
                   help="also profile NAME: refit with it held on a grid (repeatable)")
    p.add_argument("--seed", type=Number(0, SEED_MAX, integer=True), default=0, help="seed of the scrambled Sobol sample (default 0)")
    p.add_argument("--max-evals", type=Number(1, 10 ** 6, integer=True), default=200, metavar="N", help="evaluations per local fit (default 200)")
    p.add_argument("-o", "--output", type=Path, help="write the tuned parameters as a partial TOML file")
    p.add_argument("--plot", type=Path, help="write the fit figure with the correlation matrix (.png, .svg, .pdf)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--force", action="store_true")
    p.set_defaults(func=cmd_tune)


def parse_weights(specs) -> dict[str, float]:
    out = {}
    for spec in specs:
        name, _, value = spec.partition("=")
        try:
            out[name.strip()] = float(value)
        except ValueError:
            raise SheetsimError(f"--weight {spec}: expected CHANNEL=W with W a number, e.g. s_fl=2") from None
    return out


def parse_bounds(specs, ps, t_offset: float) -> dict[str, tuple[float, float]]:
    from ..studies import parse_vary
    from ..studies.tune.problem import T_OFFSET

    bounds = {}
    for spec in specs:
        name = spec.split("=", 1)[0].strip()
        if name == T_OFFSET:            # not a parameter: seconds, either sign
            try:
                lo, hi = (float(x) for x in spec.split("=", 1)[1].split(","))
            except (ValueError, IndexError):
                raise SheetsimError(f"--bounds {spec}: expected t_offset=LOW,HIGH in seconds, e.g. "
                                    "t_offset=-0.05,0.05") from None
            bounds[name] = (lo, hi)
            continue
        try:
            name, lo, hi, kind = parse_vary(spec)
        except SheetsimError as exc:
            raise SheetsimError(str(exc).replace("--vary", "--bounds")) from None
        bounds[name] = (ps[name] * (1 + lo), ps[name] * (1 + hi)) if kind == "%" else (lo, hi)
    return bounds


def cmd_tune(args):
    from ..engine import simulate
    from ..studies import tune
    from ..studies.tune.fit import check_starts
    from ..studies.tune.output import report, to_json, tuned_toml

    check_starts(args.starts, args.local)              # option errors before any work
    window = args.window                               # None, "all" or (t0, t1): compare.window
    weights = parse_weights(args.weight)
    free = [n.strip() for n in args.free.split(",") if n.strip()]
    ps = params_from(args)
    bounds = parse_bounds(args.bounds, ps, args.t_offset)
    if args.output is not None and args.output.suffix.lower() != ".toml":
        raise SheetsimError(f"-o {args.output}: expected a name ending in .toml")
    outputs_free(args, "plot")
    outputs_free(args, "output", suffixes=(".toml",))      # a parameter file, read back by --params
    test = test_data_from(args.test_data, ps)
    progress(f"fitting {', '.join(free)} to {args.test_data.name} from {args.starts} starts")
    r = tune(ps, test, free, bounds, args.max_evals, starts=args.starts, local=args.local, window=window,
             weights=weights, loss=args.loss, f_scale=args.f_scale, seed=args.seed, profile=args.profile,
             t_offset=args.t_offset, test_name=args.test_data.name)
    if args.json:
        print(json_text(to_json(r)))
        for w in r.warnings:
            print(f"sheetsim: warning: {w}", file=sys.stderr)
    else:
        print(report(r))
    if args.output:
        check_output(args.output, args.force, (".toml",))
        text = tuned_toml(r, ps)
        wrote(atomic_write(args.output, lambda tmp: Path(tmp).write_text(text, encoding="utf-8")))
    if args.plot:
        from ..report.plots import plot_tune, save

        frame = simulate(r.params.with_values(t_end=max(r.params["t_end"], r.window[1])))
        wrote(save(plot_tune(r, frame, test), args.plot, args.force))
    return 0
