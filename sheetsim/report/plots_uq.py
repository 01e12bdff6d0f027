"""Figures of the uncertainty and global-sensitivity studies (matplotlib): headline
histograms with their percentiles, bands against time, and index bars with intervals."""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..studies.uq import BAND_CHANNELS  # noqa: E402

_UNITS = {"roll_deg": "deg", "pitch_deg": "deg", "roll_rate_deg": "deg/s"}


def plot_uq(result, outputs=("roll_at_contact_deg", "pitch_at_contact_deg", "ground_contact_time_s")):
    """Histograms of the headline outputs (5/50/95 % marked) over the bands of roll, pitch
    and roll rate against time."""
    bands = result.bands
    rows = len(BAND_CHANNELS) if bands is not None else 0
    fig = plt.figure(figsize=(10, 2.8 * (1 + rows)), constrained_layout=True)
    grid = fig.add_gridspec(1 + rows, len(outputs))
    ok = result.results[result.results.refused == 0]
    for k, key in enumerate(outputs):
        ax = fig.add_subplot(grid[0, k])
        v = ok[key].to_numpy(dtype=float)
        v = v[np.isfinite(v)]
        if v.size:
            ax.hist(v, bins=min(40, max(5, v.size // 10)), color="#4472C4", alpha=0.8)
            for p, style in ((5, ":"), (50, "-"), (95, ":")):
                ax.axvline(np.percentile(v, p), color="k", ls=style, lw=0.9)
        ax.set_title(f"{key}\n{v.size} runs, {result.refused} refused", fontsize=8)
        ax.grid(alpha=0.3)
    if bands is not None:
        t = bands["t"].to_numpy()
        for j, ch in enumerate(BAND_CHANNELS):
            ax = fig.add_subplot(grid[1 + j, :])
            ax.fill_between(t, bands[f"{ch}_p5"], bands[f"{ch}_p95"], color="#4472C4", alpha=0.2, label="5-95 %")
            ax.fill_between(t, bands[f"{ch}_p25"], bands[f"{ch}_p75"], color="#4472C4", alpha=0.4, label="25-75 %")
            ax.plot(t, bands[f"{ch}_p50"], color="#C00000", lw=1.2, label="median")
            ax.set_ylabel(f"{ch} ({_UNITS[ch]})")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8, loc="upper left")
        ax.set_xlabel("Time (s); each run counted while the paper's model applies")
    return fig


def plot_indices(indices: dict, method: str = "sobol"):
    """One panel per output: first-order and total Sobol' indices (or Morris mu*) with
    their 95 % intervals."""
    keys = list(indices)
    fig, axes = plt.subplots(1, len(keys), figsize=(4.2 * len(keys), 0.5 * len(next(iter(indices.values()))) + 2),
                             constrained_layout=True, squeeze=False)
    for ax, key in zip(axes[0], keys):
        names = list(indices[key])
        y = np.arange(len(names))
        if method == "sobol":
            for off, (s, c, label) in zip((-0.2, 0.2), (("S1", "S1_conf", "first order"), ("ST", "ST_conf", "total"))):
                ax.barh(y + off, [indices[key][n][s] for n in names], height=0.38,
                        xerr=[indices[key][n][c] for n in names], capsize=2, label=label)
            ax.set_xlim(left=min(0, ax.get_xlim()[0]))
        else:
            ax.barh(y, [indices[key][n]["mu_star"] for n in names], xerr=[indices[key][n]["mu_star_conf"] for n in names],
                    capsize=2, label="mu*")
        ax.set_yticks(y, names, fontsize=8)
        ax.invert_yaxis()
        ax.set_title(key, fontsize=9)
        ax.grid(alpha=0.3, axis="x")
        ax.legend(fontsize=8)
    return fig
