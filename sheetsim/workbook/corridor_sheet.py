"""The Corridor sheet: a study's envelope (static values: it is the result of many runs)
charted against the workbook's own nominal run (live formulas on Simulation)."""
from __future__ import annotations

from xlsxwriter.utility import xl_col_to_name

from ..model.labels import label as words_label
from .charts import TIME_AXIS, study_grid, valid_range

CHANNELS = (("roll_deg", "Roll angle", "deg"), ("pitch_deg", "Pitch angle", "deg"),
            ("roll_rate_deg", "Roll rate", "deg/s"), ("pitch_rate_deg", "Pitch rate", "deg/s"))


def write_corridor(wb, envelope, label, lay, fmt):
    ws = wb.add_worksheet("Corridor")
    ws.write(0, 0, f"Corridor: {label} (static values from 'sheetsim corridor'; the nominal line is the live "
                   "Simulation run)", fmt["title"])
    header = ["t"] + [f"{ch}_{k}" for ch, _, _ in CHANNELS for k in ("min", "max")]
    for c, h in enumerate(header):
        ws.write_string(2, c, h, fmt["header"])
        ws.set_column(c, c, len(h) + 2)          # the name whole: none runs into the charts' columns
    columns = [envelope["t"].to_numpy()] + [envelope[f"{ch}_{k}"].to_numpy() for ch, _, _ in CHANNELS
                                            for k in ("min", "max")]
    for i in range(len(envelope)):
        for c, col in enumerate(columns):
            ws.write_number(3 + i, c, float(col[i]))
    last = 3 + len(envelope)
    t_ref = f"=Corridor!$A$4:$A${last}"
    made = []
    for j, (ch, title, unit) in enumerate(CHANNELS):
        chart = wb.add_chart({"type": "scatter", "subtype": "straight"})
        for k, name in enumerate(("min", "max")):
            col = xl_col_to_name(1 + 2 * j + k)
            chart.add_series({"name": f"corridor {name}", "categories": t_ref,
                              "values": f"=Corridor!${col}$4:${col}${last}",
                              "line": {"color": "#A6A6A6", "dash_type": "dash", "width": 1}})
        finish_study_chart(chart, lay, ch, f"{title}: corridor {label}", words_label(ch, lay.model))
        made.append(chart)
    study_grid(ws, made, len(header) + 1, f"Corridor: {label}", f"the envelope's values (columns A-{xl_col_to_name(len(header) - 1)}, "
                                          "one row per timestep)", fmt)
    ws.freeze_panes(3, 1)


def finish_study_chart(chart, lay, ch, title, y_title):
    """A study sheet's chart: the live run's charted values (ChartData, so the line stops
    where the paper's model does) over the study's static series, titled (``study_grid``
    sizes and places it)."""
    chart.add_series({"name": "nominal (live)", "categories": "=" + lay.sim_range("t"),
                      "values": "=" + valid_range(lay, ch), "line": {"color": "#1F4E78", "width": 1.5}})
    chart.set_title({"name": title, "name_font": {"size": 10}})
    chart.set_x_axis(TIME_AXIS)
    chart.set_y_axis({"name": y_title, "major_gridlines": {"visible": True}})
    chart.set_legend({"position": "bottom"})
