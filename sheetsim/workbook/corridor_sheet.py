"""The Corridor sheet: a study's envelope (static values: it is the result of many runs)
charted against the workbook's own nominal run (live formulas on Simulation)."""
from __future__ import annotations

from xlsxwriter.utility import xl_col_to_name

from ..model.labels import label as words_label
from .charts import valid_range

CHANNELS = (("roll_deg", "Roll angle", "deg"), ("pitch_deg", "Pitch angle", "deg"),
            ("roll_rate_deg", "Roll rate", "deg/s"), ("pitch_rate_deg", "Pitch rate", "deg/s"))


def write_corridor(wb, envelope, label, lay, fmt):
    ws = wb.add_worksheet("Corridor")
    ws.write(0, 0, f"Corridor: {label} (static values from 'sheetsim corridor'; the nominal line is the live "
                   "Simulation run)", fmt["title"])
    header = ["t"] + [f"{ch}_{k}" for ch, _, _ in CHANNELS for k in ("min", "max")]
    for c, h in enumerate(header):
        ws.write_string(2, c, h, fmt["header"])
    columns = [envelope["t"].to_numpy()] + [envelope[f"{ch}_{k}"].to_numpy() for ch, _, _ in CHANNELS
                                            for k in ("min", "max")]
    for i in range(len(envelope)):
        for c, col in enumerate(columns):
            ws.write_number(3 + i, c, float(col[i]))
    last = 3 + len(envelope)
    t_ref = f"=Corridor!$A$4:$A${last}"
    for j, (ch, title, unit) in enumerate(CHANNELS):
        chart = wb.add_chart({"type": "scatter", "subtype": "straight"})
        for k, name in enumerate(("min", "max")):
            col = xl_col_to_name(1 + 2 * j + k)
            chart.add_series({"name": f"corridor {name}", "categories": t_ref,
                              "values": f"=Corridor!${col}$4:${col}${last}",
                              "line": {"color": "#A6A6A6", "dash_type": "dash", "width": 1}})
        finish_study_chart(chart, lay, ch, f"{title}: corridor {label}", words_label(ch, lay.model))
        ws.insert_chart(f"{'KT'[j % 2]}{3 + 16 * (j // 2)}", chart)
    ws.freeze_panes(3, 1)


def finish_study_chart(chart, lay, ch, title, y_title):
    """A study sheet's chart: the live run's charted values (ChartData, so the line stops
    where the paper's model does) over the study's static series, titled and sized."""
    chart.add_series({"name": "nominal (live)", "categories": "=" + lay.sim_range("t"),
                      "values": "=" + valid_range(lay, ch), "line": {"color": "#1F4E78", "width": 1.5}})
    chart.set_title({"name": title, "name_font": {"size": 10}})
    chart.set_x_axis({"name": "Time (s)", "min": 0, "major_gridlines": {"visible": True}})
    chart.set_y_axis({"name": y_title, "major_gridlines": {"visible": True}})
    chart.set_legend({"position": "bottom"})
    chart.set_size({"width": 560, "height": 300})
