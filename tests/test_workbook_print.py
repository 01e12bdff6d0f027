"""The workbook in print: every sheet has a page setup, Parameters and Summary fit one page
wide, Simulation repeats its header rows, every numeric Summary value has a number format,
an event that did not happen reads "not reached", and the cross-section chart is drawn at an
equal aspect ratio."""
from __future__ import annotations

import re
import zipfile

import pytest
from openpyxl import load_workbook

from sheetsim.params import load_params
from sheetsim.workbook.charts import CROSS_H, CROSS_W
from sheetsim.workbook.writer import write_workbook


def _sheet_xml(path) -> dict[str, str]:
    """Each sheet's XML by sheet name (xlsxwriter numbers the parts in sheet order)."""
    with zipfile.ZipFile(path) as z:
        names = re.findall(r'<sheet name="([^"]+)" sheetId="(\d+)"', z.read("xl/workbook.xml").decode())
        return {name: z.read(f"xl/worksheets/sheet{k}.xml").decode()[:20000] + z.read(f"xl/worksheets/sheet{k}.xml").decode()[-3000:]
                for name, k in names}


@pytest.fixture(scope="module")
def book(tmp_path_factory):
    # 50 ms: enough for every sheet and the Summary's formulas; most events not reached
    ps = load_params("convertible").with_values(t_end=0.05)
    path = write_workbook(ps, tmp_path_factory.mktemp("print") / "print.xlsx")
    return path, load_workbook(path, read_only=True)


def test_every_sheet_prints_at_a_readable_size(book):
    """Sheets of descriptions fit one page across (wrapped, narrow enough to print near full
    size); the others print at 100 %, over more pages across if they must (tests/test_workbook_pdf.py
    measures the PDF)."""
    path, _ = book
    xml = _sheet_xml(path)
    assert len(xml) >= 6
    for name, text in xml.items():
        assert 'paperSize="9"' in text, name                              # A4
        fitted = '<pageSetUpPr fitToPage="1"/>' in text
        assert fitted == (name in ("Parameters", "Summary", "Columns")), name
    for name in ("Parameters", "Simulation", "Columns", "Summary", "Charts"):
        assert 'orientation="landscape"' in xml[name], name
    assert "an excerpt for print" in xml["Simulation"]
    with zipfile.ZipFile(path) as z:
        workbook = z.read("xl/workbook.xml").decode()
    titles = dict((v, k) for k, v in re.findall(r'<definedName name="_xlnm.Print_Titles" localSheetId="(\d+)">([^<]+)<', workbook))
    assert "Simulation!$A:$B,Simulation!$1:$2" in titles             # names and units, t and step, on every page
    assert "Summary!$3:$3" in titles and "Parameters!$3:$3" in titles


def test_summary_values_have_number_formats_and_missing_events_say_so(book):
    _, wb = book
    rows = [r for r in wb["Summary"].iter_rows(min_row=4) if r[0].value]
    formats = {r[0].value: (r[1].number_format, r[2].value) for r in rows}
    assert formats["ramp_exit_time_s"] == ("0.000", "s")
    assert formats["roll_at_contact_deg"] == ("0.0", "deg")
    assert formats["max_wheel_speed_m_s"] == ("0.00", "m/s")
    assert len(formats) > 20 and all(f != "General" for f, _ in formats.values())
    values = load_workbook(book[0], read_only=True, data_only=True)["Summary"]
    cached = {r[0]: r[1] for r in values.iter_rows(min_row=4, values_only=True) if r[0]}
    assert cached["rest_time_s"] == "not reached"                      # slide_on is off: never at rest
    assert cached["ground_contact_time_s"] == "not reached"            # not within 50 ms
    assert isinstance(cached["max_wheel_speed_m_s"], float)


def test_summary_formula_gives_not_reached_in_words(book):
    first = next(book[1]["Summary"].iter_rows(min_row=4, max_row=4, values_only=True))
    assert first[1].startswith("=IFERROR(INDEX(") and first[1].endswith(',"not reached")')


def test_parameter_values_show_their_digits(book):
    _, wb = book
    shown = {r[0].value: (r[1].value, r[1].number_format) for r in wb["Parameters"].iter_rows(min_row=4, max_row=40)
             if r[0].value}
    assert shown["dt"] == (0.001, "0.000") and shown["mass"][1] == "0"          # 0.001 s, 1412 kg, as given
    assert shown["k_t_f"] == (2e6, "0") and shown["I_roll"][1] == "0"

def test_cross_section_chart_has_equal_aspect(book):
    path, _ = book
    with zipfile.ZipFile(path) as z:
        charts = [z.read(n).decode() for n in z.namelist() if n.startswith("xl/charts/chart")]
    cross = [c for c in charts if "Rear cross-section" in c]
    assert len(cross) == 1
    xml = cross[0]
    (w, h), = [(float(a), float(b)) for a, b in re.findall(r'<c:w val="([\d.]+)"/><c:h val="([\d.]+)"/>', xml)][:1]
    mins = [float(v) for v in re.findall(r'<c:min val="([-\d.E]+)"/>', xml)]
    maxs = [float(v) for v in re.findall(r'<c:max val="([-\d.E]+)"/>', xml)]
    assert len(mins) == len(maxs) == 2
    y_span, z_span = maxs[0] - mins[0], maxs[1] - mins[1]
    # metres per pixel across and up are the same (the chart's size as placed)
    assert abs((y_span / (w * CROSS_W)) / (z_span / (h * CROSS_H)) - 1) < 1e-6
