"""What an analyst hands on: report (one self-contained HTML file, optionally PDF) and
animate (the roll as a GIF or MP4)."""
from __future__ import annotations

from pathlib import Path

from ..errors import SheetsimError
from ..outputs import check_output, wrote
from .common import EXIT_OK, add_params_args, fit_from, params_from, progress, test_data_from
from .compared import check_window
from .options import Number, add_window_arg


def report_arguments(p):
    _run_args(p)
    p.add_test_data_args()                        # --test-data TEST and the lab options (cli/common.py)
    add_window_arg(p)
    p.add_argument("--uq", type=Path, metavar="RESULTS",
                   help="uncertainty results (.csv or .parquet from sheetsim uq; RESULTS.bands.csv and "
                        "RESULTS.meta.json beside it are read too)")
    p.add_argument("-o", "--output", type=Path, required=True, metavar="REPORT.html", help="the report to write")
    p.add_argument("--date", metavar="YYYY-MM-DD", help="the report's date (default SOURCE_DATE_EPOCH, else today)")
    p.add_argument("--pdf", action="store_true", help="also write REPORT.pdf (needs: pip install sheetsim[pdf])")
    p.add_argument("--no-animation", action="store_true", help="leave out the rear-view animation (faster)")
    p.add_argument("--force", action="store_true", help="overwrite existing output files")
    p.set_defaults(func=cmd_report)


def animate_arguments(p):
    _run_args(p)
    p.add_argument("-o", "--output", type=Path, required=True, metavar="ROLL.gif|ROLL.mp4")
    p.add_argument("--view", default="rear", help="rear (default), side, top or all")
    p.add_argument("--fps", type=Number(0, 1000, lo_open=True), default=25.0, help="frames per second of playback (default 25)")
    p.add_argument("--slowmo", type=Number(0, 10000, lo_open=True), default=4.0, help="times slower than real time (default 4)")
    p.add_argument("--dpi", type=Number(1, 1200, integer=True), default=80, help="pixels per inch of the frames (default 80)")
    p.add_argument("--to-end", action="store_true",
                   help="run to t_end, past first ground contact (frames beyond the paper's model are marked)")
    p.add_argument("--force", action="store_true", help="overwrite an existing output file")
    p.set_defaults(func=cmd_animate)


def _run_args(p):
    p.add_argument("workbook", nargs="?", type=Path, help="an (edited) sheetsim workbook to run instead of a template")
    add_params_args(p)
    p.add_argument("--ignore-edits", action="store_true",
                   help="run an edited workbook even if Simulation formulas were overwritten")


def run_inputs(args):
    """The parameter set of the run options (as ``sheetsim run`` takes them), the test data
    a workbook carries, and the input files behind them as (role, path)."""
    from ..report.html import template_files
    from .run import run_params

    if args.workbook is not None:
        ps, test = run_params(args)
        return ps, test, [("workbook", args.workbook)]
    ps = params_from(args)
    labels = {o.rsplit(":", 1)[0] for o in ps.origin.values()}
    files = [(role, p) for role, p in template_files(ps) if p.name in labels]
    if args.params is not None:
        files.append(("parameter file", args.params))
    return ps, None, files


def _options(args) -> list[str]:
    out = []
    for flag in ("vehicle", "ramp"):
        if getattr(args, flag):
            out.append(f"--{flag} {getattr(args, flag)}")
    if args.workbook is not None:
        out.append(str(args.workbook.name))
    if args.params is not None:
        out.append(f"--params {args.params.name}")
    out += [f"--set {s}" for s in args.sets]
    return out


def cmd_report(args) -> int:
    from ..report.html import report_date, write_report
    from ..report.uq import read_uq

    date = report_date(args.date)                   # a bad date fails before any work
    check_output(args.output, args.force, (".html", ".htm"))
    ps, test, files = run_inputs(args)
    if args.test_data is not None:
        test = test_data_from(args.test_data, ps)
        files.append(("test data", args.test_data))
        if args.test_data.options.get("channels"):
            files.append(("channel mapping", args.test_data.options["channels"]))
    uq = None
    if args.uq is not None:
        from ..model import model_of

        uq = read_uq(args.uq, [s.key for s in model_of(ps).summary])
        files += [(role, p) for role, p in zip(("uncertainty results", "uncertainty bands", "uncertainty meta"),
                                               (uq.path, uq.bands_path, uq.meta_path)) if p is not None]
    check_window(args, test)
    progress("running the model and drawing the report's figures")
    written = write_report(ps, args.output, force=args.force, pdf=args.pdf, test=test, uq=uq, date=date,
                           files=files, options=_options(args), animation=not args.no_animation,
                           fit=fit_from(args) if args.workbook is None else None, window=args.window)
    for path in written:
        wrote(path, f"{path.stat().st_size} bytes")
    return EXIT_OK


def cmd_animate(args) -> int:
    from ..engine import simulate
    from ..report.animate import SUFFIXES, Animation, _ffmpeg

    check_output(args.output, args.force, SUFFIXES)
    if args.output.suffix.lower() == ".mp4":
        _ffmpeg()                                   # the optional extra, before any work
    if args.dpi <= 0:
        raise SheetsimError(f"--dpi {args.dpi}: expected a whole number greater than 0")
    ps, _, _ = run_inputs(args)
    frame = simulate(ps)
    anim = Animation(frame, ps, args.view, fps=args.fps, slowmo=args.slowmo, to_end=args.to_end, dpi=args.dpi)
    path = anim.write(args.output, args.force)
    wrote(path, f"{anim.n_frames} frames, {anim.duration:.3f} s of the run at {args.fps:g} frames/s, "
                f"{args.slowmo:g}x slower than real time, {path.stat().st_size} bytes")
    return EXIT_OK
