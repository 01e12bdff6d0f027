"""docs/model.md true line by line: every quotation of the paper is the paper's words, and the
values and behaviours it states that the suite can run are run."""
from __future__ import annotations

import re

import numpy as np
import pytest

import sheetsim
from sheetsim.cli import main
from sheetsim.engine import derived_values
from sheetsim.params import load_params

from paper_quotes import DOC, fragments, missing, normalise, quotations, read_passages

TEXT = DOC.read_text(encoding="utf-8")
PASSAGES = read_passages()
CORNERS = ("fl", "fr", "rl", "rr")


# ------------------------------------------------------------------ the paper's words

def test_every_quotation_of_the_paper_is_verbatim():
    assert len(quotations(TEXT)) >= 70
    assert missing(TEXT, PASSAGES) == []


def test_a_misquote_fails():
    line, quote = next(q for q in quotations(TEXT) if "up to a wheel velocity of 1 m/s" in q[1])
    wrong = TEXT.replace(quote, quote.replace("wheel velocity", "wheel speed"))
    bad = missing(wrong, PASSAGES)
    assert len(bad) == TEXT.count(quote) >= 1 and bad[0].startswith(f"docs/model.md:{line}: ")
    # an omission stands for words left out, in order: reversed fragments are not the paper's
    assert missing("“the rear suspension … a linear damper”", PASSAGES) != []
    assert missing("“a linear damper … the rear suspension”", PASSAGES) == []


@pytest.mark.parametrize("misquote", ["the damper data only went up to 1 m/s", "tri-linear curves",
                                      "estimates the trajectory"])
def test_the_misquotes_are_gone(misquote):
    assert misquote not in TEXT


def test_straight_quotes_are_not_the_papers_words():
    """The paper's words are in curly quotes only: a straight-quoted run of four words or more
    that is verbatim in the quoted passages would be an unmarked quotation."""
    prose = re.sub(r"```.*?```", "", TEXT, flags=re.S)
    text = normalise(PASSAGES)
    straight = [q for q in re.findall(r'"([^"`\n]+(?:\n[^"`\n]+)?)"', prose) if len(q.split()) >= 4]
    assert len(straight) >= 5
    assert [q for q in straight if all(f in text for f in fragments(q))] == []


# ------------------------------------------------------------------ what the doc says the model does

def _documented(block_start: str) -> str:
    """The one-line message of the doc's code block that begins with block_start."""
    m = re.search(r"```\n(" + re.escape(block_start) + r"[^`]*?)\n```", TEXT)
    assert m, block_start
    return " ".join(m.group(1).split())


@pytest.mark.parametrize("value, start", [("60000", "sheetsim: error: c_t_f = 60000"),
                                          ("70000", "dt = 0.001 s (simulation.toml:5) is beyond")])
def test_the_refusals_the_doc_quotes_are_the_codes(capsys, value, start):
    code = main(["run", "--vehicle", "convertible", "--set", f"c_t_f={value}"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "\n" not in err
    assert " ".join(err.split()).endswith(_documented(start).removeprefix("sheetsim: error: "))
    assert f"`sheetsim run --set c_t_f={value}`" in TEXT or f"`--set c_t_f={value}`" in TEXT


@pytest.fixture(scope="module")
def paper_runs():
    # the ramp phase is all the peak reads: the runs end after the lip (about 0.28 s)
    return {v: sheetsim.simulate(load_params(v).with_values(t_end=0.35)) for v in ("convertible", "midsize", "suv")}


@pytest.mark.parametrize("vehicle", ["convertible", "midsize", "suv"])
def test_the_peak_roll_rate_includes_the_exit_row(paper_runs, vehicle):
    df = paper_runs[vehicle]
    s = sheetsim.summarize(df)
    exit_row = int(np.argmax(df.exited.to_numpy() > 0))
    assert df.exited.iloc[exit_row] == 1 and df.exited.iloc[exit_row - 1] == 0
    assert s["peak_roll_rate_on_ramp_deg_s"] == df.roll_rate_deg.iloc[:exit_row + 1].max()
    assert s["peak_roll_rate_on_ramp_deg_s"] >= s["roll_rate_at_exit_deg_s"]
    if vehicle == "suv":        # still rising at the lip: the exit row is the peak, as the doc says
        assert s["peak_roll_rate_on_ramp_deg_s"] == s["roll_rate_at_exit_deg_s"]
        assert f"{s['peak_roll_rate_on_ramp_deg_s']:.3f}" == "268.483" and "268.483 deg/s" in TEXT
        assert df.roll_rate_deg.iloc[:exit_row].max() < df.roll_rate_deg.iloc[exit_row]


def test_the_first_row_starts_from_the_initial_state(convertible):
    """Row 0: roll = initial_roll/deg_per_rad, the rates the initial ones, and the wheel
    centres' and hull points' velocities v + omega x r with them (vwy_c = -init_p*rz_c)."""
    ps = convertible.with_values(initial_roll=30.0, initial_roll_rate=50.0, initial_pitch_rate=-20.0, friction_on=1.0,
                                 t_end=2 * convertible["dt"])
    df = sheetsim.simulate(ps)
    p = derived_values(ps)
    row = df.iloc[0]
    assert row.roll == 30.0 / p["deg_per_rad"] and row.roll_deg == pytest.approx(30.0, rel=1e-15)
    assert row.roll_rate == p["init_p"] and row.pitch_rate == p["init_q"] and row.pitch == 0.0
    assert "(`initial_roll/deg_per_rad`)" in TEXT and "(row 0: `-init_p*rz_c`" in TEXT
    for c in CORNERS:
        assert row[f"vwy_{c}"] == -(p["init_p"] * row[f"rz_{c}"]) != 0.0
        assert row[f"vwx_{c}"] == ps["speed_kmh"] / 3.6 - p["init_q"] * row[f"rz_{c}"]
    for k in (1, 7):
        assert row[f"bp_vy_{k}"] == -(p["init_p"] * row[f"bp_rz_{k}"])
