"""Native charts over the Simulation columns: the paper's figure set against time, and the
rear cross-section as a filmstrip up to first ground contact.

Every chart reads worksheet ranges, so it follows the recalculated cells when a parameter
changes.  The event markers (ramp exit, ground contact) and the filmstrip frames are
formulas on the ChartData sheet.  So are the charted values: each time series reads a
helper column on ChartData that is the Simulation column while the paper's model applies
(``model_valid`` = 1) and ``#N/A`` after it, so with the sliding phase off the lines stop at
first ground contact instead of showing the car falling through the floor.
"""
from __future__ import annotations

from xlsxwriter.utility import xl_col_to_name, xl_rowcol_to_cell

from . import layout as L
from . import sheetdata
from .printing import fit_row, page_setup

CHART_DATA_SHEET = "ChartData"
# the time axis of every time chart: its tick labels below the plot area ("low"), not beside
# the axis line where it crosses y = 0, through the lines and beside the y tick labels
TIME_AXIS = {"name": "Time (s)", "min": 0, "label_position": "low", "major_gridlines": {"visible": True}}
# rear points charted one by one at most: a chart's event markers are the MIN and MAX of its
# series' ranges, about 100 characters of formula a series (Excel allows 8192, and 255 series)
POINT_SERIES = 50
CHARTS_SHEET = "Charts"
FRAMES = 8
NO_MARKER = "not reached: no line"
BEYOND = "beyond the paper's model: no ground contact forces (slide_on = 0)"

# (title, y-axis title, [(column, legend name)])
TIME_CHARTS = [
    ("Roll and pitch angle", "Angle (deg)", [("roll_deg", "roll"), ("pitch_deg", "pitch")]),
    ("Roll and pitch rate", "Rate (deg/s)", [("roll_rate_deg", "roll rate"), ("pitch_rate_deg", "pitch rate")]),
    ("Suspension displacement", "Travel, bump positive (m)",
     [("s_fl", "front left"), ("s_fr", "front right"), ("s_rl", "rear left"), ("s_rr", "rear right")]),
    ("c.g. velocity", "Velocity (m/s)", [("vx", "vx"), ("vy", "vy"), ("vz", "vz")]),
    ("c.g. displacement", "Position (m)", [("x", "x"), ("y", "y"), ("z", "z")]),
    ("c.g. vertical acceleration", "c.g. vertical acceleration (g)", [("az_g", "az")]),
]


# In print: a landscape A4 page at 100 % holds a 2 x 2 grid of time charts (each whole), the
# cross-section a page of its own.  Rows are 15 pt; the columns are narrow (5.5 characters:
# 43 px in Excel, 58 px in LibreOffice, whose columns come out a third wider), so that 16 of
# them, two charts across, stay inside the page's 770 pt in either.
COL_WIDTH = 5.5
CHART_W, CHART_H = 330, 290          # px as xlsxwriter places them (8 columns of 43 px, 15 rows of 20)
CROSS_W, CROSS_H = 640, 440
CHART_ROWS, CHART_COLS = 15, 8       # the cells each chart's slot spans
PER_PAGE = 4
TOP_ROWS = 2                          # the title and the note above the first page's charts


def _page_top(page: int) -> int:
    """0-based first row of a page of charts (the first page below the title rows)."""
    return TOP_ROWS + 2 * CHART_ROWS * page


def chart_cell(i: int) -> tuple[int, int]:
    """(row, column) of the i-th time chart: row by row, two across, four to a page."""
    page, k = divmod(i, PER_PAGE)
    return _page_top(page) + CHART_ROWS * (k // 2), CHART_COLS * (k % 2)


def _print_charts(sheet, n_charts: int, cross_row: int):
    pages = (n_charts + PER_PAGE - 1) // PER_PAGE
    sheet.set_column(0, 2 * CHART_COLS, COL_WIDTH)
    sheet.print_area(0, 0, cross_row + 31, 2 * CHART_COLS - 1)
    sheet.set_h_pagebreaks([_page_top(p) for p in range(1, pages + 1)])
    page_setup(sheet, landscape=True, wide=None, titles=None)


def study_grid(sheet, charts, first_col: int, title: str, what: str, fmt):
    """A study sheet's charts (Corridor, Bands) in print: the Charts sheet's grid, two across
    and four to a landscape page, each whole, in columns from ``first_col`` (to the right of
    the study's values, which are left out of print: ``what`` says what they are), under
    ``title``; the cell holding it stops the sheet's own title, in A1, running into the print."""
    sheet.set_default_row(15)
    last_col = first_col + 2 * CHART_COLS - 1
    sheet.set_column(first_col, last_col, COL_WIDTH)
    words = f"the charts; {what} are left out of print"
    sheet.write_string(0, first_col, title, fmt["title"])
    sheet.write_string(1, first_col, "In print: " + words, fmt["section"])
    for i, chart in enumerate(charts):
        chart.set_size({"width": CHART_W, "height": CHART_H})
        row, col = chart_cell(i)
        sheet.insert_chart(row, first_col + col, chart, {"x_offset": 4, "y_offset": 4})
    pages = (len(charts) + PER_PAGE - 1) // PER_PAGE
    sheet.print_area(0, first_col, _page_top(pages) - 1, last_col)
    sheet.set_h_pagebreaks([_page_top(p) for p in range(1, pages)])
    page_setup(sheet, landscape=True, wide=None, titles=None, header=f"{sheet.name} in print: {words}")


def _print_chart_data(data, model, fmt):
    """ChartData prints its event markers and filmstrip frames; the charted values below them
    (one row per timestep) are left out of print, and the sheet says so."""
    end = _valid_top(model) - 1
    data.set_column(0, 0, 24)
    data.set_column(1, 1, 15)
    data.set_column(2, 5, 11)
    data.set_column(7, 7, 60)
    words = (f"In print: rows 1-{end} (the event markers and the filmstrip frames); the charted values "
             f"from row {end + 2} (one row per timestep) are left out of print")
    data.write_string(0, 7, words, fmt["para"])
    data.print_area(0, 0, end - 1, 5)
    page_setup(data, landscape=True, wide=None, titles=None,
               header=f"ChartData in print: the event markers and filmstrip frames; the charted values (from row "
                      f"{end + 2}) are left out")


def rear_point_count(model) -> int:
    return sum(1 for n in model.column_names() if n.startswith("rear_z_"))


def chart_specs(model):
    """The time charts, with the rear point heights appended (their number is structural):
    each point's, or with more than POINT_SERIES points the lowest's."""
    n = rear_point_count(model)
    if n > POINT_SERIES:
        return TIME_CHARTS + [("Lowest rear point height", "Height (m)", [("rear_min_z", "lowest rear point")])]
    return TIME_CHARTS + [("Rear point heights", "Height (m)", [(f"rear_z_{k}", f"point {k}") for k in range(1, n + 1)])]


def valid_columns(model) -> list[str]:
    """The Simulation columns the time charts plot, in the order of their helper columns."""
    return list(dict.fromkeys(c for _, _, series in chart_specs(model) for c, _ in series))


def _frames_top(model) -> int:
    """0-based ChartData row of the filmstrip block's title (below two marker rows per event)."""
    return 2 + 4 * len(chart_specs(model)) + 1


def _valid_top(model) -> int:
    """0-based ChartData row of the charted-values block's title (below the last frame)."""
    n = rear_point_count(model)
    return _frames_top(model) + 2 + (FRAMES - 1) * (n + 2) + n + 2


def valid_range(lay, column: str) -> str:
    """The ChartData helper range of ``column``: its values while model_valid = 1, #N/A after."""
    letter = xl_col_to_name(1 + valid_columns(lay.model).index(column))     # column A is t
    first = _valid_top(lay.model) + 3                                        # 1-based, below title and header
    return f"{CHART_DATA_SHEET}!${letter}${first}:${letter}${first + lay.n_rows - 1}"


def add_charts(wb, model, lay, summary_cells: dict[str, str], fmt, overlays=None, frame=None, summary=None):
    """summary_cells: summary key -> absolute reference of its value cell on Summary;
    overlays: Simulation column -> (t range, values range) of measured test data.
    Returns the ChartData rows to add after the workbook is closed: (sheet index, rows
    XML, columns, last row), for ``sheetdata.inject_sheets``."""
    overlays = overlays or {}
    # cached values (LibreOffice shows them until something is recalculated)
    cache = _Cache(frame, summary)
    sheet = wb.add_worksheet(CHARTS_SHEET)
    # charts are anchored to cells: rows of a stated height (LibreOffice's default is lower
    # than Excel's 15 pt) keep every chart its size, and the cross-section its aspect
    sheet.set_default_row(15)
    data = wb.add_worksheet(CHART_DATA_SHEET)
    sheet.write(0, 0, "Charts: the paper's figure set (they follow the Simulation sheet when a parameter changes)",
                fmt["title"])
    valid = _range(lay, "model_valid").lstrip("=")
    until = summary_cells["model_valid_until_s"]
    sheet.write_formula(1, 0, f'=IF(COUNTIF({valid},0)>0,"The lines stop at first ground contact, t = "'
                              f'&TEXT({until},"0.000")&" s: {BEYOND}; model_valid = 0 on the Simulation sheet",'
                              f'"The paper\'s model applies over the whole run (model_valid = 1 in every row)")',
                        fmt["section"], cache.note(BEYOND))
    charted_rows = _valid_data(wb, data, model, lay, fmt, cache)
    _section(data, 0, "Event markers: vertical lines from each chart's lowest to highest value while the "
                      "paper's model applies", fmt)
    data.write_row(1, 0, ["chart", "event", "t (s)", "y", "note"], fmt["header"])
    # the rows where model_valid = 1: the first n rows (it only ever falls from 1 to 0)
    n_valid = f"COUNTIF({valid},1)"
    specs = chart_specs(model)
    row = 2
    for i, (title, y_title, series) in enumerate(specs):
        chart = wb.add_chart({"type": "scatter", "subtype": "straight"})
        for column, name in series:
            chart.add_series({"name": name, "categories": _range(lay, column="t"), "values": "=" + valid_range(lay, column),
                              "line": {"width": 1.25}})
            if column in overlays:
                t_ref, y_ref = overlays[column]
                chart.add_series({"name": f"{name} (test)", "categories": t_ref, "values": y_ref,
                                  "line": {"width": 1.25, "dash_type": "round_dot"}})
        # Simulation!$X$3:INDEX(Simulation!$X$3:$X$last, n): the column's rows while the model applies
        ranges = ",".join(f"{lay.sim_range(c).split(':')[0]}:INDEX({lay.sim_range(c)},{n_valid})" for c, _ in series)
        for key, label, colour in (("ramp_exit_time_s", "ramp exit", "#7F7F7F"),
                                   ("ground_contact_time_s", "ground contact", "#C00000")):
            cell = summary_cells[key]
            for k, agg in enumerate(("MIN", "MAX")):
                data.write_string(row + k, 0, title)
                data.write_string(row + k, 1, label)
                # an event that did not happen within t_end: NA() in y draws no line; x is 0, not
                # NA(), since LibreOffice draws a series whose x are all #N/A at x = 1, 2 (and
                # stretches the time axis to 2.5 s)
                reached = cache.event(key) != "#N/A"
                data.write_formula(row + k, 2, f'=IF(ISNUMBER({cell}),{cell},0)', None, cache.event(key) if reached else 0)
                data.write_formula(row + k, 3, f"=IF(ISNUMBER({cell}),{agg}({ranges}),NA())", None,
                                   cache.bound(agg, [c for c, _ in series]) if reached else "#N/A")
                data.write_formula(row + k, 4, f'=IF(ISNUMBER({cell}),"","{NO_MARKER}")', None,
                                   "" if reached else NO_MARKER)
            chart.add_series({
                "name": label,
                "categories": f"={CHART_DATA_SHEET}!$C${row + 1}:$C${row + 2}",
                "values": f"={CHART_DATA_SHEET}!$D${row + 1}:$D${row + 2}",
                "line": {"color": colour, "dash_type": "dash", "width": 1},
            })
            row += 2
        chart.set_title({"name": title, "name_font": {"size": 11}})
        chart.set_x_axis(TIME_AXIS)
        chart.set_y_axis({"name": y_title, "major_gridlines": {"visible": True}})
        chart.set_legend({"position": "bottom"})
        chart.set_size({"width": CHART_W, "height": CHART_H})
        sheet.insert_chart(*chart_cell(i), chart, {"x_offset": 4, "y_offset": 4})
    frames_top = row + 1
    assert frames_top == _frames_top(model)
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
    # equal aspect: a metre across is a metre up, so the section is not squashed.  The inner
    # plot area is placed by hand and the axis bounds (from the cached run, a margin added)
    # are widened to its pixel ratio
    width, height, box = CROSS_W, CROSS_H, {"x": 0.08, "y": 0.1, "width": 0.74, "height": 0.76}
    (y0, y1), (z0, z1) = cache.equal_bounds(n_points, box["width"] * width / (box["height"] * height))
    cross.set_x_axis({"name": "Lateral position Y, + left (m)", "reverse": True, "min": y0, "max": y1,
                      "major_unit": 0.5, "crossing": "max", "major_gridlines": {"visible": True}})
    cross.set_y_axis({"name": "Height (m)", "min": z0, "max": z1, "major_unit": 0.5, "crossing": "min",
                      "major_gridlines": {"visible": True}})
    cross.set_plotarea({"layout": box})
    cross.set_legend({"position": "right"})
    cross.set_size({"width": width, "height": height})
    cross_row = _page_top((len(specs) + PER_PAGE - 1) // PER_PAGE)
    sheet.insert_chart(cross_row, 0, cross, {"x_offset": 4, "y_offset": 4})
    sheet.activate()
    _print_charts(sheet, len(specs), cross_row)
    _print_chart_data(data, model, fmt)
    return charted_rows


def _valid_data(wb, data, model, lay, fmt, cache):
    """The charted values, one helper column per charted Simulation column after a t column,
    one row per timestep: the value while model_valid = 1, NA() after it (a chart draws no
    point for #N/A, so the line stops).  xlsxwriter writes the title and header; the rows,
    as shared formulas like the Simulation sheet's, are added to the closed file: this
    returns (sheet index, rows, columns, last row) for ``sheetdata.inject_sheets``."""
    columns = valid_columns(model)
    top = _valid_top(model)
    data.write(top, 0, "Charted values: each Simulation column while the paper's model applies "
                       "(model_valid = 1), #N/A after it, so the chart lines stop there", fmt["section"])
    data.write_row(top + 1, 0, ["t"] + columns, fmt["header"])
    mv = lay.col_letter("model_valid")
    sim = L.SIM_SHEET
    templates = [f"={sim}!${lay.col_letter('t')}{{r}}"]
    templates += [f"=IF({sim}!${mv}{{r}}=1,{sim}!${lay.col_letter(c)}{{r}},NA())" for c in columns]
    values = cache.valid_values(["t"] + columns, lay.n_rows)
    first_row = top + 3                                  # 1-based row of t = 0
    rows = sheetdata.rows_xml(templates, templates, values, first_row, row_shift=L.SIM_FIRST_ROW + 1 - first_row)
    return wb.worksheets().index(data) + 1, rows, len(templates), first_row + lay.n_rows - 1


def _filmstrip_data(data, model, lay, summary_cells, fmt, top, cache):
    """FRAMES snapshots of the rear points, evenly spaced from t = 0 to first ground contact
    (to the end of the run if there is none); each frame closes its outline."""
    n = rear_point_count(model)
    _section(data, top, "Rear cross-section frames (lateral Y, height Z of each rear point). Choose the "
                        "instants in the yellow cells: fractions of the time to first ground contact.", fmt)
    data.write_row(top + 1, 0, ["frame", "row", "Y (m)", "Z (m)", "t (s)", "fraction"], fmt["header"])
    t_range = _range(lay, "t").lstrip("=")
    contact = summary_cells["ground_contact_time_s"]
    t_last = f"INDEX({t_range},ROWS({t_range}))"
    end = f'IF(ISNUMBER({contact}),{contact},{t_last})'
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


def _section(data, row, text, fmt):
    """A section title of ChartData's printed part: merged over A-F and wrapped, so it
    prints whole inside the print area."""
    data.merge_range(row, 0, row, 5, text, fmt["section_wrap"])
    fit_row(data, row, [(text, (24 + 15 + 4 * 11) / 1.1)])          # bold: a tenth wider


def _range(lay, column: str) -> str:
    return "=" + lay.sim_range(column)


class _Cache:
    """The chart helper cells' values as the workbook computes them, for cached values."""

    def __init__(self, frame, summary):
        self.frame, self.summary = frame, summary or {}

    def event(self, key):
        v = self.summary.get(key)
        return "#N/A" if v is None else v

    def _valid(self):
        return self.frame["model_valid"].to_numpy() == 1

    def bound(self, agg, columns):
        if self.frame is None:
            return 0
        values = self.frame[columns].to_numpy()[self._valid()]
        return float(values.min() if agg == "MIN" else values.max())

    def valid_values(self, columns, n_rows):
        """t, then each column where model_valid = 1 and NaN (cached as #N/A) after."""
        import numpy as np

        if self.frame is None:
            return np.zeros((n_rows, len(columns)))
        values = self.frame[columns].to_numpy().copy()
        values[~self._valid(), 1:] = np.nan
        return values

    def note(self, beyond):
        if self.frame is None or self._valid().all():
            return "The paper's model applies over the whole run (model_valid = 1 in every row)"
        until = self.summary.get("model_valid_until_s")
        return (f"The lines stop at first ground contact, t = {until:.3f} s: {beyond}; "
                "model_valid = 0 on the Simulation sheet")

    def frame_time(self, fraction):
        if self.frame is None:
            return 0, 1
        import numpy as np

        t = self.frame["t"].to_numpy()
        contact = self.summary.get("ground_contact_time_s")
        t_f = (t[-1] if contact is None else contact) * fraction
        return t_f, float(np.searchsorted(t, t_f, side="right"))   # MATCH(t_f, t, 1)

    def equal_bounds(self, n_points, ratio):
        """Axis bounds (Y, Z) holding every filmstrip frame's rear points, the Y span
        ``ratio`` times the Z span (so a metre across draws as long as a metre up); Z on
        whole 0.5 m steps from at most the ground."""
        import math

        import numpy as np

        if self.frame is None:
            ys, zs = np.array([-2.0, 2.0]), np.array([0.0, 2.0])
        else:
            rows = [max(int(self.frame_time(f / (FRAMES - 1))[1]) - 1, 0) for f in range(FRAMES)]
            pick = self.frame.iloc[rows]
            ys = pick[[f"rear_y_{k}" for k in range(1, n_points + 1)]].to_numpy().ravel()
            zs = pick[[f"rear_z_{k}" for k in range(1, n_points + 1)]].to_numpy().ravel()
        ys, zs = ys[np.isfinite(ys)], zs[np.isfinite(zs)]
        z0 = math.floor(min(float(zs.min()) - 0.1, 0.0) / 0.5) * 0.5
        z1 = math.ceil((float(zs.max()) + 0.1) / 0.5) * 0.5
        lo, hi = float(ys.min()) - 0.1, float(ys.max()) + 0.1
        while True:                               # Y from a whole 0.5 m, holding every point
            dy = ratio * (z1 - z0)
            y0 = math.floor(((lo + hi) - dy) / 2 / 0.5) * 0.5
            if y0 <= lo and y0 + dy >= hi:
                return (y0, y0 + dy), (z0, z1)
            z1 += 0.5

    def label(self, t_f):
        return f"t = {t_f:.3f} s"

    def at(self, column, row):
        return 0 if self.frame is None else float(self.frame[column].iloc[int(row) - 1])
