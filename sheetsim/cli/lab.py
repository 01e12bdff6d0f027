"""Crash-lab test data: ``sheetsim lab info TEST`` lists a test's channels (ISO-MME, NHTSA's
EV5 or UDS-1992, a CSV of lab channels, ...) and the model column each maps to."""
from __future__ import annotations

from pathlib import Path

from ..errors import SheetsimError
from .common import EXIT_OK, Parser, json_text


# NHTSA's fields that say what kind of test it is (sheetsim.lab.ev5): shown beside the test type
ROLLOVER_FIELDS = (("test configuration", "configuration"), ("impact angle IMPANG (deg)", "IMPANG (deg)"),
                   ("cart angle CARANG (deg)", "CARANG (deg)"), ("orientation on cart VEHOR (deg)", "VEHOR (deg)"))


def lab_arguments(p):
    lab_sub = p.add_subparsers(dest="lab_command", required=True, parser_class=Parser, metavar="info")
    q = lab_sub.add_parser("info", help="list a test's channels and the model column each maps to")
    q.add_argument("test", type=Path, help="ISO-MME test (folder, .mme, .zip, or any channel file or .chn of it); "
                   "an NHTSA test (EV5 zip, folder or .EV5 file; UDS-1992 files); a CSV of lab channels; "
                   "a TDMS or MDF file")
    q.add_argument("--channels", type=Path, metavar="MAP.toml", help="mapping file in front of the built-in mapping")
    q.add_argument("--json", action="store_true", help="one JSON object per channel")
    q.set_defaults(func=cmd_info)


def channel_rows(test, mapping, model, g) -> list[dict]:
    """What `lab info` shows, one dict per channel."""
    from ..lab import units
    from ..lab.load import channel_filter_class, is_time_channel

    rows = []
    for ch in test.channels:
        iso = ch.iso
        fc = channel_filter_class(ch)
        row = {"number": ch.number, "code": ch.code, "name": ch.name, "unit": ch.unit, "status": ch.status,
               "samples": ch.n_samples if ch.ok else None, "interval_s": ch.dt if ch.ok else None,
               "t_first_s": ch.t_first if ch.ok else None,
               "filter": fc.short, "filter_class": fc.text, "filter_conflict": fc.conflict or None,
               "description": iso.describe() if iso else "", "column": None, "maps": ""}
        entry = mapping.resolve(ch.code)
        row["error"] = ch.error
        if ch.error is not None:
            mapped = entry is not None and entry.column is not None
            row["maps"] = (f"cannot be read ({'mapped to ' + entry.column + ': a run fails' if mapped else 'left out'}):"
                           f" {ch.error}")
        elif not ch.ok:
            row["maps"] = f"left out: Data status {ch.status!r}"
        elif is_time_channel(test, ch):
            row["maps"] = "time channel"
        elif entry is None:
            row["maps"] = "-"
        elif entry.column is None:
            row["maps"] = f"left out by {entry.source}"
        else:
            row["column"] = entry.column
            sign = entry.sign * (iso.sign_to_sheetsim()[0] if iso and entry.axes == "J211" else 1)
            unit = entry.unit or ch.unit
            try:
                col_unit = model.column(entry.column).unit
                units.factor(unit or "?", col_unit, g=g)
                conv = f"{unit} -> {col_unit}" if units.normalise(unit) != units.normalise(col_unit) else unit
            except SheetsimError as exc:
                conv = f"error: {exc}"
            row["maps"] = f"{entry.column} ({conv}, sign {sign:+d})"
        rows.append(row)
    return rows


def cmd_info(args) -> int:
    from ..model import model_of
    from ..lab import load_mapping, read_test
    from ..params import load_params

    ps = load_params("convertible")
    model = model_of(ps)
    test = read_test(args.test)
    mapping = load_mapping(args.channels, model.column_names())
    rows = channel_rows(test, mapping, model, ps["g"])
    if args.json:
        print(json_text({"test": str(args.test), "kind": test.kind, "name": test.name, "header": test.header,
                          "notes": test.notes, "channels": rows}, indent=2, default=str))
        return EXIT_OK
    about = "; ".join([str(test.header[k]) for k in ("test type", "test date") if test.header.get(k)] +
                      [f"{label} {test.header[k]}" for k, label in ROLLOVER_FIELDS if test.header.get(k)])
    print(f"{args.test}: {test.kind} test {test.name!r}, {len(test.channels)} channels" + (f" ({about})" if about else ""))
    cols = (("no", 3), ("code", 16), ("name", 30), ("unit", 6), ("samples", 7), ("interval s", 10),
            ("from s", 7), ("filter", 10), ("maps to", 0))
    print("  " + " ".join(f"{c:<{w}}" for c, w in cols).rstrip())
    for r in rows:
        cells = [f"{r['number']:03d}", r["code"], (r["name"] or "")[:30], r["unit"] or "NOVALUE",
                 "-" if r["samples"] is None else str(r["samples"]),
                 "-" if r["interval_s"] is None else f"{r['interval_s']:.6g}",
                 "-" if r["t_first_s"] is None else f"{r['t_first_s']:.4g}", r["filter"], r["maps"]]
        print("  " + " ".join(f"{c:<{w}}" for c, (_, w) in zip(cells, cols)).rstrip())
    for note in test.notes:
        print(f"  note: {note}")
    return EXIT_OK
