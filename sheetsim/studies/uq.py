"""Uncertainty propagation: every estimate's spread in the headline answer.

Samples the uncertain inputs (``uncertain.sample``), runs every sample through the batch
kernel (``executors.run_variants``: this process, local workers or Dask), and reports each
headline output's mean, sd and 5/50/95 percentiles, with refused samples (outside the
model's stability or validity checks) counted, never dropped silently.  Bands of roll,
pitch and roll rate against time come from the series of the first ``band_samples``
samples, up to where each run's model applies (``model_valid``).
"""
from __future__ import annotations

import importlib
import json
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .._version import __version__
from .. import csvtext
from ..engine import kernel_series, kernel_summaries, rows_of
from ..engine.variants import ColumnRows
from ..errors import SheetsimError
from ..outputs import atomic_write, check_output, write_table
from ..params import ParamSet
from .executors import run_variants
from .uncertain import Uncertain, columns_of, sample

if TYPE_CHECKING:
    import pandas as pd

HEADLINE_OUTPUTS = ("ramp_exit_time_s", "rear_exit_time_s", "roll_at_exit_deg", "roll_rate_at_exit_deg_s", "pitch_at_exit_deg",
                    "peak_roll_rate_on_ramp_deg_s", "ground_contact_time_s", "roll_at_contact_deg",
                    "pitch_at_contact_deg", "max_wheel_speed_m_s")
BAND_CHANNELS = ("roll_deg", "pitch_deg", "roll_rate_deg")
BAND_MARGIN = 32            # band runs made beyond --band-samples, for samples the study refuses
PERCENTILES = (5, 25, 50, 75, 95)


@dataclass
class UQResult:
    results: pd.DataFrame            # one row per sample: sample, refused, refused_reason, inputs, outputs
    stats: dict                      # output -> {"mean", "sd", "p5", "p50", "p95", "n"}
    bands: pd.DataFrame | None       # t, <ch>_p5 .. <ch>_p95
    meta: dict = field(default_factory=dict)
    csv_text: str | None = field(default=None, repr=False)   # ``results`` as CSV, made as the chunks came

    @property
    def refused(self) -> int:
        return int(self.results["refused"].sum())

    def to_json(self) -> dict:
        return {"samples": len(self.results), "refused": self.refused, "outputs": self.stats}


def run_uq(base: ParamSet, entries: list[Uncertain], samples: int, *, method: str = "sobol", seed: int | None = 0,
           band_samples: int = 256, outputs=HEADLINE_OUTPUTS, results_csv: bool = False, **run) -> UQResult:
    """``run`` goes to ``executors.run_variants`` (executor, workers, chunk, parts, resume, progress).
    Up to the last chunk the study is numpy arrays: its tables (pandas) are made after it.
    results_csv: also the results' CSV text (``csv_text``), each chunk's lines made as it comes
    back, while the others run, rather than after the last."""
    rows = sample(entries, samples, method, seed)
    text = _ResultsText(rows, columns_of(entries), outputs) if results_csv and isinstance(rows, ColumnRows) else None
    # the bands' runs while the workers run the study: the first samples, a few more than the
    # bands take in case some are refused (those that are come back all NaN), and the bands
    # of those that ran (kept if the study refuses the same ones)
    head, early = rows[:band_samples + BAND_MARGIN] if band_samples else [], {}

    def meanwhile():
        if head:
            early["series"] = series = kernel_series(base, head, _band_record(), on_invalid="refuse")
            early["chosen"] = chosen = np.flatnonzero(~np.isnan(series[:, 0, -1]))[:band_samples]
            if chosen.size == band_samples or len(head) == len(rows):
                early["bands"] = band_columns(base, [head[i] for i in chosen], series[chosen])
        importlib.import_module("pandas")           # the tables' library, loaded while the workers run
    table = run_variants(base, rows, meanwhile=meanwhile, kept=text and text.add, **run)
    import pandas as pd

    inputs = pd.DataFrame({name: rows.columns[name] for name in columns_of(entries)})
    results = pd.concat([pd.DataFrame({"sample": np.arange(len(rows)), "refused": table["refused"].to_numpy(),
                                       "refused_reason": table["refused_reason"].to_numpy()}),
                         inputs, table[list(outputs)]], axis=1)
    if len(rows) and int(results.refused.sum()) == len(rows):
        raise SheetsimError(f"every one of the {len(rows)} samples was refused, e.g. sample 0: "
                            f"{results.refused_reason.iloc[0]}; narrow the uncertain inputs so that the model "
                            "accepts them")
    ran = results.refused.to_numpy() == 0
    stats = {key: describe(table[key].to_numpy()[ran]) for key in outputs}
    bands = None
    if band_samples:
        chosen = np.flatnonzero(ran)[:band_samples]
        if "bands" in early and np.array_equal(chosen, early["chosen"]):
            bands = early["bands"]
        else:
            later = [rows[i] for i in chosen if i >= len(head)]          # more refused than the margin
            parts = [early["series"][chosen[chosen < len(head)]]] + (
                [kernel_series(base, later, _band_record())] if later else [])
            bands = band_columns(base, [rows[i] for i in chosen], _stacked(parts))
        bands = None if bands is None else pd.DataFrame(bands)
    meta = {"samples": len(rows), "refused": int(results.refused.sum()), "method": method, "seed": seed,
            "uncertain": {e.name: e.spec() for e in entries}, "vehicle": base.vehicle, "ramp": base.ramp,
            "band_samples": 0 if bands is None else min(band_samples, int((results.refused == 0).sum()))}
    meta["sheetsim_version"] = __version__
    return UQResult(results, stats, bands, meta, text and text.text())


class _ResultsText:
    """The results' CSV (``write_table``'s bytes of ``UQResult.results``), a chunk's lines at a
    time: sample, refused, refused_reason, the inputs, the outputs."""

    def __init__(self, rows: ColumnRows, inputs: list[str], outputs):
        self.rows, self.inputs, self.outputs, self.parts = rows, inputs, list(outputs), {}

    def add(self, first: int, chunk):
        n = len(chunk.refused)
        at = {key: k for k, key in enumerate(chunk.keys)}
        self.parts[first] = csvtext.rows_text(
            [np.arange(first, first + n), np.asarray(chunk.refused), list(chunk.reasons)]
            + [self.rows.columns[name][first:first + n] for name in self.inputs]
            + [chunk.values[:, at[key]] for key in self.outputs])

    def text(self) -> str:
        header = csvtext.header_text(["sample", "refused", "refused_reason", *self.inputs, *self.outputs])
        return "\n".join([header] + [self.parts[k] for k in sorted(self.parts) if self.parts[k]]) + "\n"


def describe(values) -> dict:
    """Mean, sd and percentiles of the finite values; ``n`` of them (an event that did not
    happen in a run is NaN there and not counted)."""
    import pandas as pd

    v = pd.to_numeric(pd.Series(values), errors="coerce").to_numpy(dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return {"mean": None, "sd": None, "p5": None, "p50": None, "p95": None, "n": 0}
    p5, p50, p95 = np.percentile(v, [5, 50, 95])
    return {"mean": float(v.mean()), "sd": float(v.std(ddof=1)) if v.size > 1 else 0.0, "p5": float(p5),
            "p50": float(p50), "p95": float(p95), "n": int(v.size)}


def _band_record(channels=BAND_CHANNELS) -> list[str]:
    return list(channels) + ["model_valid"]


def _stacked(parts: list[np.ndarray]) -> np.ndarray:
    """Series arrays one after the other, the shorter padded with NaN to the longest run."""
    rows = max(p.shape[1] for p in parts)
    return np.concatenate([np.pad(p, ((0, 0), (0, rows - p.shape[1]), (0, 0)), constant_values=np.nan)
                           for p in parts])


def band_columns(base: ParamSet, rows: list[dict], series: np.ndarray, channels=BAND_CHANNELS) -> dict | None:
    """The bands' columns (t, <ch>_p5 .. <ch>_p95, runs_in_model) from ``series``
    (``kernel_series`` of ``rows`` with ``_band_record``)."""
    if not rows:
        return None
    length = int(min(rows_of(r.get("t_end", base["t_end"]), r.get("dt", base["dt"])) for r in rows))
    # t is step * dt (the model's t column), as the first run has it
    out = {"t": np.arange(length, dtype=float) * float(rows[0].get("dt", base["dt"]))}
    valid = series[:, :length, -1] > 0              # NaN past a run's end: not valid
    for k, ch in enumerate(channels):
        stack = np.where(valid, series[:, :length, k], np.nan)
        for p, row in zip(PERCENTILES, nan_percentiles(stack, PERCENTILES)):
            out[f"{ch}_p{p}"] = row
    # the bands' population: past first ground contact runs leave it one by one, and the
    # median of those left is not the median of all (it falls as the early rollers leave)
    out["runs_in_model"] = valid.sum(axis=0).astype(float)
    return out


def nan_percentiles(stack: np.ndarray, percentiles) -> np.ndarray:
    """``np.nanpercentile(stack, percentiles, axis=0)`` (its linear method, to the bit) in
    one pass over the columns, where numpy's own loops over them one by one: sorted (NaN
    last), each column's values counted, numpy's index and interpolation."""
    ordered = np.sort(stack, axis=0)
    n = (~np.isnan(stack)).sum(axis=0)
    out = np.full((len(percentiles), stack.shape[1]), np.nan)
    has = n > 0
    for k, p in enumerate(percentiles):
        virtual = (n[has] - 1) * np.true_divide(p, 100)
        lower = np.floor(virtual)
        below = lower.astype(np.intp)
        above = np.minimum(below + 1, n[has] - 1)
        a = np.take_along_axis(ordered[:, has], below[None, :], axis=0)[0]
        b = np.take_along_axis(ordered[:, has], above[None, :], axis=0)[0]
        gamma = virtual - lower
        diff = b - a
        value = a + diff * gamma
        out[k, has] = np.where(gamma >= 0.5, b - diff * (1 - gamma), value)
    return out


def speed_for_roll_spread(base: ParamSet, entries: list[Uncertain], samples: int, target_deg: float, *,
                          method: str = "sobol", seed: int | None = 0, lo: float = 50.0, hi: float = 110.0) -> dict:
    """For each sample, the entry speed giving ``target_deg`` of roll at first contact
    (scan then Brent, as ``speed_for_roll``, on the batch kernel); its statistics, and the
    samples for which the target is out of reach counted."""
    import pandas as pd
    from scipy.optimize import brentq

    rows = sample(entries, samples, method, seed)
    speeds = np.linspace(lo, hi, 25)
    scan = kernel_summaries(base, [r | {"speed_kmh": float(v)} for r in rows for v in speeds], on_invalid="refuse")
    roll = scan["roll_at_contact_deg"].to_numpy(dtype=float).reshape(len(rows), len(speeds)) - target_deg
    found = []
    for i, r in enumerate(rows):
        g = roll[i]
        bracket = next((k for k in range(len(speeds) - 1)
                        if np.isfinite(g[k]) and np.isfinite(g[k + 1]) and g[k] * g[k + 1] <= 0), None)
        if bracket is None:
            found.append(math.nan)
            continue

        def f(v, r=r):
            value = kernel_summaries(base, [r | {"speed_kmh": float(v)}], on_invalid="refuse")
            x = float(value["roll_at_contact_deg"].iloc[0])
            return x - target_deg if math.isfinite(x) else math.nan

        found.append(speeds[bracket] if g[bracket] == 0 else brentq(f, speeds[bracket], speeds[bracket + 1], xtol=1e-3))
    values = pd.Series(found, dtype=float)
    return {"target_deg": target_deg, "speed_kmh": describe(values), "out_of_reach": int(values.isna().sum()),
            "samples": len(rows)}


RESULT_SUFFIXES = (".csv", ".parquet")


def check_results(path, force: bool = False):
    """(results, bands, meta) paths, refused before any sample runs when one cannot be
    written: a suffix other than .csv/.parquet, parquet without pyarrow, an existing file
    (unless ``force``), a missing or unwritable folder."""
    import importlib.util
    from pathlib import Path

    path = check_output(path, force, suffixes=RESULT_SUFFIXES)
    stem = path.with_suffix("")
    bands_path, meta_path = Path(f"{stem}.bands.csv"), Path(f"{stem}.meta.json")
    for extra in (bands_path, meta_path):
        check_output(extra, force)
    if path.suffix.lower() == ".parquet" and importlib.util.find_spec("pyarrow") is None:
        raise SheetsimError(f"{path}: writing parquet needs pyarrow (pip install 'sheetsim[parquet]'), "
                            "or write .csv")
    return path, bands_path, meta_path


def write_results(result: UQResult, path, force: bool = False) -> list:
    """RESULTS.(csv|parquet), with RESULTS.bands.csv (when there are bands) and
    RESULTS.meta.json beside it; the paths written, in that order."""
    from pathlib import Path

    path, bands_path, meta_path = check_results(path, force)
    new = [p for p in (path, bands_path, meta_path) if not p.exists()]
    written = []
    try:
        if path.suffix.lower() == ".parquet":
            atomic_write(path, lambda tmp: result.results.to_parquet(tmp, index=False))
        elif result.csv_text is not None:
            atomic_write(path, lambda tmp: Path(tmp).write_text(result.csv_text, encoding="utf-8", newline=""))
        else:
            write_table(path, result.results)
        written.append(path)
        if result.bands is not None:
            written.append(write_table(bands_path, result.bands))
        text = json.dumps(result.meta | {"outputs": result.stats}, indent=2, default=float) + "\n"
        written.append(atomic_write(meta_path, lambda tmp: Path(tmp).write_text(text)))
    except BaseException:            # a full disk at the second file: not half a set of results
        for p in written:
            if p in new:
                p.unlink(missing_ok=True)
        raise
    return written
