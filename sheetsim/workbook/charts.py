"""Native charts over the Simulation columns: the paper's figure set against time, and the
rear cross-section as a filmstrip up to first ground contact.

Every chart reads worksheet ranges, so it follows the recalculated cells when a parameter
changes.  The event markers (ramp exit, ground contact) and the filmstrip frames are
formulas on the ChartData sheet.
"""
from __future__ import annotations

from xlsxwriter.utility import xl_rowcol_to_cell

from . import layout as L

CHART_DATA_SHEET = "ChartData"
CHARTS_SHEET = "Charts"
FRAMES = 8

# (title, y-axis title, [(column, legend name)])
TIME_CHARTS = [
    ("Roll and pitch angle", "Angle (deg)", [("roll_deg", "roll"), ("pitch_deg", "pitch")]),
    ("Roll and pitch rate", "Rate (deg/s)", [("roll_rate_deg", "roll rate"), ("pitch_rate_deg", "pitch rate")]),
    ("Suspension displacement", "Travel, + bump (m)",
     [("s_fl", "front left"), ("s_fr", "front right"), ("s_rl", "rear left"), ("s_rr", "rear right")]),
    ("c.g. velocity", "Velocity (m/s)", [("vx", "vx"), ("vy", "vy"), ("vz", "vz")]),
    ("c.g. displacement", "Position (m)", [("x", "x"), ("y", "y"), ("z", "z")]),
    ("c.g. vertical acceleration", "Acceleration (g)", [("az_g", "az")]),
]


def rear_point_count(model) -> int:
    return sum(1 for n in model.column_names() if n.startswith("rear_z_"))


def chart_specs(model):
    """The time charts, with the rear point heights appended (their number is structural)."""
    n = rear_point_count(model)
    return TIME_CHARTS + [("Rear point heights", "Height (m)", [(f"rear_z_{k}", f"point {k}") for k in range(1, n + 1)])]


def add_charts(wb, model, lay, summary_cells: dict[str, str], fmt, overlays=None, frame=None, summary=None):
    """summary_cells: summary key -> absolute reference of its value cell on Summary;
    overlays: Simulation column -> (t range, values range) of measured test data."""
    overlays = overlays or {}
    # cached values (LibreOffice shows them until something is recalculated)
    cache = _Cache(frame, summary)
    sheet = wb.add_worksheet(CHARTS_SHEET)
    data = wb.add_worksheet(CHART_DATA_SHEET)
    sheet.write(0, 0, "Charts: the paper's figure set (they follow the Simulation sheet when a parameter changes)",
                fmt["title"])
    data.write(0, 0, "Event markers: vertical lines from each chart's lowest to highest value", fmt["section"])
    data.write_row(1, 0, ["chart", "event", "t (s)", "y"], fmt["header"])
    specs = chart_specs(model)
    row = 2
    for i, (title, y_title, series) in enumerate(specs):
        chart = wb.add_chart({"type": "scatter", "subtype": "straight"})
        for column, name in series:
            chart.add_series({"name": name, "categories": _range(lay, column="t"), "values": _range(lay, column),
                              "line": {"width": 1.25}})
            if column in overlays:
                t_ref, y_ref = overlays[column]
                chart.add_series({"name": f"{name} (test)", "categories": t_ref, "values": y_ref,
                                  "line": {"width": 1.25, "dash_type": "round_dot"}})
        ranges = ",".join(lay.sim_range(c) for c, _ in series)
        for key, label, colour in (("ramp_exit_time_s", "ramp exit", "#7F7F7F"),
                                   ("ground_contact_time_s", "ground contact", "#C00000")):
            cell = summary_cells[key]
            for k, agg in enumerate(("MIN", "MAX")):
                data.write_string(row + k, 0, title)
                data.write_string(row + k, 1, label)
                # NA() draws no point where the event did not happen within t_end
                data.write_formula(row + k, 2, f'=IF({cell}="",NA(),{cell})', None, cache.event(key))
                data.write_formula(row + k, 3, f"={agg}({ranges})", None, cache.bound(agg, [c for c, _ in series]))
            chart.add_series({
                "name": label,
                "categories": f"={CHART_DATA_SHEET}!$C${row + 1}:$C${row + 2}",
                "values": f"={CHART_DATA_SHEET}!$D${row + 1}:$D${row + 2}",
                "line": {"color": colour, "dash_type": "dash", "width": 1},
            })
            row += 2
        chart.set_title({"name": title, "name_font": {"size": 11}})
        chart.set_x_axis({"name": "Time (s)", "min": 0, "major_gridlines": {"visible": True}})
        chart.set_y_axis({"name": y_title, "major_gridlines": {"visible": True}})
        chart.set_legend({"position": "bottom"})
        chart.set_size({"width": 620, "height": 330})
        sheet.insert_chart(f"{'BL'[i % 2]}{3 + 17 * (i // 2)}", chart)
    frames_top = row + 1
    _filmstrip_data(data, model, lay, summary_cells, fmt, frames_top, cache)
    cross = wb.add_chart({"type": "scatter", "subtype": "straight_with_markers"})
    n_points = rear_point_count(model)
    for f in range(FRAMES):
        r0 = frames_top + 2 + f * (n_points + 2)
        cross.add_series({
            "name": f"={CHART_DATA_SHEET}!$A${r0 + 1}",
            "categories": f"={CHART_DATA_SHEET}!$C${r0 + 1}:$C${r0 + n_points + 1}",
            "values": f"={CHART_DATA_SHEET}!$D${r0 + 1}:$D${r0 + n_points + 1}",
            "marker": {"type": "circle", "size": 3},
        })
    cross.set_title({"name": "Rear cross-section up to first ground contact (seen from behind)",
                     "name_font": {"size": 11}})
    cross.set_x_axis({"name": "Lateral position Y, + left (m)", "reverse": True, "major_gridlines": {"visible": True}})
    cross.set_y_axis({"name": "Height (m)", "major_gridlines": {"visible": True}})
    cross.set_legend({"position": "right"})
    cross.set_size({"width": 1260, "height": 420})
    sheet.insert_chart(f"B{3 + 17 * ((len(specs) + 1) // 2)}", cross)
    sheet.activate()
    sheet.set_landscape()
    sheet.fit_to_pages(1, 0)
    data.print_area(0, 0, 40, 5)


def _filmstrip_data(data, model, lay, summary_cells, fmt, top, cache):
    """FRAMES snapshots of the rear points, evenly spaced from t = 0 to first ground contact
    (to the end of the run if there is none); each frame closes its outline."""
    n = rear_point_count(model)
    data.write(top, 0, "Rear cross-section frames (lateral Y, height Z of each rear point). Choose the "
                       "instants in the yellow cells: fractions of the time to first ground contact.", fmt["section"])
    data.write_row(top + 1, 0, ["frame", "row", "Y (m)", "Z (m)", "t (s)", "fraction"], fmt["header"])
    t_range = _range(lay, "t").lstrip("=")
    contact = summary_cells["ground_contact_time_s"]
    t_last = f"INDEX({t_range},ROWS({t_range}))"
    end = f'IF({contact}="",{t_last},{contact})'
    for f in range(FRAMES):
        r0 = top + 2 + f * (n + 2)
        t_cell = xl_rowcol_to_cell(r0, 4, True, True)
        row_cell = xl_rowcol_to_cell(r0, 1, True, True)
        fraction = xl_rowcol_to_cell(r0, 5, True, True)
        data.write_number(r0, 5, f / (FRAMES - 1), fmt["input"])
        t_f, row_f = cache.frame_time(f / (FRAMES - 1))
        data.write_formula(r0, 4, f"={end}*{fraction}", None, t_f)
        data.write_formula(r0, 1, f"=MATCH({t_cell},{t_range},1)", None, row_f)
        data.write_formula(r0, 0, f'="t = "&TEXT({t_cell},"0.000")&" s"', None, cache.label(t_f))
        for k in range(n + 1):
            point = k % n + 1                    # back to the first point: a closed outline
            y_range = _range(lay, f"rear_y_{point}").lstrip("=")
            z_range = _range(lay, f"rear_z_{point}").lstrip("=")
            data.write_formula(r0 + k, 2, f"=INDEX({y_range},{row_cell})", None, cache.at(f"rear_y_{point}", row_f))
            data.write_formula(r0 + k, 3, f"=INDEX({z_range},{row_cell})", None, cache.at(f"rear_z_{point}", row_f))


def _range(lay, column: str) -> str:
    return "=" + lay.sim_range(column)


class _Cache:
    """The chart helper cells' values as the workbook computes them, for cached values."""

    def __init__(self, frame, summary):
        self.frame, self.summary = frame, summary or {}

    def event(self, key):
        v = self.summary.get(key)
        return "" if v is None else v

    def bound(self, agg, columns):
        if self.frame is None:
            return 0
        values = self.frame[columns].to_numpy()
        return float(values.min() if agg == "MIN" else values.max())

    def frame_time(self, fraction):
        if self.frame is None:
            return 0, 1
        import numpy as np

        t = self.frame["t"].to_numpy()
        contact = self.summary.get("ground_contact_time_s")
        t_f = (t[-1] if contact is None else contact) * fraction
        return t_f, float(np.searchsorted(t, t_f, side="right"))   # MATCH(t_f, t, 1)

    def label(self, t_f):
        return f"t = {t_f:.3f} s"

    def at(self, column, row):
        return 0 if self.frame is None else float(self.frame[column].iloc[int(row) - 1])
