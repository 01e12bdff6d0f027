"""sheetsim report: one self-contained HTML file that parses strictly, renders in headless
Chromium with every image loaded and no request made, carries the numbers of the run, the
test comparison and the uncertainty results, and is the same bytes for the same inputs."""
from __future__ import annotations

import hashlib
import io
import json
import re
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

import html5lib
import numpy as np
import pandas as pd
import pypdf
import pytest
from helpers import REGRESSION_CONTACT_S, console_script
from PIL import Image

import sheetsim
from sheetsim.cli import main
from sheetsim.params import PARAMS
from sheetsim.report import build_report, read_uq
from sheetsim.report import html as report_html
from sheetsim.report.uq import OUTPUTS, sidecar
from sheetsim.compare import errors
from sheetsim.lab import load_test_data
from sheetsim.workbook.layout import SCHEMA_VERSION

DATE = "2026-03-04"
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync"]


# -- inputs ------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def inputs(tmp_path_factory, run):
    """A test CSV (the run, scaled and offset, on a 4 ms base) and uncertainty results in the
    `sheetsim uq` contract: RESULTS.csv, RESULTS.bands.csv, RESULTS.meta.json."""
    base = tmp_path_factory.mktemp("inputs")
    t = np.arange(0.0, 0.9, 0.004)
    test = base / "test.csv"
    pd.DataFrame({"t": t, "roll_deg": np.interp(t, run["t"], run["roll_deg"]) * 1.05 + 1.0,
                  "pitch_deg": np.interp(t, run["t"], run["pitch_deg"]) - 0.5}).to_csv(test, index=False)
    rng = np.random.default_rng(7)
    n = 40
    table = pd.DataFrame({"sample": np.arange(n), "refused": (np.arange(n) % 10 == 3).astype(int)})
    table["refused_reason"] = np.where(table["refused"] == 1, "dt beyond explicit stability", "")
    table["I_pitch"] = rng.uniform(1800, 2500, n)
    table["k_t_r"] = rng.uniform(2e5, 3e5, n)
    for k, name in enumerate(OUTPUTS):
        values = rng.normal(50 + 10 * k, 3 + k, n)
        values[table["refused"] == 1] = np.nan
        table[name] = values
    table.loc[5, "ground_contact_time_s"] = np.nan          # a sample where the event did not happen
    results = base / "uq.csv"
    table.to_csv(results, index=False)
    tb = np.arange(0, 1.2, 0.01)
    bands = {"t": tb}
    for ch in ("roll_deg", "pitch_deg", "roll_rate_deg"):
        mid = np.interp(tb, run["t"], run[ch])
        for p, off in zip((5, 25, 50, 75, 95), (-20, -8, 0, 8, 20)):
            bands[f"{ch}_p{p}"] = mid + off
    pd.DataFrame(bands).to_csv(sidecar(results, ".bands.csv"), index=False)
    sidecar(results, ".meta.json").write_text(json.dumps({
        "samples": n, "refused": 4, "method": "sobol", "seed": 1, "vehicle": "convertible", "ramp": "adac",
        "uncertain": {"I_pitch": {"dist": "uniform", "low": 1800, "high": 2500},
                      "k_t_r": {"dist": "uniform", "low": 2e5, "high": 3e5}}, "sheetsim_version": "0.1.0"}))
    return {"test": test, "uq": results, "table": table, "dir": base}


@pytest.fixture(scope="module")
def plain(tmp_path_factory):
    out = tmp_path_factory.mktemp("plain") / "report.html"
    assert main(["report", "-o", str(out), "--date", DATE]) == 0
    return out


@pytest.fixture(scope="module")
def full(tmp_path_factory, inputs):
    out = tmp_path_factory.mktemp("full") / "report.html"
    assert main(["report", "-o", str(out), "--date", DATE, "--test-data", str(inputs["test"]),
                 "--uq", str(inputs["uq"]), "--pdf"]) == 0
    return out


def parse(path):
    """Strict HTML5 parse: any parse error raises."""
    return html5lib.HTMLParser(strict=True, namespaceHTMLElements=False).parse(Path(path).read_text(encoding="utf-8"))


def cells(doc, attr="data-key") -> dict:
    return {e.get(attr): e.get("data-value") for e in doc.iter() if e.get(attr) is not None}


def value(text):
    return None if text == "" else float(text)


# -- the browser ------------------------------------------------------------------------

@pytest.fixture(scope="module")
def browser():
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw, tempfile.TemporaryDirectory() as profile:
        context = pw.chromium.launch_persistent_context(profile, executable_path=CHROMIUM, headless=True,
                                                        args=CHROMIUM_ARGS, viewport={"width": 1200, "height": 900})
        yield context
        context.close()


def render(browser, path) -> dict:
    page = browser.new_page()
    seen = {"requests": [], "console": [], "errors": [], "failed": []}
    page.on("request", lambda r: seen["requests"].append(r.url))
    page.on("requestfailed", lambda r: seen["failed"].append(r.url))
    page.on("console", lambda m: seen["console"].append((m.type, m.text)))
    page.on("pageerror", lambda e: seen["errors"].append(str(e)))
    url = Path(path).resolve().as_uri()
    page.goto(url, wait_until="load")
    seen["images"] = page.evaluate("Array.from(document.images).map(i => ({src: i.src.slice(0, 22), "
                                   "complete: i.complete, width: i.naturalWidth}))")
    seen["screenshot"] = page.screenshot()
    seen["url"] = url
    page.close()
    return seen


@pytest.mark.parametrize("which", ["plain", "full"])
def test_renders_in_chromium_with_nothing_fetched(which, request, browser):
    path = request.getfixturevalue(which)
    seen = render(browser, path)
    assert [u for u in seen["requests"] if not u.startswith("data:")] == [seen["url"]]
    assert seen["failed"] == [] and seen["errors"] == []
    assert [c for c in seen["console"] if c[0] in ("error", "warning")] == []
    assert len(seen["images"]) >= (3 if which == "plain" else 6)
    for img in seen["images"]:
        assert img["complete"] and img["width"] > 0, img
        assert img["src"].startswith("data:image/")
    shot = Image.open(io.BytesIO(seen["screenshot"])).convert("RGB")
    pixels = np.asarray(shot).reshape(-1, 3)
    assert shot.size == (1200, 900)
    assert (pixels.min(axis=1) < 200).mean() > 0.02           # text and rules, not a blank page
    assert len(np.unique(pixels, axis=0)) > 50


# -- the HTML ------------------------------------------------------------------------------

@pytest.mark.parametrize("which", ["plain", "full"])
def test_parses_strictly_and_references_nothing_outside(which, request):
    doc = parse(request.getfixturevalue(which))
    for e in doc.iter():
        for attr in ("src", "href"):
            if e.get(attr) is not None:
                assert e.get(attr).startswith(("data:", "#")), (e.tag, e.get(attr)[:40])
    assert doc.find(".//head/style") is not None
    assert [e.get("id") for e in doc.iter("section")][:3] == ["run", "results", "figures"]
    # nor does its CSS: every url() a data: URI, no @import, no @font-face fetching a font
    # (a browser would load them without any src or href attribute showing it)
    css = " ".join(e.text or "" for e in doc.iter("style")) + " ".join(e.get("style") or "" for e in doc.iter())
    assert len(css) > 200                                      # the report's stylesheet is there to read
    lowered = css.lower()
    for at in ("@import", "@font-face", "@namespace"):
        assert at not in lowered, at
    for target in re.findall(r"url\(\s*['\"]?([^'\")]*)", lowered):
        assert target.startswith(("data:", "#")), target[:40]
    assert doc.find(".//link") is None and doc.find(".//script[@src]") is None and doc.find(".//base") is None


def test_headline_numbers_are_the_runs(plain, run):
    summary = sheetsim.summarize(run)
    doc = parse(plain)
    got = cells(doc)
    off = " ".join(c.text for c in doc.find(".//p[@id='summary-off']").iter("code"))
    for item in run.attrs["model"].summary:
        if item.key in got:
            assert value(got[item.key]) == summary[item.key], item.key
        else:                        # an extension's item with the extension off: named once, in a line
            assert summary[item.key] in (None, 0.0) and item.key in off, item.key
    assert "rest_time_s" in off and "slide_on = 0" in off and "damper_tables_on = 0" in off
    assert "ground_contact_time_s" in got and "stop_time_fr_s" in got       # an event not reached stays a row
    assert value(got["model_valid_until_s"]) == summary["model_valid_until_s"] == REGRESSION_CONTACT_S
    text = plain.read_text()
    assert f"The paper&#39;s model applies until t = {REGRESSION_CONTACT_S:g} s" in text
    assert "None: the paper's configuration" in text


def test_every_parameter_with_value_unit_source_and_estimate(plain, params):
    doc = parse(plain)
    rows = {r.findall("td")[0].text: r for r in doc.find(".//table[@id='parameter-table']/tbody")}
    assert list(rows) == [p.name for p in PARAMS]
    for spec in PARAMS:
        tds = rows[spec.name].findall("td")
        assert float(tds[1].get("data-value")) == params[spec.name]
        assert tds[2].text == spec.unit
        estimate = params.notes[spec.name].startswith("Estimate:")
        assert (tds[4].text == "estimate") == estimate, spec.name
        assert (rows[spec.name].get("class") == "estimate") == estimate
        assert (tds[5].text or "") in params.notes[spec.name]
    for table in ("ramp_profile", "rear_points", "body_points", "aero"):
        assert doc.find(f".//table[@id='table-{table}']") is not None


def test_provenance_versions_and_file_hashes(full, inputs):
    doc = parse(full)
    assert doc.find(".//*[@id='sheetsim-version']").text == sheetsim.__version__
    assert doc.find(".//*[@id='schema-version']").text.startswith(f"{SCHEMA_VERSION} ")
    rows = [[td.text for td in tr.findall("td")] for tr in doc.find(".//table[@id='input-files']/tbody")]
    by_name = {r[1]: r for r in rows}
    for path in (inputs["test"], inputs["uq"], sidecar(inputs["uq"], ".bands.csv"),
                 sidecar(inputs["uq"], ".meta.json")):
        assert by_name[path.name][3] == hashlib.sha256(path.read_bytes()).hexdigest()
        assert int(by_name[path.name][2]) == path.stat().st_size
    from sheetsim.params.templates import template_dir

    vehicle = template_dir() / "vehicles" / "convertible.toml"
    assert by_name["templates/vehicles/convertible.toml"][3] == hashlib.sha256(vehicle.read_bytes()).hexdigest()


def test_test_comparison_numbers(full, inputs, run):
    test = load_test_data(inputs["test"], run.columns)
    want = errors(run, test)
    got = cells(parse(full))
    for ch in ("roll_deg", "pitch_deg"):
        assert value(got[f"rms_{ch}"]) == want[ch]["rms"] and value(got[f"peak_{ch}"]) == want[ch]["peak"]
    assert want["roll_deg"]["rms"] > 1.0                           # the test really differs


def test_uncertainty_spreads_are_the_samples(full, inputs):
    table = inputs["table"]
    doc = parse(full)
    got = cells(doc)
    assert int(got["uq_samples"]) == 40 and int(got["uq_refused"]) == 4
    run_ = table[table["refused"] == 0]
    rows = {r.get("data-output"): {td.get("data-stat"): td.get("data-value") for td in r.findall("td")}
            for r in doc.find(".//table[@id='uq-spreads']/tbody")}
    assert list(rows) == list(OUTPUTS)
    for name in OUTPUTS:
        v = run_[name].dropna().to_numpy()
        assert int(rows[name]["n"]) == len(v) == (35 if name == "ground_contact_time_s" else 36)
        assert value(rows[name]["mean"]) == float(np.mean(v))
        assert value(rows[name]["sd"]) == float(np.std(v, ddof=1))
        for p in (5, 50, 95):
            assert value(rows[name][f"p{p}"]) == float(np.percentile(v, p))
    refused = [[td.text for td in tr.findall("td")] for tr in doc.find(".//table[@id='uq-refused']/tbody")]
    assert refused == [["dt beyond explicit stability", "4"]]
    assert doc.find(".//figure[@id='uq-bands']") is not None
    assert "sobol sampling, seed 1" in full.read_text()


def test_same_inputs_same_bytes(plain, tmp_path, monkeypatch):
    again = tmp_path / "again.html"
    assert main(["report", "-o", str(again), "--date", DATE]) == 0
    assert again.read_bytes() == plain.read_bytes()
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1772582400")          # 2026-03-04 00:00 UTC: --date's default
    assert report_html.report_date() == DATE and report_html.report_date("2026-03-05") == "2026-03-05"
    monkeypatch.delenv("SOURCE_DATE_EPOCH")
    import datetime

    assert report_html.report_date() in {str(datetime.date.today()), str(datetime.datetime.now(datetime.UTC).date())}


def test_pdf_is_written_and_deterministic(full, run, tmp_path):
    pdf = full.with_suffix(".pdf")
    data = pdf.read_bytes()
    assert data.startswith(b"%PDF-") and data.rstrip().endswith(b"%%EOF")
    # what it says, through a PDF text extractor: the HTML's headline numbers as printed there
    # (each headline cell's text), its sections and its date
    text = " ".join(" ".join(page.extract_text().split()) for page in pypdf.PdfReader(io.BytesIO(data)).pages)
    doc = parse(full)
    shown = {e.get("data-key"): " ".join("".join(e.itertext()).split()) for e in doc.iter()
             if e.get("data-key") is not None and e.get("data-value") not in (None, "")}
    run_keys = [item.key for item in run.attrs["model"].summary if item.key in shown]
    assert len(run_keys) >= 8
    for key in run_keys:
        assert shown[key] and shown[key] in text, (key, shown[key])
    for heading in (" ".join("".join(h.itertext()).split()) for h in doc.iter("h2")):
        assert heading in text, heading
    assert DATE in text
    again = tmp_path / "again.pdf"
    report_html.write_pdf(full.read_text(encoding="utf-8"), again)
    assert again.read_bytes() == data


def test_pdf_without_weasyprint_is_a_clear_message(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "weasyprint", None)            # as if not installed
    out = tmp_path / "r.html"
    assert main(["report", "-o", str(out), "--pdf"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "pip install sheetsim[pdf]" in err
    assert list(tmp_path.iterdir()) == []


def test_provenance_of_test_data_extensions_and_no_bands(params, inputs, tmp_path):
    """The lab loader's provenance (filter, t0) is shown; extensions are listed; results
    without a bands file have no bands figure; a parquet file reads as its CSV does."""
    test = load_test_data(inputs["test"], sheetsim.simulate(params).columns)
    test.attrs.update(source="ISO-MME 0042", kind="ISO-MME", cfc=180.0, cfc_model=None, cfc_standard="J211",
                      t0=0.012, t0_how="ramp toe contact, shifted")
    bare = tmp_path / "bare.parquet"
    inputs["table"].to_parquet(bare)
    uq = read_uq(bare)
    assert uq.bands is None and uq.meta is None
    assert uq.spreads() == read_uq(inputs["uq"]).spreads()
    ps = params.with_values(aero_on=1, rr_coefficient=0.012)
    ps.notes["mass"] = "<script>alert('x')</script> & weighed"      # text is text (Jinja2 autoescape)
    text = build_report(ps, test=test, uq=uq, date=DATE, animation=False)
    doc = html5lib.HTMLParser(strict=True, namespaceHTMLElements=False).parse(text)
    assert list(doc.iter("script")) == [] and "&lt;script&gt;alert(&#39;x&#39;)&lt;/script&gt; &amp; weighed" in text
    facts = [[x.text for x in dl] for dl in doc.iter("dl") if dl.get("id") == "test-processing"][0]
    assert facts == ["Filter", "test CFC 180 (J211); the model unfiltered", "Time zero",
                     "test time 0.012 s is model t = 0 (ramp toe contact, shifted)"]
    settings = [x.text for x in doc.find(".//dl[@id='test-settings']")]
    assert settings[:4] == ["Source", "ISO-MME 0042", "Format", "ISO-MME"]
    assert [li.find("code").text for li in doc.find(".//ul[@id='extensions']")] == ["aero_on = 1",
                                                                                   "rr_coefficient = 0.012"]
    assert doc.find(".//figure[@id='uq-bands']") is None and doc.find(".//section[@id='uq']") is not None


def test_animation_falls_back_to_the_filmstrip_when_too_large(params, run, monkeypatch):
    monkeypatch.setattr(report_html, "GIF_LIMIT", 1000)
    short = params.with_values(t_end=0.2)
    frame = sheetsim.simulate(short)
    anim = report_html._animation(frame, short, sheetsim.summarize(frame))
    assert anim["gif"] is None and anim["gif_bytes"] > 1000 and anim["filmstrip"].startswith("data:image/png;base64,")
    monkeypatch.setattr(report_html, "GIF_LIMIT", 10_000_000)
    anim = report_html._animation(frame, short, sheetsim.summarize(frame))
    assert anim["gif"].startswith("data:image/gif;base64,") and anim["frames"] == 5   # 0.2 s x 10 fps x 2 + 1


@pytest.mark.parametrize("args, message", [
    (["--date", "4 March"], "--date '4 March': expected a date as YYYY-MM-DD"),
    (["--uq", "missing.csv"], "--uq missing.csv: no such file"),
    (["--uq", "bad.csv"], "bad.csv: --uq results lack the column roll_at_contact_deg"),
    (["--uq", "typo.csv"], "column 'I_pich' is neither a parameter nor a headline output"),
    (["--test-data", "missing.csv"], "missing.csv: no such file"),
    (["--set", "speed_kmh=fast"], "speed_kmh = 'fast' (--set): expected a number in km/h"),
])
def test_bad_input_is_one_line_and_writes_nothing(args, message, inputs, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    inputs["table"].drop(columns=["roll_at_contact_deg"]).to_csv("bad.csv", index=False)
    inputs["table"].rename(columns={"I_pitch": "I_pich"}).to_csv("typo.csv", index=False)
    assert main(["report", "-o", "r.html", *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err
    assert not Path("r.html").exists()


def test_never_overwrites_without_force(plain, tmp_path, capsys):
    out = tmp_path / "r.html"
    out.write_text("mine")
    assert main(["report", "-o", str(out), "--no-animation"]) == 2
    assert "exists; use --force" in capsys.readouterr().err and out.read_text() == "mine"


def test_console_script_and_the_wheel_carries_the_templates(tmp_path):
    out = tmp_path / "r.html"
    proc = subprocess.run([console_script(), "report", "-o", str(out), "--no-animation", "--set", "t_end=0.3"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr.startswith(f"sheetsim: wrote {out}: ") and out.read_text().startswith("<!DOCTYPE html>")
    root = Path(__file__).resolve().parents[1]
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet", "-w", str(tmp_path), str(root)],
                   check=True, capture_output=True, cwd=tmp_path)
    names = zipfile.ZipFile(next(tmp_path.glob("sheetsim-*.whl"))).namelist()
    assert {"sheetsim/report/templates/report.html.j2", "sheetsim/report/templates/report.css"} <= set(names)


def test_uq_sidecars_disagreeing_are_warnings_and_bad_files_errors(inputs, tmp_path):
    import shutil

    from sheetsim.errors import SheetsimError

    results = tmp_path / "r.csv"
    shutil.copy(inputs["uq"], results)
    sidecar(results, ".meta.json").write_text(json.dumps({"samples": 41, "refused": 4, "uncertain": {"mass": {}}}))
    uq = read_uq(results)
    assert uq.warnings == ["r.meta.json says 41 samples; r.csv has 40 rows",
                           "r.meta.json lists mass as uncertain; r.csv has no column for it"]
    assert uq.refused_reasons() == {"dt beyond explicit stability": 4}
    bands = pd.read_csv(sidecar(inputs["uq"], ".bands.csv")).drop(columns=["pitch_deg_p25"])
    bands.to_csv(sidecar(results, ".bands.csv"), index=False)
    with pytest.raises(SheetsimError, match=r"r.bands.csv: channel pitch_deg lacks pitch_deg_p25$"):
        read_uq(results)
    sidecar(results, ".bands.csv").unlink()
    table = inputs["table"].copy()
    table.loc[3, "refused"] = 2
    table.to_csv(results, index=False)
    with pytest.raises(SheetsimError, match=r"row 5 refused = 2; expected 0 or 1"):
        read_uq(results)
    table = inputs["table"].copy()
    table["sample"] = table["sample"] + 1
    table.to_csv(results, index=False)
    with pytest.raises(SheetsimError, match=r"column sample must count 0..39 in order"):
        read_uq(results)


@pytest.fixture(scope="module")
def lab_report(tmp_path_factory):
    """The shipped example test, filtered at CFC 60 and the model filtered alike."""
    out = tmp_path_factory.mktemp("lab") / "lab.html"
    example = Path(__file__).resolve().parent.parent / "examples" / "corkscrew_test"
    assert main(["report", "-o", str(out), "--date", DATE, "--test-data", str(example), "--cfc", "60",
                 "--t0", "0.0523", "--no-animation"]) == 0
    return out, example


def test_lab_report_provenance_in_words_and_residuals_as_compared(lab_report, browser):
    """In Chromium: the provenance table is words (no Python repr), one row per measured
    column; each residual panel's RMS is the comparison table's, and that is the RMS of the
    model filtered at CFC 60 less the test (not of the unfiltered model)."""
    path, example = lab_report
    page = browser.new_page()
    page.goto(path.resolve().as_uri(), wait_until="load")
    prov = page.inner_text("#test-provenance")
    rows = page.evaluate("Array.from(document.querySelectorAll('#test-provenance tbody tr'))"
                         ".map(r => Array.from(r.cells).map(c => c.innerText))")
    table = page.evaluate("Object.fromEntries(Array.from(document.querySelectorAll('#test-errors [data-key]'))"
                          ".map(e => [e.dataset.key, Number(e.dataset.value)]))")
    drawn = page.evaluate("Object.assign({}, document.querySelector('#test-figure').dataset)")
    page.close()
    assert "{'" not in prov and "[{" not in prov and "'column'" not in prov
    assert [r[0] for r in rows] == ["roll_rate_deg", "pitch_rate_deg", "az_g", "s_fl", "s_fr", "s_rl", "s_rr"]
    assert rows[2][4].startswith("reversed") and "CFC 60" in rows[0][5]
    params = sheetsim.load_params("convertible")
    frame = sheetsim.simulate(params)
    test = sheetsim.load_test(example, params, cfc=60, t0=0.0523)
    want = errors(frame, test)
    unfiltered = errors(frame, sheetsim.load_test(example, params, cfc=60, cfc_model="none", t0=0.0523))
    for ch in ("roll_rate_deg", "az_g", "s_fl"):
        key = "residualRms" + "".join(w.capitalize() for w in ch.split("_"))
        assert float(drawn[key]) == pytest.approx(table[f"rms_{ch}"], rel=1e-12) == pytest.approx(want[ch]["rms"], rel=1e-12)
        assert abs(want[ch]["rms"] - unfiltered[ch]["rms"]) > 1e-6 * unfiltered[ch]["rms"]   # the filter matters
