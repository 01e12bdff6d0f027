"""The workbook as LibreOffice prints it (issue 33 item 5): ``soffice --convert-to pdf`` of a
generated workbook, measured in the PDF: no text below 8 pt on any page, no two words over
each other (a wrapped cell in a row too low for it prints over the next row; a chart's tick
labels over each other or over its lines), every chart whole on one page, and each sheet
that prints an excerpt (Simulation, TestData) or leaves part out (ChartData, Corridor, Bands)
saying so.  Three workbooks, one conversion each: a plain one; one with a Budget and a lab
test's TestData (the README's worked path); one with a Corridor and a Bands sheet.

Positions come from ``pdftotext -bbox`` (scripts/install-poppler.sh).  A word's box there is
its font's ascent-to-descent height, about 1.2 times the font size (DejaVu Sans), so the
sizes are read from the PDF's text operators with pypdf: the box let 7.5 pt text pass as 9."""
from __future__ import annotations

import html
import math
import re
import subprocess
from pathlib import Path

import numpy as np
import pypdf
import pytest

from sheetsim.cli import main

MIN_PT = 8.0
EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
_WORD = re.compile(r'<word xMin="([\d.]+)" yMin="([\d.]+)" xMax="([\d.]+)" yMax="([\d.]+)">([^<]*)</word>')
_NUMBER = re.compile(r"-?\d+(\.\d+)?")
TIME_CHARTS = ["Roll and pitch angle", "Roll and pitch rate", "Suspension displacement", "c.g. velocity",
               "c.g. displacement", "c.g. vertical acceleration", "Rear point heights"]


def _plain(d: Path) -> Path:
    book = d / "plain.xlsx"
    assert main(["workbook", "-o", str(book), "--set", "t_end=0.3"]) == 0
    return book


def _lab(d: Path) -> Path:
    """The worked path's test, compared, with the error budget: Budget and TestData."""
    book = d / "lab.xlsx"
    assert main(["workbook", "--budget", "--test-data", str(EXAMPLES / "corkscrew_test"), "--cfc", "60",
                 "--t0-from", "10ZERO000000EV00:2.5", "-o", str(book)]) == 0
    return book


def _studies(d: Path) -> Path:
    """A corridor study's sheet and an uncertainty study's bands in one workbook (the bands'
    numbers spread from the corridor's: the print does not depend on them)."""
    from sheetsim.params import load_params
    from sheetsim.studies import corridor, parse_vary
    from sheetsim.workbook import write_workbook
    from sheetsim.workbook.bands_sheet import CHANNELS, PERCENTILES

    ps = load_params("convertible", sets={"t_end": 0.3})
    envelope, _ = corridor(ps, [parse_vary("I_pitch=-15%,+15%")], 3)
    bands = {"t": envelope["t"].to_numpy()}
    for ch, _, _ in CHANNELS:
        lo, hi = envelope[f"{ch}_min"].to_numpy(), envelope[f"{ch}_max"].to_numpy()
        bands.update({f"{ch}_p{p}": lo + (hi - lo) * p / 100 for p in PERCENTILES})
    import pandas as pd

    book = d / "studies.xlsx"
    write_workbook(ps, book, corridor=(envelope, "I_pitch -15%..+15%"),
                   bands=(pd.DataFrame(bands), "1 uncertain input, 3 runs"))
    return book


BOOKS = {"plain": _plain, "lab": _lab, "studies": _studies}


class Page:
    """One printed page: its sheet (the footer's left word: the lowest on the page, then the
    leftmost), its words with their boxes (x0, y0, x1, y1 in pt), and its text's sizes."""

    def __init__(self, words, sizes):
        self.words, self.sizes = words, sizes
        self.sheet = min(words, key=lambda w: (-round(w[2]), w[1]))[0] if words else ""
        self.text = " ".join(w[0] for w in words)


def _sizes(page) -> list[float]:
    """The size in pt of each piece of text on a pypdf page: the font size scaled by the text
    and graphics matrices (their product's vertical scale)."""
    out = []

    def visit(text, cm, tm, font, size):
        if text.strip():
            c, d = tm[2] * cm[0] + tm[3] * cm[2], tm[2] * cm[1] + tm[3] * cm[3]
            out.append(size * math.hypot(c, d))
    page.extract_text(visitor_text=visit)
    return out


def _convert(d: Path, book: Path) -> list[Page]:
    profile = f"-env:UserInstallation=file://{d / 'profile'}"
    subprocess.run(["soffice", profile, "--headless", "--convert-to", "pdf", "--outdir", str(d), str(book)],
                   check=True, capture_output=True, timeout=600)
    pdf = book.with_suffix(".pdf")
    bbox = subprocess.run(["pdftotext", "-bbox", str(pdf), "-"], check=True, capture_output=True, text=True).stdout
    words = [[(html.unescape(w), float(x0), float(y0), float(x1), float(y1)) for x0, y0, x1, y1, w in
              _WORD.findall(page)] for page in bbox.split("<page ")[1:]]
    sizes = [_sizes(p) for p in pypdf.PdfReader(pdf).pages]
    assert len(words) == len(sizes)
    return [Page(w, s) for w, s in zip(words, sizes)]


@pytest.fixture(scope="module")
def printed(tmp_path_factory):
    """printed(name) -> the pages of BOOKS[name] as LibreOffice prints it (converted once)."""
    done = {}

    def get(name):
        if name not in done:
            d = tmp_path_factory.mktemp(name)
            done[name] = _convert(d, BOOKS[name](d))
        return done[name]
    return get


def _sheet(pages, name):
    return [p for p in pages if p.sheet == name]


def _overlap(a, b):
    """(vertical, horizontal) overlap in pt of two word boxes."""
    return min(a[4], b[4]) - max(a[2], b[2]), min(a[3], b[3]) - max(a[1], b[1])


@pytest.mark.parametrize("name", BOOKS)
def test_no_text_below_8_pt(printed, name):
    small = [(i, p.sheet, round(s, 2)) for i, p in enumerate(printed(name), 1) for s in p.sizes if s < MIN_PT]
    assert not small, small[:10]


@pytest.mark.parametrize("name", BOOKS)
def test_no_word_prints_over_another(printed, name):
    """Two words whose boxes share more than a quarter of a line's height and any width: the
    second line of a wrapped cell over the next row's words, a title run on under a cell, a
    tick label over another."""
    hits = []
    for i, p in enumerate(printed(name), 1):
        w = sorted(p.words, key=lambda x: x[1])
        for k, a in enumerate(w):
            for b in w[k + 1:]:
                if b[1] >= a[3]:
                    break
                v, h = _overlap(a, b)
                if v > 0.25 * min(a[4] - a[2], b[4] - b[2]) and h > 0.5:
                    hits.append((i, p.sheet, a[0], b[0]))
    assert not hits, hits[:10]


@pytest.mark.parametrize("name", BOOKS)
def test_the_tick_labels_of_a_chart_keep_apart_and_the_time_axis_is_below_the_plot(printed, name):
    """On the chart pages: tick labels on one line (the numbers, words that share more than
    half their height) at least 1 pt apart; and each time axis's row of labels (four or more
    numbers on one baseline) below the plot, not on the y = 0 line inside it, where it ran
    through the lines and beside the y axis's own labels (the lowest of which, a plot's
    bottom edge, may share a sliver of its height)."""
    close, beside = [], []
    for i, p in enumerate(printed(name), 1):
        if p.sheet not in ("Charts", "Corridor", "Bands"):
            continue
        numbers = sorted((w for w in p.words if _NUMBER.fullmatch(w[0])), key=lambda w: w[1])
        for k, a in enumerate(numbers):
            for b in numbers[k + 1:]:
                v, _ = _overlap(a, b)
                if v > 0.5 * min(a[4] - a[2], b[4] - b[2]) and b[1] - a[3] < 1.0 and b[1] >= a[1]:
                    close.append((i, a[0], b[0], round(b[1] - a[3], 1)))
        rows = {}
        for w in numbers:
            rows.setdefault(round(w[2], 1), []).append(w)
        for row in (r for r in rows.values() if len(r) >= 4):
            first = min(row, key=lambda w: w[1])
            for w in numbers:
                if w not in row and first[1] - 40 < w[3] <= first[1] + 1:
                    v, _ = _overlap(w, first)
                    if v > 0.25 * (first[4] - first[2]):
                        beside.append((i, p.sheet, w[0], first[0], round(v, 1)))
    assert not close, close[:10]
    assert not beside, beside[:10]


def _whole(pages, titles, axis="Time (s)"):
    """Each title on exactly one page; a chart cut across two pages leaves part of it (its
    axis title) on a page without its title."""
    for title in titles:
        assert len([p for p in pages if title in p.text]) == 1, title
    for p in pages:
        assert p.text.count(axis) == sum(t in p.text for t in titles), p.text[:200]


def test_each_chart_is_whole_on_one_page(printed):
    charts = _sheet(printed("plain"), "Charts")
    _whole(charts, TIME_CHARTS)
    assert len([p for p in charts if "Rear cross-section" in p.text]) == 1


def test_the_simulation_excerpt_says_what_it_is(printed):
    sim = _sheet(printed("plain"), "Simulation")
    assert sim
    for p in sim:
        assert "Simulation, an excerpt for print: timesteps 0-60 (t = 0 to 0.060 s, rows 3-63) of 301" in p.text
        assert "columns A-P (16 of" in p.text


def test_chart_data_says_what_it_leaves_out(printed):
    data = _sheet(printed("plain"), "ChartData")
    assert data and all("the charted values (from row" in p.text and "are left out" in p.text for p in data)


def test_the_budget_prints_one_page_across_with_each_headline(printed):
    budget = _sheet(printed("lab"), "Budget")
    assert len(budget) == 1                    # eight headline values: one landscape page
    def pieces(text):                     # a wrapped cell's lines are not in reading order, and break after "-"
        return {p for p in re.split(r"\s+|(?<=-)", text) if p}

    printed_words = set().union(*(pieces(w[0]) for w in budget[0].words))
    for words in ("Roll angle at first ground contact", "Timestep error", "Calibration sd", "95 % interval, low",
                  "not studied (--uncertain)", "no fit (--params from tune)"):
        assert pieces(words) <= printed_words, words


def test_test_data_prints_an_excerpt_and_says_so(printed):
    pages = printed("lab")
    data = _sheet(pages, "TestData")
    assert 0 < len(data) <= 16                 # 1348 measurements, 1501 model rows: their first 60
    for p in data:
        assert "TestData, an excerpt for print: rows 4-63 (measurements 1-60 of 1348" in p.text
        assert "and every row are on screen" in p.text
    # the overlays of the test on the charts keep them whole
    _whole(_sheet(pages, "Charts"), TIME_CHARTS)


@pytest.mark.parametrize("sheet, titles", [
    ("Corridor", [f"{t}: corridor I_pitch -15%..+15%" for t in ("Roll angle", "Pitch angle", "Roll rate", "Pitch rate")]),
    ("Bands", [f"{t}: bands over 1 uncertain input" for t in ("Roll angle", "Pitch angle", "Roll rate")])])
def test_a_study_sheet_prints_its_charts_whole_and_says_its_values_are_left_out(printed, sheet, titles):
    pages = _sheet(printed("studies"), sheet)
    assert len(pages) == math.ceil(len(titles) / 4)          # four charts to a page, nothing else
    _whole(pages, titles)
    for p in pages:
        assert f"{sheet} in print: the charts;" in p.text and "are left out of print" in p.text
    header = "roll_deg_min" if sheet == "Corridor" else "roll_deg_p5"
    assert not any(header in p.text for p in pages)           # the values' columns are not in print


def test_a_wrapped_row_is_given_the_lines_it_needs():
    """The row height estimate: Calibri's widths, breaks after spaces and hyphens, a long
    word (a formula) broken inside, with a line to spare."""
    from sheetsim.workbook.printing import wrapped_lines

    assert wrapped_lines("", 10) == 1 and wrapped_lines("short", 10) == 1
    assert wrapped_lines("one two three four five six", 10) == 3
    assert wrapped_lines("a\nb", 10) == 2
    assert wrapped_lines("x" * 40, 10) > 40 * 0.85 / 9.5
    assert np.all(np.diff([wrapped_lines("word " * n, 20) for n in range(1, 40)]) >= 0)
