"""The workbook as LibreOffice prints it (issue 33 item 5): ``soffice --convert-to pdf`` of a
generated workbook, measured with ``pdftotext -bbox`` (scripts/install-poppler.sh): no text
below 8 pt on any page, every chart whole on one page, the Simulation excerpt labelled, and
ChartData saying what it leaves out of print."""
from __future__ import annotations

import html
import re
import subprocess

import pytest

from sheetsim.cli import main

MIN_PT = 8.0
_WORD = re.compile(r'<word xMin="([\d.]+)" yMin="([\d.]+)" xMax="([\d.]+)" yMax="([\d.]+)">([^<]*)</word>')


@pytest.fixture(scope="module")
def pages(tmp_path_factory):
    """[(sheet name, page text, [(word, height in pt)])] of the PDF LibreOffice prints (the
    sheet's name is the footer's left word: the lowest on the page, then the leftmost)."""
    d = tmp_path_factory.mktemp("pdf")
    book = d / "book.xlsx"
    assert main(["workbook", "-o", str(book), "--set", "t_end=0.3"]) == 0
    profile = f"-env:UserInstallation=file://{d / 'profile'}"
    subprocess.run(["soffice", profile, "--headless", "--convert-to", "pdf", "--outdir", str(d), str(book)],
                   check=True, capture_output=True, timeout=600)
    bbox = subprocess.run(["pdftotext", "-bbox", str(d / "book.pdf"), "-"], check=True, capture_output=True,
                          text=True).stdout
    out = []
    for page in bbox.split("<page ")[1:]:
        found = [(html.unescape(w), float(x0), float(y0), float(y1)) for x0, y0, _, y1, w in _WORD.findall(page)]
        name = min(found, key=lambda f: (-round(f[2]), f[1]))[0] if found else ""
        out.append((name, " ".join(f[0] for f in found), [(f[0], f[3] - f[2]) for f in found]))
    return out


def _sheet(pages, name):
    """(text, words) of each page of one sheet."""
    return [(text, words) for sheet, text, words in pages if sheet == name]


def test_no_text_below_8_pt(pages):
    small = [(i, w, round(h, 1)) for i, (_, _, words) in enumerate(pages, 1) for w, h in words if h < MIN_PT]
    assert not small, small[:10]


def test_each_chart_is_whole_on_one_page(pages):
    titles = ["Roll and pitch angle", "Roll and pitch rate", "Suspension displacement", "c.g. velocity",
              "c.g. displacement", "c.g. vertical acceleration", "Rear point heights", "Rear cross-section"]
    charts = _sheet(pages, "Charts")
    for title in titles:
        on = [text for text, _ in charts if title in text]
        assert len(on) == 1, title
    # a chart cut across two pages leaves part of it (an axis title) on a page without its title
    for text, _ in charts:
        assert text.count("Time (s)") == sum(t in text for t in titles[:-1]), text[:200]


def test_the_simulation_excerpt_says_what_it_is(pages):
    sim = _sheet(pages, "Simulation")
    assert sim
    for text, _ in sim:
        assert "Simulation, an excerpt for print: timesteps 0-60 (t = 0 to 0.060 s, rows 3-63) of 301" in text
        assert "columns A-P (16 of" in text


def test_chart_data_says_what_it_leaves_out(pages):
    data = _sheet(pages, "ChartData")
    assert data and all("the charted values (from row" in text and "are left out" in text for text, _ in data)
