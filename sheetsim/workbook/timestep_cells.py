"""The Summary sheet's timestep parts: each headline value's timestep error beside it.

A workbook cannot run itself at dt/2, so these are numbers sheetsim computed (runs at dt,
dt/2 and dt/4) for the parameters it wrote.  Beside them the sheet keeps, in hidden
columns, the parameters as written, and a formula counts the parameter cells (and table
columns) that differ from them: once an analyst edits one, each status says "stale" and a
note says what to do, live in the sheet.
"""
from __future__ import annotations

import math

from xlsxwriter.utility import xl_rowcol_to_cell

from ..params import PARAMS, ParamSet
from . import layout as L
from .printing import fit_row

VALUE_COL, STATUS_COL = 4, 5                  # E, F: beside the Summary's Key, Value, Unit, Description
COUNT_CELL = (0, 7)                           # H1: how many written parameters now differ
WRITTEN_COL = 8                               # I: the parameters as written (hidden)
SUMS_COL = 9                                  # J, K: each table column's sum and sum of squares as written
TOLERANCE = 1e-9                              # a sum recalculated in another order differs in its last bits


def write_timestep_parts(ws, params: ParamSet, model, lay, parts: dict, fmt):
    """Columns E-F of the Summary sheet (``parts``: key -> studies.budget.numerical_part)."""
    count = _count_formula(ws, params, model, lay)
    ws.write_formula(*COUNT_CELL, count, None, 0)
    flag = f"${xl_rowcol_to_cell(*COUNT_CELL)}"
    ws.set_column(WRITTEN_COL - 1, SUMS_COL + 1, None, None, {"hidden": True})
    ws.set_column(VALUE_COL, VALUE_COL, 13)
    ws.set_column(STATUS_COL, STATUS_COL, 12)
    ws.write_string(2, VALUE_COL, "Timestep part", fmt["header"])
    ws.write_string(2, STATUS_COL, "Its status", fmt["header"])
    # merged over E2:F2 and wrapped: the note prints whole inside the page (text that runs past
    # the print area is cut, and a fitted sheet shrinks to hold it)
    ws.merge_range(1, VALUE_COL, 1, STATUS_COL, "", fmt["para"])
    ws.write_formula(1, VALUE_COL,
                     f'=IF({flag}=0,"Timestep parts: the value at dt -> 0 less the value, computed by sheetsim '
                     f'(runs at dt, dt/2, dt/4) for these parameters","Stale: "&{flag}&" parameter(s) differ from '
                     f'those the timestep parts were computed for (parameter cells and table columns): run sheetsim '
                     f'workbook again")', fmt["para"],
                     "Timestep parts: the value at dt -> 0 less the value, computed by sheetsim (runs at dt, dt/2, "
                     "dt/4) for these parameters")
    # as tall as the longer note needs (Stale: with a count of two digits)
    fit_row(ws, 1, [("Stale: 99 parameter(s) differ from those the timestep parts were computed for (parameter cells "
                     "and table columns): run sheetsim workbook again", 13 + 12)])
    units = {item.key: item.unit for item in model.summary}
    for key, part in parts.items():
        r = lay.summary_rows[key]
        error, status = part.get("error"), part["status"]
        if error is None:
            ws.write_string(r, VALUE_COL, "")
        else:
            ws.write_number(r, VALUE_COL, abs(error) if part.get("two_sided") else error,
                            fmt["number"](_format(units[key]), "value"))
        shown = f"+-, {status}" if part.get("two_sided") else status
        ws.write_formula(r, STATUS_COL, f'=IF({flag}=0,"{shown}","stale")', fmt["unit"], shown)


def _count_formula(ws, params: ParamSet, model, lay) -> str:
    """=the number of parameter cells and table columns that differ from the written ones."""
    rows = sorted(lay.param_rows[p.name] for p in PARAMS)
    assert rows == list(range(rows[0], rows[0] + len(rows))), "the inputs are one block of rows"
    by_row = {lay.param_rows[p.name]: p.name for p in PARAMS}
    for r in rows:
        ws.write_number(r, WRITTEN_COL, float(params.values[by_row[r]]))

    def block(first, last, col):
        return f"{xl_rowcol_to_cell(first, col, True, True)}:{xl_rowcol_to_cell(last, col, True, True)}"
    # the inputs' values are column B of the Parameters sheet (layout.param_cell)
    terms = [f"SUMPRODUCT(--({L.PARAM_SHEET}!{block(rows[0], rows[-1], 1)}<>{block(rows[0], rows[-1], WRITTEN_COL)}))"]
    r = rows[0]
    for table, fields in model.tables.items():
        for f in fields:
            values = [float(v) for v in params.tables[table][f]]
            s, q = math.fsum(values), math.fsum(v * v for v in values)
            ws.write_number(r, SUMS_COL, s)
            ws.write_number(r, SUMS_COL + 1, q)
            name = L.table_name(table, f)
            cs, cq = (xl_rowcol_to_cell(r, SUMS_COL + k, True, True) for k in (0, 1))
            # one count for the column, whichever of its sums moved
            terms.append(f"OR(ABS(SUM({name})-{cs})>{TOLERANCE}*(1+ABS({cs})),"
                         f"ABS(SUMSQ({name})-{cq})>{TOLERANCE}*(1+{cq}))")
            r += 1
    return "=" + "+".join(terms)


def _format(unit: str) -> str:
    return {"s": "+0.0000;-0.0000", "deg": "+0.00;-0.00", "deg/s": "+0.0;-0.0"}.get(unit, "General")
