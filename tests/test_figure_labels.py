"""Every figure's ticks, legends and bars are words, never a raw parameter or column name
(issue 33 part C, item 8): read from the matplotlib figures themselves."""
from __future__ import annotations

import re
from types import SimpleNamespace

import matplotlib.pyplot as plt
from matplotlib.text import Annotation
import numpy as np
import pandas as pd
import pytest

import sheetsim
from sheetsim.params import PARAM_BY_NAME
from sheetsim.report import figures, plots, plots_uq
from sheetsim.report.animate import Animation, filmstrip
from sheetsim.report.plots import error_words
from sheetsim.report.uq import OUTPUTS
from sheetsim.studies import corridor, parse_vary, sensitivity, sweep
from sheetsim.studies.uq import UQResult

TEST_CHANNELS = ("roll_deg", "pitch_deg", "s_fl")          # s_fl: suspension travel (m)
NAMED = re.compile(r"[A-Za-z][A-Za-z0-9]*_[A-Za-z0-9_]+")      # a token that looks like a code name


@pytest.fixture(scope="module")
def raw(run):
    """Every raw name: parameters, Simulation columns, summary keys, derived values."""
    model = run.attrs["model"]
    return (set(PARAM_BY_NAME) | {c.name for c in model.columns} | {i.key for i in model.summary}
            | {d.name for d in model.derived})


@pytest.fixture(scope="module")
def test_data(run):
    t = np.arange(0.0, 0.9, 0.004)
    frame = pd.DataFrame({"t": t, **{c: np.interp(t, run["t"], run[c]) * 1.02 for c in TEST_CHANNELS}})
    frame.attrs["cfc_model"] = None
    return frame


def labels_of(fig) -> list[str]:
    """Tick labels, legend texts and titles, and bar labels of every axes of ``fig``."""
    fig.canvas.draw()
    out = []
    for ax in fig.axes:
        out += [t.get_text() for t in ax.get_xticklabels() + ax.get_yticklabels()]
        legend = ax.get_legend()
        if legend is not None:
            out += [t.get_text() for t in legend.get_texts()] + [legend.get_title().get_text()]
        for container in ax.containers:
            out.append(container.get_label())
        out += [t.get_text() for t in ax.texts if isinstance(t, Annotation)]      # bar_label's numbers
    for legend in fig.legends:
        out += [t.get_text() for t in legend.get_texts()]
    # one line each (a long tick is wrapped); not matplotlib's own "_nolegend_" etc.
    return [" ".join(t.split()) for t in out if t and not t.startswith("_")]


def _figures(params, run, test_data, monkeypatch):
    summary = sheetsim.summarize(run)
    out = {"run": plots.plot_run(run, test_data, summary), "fit": plots.plot_fit(run, test_data)}
    envelope, _ = corridor(params.with_values(t_end=0.5), [parse_vary("I_pitch=-15%,+15%")], 2)
    out["corridor"] = plots.plot_corridor(envelope, label="I_pitch -15 %..+15 %")
    out["sweep"] = plots.plot_sweep(sweep(params.with_values(t_end=0.5), "speed_kmh", [75, 80]), "speed_kmh")
    out["tornado"] = plots.plot_tornado(sensitivity(params, ["I_roll", "k_t_f", "d_t_r", "p_max_f"], 10))
    fitted = {"c_t_f": 10400.0, "k_t_f": 1.5e6, "k_t_r": 3.25e5}
    tuned = SimpleNamespace(channels=list(TEST_CHANNELS), units={c: run.attrs["model"].column(c).unit
                                                                 for c in TEST_CHANNELS},
                            t_offset=0.0, window=(0.0, 0.8), residual_rms={c: 1.2e-4 for c in TEST_CHANNELS},
                            fitted=fitted, ci95={n: (v * 0.99, v * 1.01) for n, v in fitted.items()},
                            correlation={a: {b: 1.0 if a == b else 0.5 for b in fitted} for a in fitted},
                            test_name="test.csv")
    out["tune"] = plots.plot_tune(tuned, run, test_data)
    rng = np.random.default_rng(1)
    results = pd.DataFrame({"sample": np.arange(20), "refused": 0, "refused_reason": "",
                            **{k: rng.normal(1.0, 0.1, 20) for k in OUTPUTS}})
    bands = pd.DataFrame({"t": run["t"], **{f"{ch}_p{p}": run[ch] + p / 10 for ch in ("roll_deg", "pitch_deg",
                                                                                       "roll_rate_deg")
                                           for p in (5, 25, 50, 75, 95)}})
    out["uq"] = plots_uq.plot_uq(UQResult(results, {}, bands))
    indices = {"roll_at_contact_deg": {"I_roll": {"S1": 0.3, "S1_conf": 0.05, "ST": 0.35, "ST_conf": 0.05},
                                       "d_t_r": {"S1": 0.2, "S1_conf": 0.05, "ST": 0.25, "ST_conf": 0.05},
                                       "fit": {"S1": 0.1, "S1_conf": 0.05, "ST": 0.12, "ST_conf": 0.05}}}
    out["sobol"] = plots_uq.plot_indices(indices, "sobol")
    morris = {k: {n: {"mu_star": v["ST"], "mu_star_conf": 0.01, "sigma": 0.1} for n, v in t.items()}
              for k, t in indices.items()}
    out["morris"] = plots_uq.plot_indices(morris, "morris")
    # the report's own figures, caught before they become data URIs
    caught = []
    monkeypatch.setattr(figures, "svg_uri", lambda fig: caught.append(fig) or "")
    figures.figure_set(run, summary, test_data)
    figures.comparison(run, test_data, {c: {"rms": 1.2e-4, "peak": 3e-4} for c in TEST_CHANNELS})
    out.update({"report figure set": caught[0], "report comparison": caught[1]})
    out["filmstrip"] = filmstrip(run, params, summary)
    anim = Animation(run, params, "all", fps=5, slowmo=1, summary=summary)
    anim.rgb(0)
    out["animation"] = anim._fig
    return out


def test_every_tick_legend_and_bar_is_words(params, run, test_data, raw, monkeypatch):
    found = {}
    for name, fig in _figures(params, run, test_data, monkeypatch).items():
        for text in labels_of(fig):
            named = [tok for tok in NAMED.findall(text) if tok in raw]
            if text.strip() in raw or named:
                found.setdefault(name, []).append(text)
        plt.close(fig)
    assert not found, "\n".join(f"{k}: {sorted(set(v))}" for k, v in found.items())


def test_tornado_and_sobol_bars_and_correlation_ticks_name_the_parameter(params, run, test_data, monkeypatch):
    figs = _figures(params, run, test_data, monkeypatch)
    assert "Front suspension stop stiffness" in labels_of(figs["tornado"])
    assert "Rear bump travel to the stop" in labels_of(figs["sobol"])
    assert "fit (joint entry)" in labels_of(figs["sobol"])
    assert "Front damping beyond normal travel" in labels_of(figs["tune"])
    titles = [ax.get_title() for ax in figs["tune"].axes]
    assert any(t.endswith("residual RMS 0.12 mm") for t in titles), titles      # not "0.0001 m"
    for fig in figs.values():
        plt.close(fig)


def test_a_length_error_is_in_mm():
    assert error_words(1.2e-4, "m") == "0.12 mm"
    assert error_words(0.5, "deg") == "0.50 deg"
    assert error_words(None, "m") == "no overlap"
