"""explain: any Simulation column, parameter, derived parameter, summary item or table,
with its formulas, what it reads and what reads it (sheetsim.explain)."""
from __future__ import annotations


from ..errors import SheetsimError
from ..model.labels import value_text
from .common import EXIT_OK, add_params_args, json_text, params_from
from .options import Number


def explain_arguments(p):
    p.add_argument("name", nargs="?", help="a Simulation column, parameter, derived parameter, summary key or table")
    add_params_args(p)
    p.add_argument("--at", type=Number(0, 1e4, why="seconds"), metavar="T", help="its value at time T (s) and the values it was computed from")
    p.add_argument("--row", type=Number(1, 10 ** 7, integer=True), metavar="N", help="show the Excel formula of Simulation row N (default 100, "
                                                         "or the row of --at)")
    p.add_argument("--json", action="store_true", help="print the explanation as JSON")
    p.add_argument("--chain", action="store_true", help="print everything it rests on, down to the inputs, as a tree")
    p.add_argument("--depth", type=Number(0, 10 ** 4, integer=True), metavar="N", help="with --chain: stop N reads down")
    p.add_argument("--to", metavar="NAME", help="print the shortest chain of reads from it down to NAME")
    p.add_argument("--list", action="store_true", help="list every name explain knows, with its kind")
    p.set_defaults(func=cmd_explain)


def cmd_explain(args) -> int:
    from .. import explain as E

    ps = params_from(args)
    if args.list:
        for name, kind in E.all_names(ps).items():
            print(f"{kind:<10} {name}")
        return EXIT_OK
    if not args.name:
        raise SheetsimError("explain needs a NAME (a column, parameter, summary key or table; --list shows them)")
    if args.depth is not None and args.depth < 0:
        raise SheetsimError(f"--depth {args.depth}: expected 0 or more")
    if args.to:
        route = E.path(args.name, args.to, ps)
        if args.json:
            print(json_text({"from": args.name, "to": args.to, "path": route}))
        elif route is None:
            print(f"{args.name} does not rest on {args.to}")
        else:
            print(" -> ".join(route))
        return EXIT_OK
    if args.chain:
        entries = E.chain(args.name, ps, args.depth)
        if args.json:
            print(json_text(entries, indent=2))
        else:
            print(format_chain(entries))
        return EXIT_OK
    info = E.explain(args.name, ps, at=args.at, row=args.row)
    if args.json:
        print(json_text(info, indent=2))
    else:
        print(format_explanation(info))
    return EXIT_OK


def _num(v) -> str:
    if v is None:
        return "not reached"
    if isinstance(v, float):
        return f"{v:.10g}"
    return str(v)


def _ref(r) -> str:
    if r["kind"] == "column":
        where = "this row" if r["offset"] == 0 else "previous row"
        cell = r.get("excel") or f"column {r['excel_column']}"
        return f"{r['name']:<22} column, {where} ({cell}), {r['unit']}: {r['description']}"
    return f"{r['name']:<22} {r['kind']}, {r['unit']}: {r['description']}"


def format_explanation(e: dict) -> str:
    kind = {"column": "Simulation column", "parameter": "input parameter", "derived": "derived parameter",
            "summary": "summary value", "table": "table"}[e["kind"]]
    lines = [f"{e['name']}: {kind}, {e['unit']}", f"  {e['description']}"]
    if e["kind"] == "column":
        lines.append(f"  paper step {e['step']} ({e['section']}); Simulation column {e['excel_column']}")
        lines.append(f"  Excel, row {e['row']} (t = {e['t']:.6g} s):  {e['excel']}")
        lines.append(f"  Python (row i):  {e['python']}")
        for key, what in (("first_row", "first row"), ("later_rows", "later rows")):
            if key in e:
                other = e[key]
                lines.append(f"  {what} (Excel row {other['row']}):  {other['excel']}    Python: {other['python']}")
    elif e["kind"] in ("parameter", "derived"):
        shown = value_text(e["name"], e["value"], 10) if e["kind"] == "parameter" else _num(e["value"])
        lines.append(f"  value {shown} {e['unit']}  ({e['cell']})")
        if e["kind"] == "parameter":
            lines.append(f"  source: {e['source'] or '(none given)'}" + ("  [estimate]" if e["estimate"] else ""))
            lines.append(f"  from: {e['origin']}")
        else:
            lines.append(f"  Excel:  {e['excel']}")
            lines.append(f"  Python:  {e['python']}")
    elif e["kind"] == "summary":
        lines.append(f"  Summary cell {e['cell']}:  {e['excel']}")
        lines.append(f"  Python:  {e['python']}")
    else:
        lines.append(f"  source: {e['source'] or '(none given)'}" + ("  [estimate]" if e["estimate"] else ""))
        for f in e["fields"]:
            lines.append(f"  {f}: " + ", ".join(f"{v:g}" for v in e["value"][f]))
    if e.get("reads_detail"):
        lines.append("  reads:")
        lines += [f"    {_ref(r)}" for r in e["reads_detail"]]
    by = {}
    for r in e["read_by_detail"]:
        by.setdefault(r["kind"], []).append(r["name"])
    if by:
        lines.append("  read by:")
        lines += [f"    {kind}: {', '.join(names)}" for kind, names in by.items()]
    else:
        lines.append("  read by: nothing (a headline result)" if e["kind"] == "summary" else "  read by: nothing")
    at = e.get("at")
    if at is not None:
        if at.get("t") is None:
            lines.append(f"  value: not reached ({at['note']})")
        else:
            lines.append(f"  at t = {at['t']:.6g} s: {e['name']} = {_num(at['value'])} {e['unit']}")
            for r in at.get("reads", []):
                label = r["name"] + ("[-1]" if r.get("offset") == -1 else "")
                value = ("table" if isinstance(r["value"], dict) else
                         value_text(r["name"], r["value"], 10) if r.get("kind") == "parameter" else _num(r["value"]))
                lines.append(f"    {label:<24} {value}")
            if "python_value" in at:
                same = "equals the run" if at["python_value"] == at["value"] else "DIFFERS from the run"
                lines.append(f"    (the Python line above, evaluated on these values: "
                             f"{_num(at['python_value'])}, {same})")
    return "\n".join(lines)


def format_chain(entries) -> str:
    return "\n".join(f"{'  ' * e['depth']}{e['name']}  ({e['kind']})" for e in entries)
