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

SHEET = "Budget"
PREFIX = "budget."
FINGERPRINT = "budget.parameters_fingerprint"
FIELDS = (("numerical.error", "timestep error (extrapolated - value)"), ("numerical.extrapolated", "value at dt -> 0"),
          ("numerical.order", "observed order"), ("estimates.sd", "sd over the uncertain inputs"),
          ("calibration.sd", "sd over the fit's covariance"), ("total.low", "95 % interval, low"),
          ("total.high", "95 % interval, high"))
FIRST_ROW = 5            # 0-based row of the first budget line (title, note, fingerprint, header above)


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


def write_budget(wb, params: ParamSet, budget: dict, units: dict, note: str, fmt):
    ws = wb.add_worksheet(SHEET)
    ws.set_column(0, 0, 44)
    ws.set_column(1, 1, 16)
    ws.set_column(2, 3, 12)
    ws.set_column(4, 4, 60)
    ws.write_string(0, 0, "Error budget of the headline values (values, not formulas)", fmt["title"])
    ws.write_string(1, 0, note)
    ws.write_string(2, 0, FINGERPRINT)
    ws.write_string(2, 1, fingerprint(params))
    ws.write_string(2, 4, "the parameters these values were computed for; after an edit they no longer apply: run "
                          "'sheetsim workbook --budget' again", fmt["unit"])
    for c, text in enumerate(("key", "value", "unit", "status", "meaning")):
        ws.write_string(FIRST_ROW - 1, c, text, fmt["header"])
    row = FIRST_ROW
    for key, entry in budget.items():
        status = entry["numerical"]["status"]
        for part, meaning in FIELDS:
            section, name = part.split(".")
            value = (entry.get(section) or {}).get(name)
            ws.write_string(row, 0, key_of(key, part))
            if value is None:
                ws.write_string(row, 1, "")
            else:
                ws.write_number(row, 1, float(value))
            ws.write_string(row, 2, "-" if name == "order" else units[key], fmt["unit"])
            ws.write_string(row, 3, status if section == "numerical" else "")
            ws.write_string(row, 4, f"{key}: {meaning}")
            row += 1
    ws.freeze_panes(FIRST_ROW, 1)
    ws.set_landscape()
    ws.fit_to_pages(1, 0)
    return ws


def read_budget(rows) -> tuple[dict[str, float | None], str | None]:
    """(the block's values by key, the fingerprint) from the sheet's rows (values only)."""
    values, print_ = {}, None
    for r in rows:
        if not r or not isinstance(r[0], str):
            continue
        if r[0] == FINGERPRINT:
            print_ = str(r[1]) if len(r) > 1 and r[1] is not None else None
        elif r[0].startswith(PREFIX):
            v = r[1] if len(r) > 1 else None
            values[r[0]] = float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else None
    return values, print_


def budget_state(rows, params: ParamSet) -> str:
    """``current`` when the block was computed for these parameters, else ``stale``."""
    _, found = read_budget(rows)
    return "current" if found == fingerprint(params) else "stale"

