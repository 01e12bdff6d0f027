"""The live-formula workbook: Parameters (inputs as defined names), Simulation (one row per
timestep, every cell a formula), Summary (headline results as formulas), Columns (what
each column means and computes).

Cached values are the evaluator's, so viewers that do not recalculate still show numbers;
LibreOffice and Excel recalculate every dependent cell when a parameter is edited.
"""
from __future__ import annotations

import datetime as _dt
import math
from pathlib import Path

import numpy as np
import pandas as pd
import xlsxwriter
from xlsxwriter.utility import xl_col_to_name, xl_rowcol_to_cell

from ..compare import errors as test_errors
from ..engine import derived_values, n_rows, run_array, summarize
from ..errors import SheetsimError
from ..expr import to_excel
from ..model import STEPS, Model, model_of
from ..model.labels import NOT_REACHED, excel_format, sig_format
from ..outputs import atomic_write, check_output
from ..params import PARAMS, TABLE_BY_NAME, ParamSet
from . import charts, sheetdata, testdata_sheet
from . import layout as L
from .bands_sheet import write_bands
from .budget_sheet import write_budget
from .rows_cell import write_rows_cell
from .timestep_cells import write_timestep_parts
from .corridor_sheet import write_corridor
from .printing import fit_row, page_setup, page_setup_rest

PARAM_WIDTHS = (19, 12, 8, 44, 40)          # Name, Value, Unit, Description, Source / note
COLUMN_WIDTHS = (20, 18, 8, 40, 48)         # Column, Paper step, Unit, Description, Formula
SUMMARY_WIDTHS = (30, 12, 7, 40)            # Key, Value, Unit, Description

# fixed document time: the same inputs give the same bytes
_FIXED_TIME = _dt.datetime(2000, 1, 1, 0, 0, 0)
_STEP_COLOURS = {1: "#D9D9D9", 2: "#DDEBF7", 3: "#FCE4D6", 4: "#E2EFDA", 5: "#FFF2CC", 6: "#EDE1F5", 7: "#F2F2F2"}


def write_workbook(params: ParamSet, path, *, force: bool = False, cached: bool = True,
                   sentinel: float | None = None, test_data=None, corridor=None, bands=None, budget=None,
                   timestep=None) -> Path:
    """Write the workbook atomically; refuse to overwrite ``path`` unless ``force``.

    ``sentinel`` replaces every cached value (tests use it to prove that values read back
    were recalculated, not ours); ``test_data`` (a DataFrame from sheetsim.compare) adds the
    TestData sheet, chart overlays and error rows on Summary; ``budget`` (the error budget,
    the headline values' units, a note on how it was made) adds the Budget sheet of values;
    ``timestep`` (key -> studies.budget.numerical_part) each headline value's timestep part
    beside it on Summary, with a live "stale" once a parameter cell is edited."""
    path = check_output(path, force, (".xlsx",))
    model = model_of(params)
    values = np.full((n_rows(params), len(model.columns)), 0.0 if not cached else math.nan)
    if cached:                  # a run that broke down after the model's window: #N/A past it
        run = run_array(params, model)
        values[:len(run)] = run
    atomic_write(path, lambda tmp: _write(params, model, values, tmp, sentinel, test_data, corridor, bands, budget,
                                          timestep))
    return path


def _write(params: ParamSet, model: Model, values: np.ndarray, filename: str, sentinel, test_data=None,
           corridor=None, bands=None, budget=None, timestep=None):
    lay = L.Layout.plan(model, params, values.shape[0])
    wb = xlsxwriter.Workbook(filename, {"constant_memory": False, "strings_to_formulas": False,
                                        "strings_to_urls": False})
    wb.set_properties({"title": f"sheetsim corkscrew model: {params.vehicle} on {params.ramp}",
                       "subject": "Corkscrew rollover, 9-DOF explicit time-stepping model",
                       "author": "sheetsim", "created": _FIXED_TIME,
                       "comments": f"sheetsim schema {L.SCHEMA_VERSION}"})
    wb.set_custom_property("sheetsim_schema", str(L.SCHEMA_VERSION))
    wb.set_custom_property("sheetsim_vehicle", params.vehicle or "custom")
    wb.set_custom_property("sheetsim_ramp", params.ramp or "custom")
    fmt = _formats(wb)
    derived = derived_values(params, model)
    names = L.FormulaNames(lay)
    _parameters_sheet(wb, params, model, lay, derived, names, fmt, sentinel)
    _simulation_sheet(wb, model, lay, names, fmt, params["dt"])
    frame = pd.DataFrame(values, columns=model.column_names())    # the cached run, once
    results = summarize(frame, model)
    summary_ws = _summary_sheet(wb, model, lay, results, fmt, sentinel)
    write_rows_cell(summary_ws, lay, params["dt"], fmt)
    if timestep is not None:
        write_timestep_parts(summary_ws, params, model, lay, timestep, fmt)
    summary_cells = {key: f"{L.SUMMARY_SHEET}!$B${row + 1}" for key, row in lay.summary_rows.items()}
    overlays, items = {}, {}
    if test_data is not None:
        overlays, items = testdata_sheet.write_test_data(wb, test_data, model, lay, fmt,
                                                         test_errors(frame, test_data), frame)
        row = 3 + len(model.summary)
        for key, (formula, cached) in items.items():
            ch = key.split("_", 2)[2]
            what = "RMS" if key.startswith("test_rms_") else "Peak"
            summary_ws.write_string(row, 0, key, fmt["name"])
            summary_ws.write_formula(row, 1, formula, fmt["number"](excel_format(model.column(ch).unit), "value"),
                                     ("" if cached is None else cached) if sentinel is None else sentinel)
            summary_ws.write_string(row, 2, model.column(ch).unit, fmt["unit"])
            words = (f"{what} error of {ch}, model - test, on the model's time base while the model applies "
                     "(the rows TestData marks compared: model_valid = 1)")
            summary_ws.write_string(row, 3, words, fmt["para"])
            fit_row(summary_ws, row, [(words, SUMMARY_WIDTHS[3])])
            row += 1
    summary_ws.print_area(0, 0, 2 + len(model.summary) + len(items), 5)   # A-F: not the hidden H-K
    charted = charts.add_charts(wb, model, lay, summary_cells, fmt, overlays, frame, results)
    if corridor is not None:
        write_corridor(wb, corridor[0], corridor[1], lay, fmt)
    if bands is not None:                   # (bands DataFrame, label) from sheetsim uq
        write_bands(wb, bands[0], bands[1], lay, fmt)
    _columns_sheet(wb, model, names, fmt)
    if budget is not None:                  # last: the sheets before it keep their numbers
        write_budget(wb, params, *budget, fmt, {item.key: item.description for item in model.summary})
    page_setup_rest(wb)
    wb.close()
    first, later = _templates(model, names)
    cached = values if sentinel is None else np.full_like(values, sentinel)
    rows = sheetdata.rows_xml(first, later, cached, L.SIM_FIRST_ROW + 1)
    # the Simulation rows, and the charted-values rows on ChartData, in one pass
    sheetdata.inject_sheets(filename, {2: (rows, len(model.columns), lay.last_row + 1), charted[0]: charted[1:]})


def _formats(wb):
    return {
        "title": wb.add_format({"bold": True, "font_size": 14}),
        "header": wb.add_format({"bold": True, "bottom": 1}),
        "header_wrap": wb.add_format({"bold": True, "bottom": 1, "text_wrap": True, "valign": "bottom"}),
        "section": wb.add_format({"bold": True, "font_color": "#1F4E78"}),
        "section_wrap": wb.add_format({"bold": True, "font_color": "#1F4E78", "text_wrap": True, "valign": "top"}),
        # the cells of a row whose description wraps: at its top, beside the description's first line
        "name": wb.add_format({"valign": "top"}),
        "input": wb.add_format({"bg_color": "#FFF2CC", "font_color": "#0000FF", "border": 1, "border_color": "#BFBFBF",
                                "valign": "top"}),
        "calc": wb.add_format({"font_color": "#000000", "bg_color": "#F2F2F2", "valign": "top"}),
        "unit": wb.add_format({"italic": True, "font_color": "#595959", "valign": "top"}),
        "note": wb.add_format({"italic": True, "font_color": "#595959", "text_wrap": True, "valign": "top"}),
        "wrap": wb.add_format({"text_wrap": False, "font_color": "#404040"}),
        # a description column: wrapped, so the sheet prints at full size one page across
        "para": wb.add_format({"text_wrap": True, "valign": "top"}),
        "number": _NumberFormats(wb),
        "steps": {s: wb.add_format({"bold": True, "bg_color": c, "bottom": 1}) for s, c in _STEP_COLOURS.items()},
        "units": {s: wb.add_format({"italic": True, "bg_color": c}) for s, c in _STEP_COLOURS.items()},
    }


class _NumberFormats:
    """One xlsxwriter format per (number format, cell kind), made once: the Parameters inputs
    keep their yellow, the derived values their grey."""
    KINDS = {"input": {"bg_color": "#FFF2CC", "font_color": "#0000FF", "border": 1, "border_color": "#BFBFBF",
                       "valign": "top"},
             "calc": {"font_color": "#000000", "bg_color": "#F2F2F2", "valign": "top"},
             "value": {"align": "right", "valign": "top"}}

    def __init__(self, wb):
        self.wb, self.made = wb, {}

    def __call__(self, num_format: str, kind: str):
        key = (num_format, kind)
        if key not in self.made:
            self.made[key] = self.wb.add_format({**self.KINDS[kind], "num_format": num_format})
        return self.made[key]


def _define(wb, name: str, ref: str):
    # xlsxwriter warns and returns -1 for names Excel forbids (cell-like, R1C1); never let that pass
    if wb.define_name(name, ref) == -1:
        raise SheetsimError(f"internal: Excel refuses the defined name {name!r}")


def _parameters_sheet(wb, params, model, lay, derived, names, fmt, sentinel):
    ws = wb.add_worksheet(L.PARAM_SHEET)
    # narrow enough that one page across prints at about 9 pt (LibreOffice; larger in Excel)
    widths = PARAM_WIDTHS
    for c, w in enumerate(widths):
        ws.set_column(c, c, w)
    ws.write(0, 0, f"Parameters: {params.vehicle} on {params.ramp}", fmt["title"])
    ws.write(1, 0, "Yellow cells are inputs: edit them and the whole workbook recalculates. "
                   "Each is a defined name used in the formulas.", fmt["wrap"])
    for c, text in enumerate(("Name", "Value", "Unit", "Description", "Source / note")):
        ws.write(L.PARAM_FIRST_ROW - 1, c, text, fmt["header"])
    for spec in PARAMS:
        r = lay.param_rows[spec.name]
        ws.write_string(r, 0, spec.name, fmt["name"])
        value = params.values[spec.name]
        ws.write_number(r, 1, value, fmt["number"](sig_format(value), "input"))
        ws.write_string(r, 2, spec.unit, fmt["unit"])
        ws.write_string(r, 3, spec.description, fmt["para"])
        ws.write_string(r, 4, params.notes.get(spec.name, ""), fmt["para"])
        fit_row(ws, r, [(spec.description, widths[3]), (params.notes.get(spec.name, ""), widths[4])])
        _define(wb, spec.name, lay.param_cell(spec.name))
    first = min(lay.derived_rows.values())
    ws.write(first - 1, 0, "Derived (calculated from the inputs; do not edit)", fmt["section"])
    for d in model.derived:
        r = lay.derived_rows[d.name]
        ws.write_string(r, 0, d.name, fmt["name"])
        text = "=" + to_excel(d.expr, names).replace("{r}", "").replace("{p}", "")
        ws.write_formula(r, 1, text, fmt["number"](sig_format(derived[d.name], 4), "calc"),
                         derived[d.name] if sentinel is None else sentinel)
        ws.write_string(r, 2, d.unit, fmt["unit"])
        ws.write_string(r, 3, d.description, fmt["para"])
        fit_row(ws, r, [(d.description, widths[3])])
        _define(wb, d.name, lay.param_cell(d.name))
    for table, fields in model.tables.items():
        spec = TABLE_BY_NAME[table]
        r0, c0, r1, c1 = lay.table_blocks[table]
        # the title merged across and wrapped: a long one ran past column E, and one page
        # across then printed smaller; the table's note wraps in column A above its values
        title = f"Table {table}: {spec.description}"
        ws.merge_range(r0 - 2, 0, r0 - 2, len(widths) - 1, title, fmt["section_wrap"])
        fit_row(ws, r0 - 2, [(title, sum(widths) / 1.1)])               # bold: a tenth wider
        ws.write_string(r0 - 1, 0, params.notes.get(table, ""), fmt["para"])
        fit_row(ws, r0 - 1, [(params.notes.get(table, ""), widths[0])])
        for k, (f, unit) in enumerate(zip(fields, spec.units)):
            ws.write_string(r0 - 1, 1 + k, f"{f} ({unit})", fmt["header"])
            col_values = params.tables[table][f]
            for i, v in enumerate(col_values):
                ws.write_number(r0 + i, 1 + k, float(v), fmt["input"])
            _define(wb, L.table_name(table, f), lay.table_range(table, f))
        _define(wb, table, f"={L.PARAM_SHEET}!{xl_rowcol_to_cell(r0, c0, True, True)}:"
                           f"{xl_rowcol_to_cell(r1, c1, True, True)}")
    ws.freeze_panes(L.PARAM_FIRST_ROW, 1)
    page_setup(ws, landscape=True, wide=1, titles=(L.PARAM_FIRST_ROW - 1, L.PARAM_FIRST_ROW - 1))


def _templates(model: Model, names) -> tuple[list[str], list[str]]:
    """Per column: the formula for the first row and for every later row, as templates."""
    first, later = [], []
    for c in model.columns:
        body = "=" + to_excel(c.expr, names)
        later.append(body)
        first.append(body if c.init is None else "=" + to_excel(c.init, names))
    return first, later


def _simulation_sheet(wb, model, lay, names, fmt, dt):
    """Header and units rows; the timestep rows are added by ``sheetdata`` after close."""
    ws = wb.add_worksheet(L.SIM_SHEET)
    for k, c in enumerate(model.columns):
        ws.write_string(L.SIM_HEADER_ROW, k, c.name, fmt["steps"][c.step])
        ws.write_string(L.SIM_UNITS_ROW, k, c.unit, fmt["units"][c.step])
    # column groups by the paper's step: each step collapses onto its first column
    ws.set_column(0, 1, 8)
    for step in STEPS:
        cols = [k for k, c in enumerate(model.columns) if c.step == step]
        if len(cols) > 1 and step > 1:
            ws.set_column(cols[0], cols[0], 11)
            ws.set_column(cols[1], cols[-1], 11, None, {"level": 1})
    ws.freeze_panes(L.SIM_FIRST_ROW, 2)
    # printing a quarter of a million cells helps nobody: print the first steps only, and say so
    last_row, last_col = min(L.SIM_FIRST_ROW + 60, lay.last_row), min(15, len(model.columns) - 1)
    ws.print_area(0, 0, last_row, last_col)
    page_setup(ws, landscape=True, wide=None, titles=(L.SIM_HEADER_ROW, L.SIM_UNITS_ROW), columns=(0, 1),
               header=excerpt_text(lay, dt, last_row, last_col))


def excerpt_text(lay, dt: float, last_row: int, last_col: int) -> str:
    """The Simulation print's header: which rows and columns the excerpt holds, of how many."""
    steps = last_row - L.SIM_FIRST_ROW + 1
    t_last = (steps - 1) * dt
    return (f"Simulation, an excerpt for print: timesteps 0-{steps - 1} (t = 0 to {t_last:.3f} s, rows 3-{last_row + 1}) "
            f"of {lay.n_rows}, columns A-{xl_col_to_name(last_col)} ({last_col + 1} of {len(lay.model.columns)}); "
            f"every row and column is on screen")


def summary_formula(item, lay, model) -> str:
    if item.kind == "last":
        # the last row where the model applies (model_valid = 1: the first rows); past it a
        # run that broke down holds errors, and every such item is settled
        valid = lay.sim_range(model.summary_final_when_zero)
        return f"=INDEX({lay.sim_range(item.value)},COUNTIF({valid},1))"
    flag = lay.sim_range(item.flag)
    target = lay.sim_range(item.value)
    # in words when the event does not happen within t_end (the evaluator's None)
    return f'=IFERROR(INDEX({target},MATCH(1,{flag},0)),"{NOT_REACHED}")'


def _summary_sheet(wb, model, lay, results, fmt, sentinel):
    ws = wb.add_worksheet(L.SUMMARY_SHEET)
    for c, w in enumerate(SUMMARY_WIDTHS):
        ws.set_column(c, c, w)
    ws.write(0, 0, "Summary: headline results (formulas over the Simulation sheet)", fmt["title"])
    for c, text in enumerate(("Key", "Value", "Unit", "Description")):
        ws.write(2, c, text, fmt["header"])
    for item in model.summary:
        r = lay.summary_rows[item.key]
        cached = results[item.key]
        cached = NOT_REACHED if cached is None else cached
        ws.write_string(r, 0, item.key, fmt["name"])
        ws.write_formula(r, 1, summary_formula(item, lay, model), fmt["number"](excel_format(item.unit), "value"),
                         cached if sentinel is None else sentinel)
        ws.write_string(r, 2, item.unit, fmt["unit"])
        ws.write_string(r, 3, item.description, fmt["para"])
        fit_row(ws, r, [(item.description, SUMMARY_WIDTHS[3])])
    page_setup(ws, landscape=True, wide=1, titles=(2, 2))
    return ws


def _columns_sheet(wb, model, names, fmt):
    ws = wb.add_worksheet(L.COLUMNS_SHEET)
    for c, w in enumerate(COLUMN_WIDTHS):
        ws.set_column(c, c, w)
    for c, text in enumerate(("Column", "Paper step", "Unit", "Description", "Formula in row n ((n-1) is the previous row)")):
        ws.write(0, c, text, fmt["header"])
    for k, c in enumerate(model.columns, 1):
        ws.write_string(k, 0, c.name, fmt["name"])
        formula = to_excel(c.expr, names).replace("{r}", "n").replace("{p}", "(n-1)")
        cells = (STEPS[c.step], c.unit, c.description, formula)
        for j, text in enumerate(cells, 1):
            ws.write_string(k, j, text, fmt["para"])
        fit_row(ws, k, [(text, COLUMN_WIDTHS[j]) for j, text in enumerate(cells, 1)])
    ws.freeze_panes(1, 1)
    page_setup(ws, landscape=True, wide=1, titles=(0, 0))

