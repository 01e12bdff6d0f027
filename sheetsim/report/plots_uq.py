"""Figures of the uncertainty and global-sensitivity studies (matplotlib): headline
histograms with their percentiles, bands against time, and index bars with intervals."""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..studies.uq import BAND_CHANNELS  # noqa: E402
from .plots import column_label, tick_words  # noqa: E402


def plot_uq(result, outputs=("roll_at_contact_deg", "pitch_at_contact_deg", "ground_contact_time_s")):
    """Histograms of the headline outputs (5/50/95 % marked) over the bands of roll, pitch
    and roll rate against time."""
    bands = result.bands
    rows = len(BAND_CHANNELS) if bands is not None else 0
    count = bands is not None and "runs_in_model" in bands
    fig = plt.figure(figsize=(10, 2.8 * (1 + rows) + (1.4 if count else 0)), constrained_layout=True)
    grid = fig.add_gridspec(1 + rows + int(count), len(outputs),
                            height_ratios=[1] * (1 + rows) + ([0.5] if count else []))
    ok = result.results[result.results.refused == 0]
    for k, key in enumerate(outputs):
        ax = fig.add_subplot(grid[0, k])
        v = ok[key].to_numpy(dtype=float)
        v = v[np.isfinite(v)]
        if v.size:
            ax.hist(v, bins=min(40, max(5, v.size // 10)), color="#4472C4", alpha=0.8)
            for p, style in ((5, ":"), (50, "-"), (95, ":")):
                ax.axvline(np.percentile(v, p), color="k", ls=style, lw=0.9)
        what = column_label(key)
        ax.set_title(f"{what.rsplit(' (', 1)[0]}\n{v.size} runs, {result.refused} refused; 5, 50, 95 % marked",
                     fontsize=8)
        ax.set_xlabel(what, fontsize=8)
        ax.set_ylabel("Runs", fontsize=8)
        ax.grid(alpha=0.3)
    if bands is not None:
        t = bands["t"].to_numpy()
        for j, ch in enumerate(BAND_CHANNELS):
            ax = fig.add_subplot(grid[1 + j, :])
            ax.fill_between(t, bands[f"{ch}_p5"], bands[f"{ch}_p95"], color="#4472C4", alpha=0.2, label="5-95 %")
            ax.fill_between(t, bands[f"{ch}_p25"], bands[f"{ch}_p75"], color="#4472C4", alpha=0.4, label="25-75 %")
            ax.plot(t, bands[f"{ch}_p50"], color="#C00000", lw=1.2, label="median")
            ax.set_ylabel(column_label(ch), fontsize=8)
            ax.set_xlim(t[0], t[-1])
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8, loc="upper left")
        if count:
            n_runs = int(bands["runs_in_model"].max())
            ax = fig.add_subplot(grid[1 + rows, :], sharex=ax)
            ax.step(t, bands["runs_in_model"], where="post", color="0.3", lw=1.2)
            ax.set_ylim(0, n_runs * 1.05)
            ax.set_ylabel("Runs", fontsize=8)
            ax.set_title("Runs still within the paper's model (before first ground contact): the bands above are "
                         "over these, so the median shifts as runs leave", fontsize=8)
            ax.grid(alpha=0.3)
        ax.set_xlabel("Time (s); each run counted while the paper's model applies")
    return fig


def plot_indices(indices: dict, method: str = "sobol", caveat: str | None = None):
    """One panel per output: first-order and total Sobol' indices (or Morris mu*) with
    their 95 % intervals; ``caveat`` (``studies.sobol_caveats``) printed under them, so the
    figure says what the command line warned."""
    keys = list(indices)
    fig, axes = plt.subplots(1, len(keys), figsize=(4.2 * len(keys), 0.5 * len(next(iter(indices.values()))) + 2),
                             constrained_layout=True, squeeze=False)
    for ax, key in zip(axes[0], keys):
        # largest first: total index (Sobol') or mu* (Morris)
        rank = "ST" if method == "sobol" else "mu_star"
        names = sorted(indices[key], key=lambda n: -np.nan_to_num(indices[key][n][rank], nan=-np.inf))
        y = np.arange(len(names))
        if method == "sobol":
            for off, (s, c, label) in zip((-0.2, 0.2), (("S1", "S1_conf", "first order"), ("ST", "ST_conf", "total"))):
                ax.barh(y + off, [indices[key][n][s] for n in names], height=0.38,
                        xerr=[indices[key][n][c] for n in names], capsize=2, label=label)
            ax.set_xlim(left=min(0, ax.get_xlim()[0]))
            ax.set_xlabel("Sobol' index: share of the output's variance", fontsize=8)
        else:
            bars = ax.barh(y, [indices[key][n]["mu_star"] for n in names],
                           xerr=[indices[key][n]["mu_star_conf"] for n in names], capsize=2, label="mu*")
            ax.bar_label(bars, fmt="%.3g", fontsize=6, padding=3)
            unit = column_label(key).rsplit("(", 1)[-1].rstrip(")")
            ax.set_xlabel(f"Morris mu*: mean absolute elementary effect ({unit})", fontsize=8)
        ax.set_yticks(y, [tick_words(n) for n in names], fontsize=8)
        ax.invert_yaxis()
        ax.set_title(column_label(key), fontsize=9)
        ax.grid(alpha=0.3, axis="x")
        ax.legend(fontsize=8)
    fig.suptitle(("Sobol' indices, first order and total, with 95 % intervals" if method == "sobol" else
                  "Morris screening: mu* with 95 % intervals") + ", largest first", fontsize=10)
    if caveat:
        import textwrap

        fig.supxlabel(textwrap.fill(f"Not to be trusted: {caveat}", int(fig.get_figwidth() * 14)), fontsize=8,
                      color="#C00000")
    return fig
