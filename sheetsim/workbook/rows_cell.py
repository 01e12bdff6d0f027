"""The Summary cell that says whether the Simulation rows still fit dt and t_end.

A workbook has fixed rows and no macros: after an analyst edits dt or t_end the rows keep
their count, so the run no longer ends at t_end.  This formula says so in words, live,
with the time the rows cover and what to do (``sheetsim regen`` writes the right count).
"""
from __future__ import annotations

from . import layout as L
from .printing import fit_row

CELL = (1, 0)            # Summary!A2, under the title


def rows_formula(lay: L.Layout) -> str:
    """=the rows' verdict; the count asked for is the evaluator's, floor(t_end/dt + 1e-9) + 1."""
    n = lay.n_rows
    last_t = f"{L.SIM_SHEET}!$A${lay.last_row + 1}"
    want = "(INT(t_end/dt+1E-9)+1)"

    def s(x):
        return f'TEXT({x},"0.0##")'
    fits = f'"Rows: {n} timesteps, t = 0 to "&{s(last_t)}&" s, as dt and t_end ask"'
    short = (f'"Rows short: the {n} rows cover "&{s(last_t)}&" s of t_end "&{s("t_end")}&" s (dt and t_end ask for "'
             f'&{want}&"): run sheetsim regen; a workbook has fixed rows"')
    long_ = (f'"Too many rows: the {n} rows run to "&{s(last_t)}&" s, past t_end "&{s("t_end")}&" s (dt and t_end ask '
             f'for "&{want}&"): run sheetsim regen; a workbook has fixed rows"')
    return f"=IF({want}={n},{fits},IF({want}>{n},{short},{long_}))"


def write_rows_cell(ws, lay: L.Layout, dt: float, fmt):
    """The cell, with its cached text (the rows fit when the workbook is written)."""
    last = (lay.n_rows - 1) * dt
    cached = f"Rows: {lay.n_rows} timesteps, t = 0 to {_text(last)} s, as dt and t_end ask"
    # merged over A2:D2 and wrapped, so the words print whole inside the page
    ws.merge_range(*CELL, CELL[0], CELL[1] + 3, "", fmt["para"])
    ws.write_formula(*CELL, rows_formula(lay), fmt["para"], cached)
    longest = (f"Too many rows: the {lay.n_rows} rows run to 99.999 s, past t_end 99.999 s (dt and t_end ask for "
               f"{lay.n_rows}0): run sheetsim regen; a workbook has fixed rows")
    fit_row(ws, CELL[0], [(longest, 30 + 12 + 7 + 40)])          # Summary's A-D


def _text(x: float) -> str:
    """As TEXT(x, "0.0##") shows it."""
    t = f"{x:.3f}".rstrip("0")
    return t + "0" if t.endswith(".") else t
