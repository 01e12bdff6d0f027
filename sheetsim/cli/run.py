"""Commands that run one parameter set: templates, params, run."""
from __future__ import annotations

import math
import sys
from pathlib import Path

from ..errors import SheetsimError
from ..model.labels import error_text, event_times, value_text
from ..outputs import check_output, write_array, wrote
from ..params import PARAMS, TABLES, available
from ..params.templates import template_differences
from .budget import add_budget_args, add_no_budget_arg, budget_for, budget_lines, check_budget_args, timestep_parts
from .common import EXIT_OK, add_params_args, json_text, params_from, progress, test_data_from
from .compared import compared_window, window_text
from .options import add_window_arg


def templates_arguments(p):
    p.set_defaults(func=cmd_templates)


def params_arguments(p):
    add_params_args(p)
    p.add_argument("--toml", action="store_true", help="print a template-shaped TOML to edit and pass to --params")
    p.add_argument("--fleet", action="store_true", help="each mass, inertia and c.g. value in the measured fleet's "
                                                        "95 %% prediction interval for a vehicle of its size")
    p.add_argument("--body", help="with --fleet: the body group to hold it against (default: the vehicle's, e.g. "
                                  "suv -> MP)")
    p.set_defaults(func=cmd_params)


def run_arguments(p):
    p.add_argument("workbook", nargs="?", type=Path, help="an (edited) sheetsim workbook to run instead of a template")
    add_params_args(p)
    p.add_test_data_args()                        # --test-data TEST and the lab options (cli/common.py)
    add_window_arg(p)
    p.add_argument("--csv", type=Path, help="write every column of every row to this CSV file")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--force", action="store_true", help="overwrite an existing --csv file")
    p.add_argument("--ignore-edits", action="store_true",
                   help="run an edited workbook even if Simulation formulas were overwritten")
    p.add_argument("--dt-study", action="store_true",
                   help="run at dt, dt/2 and dt/4: each headline value, its observed order of convergence and "
                        "its Richardson-extrapolated value (how much of the answer is the timestep)")
    add_budget_args(p, "each headline value with its error budget")
    add_no_budget_arg(p)
    p.set_defaults(func=cmd_run)


def cmd_templates(args) -> int:
    for kind in ("vehicles", "ramps"):
        print(f"{kind}:")
        for name, description in available(kind).items():
            print(f"  {name:<14} {description}")
    return EXIT_OK


def cmd_params(args) -> int:
    ps = params_from(args)
    if args.fleet:
        from .fleet import print_against_fleet

        return print_against_fleet(ps, args.body, args.toml)
    if args.body is not None:
        raise SheetsimError("--body goes with --fleet (the body group to hold the parameters against)")
    if args.toml:
        from ..params.files import to_toml

        sys.stdout.write(to_toml(ps))
        return EXIT_OK
    print(f"# {ps.vehicle} on {ps.ramp}")
    print(f"{'name':<20} {'value':>14}  {'unit':<8} note")
    for spec in PARAMS:
        print(f"{spec.name:<20} {value_text(spec.name, ps.values[spec.name]):>14}  {spec.unit:<8} {ps.notes.get(spec.name, '')}")
    for table in TABLES:
        rows = ps.tables[table.name]
        print(f"\n# table {table.name} ({', '.join(f'{f} {u}' for f, u in zip(table.fields, table.units))}): "
              f"{ps.notes.get(table.name, '')}")
        for i in range(len(rows[table.fields[0]])):
            print("  " + "  ".join(f"{rows[f][i]:>10.4g}" for f in table.fields))
    return EXIT_OK


def cmd_run(args) -> int:
    # the run's numbers from its rows as an array (engine.run.run_rows, as simulate runs
    # them): a DataFrame (pandas) only to compare with test data
    from ..engine.run import as_frame, run_rows
    from ..engine.summary import summarize_array
    from ..model import model_of

    if args.dt_study:
        for flag, given in (("--csv", args.csv), ("--test-data", args.test_data)):
            if given is not None:
                raise SheetsimError(f"--dt-study runs three timesteps and prints their headline values; {flag} "
                                    "belongs to a single run (give it without --dt-study, with --set dt=... "
                                    "for another timestep)")
    check_budget_args(args)
    ps, test = run_params(args)
    if args.dt_study:
        return cmd_dt_study(args, ps)
    budget = budget_for(args, ps) if args.budget else None
    source = args.workbook or args.params
    changed = template_differences(ps) if source is not None else None
    if changed is not None:              # said always (stderr: stdout is the answer)
        print(f"sheetsim: {differences_text(source, ps, changed)}", file=sys.stderr)
    timestep = None if args.no_budget else (
        {k: e["numerical"] for k, e in budget[0].items()} if budget is not None else timestep_parts(ps))
    if args.test_data is not None:
        test = test_data_from(args.test_data, ps)
    if args.csv is not None:
        check_output(args.csv, args.force)
    model = model_of(ps)
    values, broke = run_rows(ps, model)
    summary = summarize_array(values, model)
    frame = None if test is None else as_frame(values, model, broke)
    window = compared_window(args, frame, test)
    if test is not None:
        from ..compare import errors

        for ch, e in errors(frame, test, args.window).items():
            summary[f"test_rms_{ch}"], summary[f"test_peak_{ch}"] = e["rms"], e["peak"]
    if args.csv is not None:
        wrote(write_array(args.csv, values, model.column_names()),
              f"{values.shape[0]} rows x {values.shape[1]} columns")
    if args.json:
        row_events = ps["step_events"] == 0 or (ps["step_events"] == 2 and ps["tyre_limit"] == 0)
        out = _public(event_times(summary, model, ps["dt"], row_events))
        if budget is not None:
            out["budget"] = budget[0]
        elif timestep is not None:
            out["timestep"] = timestep
        if changed is not None:
            out["differs_from_template"] = changed
        if broke is not None:
            out["breakdown"] = {"row": broke.row, "t_s": broke.t, "column": broke.column,
                                "window_closed_s": broke.window_closed_s, "message": broke.message()}
        if window is not None:
            out["window"] = window.to_json()
        print(json_text(out, indent=2))
    else:
        print(format_summary(summary, ps, timestep))
        if broke is not None:
            print(f"  note: {broke.message()}")
        if budget is not None:
            print("\n".join(budget_lines(*budget)))
        if window is not None:
            print(f"  test errors {window_text(window)}")
        for key in (k for k in summary if k.startswith("test_rms_")):
            ch = key[len("test_rms_"):]
            rms, peak = summary[key], summary[f"test_peak_{ch}"]
            unit = model.column(ch).unit
            print(f"  test {ch:<28} " + ("no overlap with the run" if rms is None else
                                         f"RMS error {error_text(rms, unit)}, peak error {error_text(peak, unit)}"))
    return EXIT_OK


def differences_text(source, ps, changed: list[dict]) -> str:
    """One line: what a parameter file or an edited workbook changes of its template."""
    where = f"the {ps.vehicle} template on {ps.ramp}"
    if not changed:
        return f"{source}: the values of {where}, unchanged"
    def unit(c):
        return "" if c["unit"] in ("-", "") else " " + c["unit"]
    parts = [f"table {c['name']}" if c["value"] is None else
             f"{c['name']} {value_text(c['name'], c['value'])}{unit(c)} (template {value_text(c['name'], c['template'])})"
             for c in changed]
    return f"{source} differs from {where} in {len(changed)}: " + ", ".join(parts)


def run_params(args):
    """The run's parameters (a workbook, then --set; or --params/templates, then --set) and
    the workbook's TestData, if any."""
    test = None
    if args.workbook is not None:
        from ..workbook.reader import find_edits, read_workbook, rows_note
        from .workbook import describe_edits

        if args.vehicle or args.ramp or args.params:
            raise SheetsimError(f"{args.workbook}: the workbook holds its parameters; give it or "
                                "--vehicle/--ramp/--params, not both")

        progress(f"reading {args.workbook}")
        contents = read_workbook(args.workbook)
        ps = params_from(args, workbook=args.workbook) if args.sets else contents.params
        test = contents.test_data
        if contents.budget == "stale":
            print(f"note: {args.workbook}'s Budget sheet was computed for other parameters (they were edited "
                  "since); its error budget no longer applies: 'sheetsim workbook --budget' makes a new one, or "
                  "'sheetsim run --budget' prints it", file=sys.stderr)
        if not args.ignore_edits:
            edits = find_edits(args.workbook, contents.params, limit=50)
            note = rows_note(edits, contents.params)
            edits = [e for e in edits if e.kind != "rows"]
            if note and not edits:
                # a workbook has fixed rows: the run is the edited parameters', not the sheet's
                print(f"note: {args.workbook}: {note}; this run uses the edited dt and t_end, the sheet does not "
                      f"until 'sheetsim regen' resizes it", file=sys.stderr)
            if edits:
                raise SheetsimError(f"{args.workbook}: {describe_edits(edits)}; the evaluator runs the model's "
                                    "formulas, so it would not match this workbook (use --ignore-edits to run anyway, "
                                    "or 'sheetsim regen' to restore them)")
    else:
        ps = params_from(args)
    return ps, test


def cmd_dt_study(args, ps) -> int:
    from ..studies import dt_study

    study = dt_study(ps)
    if args.json:
        print(study.to_json(indent=2))
    else:
        print(format_dt_study(study, ps))
    return EXIT_OK


def format_dt_study(study, ps) -> str:
    """The timestep study as a table (values at each dt, order, extrapolated value, what the
    user's dt is off by) and the lines that say what dominates."""
    from ..studies.dt_study import DOMINATED_PCT, dt_label

    quantum = min(study.dts)
    time_decimals = next(d for d in range(3, 10) if abs(round(quantum, d) - quantum) < 1e-12) if quantum > 1e-9 else 9

    def fmt(v, unit):
        if v is None:
            return "-"
        if v in (math.inf, -math.inf):
            return "inf" if v > 0 else "-inf"
        spec = {"s": f".{time_decimals}f", "deg": ".2f", "deg/s": ".1f", "m/s": ".3f", "m": ".3f"}.get(unit, ".4g")
        return f"{v:{spec}}"

    labels = [dt_label(i) for i in range(len(study.dts))]
    ms = ", ".join(f"{dt * 1000:g}" for dt in study.dts)
    lines = [(f"{ps.vehicle} on {ps.ramp} at {ps['speed_kmh']:g} km/h: timestep study at dt = {ms} ms "
              f"(t_end {study.t_end:g} s in every run)")]
    width = max(len(f"{k} [{study.units[k]}]") for k in study.keys) + 2
    header = (f"  {'value':<{width}}" + "".join(f"{lab:>10}" for lab in labels)
              + f"{'order':>8}{'extrapolated':>14}{'dt off by':>11}  note")
    lines.append(header)
    for k in study.keys:
        unit, vals, extra = study.units[k], study.values[k], study.extrapolated[k]
        off = None if extra is None or vals[0] is None else vals[0] - extra
        order = study.order[k]
        lines.append(f"  {f'{k} [{unit}]':<{width}}" + "".join(f"{fmt(v, unit):>10}" for v in vals)
                     + f"{'-' if order is None else f'{order:.2f}':>8}{fmt(extra, unit):>14}"
                     + f"{fmt(off, unit) if off is not None else '-':>11}  {study.note(k)}")
    v1, v2, v3 = (f"v({lab})" for lab in labels[-3:])
    lines.append(f"  order p = log2(({v1} - {v2}) / ({v2} - {v3})); "
                 f"extrapolated = {v3} + ({v3} - {v2}) / (2^p - 1) (Richardson);")
    lines.append("  dt off by = v(dt) - extrapolated: how much of the value at the parameter set's dt is the timestep")
    dominated = study.dominated()
    if dominated:
        parts = [f"{k} (event not reached in every run)" if None in study.values[k]
                 else f"{k} ({study.change_pct(k):.1f} %)" for k in dominated]
        lines.append(f"  dominated by the timestep ({labels[-2]} -> {labels[-1]} changes the value by more than "
                     f"{DOMINATED_PCT:g} %): " + ", ".join(parts))
    else:
        lines.append(f"  no headline value changes by more than {DOMINATED_PCT:g} % from {labels[-2]} to {labels[-1]}")
    if study.time_keys:
        lines.append(f"  event times ({', '.join(study.time_keys)}) are multiples of each run's dt and late by up to "
                     f"one step: a change of one step ({study.dts[-2] * 1000:g} ms at {labels[-2]}) or less is "
                     "quantisation, not convergence")
    if len(set(study.t_last)) > 1:
        lines.append(f"  t_end = {study.t_end:g} s is not a multiple of every dt: the runs end at "
                     + ", ".join(f"{t:g}" for t in study.t_last) + " s")
    return "\n".join(lines)


def _public(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if not k.startswith("stop_time_")}


def format_summary(s: dict, ps, timestep: dict | None = None) -> str:
    """The headline, each value with its timestep part when ``timestep`` is given (the
    numerical parts of ``timestep_parts``), or a line saying it was skipped."""
    def num(v, unit, fmt=".3f", key=None):
        if v is None:
            return "not reached"
        return f"{v:{fmt}} {unit}" + ("" if timestep is None or key is None else
                                      timestep_text(timestep.get(key), unit, fmt))

    stops = ", ".join(f"{x['corner'].upper()} at {x['time_s']:.3f} s" for x in s["stops_reached"]) or "none"
    lines = [
        f"{ps.vehicle} on {ps.ramp} at {ps['speed_kmh']:g} km/h (dt {ps['dt'] * 1000:g} ms, t_end {ps['t_end']:g} s)",
        f"  ramp exit (front ramp-side wheel)  {num(s['ramp_exit_time_s'], 's', '.3f', key='ramp_exit_time_s')}",
        f"  rear wheel leaves the ramp         {num(s['rear_exit_time_s'], 's')}",
        f"  roll at exit                       {num(s['roll_at_exit_deg'], 'deg', '.1f', key='roll_at_exit_deg')}",
        f"  roll rate at exit                  {num(s['roll_rate_at_exit_deg_s'], 'deg/s', '.1f', key='roll_rate_at_exit_deg_s')}",
        f"  pitch at exit                      {num(s['pitch_at_exit_deg'], 'deg', '.1f', key='pitch_at_exit_deg')}",
        f"  peak roll rate on the ramp         {num(s['peak_roll_rate_on_ramp_deg_s'], 'deg/s', '.1f', key='peak_roll_rate_on_ramp_deg_s')}",
        f"  first ground contact               {num(s['ground_contact_time_s'], 's')}"
        + ("" if s["contact_point"] is None else f" (rear point {s['contact_point']})")
        + ("" if timestep is None or s["ground_contact_time_s"] is None else
           timestep_text(timestep.get("ground_contact_time_s"), "s", ".3f")),
        f"  roll at contact                    {num(s['roll_at_contact_deg'], 'deg', '.1f', key='roll_at_contact_deg')}",
        f"  pitch at contact                   {num(s['pitch_at_contact_deg'], 'deg', '.1f', key='pitch_at_contact_deg')}",
        f"  first body contact                 {_body_contact(s)}",
        f"  largest suspension travel speed    {num(s['max_wheel_speed_m_s'], 'm/s', '.2f')}",
        f"  suspension stops reached           {stops}",
    ]
    if ps["yaw_on"] > 0 or ps["friction_on"] > 0:
        # after the pitch lines (the paper configuration's text stays as it was)
        at = lines.index(next(x for x in lines if x.startswith("  pitch at contact"))) + 1
        lines[at:at] = [
            f"  yaw at exit                        {num(s['yaw_at_exit_deg'], 'deg', '.1f', key='yaw_at_exit_deg')}",
            f"  yaw at contact                     {num(s['yaw_at_contact_deg'], 'deg', '.1f', key='yaw_at_contact_deg')}",
            f"  c.g. Y at contact (drift)          {num(s['y_at_contact_m'], 'm', '.3f', key='y_at_contact_m')}"]
    if ps["damper_tables_on"] > 0:
        lines.append(f"  damper tables                      {_damper_range(s, ps)}")
    lines.append(f"  {_validity(s, ps)}")
    if timestep is None:
        lines.append("  timestep parts not computed (--no-budget)")
    elif "error" in timestep:
        lines.append(f"  timestep parts not computed: {timestep['error']}")
    else:
        lines.append("  dt: each value's timestep part (its value at dt -> 0 less it, from runs at dt, dt/2, dt/4; rough: "
                     "not yet asymptotic); --budget for the whole error budget")
    return "\n".join(lines)


def timestep_text(part: dict | None, unit: str, fmt: str) -> str:
    """ "  (dt +25.9 deg, asymptotic)": the timestep part beside its value."""
    if not part or part.get("error") is None:
        return ""
    sign = "+-" if part.get("two_sided") else ""
    error = abs(part["error"]) if sign else part["error"]
    return f"  (dt {sign}{error:{'' if sign else '+'}{fmt}} {unit}, {part['status']})"


def _body_contact(s: dict) -> str:
    """The first hull point at or below the ground, and whether it came before the first
    ground contact (a part of the body on the ground while a wheel is still down)."""
    t = s["first_body_contact_time_s"]
    if t is None:
        return "none while the model applies"
    text = (f"{t:.3f} s (hull point {s['first_body_contact_point']}), roll {s['roll_at_first_body_contact_deg']:.1f} deg, "
            f"pitch {s['pitch_at_first_body_contact_deg']:.1f} deg")
    contact = s["ground_contact_time_s"]
    if contact is None or t < contact:
        text += ": before the first ground contact"
    return text


def _damper_range(s: dict, ps) -> str:
    """The paper's caution made visible: the largest suspension speed against the damper
    tables' velocity range (its manufacturer data stopped at 1 m/s, the wheels reached 4)."""
    ranges = ", ".join(f"{ps.tables[f'damper_table_{a}']['velocity'][0]:g} to "
                       f"{ps.tables[f'damper_table_{a}']['velocity'][-1]:g} m/s ({side})"
                       for a, side in (("f", "front"), ("r", "rear")))
    how = "held at their end forces" if ps["damper_extrapolate"] > 0 else "extended linearly"
    if s["damper_table_left_time_s"] is None:
        return f"the suspension speeds stayed within them ({ranges})"
    return (f"left their velocity range at {s['damper_table_left_time_s']:.3f} s: largest suspension speed "
            f"{s['max_wheel_speed_m_s']:.2f} m/s against {ranges}, up to {s['damper_speed_beyond_table_m_s']:.2f} m/s "
            f"beyond; beyond the tables the forces are {how} (damper_extrapolate)")


def _validity(s: dict, ps) -> str:
    """Where the paper's model stops (the model_valid column)."""
    if ps["slide_on"] > 0:
        return "model valid throughout (the sliding phase, slide_on = 1, gives the ground forces after contact)"
    if s["ground_contact_time_s"] is None:
        return f"model valid throughout (no ground contact by t_end = {ps['t_end']:g} s)"
    return (f"model valid until {s['model_valid_until_s']:.3f} s (first ground contact; past it the paper's model "
            "has no ground forces, see --set slide_on=1)")
