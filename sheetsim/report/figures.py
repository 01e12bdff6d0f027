"""The report's figures, as data URIs that render the same bytes for the same inputs.

matplotlib's SVG carries a date and random element ids unless told otherwise: the date is
dropped (``metadata={"Date": None}``), the ids are seeded (``svg.hashsalt``), text is drawn
as paths (``svg.fonttype = "path"``: no font is fetched or substituted by the viewer).
PNGs carry no date from the Agg backend (their "Software" entry names matplotlib's version).
"""
from __future__ import annotations

import base64
import io

import matplotlib
import matplotlib.pyplot as plt
import numpy as np

from ..compare import compared, interpolate, model_values
from ..model.labels import label
from .plots import BEYOND_SHORT, column_label, error_words, plot_run, valid_rows  # selects the headless backend (Agg)

LEFT_OUT = "left out of the errors"
DETERMINISTIC = {"svg.hashsalt": "sheetsim-report", "svg.fonttype": "path", "path.simplify": True}


def svg_uri(fig) -> str:
    """The figure as an SVG data URI (and the figure closed)."""
    buf = io.BytesIO()
    try:
        with matplotlib.rc_context(DETERMINISTIC):
            fig.savefig(buf, format="svg", metadata={"Date": None})
    finally:
        plt.close(fig)
    return "data:image/svg+xml;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def png_uri(fig, dpi: int = 100) -> str:
    buf = io.BytesIO()
    try:
        fig.savefig(buf, format="png", dpi=dpi)
    finally:
        plt.close(fig)
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def figure_set(frame, summary, test=None) -> str:
    """The paper's figure set and the rear cross-section (sheetsim.report.plots.plot_run)."""
    with matplotlib.rc_context(DETERMINISTIC):
        return svg_uri(plot_run(frame, test=test, summary=summary))


def comparison(frame, test, errors: dict, rows=None, window=None) -> tuple[str, dict[str, float | None]]:
    """Per measured channel: model and test against time, and their difference on the
    model's time base: the residual the RMS and peak are taken of, with the model filtered
    as the comparison filters it (--cfc-model, ``compare.model_values``), over ``rows`` (the
    window's, ``compare.compared``; the rest shaded and drawn grey).  Returns the figure and
    the RMS of each residual as drawn (the report shows it beside the table's, equal)."""
    if rows is None:
        rows, window = compared(frame, test)
    channels = list(test.columns[1:])
    model_info = frame.attrs["model"]
    cfc = test.attrs.get("cfc_model")
    model_name = f"model, CFC {cfc:g}" if cfc else "model"
    with matplotlib.rc_context(DETERMINISTIC):
        # at most 1.4 times as tall as wide: the figure fits an A4 page in print
        fig, axes = plt.subplots(len(channels), 2, figsize=(11, min(2.6 * len(channels), 15.4)), squeeze=False,
                                 constrained_layout=True, gridspec_kw={"width_ratios": [3, 2]})
        t = frame["t"].to_numpy()
        n_valid = valid_rows(frame)
        drawn = {}
        for (ax, ax_err), ch in zip(axes, channels):
            model = model_values(frame, test, ch)
            unit = model_info.column(ch).unit
            ax.plot(t[:n_valid], model[:n_valid], lw=1.2, label=model_name, zorder=3)
            ax.plot(test["t"], test[ch], ls=":", lw=1.5, color="k", label="test", zorder=2)
            _beyond(ax, t, n_valid)
            ax.set_ylabel(label(ch, model_info), fontsize=8)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
            measured = interpolate(test["t"].to_numpy(), test[ch].to_numpy(), t)
            err = model - measured
            inside = err[rows]
            drawn[ch] = float(np.sqrt(np.mean(inside * inside))) if inside.size else None
            _residual(ax_err, t, err, rows)
            e = errors.get(ch, {})
            if e.get("rms") is not None:
                ax_err.set_title(f"({model_name}) - test: RMS {error_words(e['rms'], unit)}, "
                                 f"peak {error_words(e['peak'], unit)}", fontsize=9)
            ax_err.set_ylabel(f"Residual ({unit})", fontsize=8)
            ax_err.grid(alpha=0.3)
        axes[-1][0].set_xlabel(f"Time (s); the errors are {window.words()}")
        axes[-1][1].set_xlabel(f"Time (s); shaded: {LEFT_OUT}")
        return svg_uri(fig), drawn


def _residual(ax, t, err, rows):
    """The residual: red where it is in the errors, grey and shaded where it is left out; the
    axis scaled to the part in the errors (the rest may run off it: it is not compared)."""
    ax.plot(t, np.where(rows, np.nan, err), lw=0.8, color="0.55")
    ax.plot(t, np.where(rows, err, np.nan), lw=1, color="#C00000")
    ax.axhline(0, color="k", lw=0.6)
    first = True
    for a, b in _runs(~rows):
        ax.axvspan(t[max(a - 1, 0)], t[b - 1], color="0.6", alpha=0.18, lw=0, zorder=0,
                   label=LEFT_OUT if first else None)
        first = False
    ax.set_xlim(t[0], t[-1])
    kept = err[rows]
    if kept.size and np.isfinite(kept).all():
        top = float(np.max(np.abs(kept))) or 1.0
        ax.set_ylim(-1.15 * top, 1.15 * top)


def _beyond(ax, t, n_valid):
    if n_valid < len(t):
        ax.axvspan(t[n_valid - 1], t[-1], color="0.6", alpha=0.18, lw=0, zorder=0, label=BEYOND_SHORT)


def _runs(mask) -> list[tuple[int, int]]:
    """[start, stop) of each run of True in ``mask``."""
    edges = np.flatnonzero(np.diff(np.concatenate(([0], mask.astype(np.int8), [0]))))
    return list(zip(edges[::2], edges[1::2]))


def uq_histograms(uq, nominal: dict) -> str:
    """A histogram of each headline output over the samples run; the nominal run marked."""
    names = uq.outputs
    cols = 3
    rows = (len(names) + cols - 1) // cols
    with matplotlib.rc_context(DETERMINISTIC):
        fig, axes = plt.subplots(rows, cols, figsize=(11, 2.4 * rows), squeeze=False, constrained_layout=True)
        for ax, name in zip(axes.ravel(), names):
            v = uq.run[name].to_numpy(dtype=float)
            v = v[np.isfinite(v)]
            if v.size:
                ax.hist(v, bins=min(30, max(5, int(np.sqrt(v.size)))), color="#4472C4", alpha=0.8)
            else:
                ax.text(0.5, 0.5, "no sample reached this event", ha="center", va="center", transform=ax.transAxes)
            if nominal.get(name) is not None:
                ax.axvline(nominal[name], color="#C00000", lw=1.2, label="this report's run")
                ax.legend(fontsize=6)
            what = column_label(name)
            ax.set_title(f"{what.rsplit(' (', 1)[0]} (n = {v.size})", fontsize=8)
            ax.set_xlabel(what, fontsize=7)
            ax.set_ylabel("Runs", fontsize=7)
            ax.grid(alpha=0.3)
        for ax in axes.ravel()[len(names):]:
            ax.set_visible(False)
        return svg_uri(fig)


def uq_bands(bands, channels, frame) -> str:
    """The 5-95 % and 25-75 % bands and the median of each channel, the nominal run over them."""
    with matplotlib.rc_context(DETERMINISTIC):
        fig, axes = plt.subplots(len(channels), 1, figsize=(9, 2.6 * len(channels)), squeeze=False, sharex=True,
                                 constrained_layout=True)
        t = bands["t"].to_numpy(dtype=float)
        n_valid = valid_rows(frame)
        for ax, ch in zip(axes[:, 0], channels):
            ax.fill_between(t, bands[f"{ch}_p5"], bands[f"{ch}_p95"], color="#4472C4", alpha=0.2, lw=0,
                            label="5-95 %")
            ax.fill_between(t, bands[f"{ch}_p25"], bands[f"{ch}_p75"], color="#4472C4", alpha=0.35, lw=0,
                            label="25-75 %")
            ax.plot(t, bands[f"{ch}_p50"], color="#1F3864", lw=1.2, label="median")
            if ch in frame:
                ax.plot(frame["t"].to_numpy()[:n_valid], frame[ch].to_numpy()[:n_valid], color="#C00000", lw=1,
                        ls="--", label="this report's run")
            ax.set_ylabel(label(ch, frame.attrs["model"]), fontsize=8)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7, ncol=4)
        if "runs_in_model" in bands:              # how many runs the bands are over, at each time
            twin = axes[0, 0].twinx()
            twin.step(t, bands["runs_in_model"], where="post", color="0.4", lw=0.9, ls="-.")
            twin.set_ylim(0, float(bands["runs_in_model"].max()) * 1.05)
            twin.set_ylabel("Runs within the model (dash-dot)", fontsize=7)
        axes[-1, 0].set_xlabel("Time (s); the bands are over the runs still within the paper's model")
        return svg_uri(fig)
