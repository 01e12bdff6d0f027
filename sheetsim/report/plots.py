"""matplotlib figures: the paper's figure set (the same list the workbook charts use),
corridors, sweeps, tornado charts and tuning fits."""
from __future__ import annotations

import os
from pathlib import Path

import matplotlib

if not os.environ.get("MPLBACKEND"):
    matplotlib.use("Agg")            # headless unless the user chose a backend
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..compare import model_values  # noqa: E402  (--cfc-model: the model as it is compared)
from ..engine import summarize  # noqa: E402
from ..model import model_of  # noqa: E402
from ..model.labels import decimals, describe  # noqa: E402
from ..model.labels import label as words_label  # noqa: E402
from ..params import load_params  # noqa: E402
from ..outputs import FIGURE_SUFFIXES, atomic_write, check_output  # noqa: E402
from ..workbook.charts import BEYOND, chart_specs, rear_point_count  # noqa: E402

BEYOND_SHORT = "beyond the paper's model"


def valid_rows(frame) -> int:
    """The number of leading rows where the paper's model applies (``model_valid`` = 1; it
    only ever falls from 1 to 0, at the row after first ground contact with slide_on off)."""
    if "model_valid" not in frame:
        return len(frame)
    invalid = np.flatnonzero(frame["model_valid"].to_numpy() != 1)
    return len(frame) if invalid.size == 0 else int(invalid[0])


def _beyond(ax, t, n_valid, label=BEYOND_SHORT):
    """Shade the time after the last row where the paper's model applies."""
    if n_valid < len(t):
        ax.axvspan(t[n_valid - 1], t[-1], color="0.6", alpha=0.18, lw=0, zorder=0, label=label)
        ax.set_xlim(t[0], t[-1])


_DEFAULT_MODEL = []
STUDY_WORDS = {"t_offset": "Test time shift"}      # a study's own unknowns, not parameters


def column_label(name: str, frame=None) -> str:
    """A column, summary key or parameter in words with its unit (``labels.label``), from the
    frame's model or the default one."""
    return words_label(name, _model(frame))


def _model(frame=None):
    model = frame.attrs.get("model") if frame is not None else None
    if model is None:
        if not _DEFAULT_MODEL:
            _DEFAULT_MODEL.append(model_of(load_params("convertible")))
        model = _DEFAULT_MODEL[0]
    return model


def name_words(name: str, frame=None) -> str:
    """A parameter (or column) in words without its unit, for a tick or a bar: 'Front
    suspension stop stiffness', not ``k_t_f``; a name the model does not know (a joint
    entry's group, e.g. ``fit``) as the joint entry it is."""
    if name in STUDY_WORDS:
        return STUDY_WORDS[name]
    text = column_label(name, frame)
    description, unit = describe(name, _model(frame))
    if description is None:
        return f"{name} (joint entry)"
    suffix = f" ({unit})"
    return text[:-len(suffix)] if unit not in ("-", "") and text.endswith(suffix) else text


def series_label(column: str, name: str, frame) -> str:
    """A workbook chart's series name for a figure's legend: a raw column name ("roll", "vx")
    in words, a name already in words ("front left") as it is."""
    return name_words(column, frame) if name in {c.name for c in _model(frame).columns} else name


def tick_words(name: str, frame=None, width: int = 28) -> str:
    """``name_words`` wrapped for a tick: a long label on two lines rather than squeezing the
    plot."""
    import textwrap

    return textwrap.fill(name_words(name, frame), width)


def error_parts(value, unit: str) -> tuple[str, str]:
    """An error (RMS, peak) one decimal finer than its quantity, and the unit it is in: a
    length in mm (a suspension's RMS of 0.12 mm read "0.0001 m")."""
    if unit == "m":
        unit = "mm"
        value = None if value is None else value * 1000.0
    return ("no overlap" if value is None else f"{value:.{decimals(unit) + 1}f}"), unit


def error_words(value, unit: str) -> str:
    """``error_parts`` as one text: "0.12 mm"."""
    text, unit = error_parts(value, unit)
    return text if value is None or unit in ("-", "") else f"{text} {unit}"


def _beyond_note(fig, t, n_valid, what="The lines stop at first ground contact"):
    """The note under a figure whose lines stop at first ground contact, wrapped to the
    figure's width so it is never clipped."""
    import textwrap

    if n_valid < len(t):
        text = (f"Shaded: {BEYOND}. {what}, t = {t[n_valid - 1]:.3f} s (model_valid = 0 after it; "
                "--set slide_on=1 models the ground phase).")
        width = int(fig.get_figwidth() * 14)            # characters of 8 pt text per inch, with margins
        fig.supxlabel(textwrap.fill(text, width), fontsize=8)


def _events(ax, summary):
    for key, label, colour in (("ramp_exit_time_s", "ramp exit", "0.5"), ("ground_contact_time_s", "ground contact", "#C00000")):
        if summary and summary.get(key) is not None:
            ax.axvline(summary[key], color=colour, ls="--", lw=0.8, label=label)


# with yaw_on or friction_on the car turns and drifts (issue 31): two panels more
TURN_CHARTS = [("Yaw angle", "Angle (deg)", [("yaw_deg", "yaw (+ nose left)")]),
               ("Lateral position", "Y (m)", [("y", "c.g. Y (+ left)")])]


def turns(frame) -> bool:
    """Whether the run yaws or has tyre friction (its columns are 0 in every row otherwise)."""
    cols = [c for c in frame.columns if c == "yaw" or c.startswith("fric_f_")]
    return bool(cols) and bool(np.any(frame[cols].to_numpy() != 0))


def plot_run(frame, test=None, summary=None, title: str = ""):
    """The paper's figure set against time plus the rear cross-section filmstrip."""
    model = frame.attrs["model"]
    summary = summary or summarize(frame)
    specs = chart_specs(model) + (TURN_CHARTS if turns(frame) else [])
    fig, axes = plt.subplots((len(specs) + 2) // 2, 2, figsize=(13, 3.1 * ((len(specs) + 2) // 2)),
                             constrained_layout=True)
    axes = axes.ravel()
    t = frame["t"].to_numpy()
    n_valid = valid_rows(frame)          # the lines stop where the paper's model does
    for ax, (chart_title, y_title, series) in zip(axes, specs):
        for column, name in series:
            name = series_label(column, name, frame)
            y = frame[column].to_numpy()
            if test is not None and column in test.columns and test.attrs.get("cfc_model"):
                y, name = model_values(frame, test, column), f"{name} (CFC {test.attrs['cfc_model']:g})"
            line, = ax.plot(t[:n_valid], y[:n_valid], lw=1.2, label=name)
            if test is not None and column in test.columns:
                ax.plot(test["t"], test[column], ls=":", lw=1.4, color=line.get_color(), label=f"{name} (test)")
        _events(ax, summary)
        _beyond(ax, t, n_valid)
        ax.set_title(chart_title, fontsize=10)
        ax.set_xlabel("Time (s)")
        ax.set_ylabel(y_title)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
    ax = axes[len(specs)]
    _cross_section(ax, frame, summary, rear_point_count(model))
    for extra in axes[len(specs) + 1:]:
        extra.set_visible(False)
    if title:
        fig.suptitle(title)
    _beyond_note(fig, t, n_valid)
    return fig


def _cross_section(ax, frame, summary, n, frames=8):
    end = summary.get("ground_contact_time_s") or float(frame["t"].iloc[-1])
    t = frame["t"].to_numpy()
    for k, tf in enumerate(np.linspace(0, end, frames)):
        i = min(int(np.searchsorted(t, tf, side="right")) - 1, len(t) - 1)
        ys = [frame[f"rear_y_{p % n + 1}"].iloc[i] for p in range(n + 1)]
        zs = [frame[f"rear_z_{p % n + 1}"].iloc[i] for p in range(n + 1)]
        ax.plot(ys, zs, marker="o", ms=2, lw=1, color=plt.cm.viridis(k / (frames - 1)), label=f"t = {t[i]:.3f} s")
    ax.axhline(0, color="k", lw=0.8)
    ax.invert_xaxis()
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title("Rear cross-section up to first ground contact (from behind)", fontsize=10)
    ax.set_xlabel("Lateral position Y, + left (m)")
    ax.set_ylabel("Height (m)")
    ax.legend(fontsize=6, ncol=2)
    ax.grid(alpha=0.3)


def plot_corridor(envelope, channels=("roll_deg", "pitch_deg", "roll_rate_deg", "pitch_rate_deg"), label=""):
    fig, axes = plt.subplots(len(channels), 1, figsize=(8, 2.6 * len(channels)), sharex=True, constrained_layout=True)
    axes = np.atleast_1d(axes)
    t = envelope["t"].to_numpy()
    n_valid = valid_rows(envelope)       # 1 while every run of the corridor is within the paper's model
    for ax, ch in zip(axes, channels):
        ax.fill_between(envelope["t"], envelope[f"{ch}_min"], envelope[f"{ch}_max"], alpha=0.3,
                        label="corridor (every run)")
        ax.plot(envelope["t"], envelope[ch], lw=1.2, label="nominal")
        _beyond(ax, t, n_valid, f"{BEYOND_SHORT} (for some runs)")
        ax.set_ylabel(column_label(ch, envelope), fontsize=8)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[-1].set_xlabel("Time (s)")
    fig.suptitle(f"Corridor: {label}" if label else "Corridor", fontsize=11)
    _beyond_note(fig, t, n_valid, "The first run reaches first ground contact")
    return fig


def plot_sweep(table, name, outputs=("roll_at_contact_deg", "pitch_at_contact_deg")):
    fig, ax = plt.subplots(figsize=(7, 4), constrained_layout=True)
    for out in outputs:
        ax.plot(table[name], table[out].astype(float), marker="o", ms=3, label=column_label(out))
    ax.set_xlabel(column_label(name))
    units = {column_label(o).rsplit("(", 1)[-1].rstrip(")") for o in outputs}
    ax.set_ylabel(f"Value at the event ({units.pop()})" if len(units) == 1 else "Value")
    what = column_label(name)
    unit = what.rsplit("(", 1)[-1].rstrip(")") if what.endswith(")") else ""
    ax.set_title(f"Sweep: {what.rsplit(' (', 1)[0].lower()} from {table[name].min():g} to {table[name].max():g} "
                 f"{unit}, {len(table)} runs", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def plot_tornado(table, output="roll_at_contact_deg"):
    fig, ax = plt.subplots(figsize=(8.5, 0.5 * len(table) + 1.8), constrained_layout=True)
    nominal = float(table[f"{output}_nominal"].iloc[0])
    first = table.iloc[0]
    pct = 100 * (first["high_value"] / first["nominal_value"] - 1) if first["nominal_value"] else float("nan")
    for i, row in enumerate(table.itertuples()):
        lo, hi = getattr(row, f"{output}_low"), getattr(row, f"{output}_high")
        ax.barh(i, (lo or nominal) - nominal, left=nominal, color="#4472C4", label=f"-{pct:g} %" if i == 0 else None)
        ax.barh(i, (hi or nominal) - nominal, left=nominal, color="#ED7D31", label=f"+{pct:g} %" if i == 0 else None)
    ax.set_yticks(range(len(table)), [tick_words(n) for n in table["parameter"]], fontsize=8)
    ax.invert_yaxis()
    ax.axvline(nominal, color="k", lw=0.8)
    what = column_label(output)
    ax.set_xlabel(what)
    unit = what.rsplit("(", 1)[-1].rstrip(")") if what.endswith(")") else ""
    ax.set_title(f"{what.rsplit(' (', 1)[0]}: each parameter {pct:g} % down and up\n"
                 f"(nominal {nominal:.{decimals(unit)}f} {unit})", fontsize=9)
    ax.legend(title="parameter changed by", fontsize=8)
    ax.grid(alpha=0.3, axis="x")
    return fig


def plot_fit(frame, test, title="Fit to test data"):
    channels = list(test.columns[1:])
    fig, axes = plt.subplots(len(channels), 1, figsize=(8, 2.8 * len(channels)), sharex=True, constrained_layout=True)
    t = frame["t"].to_numpy()
    n_valid = valid_rows(frame)
    for ax, ch in zip(np.atleast_1d(axes), channels):
        ax.plot(t[:n_valid], frame[ch].to_numpy()[:n_valid], lw=2.0, alpha=0.8, label="model (tuned)", zorder=2)
        ax.plot(test["t"], test[ch], ls=":", lw=1.2, color="k", label="test", zorder=3)
        _beyond(ax, t, n_valid)
        ax.set_ylabel(column_label(ch, frame), fontsize=8)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(title)
    _beyond_note(fig, t, n_valid, "The model line stops at first ground contact")
    return fig


def plot_correlation(ax, names, correlation, title="Correlation of the fitted values"):
    """The correlation matrix as a heat map with its numbers; |r| > 0.95 (the pair cannot
    be told apart by the channels) in bold."""
    n = len(names)
    grid = np.array([[np.nan if correlation[a][b] is None else correlation[a][b] for b in names] for a in names])
    image = ax.imshow(grid, cmap="RdBu_r", vmin=-1, vmax=1)
    for i in range(n):
        for j in range(n):
            v = grid[i, j]
            ax.text(j, i, "-" if np.isnan(v) else f"{v:+.2f}", ha="center", va="center", fontsize=9,
                    fontweight="bold" if i != j and abs(v) > 0.95 else "normal",
                    color="white" if not np.isnan(v) and abs(v) > 0.6 else "black")
    words = [tick_words(x, width=22) for x in names]
    ax.set_xticks(range(n), words, rotation=45, ha="right", fontsize=8)
    ax.set_yticks(range(n), words, fontsize=8)
    ax.set_title(title, fontsize=10)
    return image


def plot_tune(result, frame, test, title=None):
    """A tuning: each compared channel (the test on the model's time base dotted over the
    tuned model, the window compared shaded outside) with its residual below it, and the
    fitted values' correlation matrix."""
    channels = result.channels
    fig = plt.figure(figsize=(13, max(3.6 * len(channels), 5.5)), constrained_layout=True)
    gs = fig.add_gridspec(2 * len(channels), 2, width_ratios=[2.3, 1], height_ratios=[3, 1] * len(channels))
    t = frame["t"].to_numpy()
    values = frame.to_numpy()            # (column access on the frame would deep-copy attrs)
    n_valid = valid_rows(frame)
    measured = test.to_numpy(dtype=float)
    test_t = measured[:, 0] + result.t_offset
    axes = []
    lo, hi = result.window
    for k, ch in enumerate(channels):
        ax = fig.add_subplot(gs[2 * k, 0], sharex=axes[0] if axes else None)
        ax_r = fig.add_subplot(gs[2 * k + 1, 0], sharex=ax)
        axes += [ax, ax_r]
        unit = result.units.get(ch, "")
        y_test = measured[:, list(test.columns).index(ch)]
        y_model = values[:, frame.columns.get_loc(ch)]
        # the model under, the test dotted over it in black: each stays visible where they meet
        ax.plot(t[:n_valid], y_model[:n_valid], lw=2.0, color="#4472C4", alpha=0.8, label="model (tuned)", zorder=2)
        ax.plot(test_t, y_test, ls=":", lw=1.2, color="k", label="test" + (
            f" (shifted {result.t_offset * 1000:+.1f} ms)" if result.t_offset else ""), zorder=3)
        inside = (t >= max(lo, test_t[0])) & (t <= min(hi, test_t[-1])) & (np.arange(len(t)) < n_valid)
        residual = np.full(t.shape, np.nan)
        residual[inside] = y_model[inside] - np.interp(t[inside], test_t, y_test)
        ax_r.plot(t, residual, lw=0.9, color="#C00000")
        ax_r.axhline(0, color="k", lw=0.6)
        ax_r.set_ylabel(f"model - test\n({unit})", fontsize=7)
        for a_ in (ax, ax_r):
            for a, b in ((min(t[0], test_t[0]), lo), (hi, max(t[-1], test_t[-1]))):
                if b > a:
                    a_.axvspan(a, b, color="0.6", alpha=0.15, lw=0, zorder=0)
            a_.grid(alpha=0.3)
        ax.set_ylabel(column_label(ch, frame), fontsize=8)
        ax.set_title(f"{column_label(ch, frame)}: residual RMS {error_words(result.residual_rms[ch], unit)}",
                     fontsize=9)
        ax.legend(fontsize=8)
        ax.tick_params(labelbottom=False)
    axes[-1].set_xlabel("Time (s); shaded: outside the window compared")
    names = list(result.fitted)
    ax = fig.add_subplot(gs[:, 1])
    plot_correlation(ax, names, result.correlation)
    lines = []
    for n in names:
        ci = result.ci95.get(n)
        lines.append(f"{name_words(n)} = {result.fitted[n]:.4g}  "
                     + (f"[{ci[0]:.4g}, {ci[1]:.4g}]" if ci else "(not determined)"))
    ax.set_xlabel("fitted, 95 % interval:\n" + "\n".join(lines), fontsize=8)
    fig.suptitle(title or f"Tuned to {result.test_name}")
    return fig


def save(fig, path, force: bool = False) -> Path:
    """Write a figure (format from the suffix: .png, .svg, .pdf) atomically."""
    path = check_output(path, force, FIGURE_SUFFIXES)
    suffix = path.suffix.lower()
    try:
        return atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=120, format=suffix[1:],
                                                           metadata={"Date": None} if suffix in (".svg", ".pdf") else None))
    finally:
        plt.close(fig)
