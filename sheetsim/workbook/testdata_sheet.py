"""The TestData sheet: the measurements as pasted (numbers only; text from a file is never
a formula), the same channels interpolated onto the model's time base as formulas, and the
error of the model against each, summarised on the Summary sheet over the rows a "compared"
column marks: those where the Simulation sheet's model_valid is 1 (past first ground contact
the paper's model has no ground forces), as sheetsim.compare's default window. A lab test
(sheetsim.compare) adds its provenance (file, channel, unit converted from, filter, t0) to the
right; with --cfc-model the model columns are CFC filtered by formulas (cfc_formulas.py) before
the errors."""
from __future__ import annotations

import numpy as np
import pandas as pd
from xlsxwriter.utility import xl_col_to_name

from ..compare.metrics import interpolate
from ..compare.window import compared
from ..errors import SheetsimError
from ..lab.simcsv import parse_frame
from . import layout as L
from .cfc_formulas import write_cfc_block
from .printing import fit_row, page_setup

SHEET = "TestData"
EXCERPT_ROWS = 60       # the rows in print
MODEL_WIDTH = 12        # the model time base block's columns (characters)
FIRST_ROW = 3           # 0-based row of the first measurement (header in row 2)
PROVENANCE = "provenance: column"
COMPARED = "compared"
PROVENANCE_FIELDS = (("column", PROVENANCE), ("unit", "unit"), ("file", "test file"), ("code", "channel code"),
                     ("name", "channel name"), ("unit_from", "unit in the test"), ("factor", "unit factor"),
                     ("sign", "sign"), ("sign_reason", "sign because"), ("filter", "filter"), ("t0", "t0 (s)"),
                     ("t0_how", "t0 from"), ("mapping", "mapping"), ("resampled", "resampled"), ("note", "note"))
TEST_FIELDS = ("source", "kind", "t0", "t0_how", "cfc", "cfc_standard", "cfc_model")


def measured_name(channel: str) -> str:
    return f"test_{channel}"


def write_test_data(wb, test, model, lay, fmt, errors, frame):
    """Returns {channel: (t_range, y_range)} of the raw measurements, for chart overlays, and
    {summary key: (formula, cached value)} for the Summary sheet."""
    ws = wb.add_worksheet(SHEET)
    channels = list(test.columns[1:])
    n = len(test)
    ws.write(0, 0, "Test data: measured channels (left) and the same on the model's time base (right)", fmt["title"])
    for k, name in enumerate(test.columns):
        ws.write_string(FIRST_ROW - 1, k, str(name), fmt["header"])
        ws.set_column(k, k, max(9, len(str(name)) + 2))       # the name whole in print
    for i, row in enumerate(test.itertuples(index=False)):
        for k, v in enumerate(row):
            ws.write_number(FIRST_ROW + i, k, float(v))
    last = FIRST_ROW + n                   # 1-based row of the last measurement
    raw = {name: f"{SHEET}!${xl_col_to_name(k)}${FIRST_ROW + 1}:${xl_col_to_name(k)}${last}"
           for k, name in enumerate(test.columns)}
    for name, ref in raw.items():
        _define(wb, f"test_{name}" if name != "t" else "test_t", "=" + ref)
    # model time base block
    c0 = len(test.columns) + 1
    cfc = test.attrs.get("cfc_model")
    model_label = f"model CFC {cfc:g}" if cfc else "model"
    headers = ["t (model)", "segment"] + [h for ch in channels
                                          for h in (f"{ch} measured", f"{ch} error ({model_label} - measured)")]
    cm = c0 + 2 + 2 * len(channels)               # the mask of the rows the errors are over
    ws.set_column(c0, cm, MODEL_WIDTH)
    for k, h in enumerate(headers + [COMPARED]):  # wrapped: each prints whole
        ws.write_string(FIRST_ROW - 1, c0 + k, h, fmt["header_wrap"])
    fit_row(ws, FIRST_ROW - 1, [(h, MODEL_WIDTH) for h in headers])
    # right-aligned, the words run to the left over the empty cells, inside the print
    ws.write_string(FIRST_ROW - 2, cm, "1: in the errors (measured, and model_valid = 1)",
                    wb.add_format({"bold": True, "font_color": "#1F4E78", "align": "right"}))
    cp = cm + 2                                   # provenance block, then the CFC filter block
    _write_provenance(ws, test, cp, fmt)
    filtered = {}
    if cfc:
        filtered = write_cfc_block(wb, ws, frame, channels, lay, fmt, FIRST_ROW, cp + len(PROVENANCE_FIELDS) + 1,
                                   cfc, test.attrs.get("cfc_standard", "J211"))

    t_model = frame["t"].to_numpy()
    test_t = test["t"].to_numpy()
    inside = (t_model >= test_t[0]) & (t_model <= test_t[-1])
    segments = np.clip(np.searchsorted(test_t, t_model, side="right"), 1, n - 1)
    measured = {ch: interpolate(test_t, test[ch].to_numpy(), t_model) for ch in channels}
    rows, _ = compared(frame, test)
    t_letter, valid_letter = lay.col_letter("t"), lay.col_letter("model_valid")
    tc, sc = xl_col_to_name(c0), xl_col_to_name(c0 + 1)
    err_ranges = {}
    for i in range(lay.n_rows):
        r = FIRST_ROW + i
        sim_row = L.SIM_FIRST_ROW + 1 + i
        ws.write_formula(r, c0, f"={L.SIM_SHEET}!{t_letter}{sim_row}", None, float(t_model[i]))
        t = f"{tc}{r + 1}"
        ws.write_formula(r, c0 + 1, f'=IF(OR({t}<INDEX(test_t,1),{t}>INDEX(test_t,ROWS(test_t))),"",'
                                    f"MIN(MATCH({t},test_t,1),ROWS(test_t)-1))", None,
                         float(segments[i]) if inside[i] else "")
        seg = f"{sc}{r + 1}"
        ws.write_formula(r, cm, f'=IF({seg}="",0,IF({L.SIM_SHEET}!{valid_letter}{sim_row}=1,1,0))', None,
                         1 if rows[i] else 0)
        for j, ch in enumerate(channels):
            y = f"test_{ch}"
            ws.write_formula(r, c0 + 2 + 2 * j,
                             f'=IF({seg}="","",INDEX({y},{seg})+({t}-INDEX(test_t,{seg}))*(INDEX({y},{seg}+1)'
                             f"-INDEX({y},{seg}))/(INDEX(test_t,{seg}+1)-INDEX(test_t,{seg})))", None,
                             float(measured[ch][i]) if inside[i] else "")
            m = f"{xl_col_to_name(c0 + 2 + 2 * j)}{r + 1}"
            if ch in filtered:
                col, row0, values = filtered[ch]
                model_cell, model_value = f"{col}{row0 + i}", float(values[i])
            else:
                model_cell, model_value = f"{L.SIM_SHEET}!{lay.col_letter(ch)}{sim_row}", float(frame[ch].iloc[i])
            ws.write_formula(r, c0 + 3 + 2 * j, f'=IF({m}="","",{model_cell}-{m})', None,
                             model_value - float(measured[ch][i]) if inside[i] else "")
    for j, ch in enumerate(channels):
        col = xl_col_to_name(c0 + 3 + 2 * j)
        err_ranges[ch] = f"{SHEET}!${col}${FIRST_ROW + 1}:${col}${FIRST_ROW + lay.n_rows}"
    ws.freeze_panes(FIRST_ROW, 1)
    _print_excerpt(ws, test, lay, cm, cp)
    mc = xl_col_to_name(cm)
    mask = f"{SHEET}!${mc}${FIRST_ROW + 1}:${mc}${FIRST_ROW + lay.n_rows}"
    items = {}
    for ch in channels:
        # SUMPRODUCT takes the blank ("") errors outside the measured range as 0, and MAXIFS
        # and MINIFS skip them: no array formula, the same in Excel and LibreOffice
        e = err_ranges[ch]
        n = f"SUMPRODUCT({mask},--ISNUMBER({e}))"
        items[f"test_rms_{ch}"] = (f'=IF({n}=0,"",SQRT(SUMPRODUCT({mask},{e},{e})/{n}))', errors[ch]["rms"])
        items[f"test_peak_{ch}"] = (f'=IF({n}=0,"",MAX(_xlfn.MAXIFS({e},{mask},1),-_xlfn.MINIFS({e},{mask},1)))',
                                    errors[ch]["peak"])
    overlays = {ch: ("=" + raw["t"], "=" + raw[ch]) for ch in channels}
    return overlays, items


def _print_excerpt(ws, test, lay, cm, cp):
    """TestData in print: its first rows, the measurements and the model's time base (up to
    the compared column), and the header says so; the provenance and the CFC-filtered model
    columns to the right, and every row, are on screen."""
    rows = min(EXCERPT_ROWS, max(len(test), lay.n_rows))
    last_row = FIRST_ROW + rows - 1
    ws.print_area(0, 0, last_row, cm)
    t = test["t"].to_numpy()
    shown = min(rows, len(test))
    header = (f"TestData, an excerpt for print: rows {FIRST_ROW + 1}-{last_row + 1} (measurements 1-{shown} of "
              f"{len(test)}, t = {t[0]:.3f} to {t[shown - 1]:.3f} s), columns A-{xl_col_to_name(cm)}; the "
              f"provenance (from column {xl_col_to_name(cp)}) and every row are on screen")
    page_setup(ws, landscape=True, wide=None, titles=(FIRST_ROW - 1, FIRST_ROW - 1), columns=(0, 0), header=header)


def _write_provenance(ws, test, col, fmt):
    """Where each column came from (a lab test only), then the test-level settings."""
    provenance = test.attrs.get("provenance") or []
    if not provenance:
        return
    ws.write_string(0, col, "Provenance of the measured channels (sheetsim.lab)", fmt["section"])
    for k, (_, title) in enumerate(PROVENANCE_FIELDS):
        ws.write_string(FIRST_ROW - 1, col + k, title, fmt["header"])
    for i, p in enumerate(provenance):
        for k, (key, _) in enumerate(PROVENANCE_FIELDS):
            _cell(ws, FIRST_ROW + i, col + k, p.get(key))
    row = FIRST_ROW + len(provenance) + 1
    for key in TEST_FIELDS:
        ws.write_string(row, col, key, fmt["header"])
        _cell(ws, row, col + 1, test.attrs.get(key))
        row += 1
    for note in test.attrs.get("notes") or []:
        ws.write_string(row, col, "note", fmt["header"])
        ws.write_string(row, col + 1, str(note))
        row += 1


def _cell(ws, row, col, value):
    if value is None or value == "":
        return
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        ws.write_number(row, col, float(value))
    else:
        ws.write_string(row, col, str(value))


def read_provenance(rows) -> dict:
    """The attrs a lab test carries, from the TestData rows (header row first) as read
    back: {"provenance": [...], "source": ..., "cfc_model": ..., ...}; {} when none."""
    header = list(rows[0]) if rows else []
    if PROVENANCE not in header:
        return {}
    col = header.index(PROVENANCE)
    keys = [key for key, _ in PROVENANCE_FIELDS]
    provenance, attrs, notes = [], {}, []
    body = iter(rows[1:])
    for r in body:
        cells = list(r[col:col + len(keys)]) + [None] * len(keys)
        if cells[0] in (None, ""):
            break
        provenance.append({k: v for k, v in zip(keys, cells)})
    for r in body:
        key, value = (list(r[col:col + 2]) + [None, None])[:2]
        if key in (None, ""):
            break
        if key == "note":
            notes.append(value)
        elif key in TEST_FIELDS:
            attrs[key] = value
    attrs.update(provenance=provenance, notes=notes)
    return attrs


def _define(wb, name, ref):
    if wb.define_name(name, ref) == -1:
        raise SheetsimError(f"test data channel name {name!r} cannot be a defined name")


def read_test_data_sheet(ws, path, columns=None) -> pd.DataFrame:
    """The measurements block of a workbook's TestData sheet (header in row 3, data below)."""
    values = [list(r) for r in ws.iter_rows(min_row=3, values_only=True)]
    if not values:
        raise SheetsimError(f"{path}: the TestData sheet is empty")
    header = []
    for cell in values[0]:
        if cell is None or cell == "":
            break
        header.append(str(cell).strip())
    body = []
    for r in values[1:]:
        cells = r[:len(header)]
        if all(c is None for c in cells):
            break
        body.append(["" if c is None else c for c in cells])
    frame = parse_frame(header, body, columns, lambda line: f"{path} TestData!row {line}", first_line=4)
    frame.attrs.update(read_provenance(values))     # a lab test's provenance and --cfc-model, if any
    return frame
