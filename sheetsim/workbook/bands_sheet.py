"""The Bands sheet: an uncertainty study's 5-25-50-75-95 % bands of roll, pitch and roll
rate (static values: the result of many runs) charted against the workbook's own live
nominal run."""
from __future__ import annotations

from xlsxwriter.utility import xl_col_to_name

from ..model.labels import label as words_label
from .charts import study_grid
from .corridor_sheet import finish_study_chart

CHANNELS = (("roll_deg", "Roll angle", "deg"), ("pitch_deg", "Pitch angle", "deg"),
            ("roll_rate_deg", "Roll rate", "deg/s"))
PERCENTILES = (5, 25, 50, 75, 95)
_STYLE = {5: ("#BFBFBF", "dash"), 25: ("#7F7F7F", "solid"), 50: ("#C00000", "solid"), 75: ("#7F7F7F", "solid"),
          95: ("#BFBFBF", "dash")}


def write_bands(wb, bands, label, lay, fmt):
    ws = wb.add_worksheet("Bands")
    ws.write(0, 0, f"Uncertainty bands: {label} (static values from 'sheetsim uq'; each run counted while the "
                   "paper's model applies; the nominal line is the live Simulation run)", fmt["title"])
    header = ["t"] + [f"{ch}_p{p}" for ch, _, _ in CHANNELS for p in PERCENTILES]
    for c, h in enumerate(header):
        ws.write_string(2, c, h, fmt["header"])
        ws.set_column(c, c, len(h) + 2)          # the name whole: none runs into the charts' columns
    for c, name in enumerate(header):
        values = bands[name].to_numpy()
        for i, v in enumerate(values):
            if v == v:                       # NaN (no run valid there) stays an empty cell
                ws.write_number(3 + i, c, float(v))
    last = 3 + len(bands)
    t_ref = f"=Bands!$A$4:$A${last}"
    made = []
    for j, (ch, title, unit) in enumerate(CHANNELS):
        chart = wb.add_chart({"type": "scatter", "subtype": "straight"})
        for k, p in enumerate(PERCENTILES):
            col = xl_col_to_name(1 + len(PERCENTILES) * j + k)
            color, dash = _STYLE[p]
            chart.add_series({"name": f"{p} %", "categories": t_ref, "values": f"=Bands!${col}$4:${col}${last}",
                              "line": {"color": color, "dash_type": dash, "width": 1.25 if p == 50 else 1}})
        finish_study_chart(chart, lay, ch, f"{title}: bands over {label}", words_label(ch, lay.model))
        made.append(chart)
    study_grid(ws, made, len(header) + 1, f"Uncertainty bands: {label}", f"the bands' values (columns A-{xl_col_to_name(len(header) - 1)}, "
                                          "one row per timestep)", fmt)
    ws.freeze_panes(3, 1)
