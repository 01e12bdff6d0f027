"""--cfc-model in the workbook: the model's compared columns CFC filtered by formulas on the
TestData sheet, so the errors on Summary stay live (edit a parameter or the CFC cell and the
filtered model, the errors and the charts follow).

Per channel three columns of n + 2P rows (P = max(100, 10 ms / dt), sheetsim.lab.cfc):
the padded model column (point reflection 2 x0 - x[k] at the start, 2 x[n-1] - x[n-1-k] at
the end, the Simulation cells in between), the forward pass
``F[j] = a0 E[j] + a1 E[j-1] + a2 E[j-2] + b1 F[j-1] + b2 F[j-2]`` starting at rest on E[0],
and the backward pass the same from the end on F. The coefficients are formulas of the CFC
cell and the ``dt`` parameter (SAE J211-1: wa = TAN(PI() * 2.0775 * CFC * dt), ...).
"""
from __future__ import annotations

import numpy as np
from xlsxwriter.utility import xl_col_to_name, xl_rowcol_to_cell

from ..errors import SheetsimError
from ..lab.cfc import STANDARDS, cfc_passes, pad_length
from . import layout as L


def write_cfc_block(wb, ws, frame, channels, lay, fmt, first_row, col, cfc, standard):
    """Writes the block from column ``col``; returns {channel: cell address of the filtered
    model at model row i} as a function i -> 'Sheet!$X$r' for the error formulas."""

    dt = float(frame["t"].iloc[1] - frame["t"].iloc[0])
    pad = pad_length(dt)
    n = lay.n_rows
    total = n + 2 * pad
    sheet = ws.get_name()
    ws.write_string(0, col, f"Model outputs CFC filtered for the comparison ({'SAE J211-1' if standard == 'J211' else 'ISO 6487'}; "
                            f"padding {pad} rows each end; forward then backward pass)", fmt["section"])
    names = {}
    labels = [("CFC", float(cfc)), ("factor", STANDARDS[standard])]
    for k, (label, value) in enumerate(labels):
        ws.write_string(1, col + 2 * k, label, fmt["header"])
        ws.write_number(1, col + 2 * k + 1, value, fmt["input"])
        names[label] = f"{sheet}!{xl_rowcol_to_cell(1, col + 2 * k + 1, True, True)}"
    _define(wb, "cfc_model_class", "=" + names["CFC"])
    _define(wb, "cfc_model_factor", "=" + names["factor"])
    coeff = {
        "cfc_wa": "=TAN(PI()*cfc_model_factor*cfc_model_class*dt)",
        "cfc_den": "=1+SQRT(2)*cfc_wa+cfc_wa^2",
        "cfc_a0": "=cfc_wa^2/cfc_den",
        "cfc_a1": "=2*cfc_a0",
        "cfc_a2": "=cfc_a0",
        "cfc_b1": "=-2*(cfc_wa^2-1)/cfc_den",
        "cfc_b2": "=(-1+SQRT(2)*cfc_wa-cfc_wa^2)/cfc_den",
    }
    c = col + 4
    for k, (name, formula) in enumerate(coeff.items()):
        ws.write_string(1, c + 2 * k, name, fmt["header"])
        ws.write_formula(1, c + 2 * k + 1, formula)
        _define(wb, name, f"={sheet}!{xl_rowcol_to_cell(1, c + 2 * k + 1, True, True)}")
    filtered = {}
    for j, ch in enumerate(channels):
        e_col, f_col, b_col = col + 3 * j, col + 3 * j + 1, col + 3 * j + 2
        for k, title in enumerate(("padded", "forward", "filtered (backward)")):
            ws.write_string(first_row - 1, e_col + k, f"{ch} {title}", fmt["header"])
        ext, fwd, bwd = cfc_passes(frame[ch].to_numpy(), dt, cfc, standard)
        sim = L.SIM_SHEET + "!" + lay.col_letter(ch)
        E, F, B = (xl_col_to_name(x) for x in (e_col, f_col, b_col))
        x0, xn = f"{sim}${L.SIM_FIRST_ROW + 1}", f"{sim}${L.SIM_FIRST_ROW + n}"
        for r in range(total):
            row = first_row + r + 1                   # 1-based
            if r < pad:
                e = f"=2*{x0}-{sim}{L.SIM_FIRST_ROW + 1 + pad - r}"
            elif r < pad + n:
                e = f"={sim}{L.SIM_FIRST_ROW + 1 + r - pad}"
            else:
                e = f"=2*{xn}-{sim}{L.SIM_FIRST_ROW + 1 + 2 * n + pad - 2 - r}"
            ws.write_formula(first_row + r, e_col, e, None, float(ext[r]))
            if r == 0:
                f = f"={E}{row}"
            elif r == 1:
                f = f"=cfc_a0*{E}{row}+(cfc_a1+cfc_a2)*{E}{row - 1}+(cfc_b1+cfc_b2)*{F}{row - 1}"
            else:
                f = (f"=cfc_a0*{E}{row}+cfc_a1*{E}{row - 1}+cfc_a2*{E}{row - 2}"
                     f"+cfc_b1*{F}{row - 1}+cfc_b2*{F}{row - 2}")
            ws.write_formula(first_row + r, f_col, f, None, float(fwd[r]))
            if r == total - 1:
                b = f"={F}{row}"
            elif r == total - 2:
                b = f"=cfc_a0*{F}{row}+(cfc_a1+cfc_a2)*{F}{row + 1}+(cfc_b1+cfc_b2)*{B}{row + 1}"
            else:
                b = (f"=cfc_a0*{F}{row}+cfc_a1*{F}{row + 1}+cfc_a2*{F}{row + 2}"
                     f"+cfc_b1*{B}{row + 1}+cfc_b2*{B}{row + 2}")
            ws.write_formula(first_row + r, b_col, b, None, float(bwd[r]))
        filtered[ch] = (B, first_row + pad + 1, np.asarray(bwd[pad:pad + n]))
    return filtered


def _define(wb, name, ref):
    if wb.define_name(name, ref) == -1:
        raise SheetsimError(f"internal: Excel refuses the defined name {name!r}")
