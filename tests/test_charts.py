"""Native charts: their XML reads the intended Simulation ranges, and after a LibreOffice
recalculation with a changed parameter the cells they chart hold the new values."""
from __future__ import annotations

import re
import zipfile

import numpy as np
import pandas as pd
import pytest
from openpyxl import load_workbook
from xlsxwriter.utility import xl_col_to_name

import sheetsim
from sheetsim.recalc import recalculate
from sheetsim.workbook import layout as L
from sheetsim.workbook import write_workbook
from sheetsim.workbook.charts import FRAMES, chart_specs, valid_columns, valid_range


@pytest.fixture(scope="module")
def book(tmp_path_factory, convertible):
    frame = sheetsim.simulate(convertible)
    test = pd.DataFrame({"t": frame.t.to_numpy()[::10], "roll_rate_deg": frame.roll_rate_deg.to_numpy()[::10]})
    path = write_workbook(convertible, tmp_path_factory.mktemp("charts") / "charts.xlsx", test_data=test)
    return path, frame


def chart_refs(path):
    with zipfile.ZipFile(path) as z:
        charts = sorted(n for n in z.namelist() if n.startswith("xl/charts/chart"))
        return [(re.search(r"<a:t>([^<]*)</a:t>", z.read(n).decode()).group(1),
                 re.findall(r"<c:f>([^<]*)</c:f>", z.read(n).decode())) for n in charts]


def charted(path):
    """ChartData's charted-values block: header -> (first formula, formulas, cached values)."""
    wb_f = load_workbook(path, read_only=True)["ChartData"]
    wb_v = load_workbook(path, read_only=True, data_only=True)["ChartData"]
    formulas, values = list(wb_f.iter_rows(values_only=True)), list(wb_v.iter_rows(values_only=True))
    top = next(i for i, r in enumerate(formulas) if r[0] == "t" and r[1] == "roll_deg")   # the header row
    return top, formulas, values


def test_every_time_chart_reads_its_simulation_columns(book, convertible):
    """Each line reads its column's helper range on ChartData, which is the Simulation column
    while model_valid = 1 and NA() after; against Simulation's t."""
    path, frame = book
    refs = dict(chart_refs(path))
    model = frame.attrs["model"]
    letters = {n: xl_col_to_name(i) for i, n in enumerate(model.column_names())}
    lay = L.Layout.plan(model, convertible, len(frame))
    top, formulas, _ = charted(path)
    header = formulas[top]
    for title, _, series in chart_specs(model):
        got = refs[title]
        for column, _ in series:
            helper = valid_range(lay, column)
            assert helper in got, (title, column)
            k = header.index(column)
            assert helper.startswith(f"ChartData!${xl_col_to_name(k)}${top + 2}:")       # the block's first row is t = 0
            assert formulas[top + 1][k] == (f"=IF(Simulation!${letters['model_valid']}3=1,"
                                            f"Simulation!${letters[column]}3,NA())")
            assert formulas[top + 1 + len(frame) - 1][k].endswith(f"{letters[column]}1503,NA())")
        assert "Simulation!$A$3:$A$1503" in got                    # against time
        markers = [r for r in got if re.fullmatch(r"ChartData!\$C\$(\d+):\$C\$(\d+)", r)
                   and int(r.split("$")[-1]) - int(r.split("$")[2][:-1]) == 1]
        assert len(markers) == 2                                   # the two event markers
    assert "TestData!$B$4:$B$154" in refs["Roll and pitch rate"]    # the measured overlay
    cross = refs["Rear cross-section up to first ground contact (seen from behind)"]
    assert len([r for r in cross if r.startswith("ChartData!$C$")]) == FRAMES


def test_charted_cells_follow_a_changed_parameter(book, convertible):
    path, frame = book
    before = sheetsim.summarize(frame)
    after_ps = convertible.with_values(speed_kmh=70.0)
    after = sheetsim.summarize(sheetsim.simulate(after_ps))
    assert after["ground_contact_time_s"] != before["ground_contact_time_s"]
    data = recalculate(path, overrides={"speed_kmh": 70.0}, sheets=("ChartData",))["ChartData"]
    markers = {(r[0], r[1]): r[2] for r in data[2:] if r and r[1] in ("ramp exit", "ground contact")}
    assert markers[("Roll and pitch angle", "ground contact")] == after["ground_contact_time_s"]
    assert markers[("Roll and pitch rate", "ramp exit")] == after["ramp_exit_time_s"]
    frame_rows = [r for r in data if r and isinstance(r[0], str) and r[0].startswith("t = ")]
    assert len(frame_rows) == FRAMES
    assert frame_rows[-1][4] == pytest.approx(after["ground_contact_time_s"])   # the last frame is at contact
    new = sheetsim.simulate(after_ps)
    row = int(frame_rows[-1][1]) - 1
    assert frame_rows[-1][2] == pytest.approx(new["rear_y_1"].iloc[row], rel=1e-12)
    # the charted values follow too: the lines now stop at the new contact row
    top = next(i for i, r in enumerate(data) if r and r[0] == "t" and r[1] == "roll_deg")
    block = data[top + 1:top + 1 + len(new)]
    contact = _contact_row(new)
    assert contact != _contact_row(frame)
    for k, column in enumerate(valid_columns(new.attrs["model"]), 1):
        got = [r[k] for r in block]
        assert np.allclose(got[:contact + 1], new[column].iloc[:contact + 1], rtol=1e-9, atol=1e-12), column
        assert set(got[contact + 1:]) == {"#ERR:32767"}, column                   # #N/A
    markers = [r for r in data[2:] if r and r[0] == "c.g. displacement" and r[1] == "ramp exit"]
    xyz = new[["x", "y", "z"]].to_numpy()[:contact + 1]
    assert markers[0][3] == pytest.approx(xyz.min(), rel=1e-12) and markers[1][3] == pytest.approx(xyz.max(), rel=1e-12)


def _contact_row(frame):
    return int(np.flatnonzero(frame.ground_contact.to_numpy() == 1)[0])


def test_charted_values_stop_after_first_ground_contact(book):
    """The cached helper cells: the column's value up to and including the contact row,
    #N/A on every row after it (the lines stop where the paper's model does)."""
    path, frame = book
    top, _, values = charted(path)
    contact = _contact_row(frame)
    block = values[top + 1:top + 1 + len(frame)]
    assert [r[0] for r in block] == frame.t.tolist()
    for k, column in enumerate(valid_columns(frame.attrs["model"]), 1):
        got = [r[k] for r in block]
        assert got[:contact + 1] == frame[column].iloc[:contact + 1].tolist(), column
        assert set(got[contact + 1:]) == {"#N/A"}, column
    # the event markers span the charted (valid) values only, not the body in the floor
    markers = [r for r in values[2:] if r[0] == "Rear point heights" and r[1] == "ground contact"]
    heights = frame[[f"rear_z_{k}" for k in range(1, 7)]].to_numpy()
    assert markers[0][3] == heights[:contact + 1].min() > heights.min() + 0.5
    assert markers[1][3] == heights[:contact + 1].max()
    note = load_workbook(path, read_only=True, data_only=True)["Charts"]["A2"].value
    assert note.startswith(f"The lines stop at first ground contact, t = {frame.t.iloc[contact]:.3f} s: "
                           "beyond the paper's model: no ground contact forces (slide_on = 0)")


def test_charted_values_run_to_t_end_with_the_sliding_phase_on(tmp_path, convertible):
    ps = convertible.with_values(slide_on=1.0)
    path = write_workbook(ps, tmp_path / "slide.xlsx")
    frame = sheetsim.simulate(ps)
    top, _, values = charted(path)
    block = values[top + 1:top + 1 + len(frame)]
    k = 1 + valid_columns(frame.attrs["model"]).index("z")
    assert [r[k] for r in block] == frame.z.tolist()
    assert load_workbook(path, read_only=True, data_only=True)["Charts"]["A2"].value.startswith(
        "The paper's model applies over the whole run")


# -- matplotlib figures: the region beyond the paper's model --------------------------------

def _spans(ax):
    return [p for p in ax.patches if p.get_label().startswith("beyond the paper's model")]


def test_figure_lines_stop_at_first_contact_and_the_rest_is_shaded(book):
    import matplotlib.pyplot as plt

    from sheetsim.report.plots import plot_run, series_label

    _, frame = book
    contact = sheetsim.summarize(frame)["ground_contact_time_s"]
    fig = plot_run(frame)
    try:
        specs = chart_specs(frame.attrs["model"])
        for ax, (title, _, series) in zip(fig.axes, specs):
            names = {series_label(column, name, frame) for column, name in series}       # in words
            lines = [ln for ln in ax.get_lines() if ln.get_label() in names]
            assert len(lines) == len(series), title
            assert all(ln.get_xdata()[-1] == contact for ln in lines), title
            (span,) = _spans(ax)
            box = span.get_bbox()
            assert (box.x0, box.x1) == (contact, frame.t.iloc[-1]), title
        assert "no ground contact forces (slide_on = 0)" in fig._supxlabel.get_text()
    finally:
        plt.close(fig)


def test_figure_with_the_sliding_phase_on_is_not_shaded(convertible):
    import matplotlib.pyplot as plt

    from sheetsim.report.plots import plot_fit, plot_run

    frame = sheetsim.simulate(convertible.with_values(slide_on=1.0))
    for fig in (plot_run(frame), plot_fit(frame, frame[["t", "roll_deg"]])):
        try:
            ax = fig.axes[0]
            assert not _spans(ax)
            assert max(ln.get_xdata()[-1] for ln in ax.get_lines()) == frame.t.iloc[-1]
        finally:
            plt.close(fig)


def test_fit_and_corridor_figures_mark_the_region_beyond_the_model(book, convertible):
    import matplotlib.pyplot as plt

    from sheetsim.report.plots import plot_corridor, plot_fit
    from sheetsim.studies import corridor, parse_vary

    _, frame = book
    contact = sheetsim.summarize(frame)["ground_contact_time_s"]
    fig = plot_fit(frame, frame[["t", "roll_deg"]])
    try:
        ax = fig.axes[0]
        model_line = next(ln for ln in ax.get_lines() if ln.get_label() == "model (tuned)")
        assert model_line.get_xdata()[-1] == contact and _spans(ax)
    finally:
        plt.close(fig)
    env, _ = corridor(convertible, [parse_vary("I_pitch=-15%,+15%")], samples=2)
    runs = [frame] + [sheetsim.simulate(convertible.with_values(I_pitch=convertible["I_pitch"] * f)) for f in (0.85, 1.15)]
    first = min(sheetsim.summarize(r)["ground_contact_time_s"] for r in runs)
    assert env.t[env.model_valid == 1].iloc[-1] == first          # 1 while every run is within the model
    fig = plot_corridor(env)
    try:
        (span,) = _spans(fig.axes[0])
        assert span.get_bbox().x0 == first
    finally:
        plt.close(fig)
