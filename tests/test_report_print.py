"""The report in print and in words (issue 33 part C, item 7): each figure on one page with
its caption, the uncertain inputs with their distribution (a joint fitted entry too) and
units, the headline spreads with units, and the budget's sd to the command line's digits;
read from the PDF as WeasyPrint lays it out and from its text."""
from __future__ import annotations

import io
import json

import numpy as np
import pandas as pd
import pypdf
import pytest

import sheetsim
from sheetsim.report import build_report, read_uq
from sheetsim.report import html as report_html
from sheetsim.report.uq import OUTPUTS, sidecar
from sheetsim.lab import load_test_data
from sheetsim.studies.budget import budget_text

DATE = "2026-03-04"
CHANNELS = ("roll_deg", "pitch_deg", "roll_rate_deg", "pitch_rate_deg", "s_fl", "s_rr")


@pytest.fixture(scope="module")
def inputs(tmp_path_factory, params):
    """Six measured channels (a comparison figure taller than a page's width allows) and uq
    results whose ramp exit varies by 0.4 ms, with a joint fitted entry in the meta file."""
    run = sheetsim.simulate(params)
    base = tmp_path_factory.mktemp("print")
    t = np.arange(0.0, 0.9, 0.004)
    channels = [c for c in CHANNELS if c in run.columns]
    assert len(channels) >= 5
    test = base / "test.csv"
    pd.DataFrame({"t": t, **{c: np.interp(t, run["t"], run[c]) * 1.05 for c in channels}}).to_csv(test, index=False)
    rng = np.random.default_rng(3)
    n = 32
    table = pd.DataFrame({"sample": np.arange(n), "refused": 0, "refused_reason": ""})
    table["I_roll"] = rng.uniform(400, 500, n)
    for name, median in (("c_t_f", 10400.0), ("k_t_f", 1.5e6), ("k_t_r", 3.25e5)):
        table[name] = median * np.exp(rng.normal(0, 0.02, n))
    for k, name in enumerate(OUTPUTS):
        table[name] = rng.normal(50 + 10 * k, 3, n)
    table["ramp_exit_time_s"] = 0.281 + rng.normal(0, 0.0004, n)
    results = base / "uq.csv"
    table.to_csv(results, index=False)
    sidecar(results, ".meta.json").write_text(json.dumps({
        "samples": n, "refused": 0, "method": "sobol", "seed": 1,
        "uncertain": {"I_roll": {"dist": "uniform", "low": 400, "high": 500},
                      "fit": {"dist": "joint_lognormal", "names": ["c_t_f", "k_t_f", "k_t_r"],
                              "median": [10400.0, 1.5e6, 3.25e5], "sigma": [0.02, 0.02, 0.02],
                              "correlation": [[1, 0.8, -0.2], [0.8, 1, 0.1], [-0.2, 0.1, 1]]}}}))
    return {"test": load_test_data(test, run.columns), "uq": read_uq(results)}


@pytest.fixture(scope="module")
def report(params, inputs):
    html = build_report(params, test=inputs["test"], uq=inputs["uq"], date=DATE)
    buf = io.BytesIO()
    report_html.write_pdf(html, buf)
    text = " ".join(" ".join(page.extract_text().split()) for page in pypdf.PdfReader(buf).pages)
    return {"html": html, "text": text, "pdf": buf.getvalue()}


def _boxes(box):
    yield box
    for child in getattr(box, "children", None) or []:
        yield from _boxes(child)


def test_every_figure_is_on_one_page_with_its_caption(report):
    """As WeasyPrint lays the pages out: each figure's image and caption on one page."""
    import weasyprint

    doc = weasyprint.HTML(string=report["html"])
    parent = {child: el for el in doc.etree_element.iter() for child in el}
    pages = {}                     # figure element -> the pages its image and caption are on
    for number, page in enumerate(doc.render().pages):
        for box in _boxes(page._page_box):
            if getattr(box, "element_tag", None) in ("img", "figcaption") and parent.get(box.element) is not None:
                figure = parent[box.element]
                if figure.tag == "figure" and "screen-only" not in figure.get("class", ""):
                    pages.setdefault(figure, set()).add(number)
    assert len(pages) == 4                 # figure set, filmstrip, test comparison, histograms
    for figure, on in pages.items():
        assert len(on) == 1, (figure.get("id"), on)


def test_uncertain_inputs_have_a_distribution_and_a_unit(report):
    text = report["text"]
    start = text.index("Uncertain parameters Parameter Distribution This run Sampled min Sampled max Unit")
    part = text[start:text.index("Headline spreads", start)]
    assert "I_roll uniform, low 400, high 500" in part and "kg m^2" in part
    for name, unit in (("c_t_f", "N s/m"), ("k_t_f", "N/m"), ("k_t_r", "N/m")):
        assert f"{name} joint lognormal (fit), median" in part, part
        assert unit in part
    assert "r +0.80 with k_t_f, -0.20 with k_t_r" in part


def test_headline_spreads_have_units(report, inputs):
    text = report["text"]
    start = text.index("Output n This run Mean SD p5 p50 p95 Unit")
    part = text[start:start + 2000]
    assert " s rear_exit_time_s" in part                     # ramp exit's row ends in its unit
    assert "deg/s" in part and "m/s" in part


def test_budget_sd_has_the_command_lines_digits(report, inputs):
    sd = next(s["sd"] for s in inputs["uq"].spreads() if s["output"] == "ramp_exit_time_s")
    assert 0.0002 < sd < 0.0006
    shown = budget_text(sd, "s")
    assert shown != "0.000" and shown.startswith("0.000") and len(shown) == 6     # 4 decimals, as the CLI
    start = report["text"].index("Result Value Timestep error Status Estimates sd")
    row = report["text"][start:start + 400]
    assert f"ramp_exit_time_s 0.2810 +0.0005 converged {shown} - " in row, row


def test_a_heading_is_on_the_page_of_what_follows_it(report):
    import weasyprint

    doc = weasyprint.HTML(string=report["html"])
    parent = {child: el for el in doc.etree_element.iter() for child in el}
    first = {}                     # element -> the first page it is on
    for number, page in enumerate(doc.render().pages):
        for box in _boxes(page._page_box):
            element = getattr(box, "element", None)
            if element is not None and element not in first:
                first[element] = number
    headings = [el for el in first if el.tag in ("h2", "h3")]
    assert len(headings) > 10
    for heading in headings:
        siblings = list(parent[heading])
        after = siblings[siblings.index(heading) + 1:]
        # what follows: the next element, and past a lead paragraph the table or figure it leads to
        kept = after[:2] if after and after[0].tag == "p" else after[:1]
        for el in kept:
            if el in first:
                assert first[el] == first[heading], ("".join(heading.itertext()), el.tag)
