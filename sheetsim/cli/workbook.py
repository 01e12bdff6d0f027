"""Commands on workbooks: workbook, regen, verify."""
from __future__ import annotations

from pathlib import Path

from ..errors import SheetsimError
from ..params import PARAMS, TABLES, parse_set
from ..outputs import check_output, wrote
from .budget import add_budget_args, add_no_budget_arg, budget_for, check_budget_args, timestep_parts
from .common import EXIT_FAILED, EXIT_OK, add_params_args, load_param_file, params_from, progress, test_data_from
from .options import Number


def workbook_arguments(p):
    add_params_args(p)
    p.add_test_data_args()                        # TestData sheet, overlays, errors; lab options
    p.add_argument("-o", "--output", type=Path, required=True, help="output .xlsx")
    p.add_argument("--force", action="store_true", help="overwrite an existing file")
    add_budget_args(p, "add a Budget sheet (values: the workbook cannot run dt/2 itself) with each headline value's "
                       "error budget")
    add_no_budget_arg(p)
    p.set_defaults(func=cmd_workbook)


def regen_arguments(p):
    p.add_argument("workbook", type=Path, help="the edited sheetsim workbook")
    p.add_argument("--params", type=Path, metavar="FILE",
                   help="take the parameters from this TOML file or workbook instead (notes and TestData kept)")
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="NAME=VALUE")
    p.add_argument("-o", "--output", type=Path, required=True, help="output .xlsx (never the input)")
    p.add_argument("--force", action="store_true", help="overwrite an existing output file")
    p.set_defaults(func=cmd_regen)


def verify_arguments(p):
    p.add_argument("workbook", type=Path)
    p.add_argument("--rtol", type=Number(0, 1), default=1e-9, help="relative tolerance (default 1e-9)")
    p.add_argument("--verbose", "-v", action="store_true",
                   help="a row for every column and summary value (default: the verdict, then the ones that differ)")
    p.set_defaults(func=cmd_verify)


def cmd_workbook(args) -> int:
    from ..model import model_of
    from ..workbook import write_workbook

    check_budget_args(args)
    ps = params_from(args)
    test = test_data_from(args.test_data, ps) if args.test_data is not None else None
    budget = None
    if args.budget:
        check_output(args.output, args.force, (".xlsx",))         # before the budget's runs
        b, units, how = budget_for(args, ps)
        note = ("Computed by 'sheetsim workbook --budget' when this workbook was written, not by its formulas: "
                "the timestep error from runs at dt, dt/2 and dt/4 (Richardson)"
                + (f"; estimates: {how['estimates']}" if how.get("estimates") else "")
                + (f"; calibration: {how['calibration']}" if how.get("calibration") else "")
                + ". The interval's rule is below (docs/uq.md).")
        budget = (b, units, note)
    timestep = None
    if budget is not None:
        timestep = {k: e["numerical"] for k, e in budget[0].items()}
    elif not args.no_budget:
        check_output(args.output, args.force, (".xlsx",))         # before the runs at dt/2, dt/4
        timestep = timestep_parts(ps)
        if "error" in timestep:
            progress(f"timestep parts not computed: {timestep['error']}")
            timestep = None
    progress(f"writing {args.output}")
    path = write_workbook(ps, args.output, force=args.force, test_data=test, budget=budget, timestep=timestep)
    model = model_of(ps)
    wrote(path, f"{ps.vehicle} on {ps.ramp}, {len(model.columns)} columns x {int(ps['t_end'] / ps['dt'] + 1e-9) + 1} "
                "rows, every cell a formula" + ("; the Budget sheet holds the error budget as values" if budget else ""))
    return EXIT_OK


def cmd_verify(args) -> int:
    from ..engine import simulate, summarize
    from ..recalc import RecalcError, recalculate
    from ..studies.budget import budget
    from ..workbook.budget_sheet import flat
    from ..workbook.damage import recalc_hazards
    from ..workbook.reader import budget_rows, hazard_limits, read_params
    from ..workbook.verify import agrees, compare_budget, compare_frames, compare_summary

    progress(f"reading {args.workbook}")
    ps = read_params(args.workbook)
    recalc_hazards(args.workbook, hazard_limits(ps))
    progress("recalculating it in LibreOffice (about half a minute)")
    try:
        sheets = recalculate(args.workbook, sheets=("Simulation", "Summary"))
    except RecalcError as exc:
        raise SheetsimError(str(exc)) from None
    frame = simulate(ps)
    diffs = compare_frames(sheets["Simulation"], frame) + compare_summary(sheets["Summary"], summarize(frame))
    rows = budget_rows(args.workbook)
    if rows is not None:
        # the Budget sheet's timestep part, recomputed for the workbook's parameters (the
        # estimates and calibration parts came from files verify does not have)
        want = {k: v for k, v in flat(budget(ps)).items() if ".numerical." in k}
        diffs += compare_budget(rows, want)
    ok = agrees(diffs, args.rtol)
    worst = max(diffs, key=lambda d: d.worst)
    bad = [d for d in diffs if d.worst > args.rtol or d.problem]
    print(f"{'AGREE' if ok else 'DIFFER'}: {len(diffs)} columns and summary values"
          + ("" if ok else f", {len(bad)} differ") + f"; worst {worst.name} {worst.worst:.3e} "
          f"(tolerance {args.rtol:g} relative)")
    shown = diffs if args.verbose else bad
    if shown:
        print(f"\n{'column':<28} {'worst rel. diff':>16} {'abs diff':>12}  at t")
    for d in shown:
        flag = "" if (d.worst <= args.rtol and not d.problem) else "  <-- DIFFERS"
        extra = f"  {d.problem}" if d.problem else ""
        t = d.row * ps["dt"]
        print(f"{d.name:<28} {d.worst:>16.3e} {d.abs_diff:>12.3e}  {t:.3f}{flag}{extra}")
    if not args.verbose and ok:
        print("(--verbose lists every column)")
    return EXIT_OK if ok else EXIT_FAILED


def cmd_regen(args) -> int:
    from ..params import load_params as _load
    from ..workbook import write_workbook
    from ..workbook.reader import find_edits, read_workbook

    if args.output.resolve() == args.workbook.resolve():
        raise SheetsimError(f"{args.output}: regen never overwrites the workbook it reads; choose another -o")
    progress(f"reading {args.workbook}")
    contents = read_workbook(args.workbook)
    ps = contents.params
    if args.params is not None:
        ps = load_param_file(args.params)
        ps.notes.update(contents.notes)          # the analyst's notes column wins
    for name, value in (parse_set(s) for s in args.sets):
        ps.set(name, value)
    ps.validate()
    edits = find_edits(args.workbook, contents.params)
    wrote(write_workbook(ps, args.output, force=args.force, test_data=contents.test_data), f"from {args.workbook}")
    try:
        template = _load(ps.vehicle, ps.ramp)
        changes = changed_params(template, ps)
        label = f"template {ps.vehicle} on {ps.ramp}"
    except SheetsimError:
        changes, label = None, "a template (its names are not bundled)"
    if changes is None:
        print(f"  parameters: not compared with {label}")
    elif changes:
        print(f"  changed versus {label}:")
        for line in changes:
            print(f"    {line}")
    else:
        print(f"  parameters: as {label}")
    if contents.test_data is not None:
        print(f"  TestData carried over: {', '.join(contents.test_data.columns[1:])} "
              f"({len(contents.test_data)} rows)")
    if edits:
        cells = [e for e in edits if e.kind != "rows"]
        if cells:
            print(f"  restored {len(cells)} cell(s) to the model's formulas: "
                  + ", ".join(f"{e.sheet}!{e.cell} ({e.column}, was {'a value' if e.kind == 'value' else 'another formula'})"
                              for e in cells[:20]) + (" ..." if len(cells) > 20 else ""))
        for e in edits:
            if e.kind == "rows":
                print(f"  resized the Simulation sheet: it had {e.found} (dt or t_end was edited; no formula was)")
    return EXIT_OK


def changed_params(template, ps) -> list[str]:
    lines = []
    for spec in PARAMS:
        a, b = template.values[spec.name], ps.values[spec.name]
        if a != b:
            lines.append(f"{spec.name}: {a:g} -> {b:g} {spec.unit}")
    for table in TABLES:
        if template.tables[table.name] != ps.tables[table.name]:
            lines.append(f"table {table.name}: edited")
    return lines


def describe_edits(edits) -> str:
    shown = ", ".join(f"{e.sheet}!{e.cell} ({e.column}) " + (
        f"holds the value {e.found!r}" if e.kind == "value" else f"has {e.found}" if e.kind == "rows"
        else f"holds {e.found}") for e in edits[:3])
    more = f" and {len(edits) - 3} more" if len(edits) > 3 else ""
    return f"Simulation formulas were overwritten: {shown}{more}"
