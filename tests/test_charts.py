"""Native charts: their XML reads the intended Simulation ranges, and after a LibreOffice
recalculation with a changed parameter the cells they chart hold the new values."""
from __future__ import annotations

import re
import zipfile

import pandas as pd
import pytest

import sheetsim
from sheetsim.recalc import recalculate
from sheetsim.workbook import write_workbook
from sheetsim.workbook.charts import FRAMES, chart_specs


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


def test_every_time_chart_reads_its_simulation_columns(book, convertible):
    path, frame = book
    refs = dict(chart_refs(path))
    model = frame.attrs["model"]
    letters = {n: i for i, n in enumerate(model.column_names())}
    from xlsxwriter.utility import xl_col_to_name

    for title, _, series in chart_specs(model):
        got = refs[title]
        for column, _ in series:
            col = xl_col_to_name(letters[column])
            assert f"Simulation!${col}$3:${col}$1503" in got, (title, column)
        assert "Simulation!$A$3:$A$1503" in got                    # against time
        assert sum(r.startswith("ChartData!$C$") for r in got) == 2   # the two event markers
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
