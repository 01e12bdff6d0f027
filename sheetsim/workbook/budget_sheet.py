"""The Budget sheet (``workbook --budget``): each headline value's error budget, as values.

A workbook cannot run itself at dt/2, so this block is what sheetsim computed when it wrote
the workbook: runs at dt, dt/2 and dt/4 (the timestep part), the uncertainty study and the
fit's covariance (when given).  Its keys are its own (``budget.KEY.PART``, never the
Summary's), and it carries a fingerprint of the parameters it was computed for: after an
analyst edits a parameter the block no longer applies, and the reader says so
(``budget_state``); ``verify`` recomputes it and compares (``compare_budget`` in verify.py).
"""
from __future__ import annotations

import hashlib
import json

from ..params import ParamSet
from .printing import fit_row, page_setup

SHEET = "Budget"
PREFIX = "budget."
FINGERPRINT = "budget.parameters_fingerprint"
FIELDS = (("numerical.error", "timestep error (extrapolated - value)"), ("numerical.extrapolated", "value at dt -> 0"),
          ("numerical.order", "observed order"), ("estimates.sd", "sd over the uncertain inputs"),
          ("calibration.sd", "sd over the fit's covariance"), ("total.low", "95 % interval, low"),
          ("total.high", "95 % interval, high"))
PARTS = "budget.parts"       # the hidden row naming each column's part, for the reader
# one row per headline value: (header in words, the part the column holds or None for words)
COLUMNS = (("key", None), ("Headline value", None), ("Unit", None), ("Value (run at dt)", "numerical.value"),
           ("Timestep error", "numerical.error"), ("Timestep status", None), ("Value at dt -> 0", "numerical.extrapolated"),
           ("Observed order", "numerical.order"), ("Estimates sd", "estimates.sd"), ("Calibration sd", "calibration.sd"),
           ("95 % interval, low", "total.low"), ("95 % interval, high", "total.high"))
FIRST_ROW = 6            # 0-based row of the first headline (title, note, fingerprint, rule, parts, header above)
RULE = ("95 % interval: value + min(0, error) - 1.96 sd to value + max(0, error) + 1.96 sd, with sd = "
        "sqrt(estimates sd^2 + calibration sd^2): the timestep error is a bias with a sign, on its own side only. "
        "When its sign is unknown (shown +-, status rough): value - |error| - 1.96 sd to value + |error| + 1.96 sd. "
        "Numbers are rounded by their cell's format; each cell keeps its full value.")
# column widths (characters): the hidden key, then each column of COLUMNS after it
WIDTHS = (8, 26, 6, 10, 10, 12, 10, 9, 12, 12, 10, 10)
_DIGITS = {"s": "0.0000", "deg": "0.00", "deg/s": "0.0", "m/s": "0.000", "m": "0.000"}


def fingerprint(ps: ParamSet) -> str:
    """A short hash of every value and table: the parameters the block was computed for (to
    12 significant digits: a workbook keeps 16, not the last bit)."""
    def g(x):
        return f"{float(x):.12g}"

    data = {"values": {k: g(v) for k, v in sorted(ps.values.items())},
            "tables": {t: {f: [g(x) for x in v] for f, v in sorted(fields.items())}
                       for t, fields in sorted(ps.tables.items())}}
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:16]


def key_of(key: str, part: str) -> str:
    return f"{PREFIX}{key}.{part}"


def flat(budget: dict) -> dict[str, float | None]:
    """``{budget.KEY.PART: number or None}`` for every line and field of the block."""
    out = {}
    for key, entry in budget.items():
        for part, _ in FIELDS:
            section, name = part.split(".")
            value = (entry.get(section) or {}).get(name)
            out[key_of(key, part)] = None if value is None else float(value)
    return out


def write_budget(wb, params: ParamSet, budget: dict, units: dict, note: str, fmt, labels: dict | None = None):
    """The sheet: one row per headline value, columns in words and units (``labels``: key ->
    the headline in words), the keys in hidden column A and the parts in a hidden row."""
    labels = labels or {}
    ws = wb.add_worksheet(SHEET)
    # narrow, the words wrapped: one page across prints at about 9 pt
    widths = WIDTHS
    for c, w in enumerate(widths):
        ws.set_column(c, c, w, None, {"hidden": True} if c == 0 else None)
    last = len(COLUMNS) - 1
    ws.write_string(0, 1, "Error budget of the headline values (values, not formulas)", fmt["title"])
    ws.merge_range(1, 1, 1, last, note, fmt["para"])
    fit_row(ws, 1, [(note, sum(widths[1:]))])
    ws.write_string(2, 0, FINGERPRINT)
    ws.write_string(2, 1, fingerprint(params))
    stale = ("the parameters these values were computed for (a fingerprint); after an edit they no longer apply: "
             "run 'sheetsim workbook --budget' again")
    ws.merge_range(2, 2, 2, last, stale, fmt["note"])
    fit_row(ws, 2, [(stale, sum(widths[2:]))])
    ws.merge_range(3, 1, 3, last, RULE, fmt["para"])
    fit_row(ws, 3, [(RULE, sum(widths[1:]))])
    ws.write_string(4, 0, PARTS)
    for c, (_, part) in enumerate(COLUMNS):
        if part:
            ws.write_string(4, c, part)
    ws.set_row(4, None, None, {"hidden": True})
    for c, (text, _) in enumerate(COLUMNS):
        ws.write_string(FIRST_ROW - 1, c, text, fmt["header_wrap"])
    fit_row(ws, FIRST_ROW - 1, [(text, widths[c]) for c, (text, _) in enumerate(COLUMNS) if c])
    for row, (key, entry) in enumerate(budget.items(), FIRST_ROW):
        unit, num = units[key], entry["numerical"]
        digits = _DIGITS.get(unit, "0.0000")
        shown = {"numerical.value": digits, "numerical.extrapolated": digits, "numerical.order": "0.00",
                 "estimates.sd": digits, "calibration.sd": digits, "total.low": digits, "total.high": digits,
                 # the sign kept in the cell; shown +- when it is unknown
                 "numerical.error": f'"+-"{digits};"+-"{digits}' if num.get("two_sided") else f"+{digits};-{digits}"}
        ws.write_string(row, 0, key)
        ws.write_string(row, 1, labels.get(key, key), fmt["para"])
        ws.write_string(row, 2, unit, fmt["unit"])
        words = [(labels.get(key, key), widths[1])]
        for c, (_, part) in enumerate(COLUMNS):
            if not part:
                continue
            section, name = part.split(".")
            value = (entry.get(section) or {}).get(name)
            if value is not None:
                ws.write_number(row, c, float(value), fmt["number"](shown[part], "value"))
            else:
                ws.write_string(row, c, _missing(section, entry), fmt["note"])
                words.append((_missing(section, entry), widths[c]))
        status = num["status"] + (", sign unknown (+-)" if num.get("two_sided") else "")
        ws.write_string(row, 5, status, fmt["para"])
        fit_row(ws, row, words + [(status, widths[5])])
    ws.freeze_panes(FIRST_ROW, 2)
    page_setup(ws, landscape=True, wide=1, titles=(FIRST_ROW - 1, FIRST_ROW - 1))
    return ws


def _missing(section: str, entry: dict) -> str:
    """A part with no number, in words."""
    if section == "estimates":
        return "not studied (--uncertain)"
    if section == "calibration":
        cal = entry.get("calibration")
        if cal and "sampled" in cal.get("note", ""):
            return "in the estimates sd (the fit sampled jointly)"
        return "no fit (--params from tune)" if not cal else "-"
    return "-"


def read_budget(rows) -> tuple[dict[str, float | None], str | None]:
    """(the block's values by ``budget.KEY.PART``, the fingerprint) from the sheet's rows
    (values only): the keys from hidden column A, the parts from the hidden parts row; a
    cell in words is None."""
    values, print_, parts = {}, None, None
    for r in rows:
        if not r or not isinstance(r[0], str):
            continue
        if r[0] == FINGERPRINT:
            print_ = str(r[1]) if len(r) > 1 and r[1] is not None else None
        elif r[0] == PARTS:
            parts = {c: p for c, p in enumerate(r) if c and isinstance(p, str) and p}
        elif parts is not None and r[0] not in ("key",):
            for c, part in parts.items():
                v = r[c] if c < len(r) else None
                values[key_of(r[0], part)] = (float(v) if isinstance(v, (int, float)) and not isinstance(v, bool)
                                              else None)
    return values, print_


def budget_state(rows, params: ParamSet) -> str:
    """``current`` when the block was computed for these parameters, else ``stale``."""
    _, found = read_budget(rows)
    return "current" if found == fingerprint(params) else "stale"

