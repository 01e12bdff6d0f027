"""Study commands: sweep, speed-for-roll, corridor, sensitivity, plot."""
from __future__ import annotations

import sys
from pathlib import Path

from ..errors import SheetsimError
from ..outputs import FIGURE_SUFFIXES, wrote
from .common import add_params_args, json_text, outputs_free, params_from, progress, test_data_from, write_csv
from .options import ROLL, SEED_MAX, SPEED, Number, samples_type


def sweep_arguments(p):
    add_params_args(p)
    p.add_argument("range", nargs="?", metavar="NAME=START:STOP:COUNT",
                   help="e.g. speed_kmh=60:100:41 (or give it as --set speed_kmh=60:100:41)")
    p.add_argument("--csv", type=Path, help="write the table")
    p.add_argument("--plot", type=Path, help="write the figure (.png, .svg, .pdf)")
    p.add_argument("--json", action="store_true")
    p.add_argument("--force", action="store_true")
    p.set_defaults(func=cmd_sweep)


def speed_for_roll_arguments(p):
    add_params_args(p)
    p.add_argument("--roll", type=Number(**ROLL), required=True, help="target roll at first ground contact (deg)")
    p.add_argument("--min", dest="lo", type=Number(**SPEED), default=50.0, help="lowest speed tried (km/h, default 50)")
    p.add_argument("--max", dest="hi", type=Number(**SPEED), default=110.0, help="highest speed tried (km/h, default 110)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_speed_for_roll)


def corridor_arguments(p):
    add_params_args(p)
    p.add_argument("--vary", action="append", required=True, metavar="NAME=LOW,HIGH",
                   help="e.g. I_pitch=-15%%,+15%% (repeatable)")
    p.add_argument("--samples", type=Number(2, 101, integer=True), default=3, help="values per varied parameter (default 3)")
    p.add_argument("--csv", type=Path, help="write the envelope (t, channel, channel_min, channel_max, model_valid)")
    p.add_argument("--plot", type=Path, help="write the figure")
    p.add_argument("--workbook", type=Path, help="write the nominal workbook with a Corridor sheet")
    p.add_argument("--force", action="store_true")
    p.set_defaults(func=cmd_corridor)


def sensitivity_arguments(p):
    add_params_args(p)
    p.add_argument("--method", default="oat", choices=("oat", "sobol", "morris"),
                   help="oat: each parameter -X%% and +X%% (default); sobol: first-order and total indices; "
                        "morris: elementary-effects screening")
    p.add_argument("--param", dest="names", action="append", metavar="NAME",
                   help="oat: parameters to vary (default: the estimated ones that matter most)")
    p.add_argument("--pct", type=Number(0, 100, lo_open=True, hi_open=True, why="percent"), default=10.0, help="oat: change in percent (default 10)")
    p.add_argument("--uncertain", type=Path, metavar="U.toml", help="sobol/morris: the uncertain inputs")
    p.add_argument("--samples", type=samples_type("base samples or trajectories"), default=256,
                   help="sobol: base samples N, a power of 2 (N x (inputs + 2) runs); morris: trajectories")
    p.add_argument("--seed", type=Number(0, SEED_MAX, integer=True), default=0)
    p.add_argument("--output", dest="outputs", action="append", metavar="KEY",
                   help="sobol/morris: headline outputs (default roll_at_contact_deg, pitch_at_contact_deg, "
                        "ground_contact_time_s)")
    p.add_argument("--json", action="store_true", help="sobol/morris: print the indices as JSON")
    p.add_argument("--csv", type=Path)
    p.add_argument("--plot", type=Path)
    p.add_argument("--force", action="store_true")
    from .uq import add_executor_args

    add_executor_args(p)
    p.set_defaults(func=cmd_sensitivity)


def plot_arguments(p):
    add_params_args(p)
    p.add_test_data_args()                        # overlay measurements; lab options
    p.add_argument("-o", "--output", type=Path, required=True, help=".png, .svg or .pdf")
    p.add_argument("--force", action="store_true")
    p.set_defaults(func=cmd_plot)


DEFAULT_SENSITIVITY = ("I_pitch", "I_roll", "h_cg", "mass", "k_t_f", "k_t_r", "c_t_f", "d_t_f", "d_t_r", "p_max_f")


def cmd_sweep(args):
    from ..engine import grid
    from ..studies import sweep

    ranges = [x for x in args.sets if ":" in x.split("=", 1)[-1]]
    if args.range:
        ranges.append(args.range)
    if len(ranges) != 1:
        raise SheetsimError("sweep needs exactly one range NAME=START:STOP:COUNT, e.g. --set speed_kmh=60:100:41")
    args.sets = [x for x in args.sets if x not in ranges]
    ps = params_from(args)
    name, values = grid(ranges[0])
    outputs_free(args, "csv", "plot")
    progress(f"running {len(values)} runs of {name}")
    table = sweep(ps, name, values)
    cols = [name, "roll_at_contact_deg", "pitch_at_contact_deg", "ground_contact_time_s", "ramp_exit_time_s",
            "roll_rate_at_exit_deg_s"]
    if args.json:
        print(table[cols].to_json(orient="records"))
    else:
        print(table[cols].to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    write_csv(args.csv, table, args.force)
    if args.plot:
        from ..report.plots import plot_sweep, save

        wrote(save(plot_sweep(table, name), args.plot, args.force))
    return 0


def cmd_speed_for_roll(args):
    from ..studies import speed_for_roll

    ps = params_from(args)
    if "t_end" not in {s.split("=", 1)[0].strip() for s in args.sets}:
        ps = ps.with_values(t_end=max(ps["t_end"], 2.5))      # slower runs touch down later
    progress(f"searching {args.lo:g}-{args.hi:g} km/h for {args.roll:g} deg of roll")
    r = speed_for_roll(ps, args.roll, args.lo, args.hi)
    if args.json:
        print(json_text({"speed_kmh": r.speed_kmh, "roll_at_contact_deg": r.roll_at_contact_deg,
                          "target_deg": r.target_deg, "bracket_kmh": list(r.bracket), "runs": r.evaluations}))
    else:
        print(f"{r.speed_kmh:.2f} km/h gives {r.roll_at_contact_deg:.2f} deg of roll at first ground contact "
              f"(target {r.target_deg:g}; {ps.vehicle} on {ps.ramp}; {r.evaluations} runs)")
    return 0


def cmd_corridor(args):
    from ..studies import corridor, parse_vary

    ps = params_from(args)
    varies = [parse_vary(v) for v in args.vary]
    outputs_free(args, "csv", "plot", "workbook")
    progress(f"running {args.samples} runs for the corridor")
    envelope, summaries = corridor(ps, varies, args.samples)
    label = ", ".join(f"{n} {lo:+.0%}..{hi:+.0%}" if k == "%" else f"{n} {lo:g}..{hi:g}" for n, lo, hi, k in varies)
    roll = summaries["roll_at_contact_deg"].astype(float)
    print(f"{len(summaries)} runs ({label}): roll at contact {roll.min():.1f} .. {roll.max():.1f} deg")
    write_csv(args.csv, envelope, args.force)
    if args.plot:
        from ..report.plots import plot_corridor, save

        wrote(save(plot_corridor(envelope, label=label), args.plot, args.force))
    if args.workbook:
        from ..workbook import write_workbook

        wrote(write_workbook(ps, args.workbook, force=args.force, corridor=(envelope, label)))
    return 0


def cmd_sensitivity(args):
    from ..studies import sensitivity

    ps = params_from(args)
    outputs_free(args, "csv", "plot")
    if args.method != "oat":
        return _global_sensitivity(args, ps)
    table = sensitivity(ps, args.names or DEFAULT_SENSITIVITY, args.pct)
    cols = ["parameter", "roll_at_contact_deg_low", "roll_at_contact_deg_high", "pitch_at_contact_deg_low",
            "pitch_at_contact_deg_high", "ground_contact_time_s_low", "ground_contact_time_s_high"]
    print(f"{ps.vehicle}: each parameter -{args.pct:g}% / +{args.pct:g}% (nominal roll at contact "
          f"{table['roll_at_contact_deg_nominal'].iloc[0]:.2f} deg)")
    print(table[cols].to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    write_csv(args.csv, table, args.force)
    if args.plot:
        from ..report.plots import plot_tornado, save

        wrote(save(plot_tornado(table), args.plot, args.force))
    return 0


def _global_sensitivity(args, ps):
    import pandas as pd

    from ..studies.global_sensitivity import DEFAULT_OUTPUTS, analyse, model_evaluator
    from ..studies.sobol_caveats import sobol_caveat
    from ..studies.uncertain import load_uncertain
    from .uq import executor_options

    if args.uncertain is None:
        raise SheetsimError(f"--method {args.method} needs --uncertain U.toml ('sheetsim uq --init -o U.toml' "
                            "writes a starting one)")
    entries = load_uncertain(args.uncertain, ps)
    outputs = tuple(args.outputs or DEFAULT_OUTPUTS)
    from ..model import model_of

    keys = [item.key for item in model_of(ps).summary]
    for key in outputs:
        if key not in keys:
            from ..params.paramset import unknown_message

            raise SheetsimError(unknown_message("output", key, keys) + " (--output)")
    if "t_end" not in {s.split("=", 1)[0].strip() for s in args.sets}:
        ps = ps.with_values(t_end=max(ps["t_end"], 2.5))      # every sample should reach ground contact
    options = executor_options(args)
    indices = analyse(entries, model_evaluator(ps, outputs, **options), args.samples, method=args.method,
                      seed=args.seed, workers=options["workers"] if options["executor"] is None else 1)
    caveat = sobol_caveat(indices, args.samples) if args.method == "sobol" else None
    if args.json:
        print(json_text(indices, indent=2))
    else:
        cols = ("S1", "S1_conf", "ST", "ST_conf") if args.method == "sobol" else ("mu_star", "mu_star_conf", "sigma")
        for key, table in indices.items():
            print(f"{key} ({args.method}, {args.samples} samples, 95 % intervals):")
            frame = pd.DataFrame(table).T[list(cols)]
            print(frame.to_string(float_format=lambda v: f"{v:.3f}"))
    if caveat:
        print(f"sheetsim: warning: {caveat}", file=sys.stderr)
    if args.csv:
        rows = [{"output": k, "parameter": n, **v} for k, t in indices.items() for n, v in t.items()]
        write_csv(args.csv, pd.DataFrame(rows), args.force)
    if args.plot:
        from ..report.plots import save
        from ..report.plots_uq import plot_indices

        brief = sobol_caveat(indices, args.samples, detail=False) if caveat else None
        wrote(save(plot_indices(indices, args.method, brief), args.plot, args.force))
    return 0


def cmd_plot(args):
    from ..engine import simulate
    from ..report.plots import plot_run, save

    outputs_free(args, "output", suffixes=FIGURE_SUFFIXES)
    ps = params_from(args)
    test = test_data_from(args.test_data, ps) if args.test_data else None
    frame = simulate(ps)
    wrote(save(plot_run(frame, test, title=f"{ps.vehicle} on {ps.ramp} at {ps['speed_kmh']:g} km/h"), args.output,
               args.force))
    return 0
