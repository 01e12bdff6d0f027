"""Uncertainty results (written by ``sheetsim uq``) read for the report.

The contract: ``RESULTS.csv`` (or ``.parquet``) holds one row per sample: ``sample``
(0..N-1), ``refused`` (0/1: outside the model's validity or stability limits, not run),
``refused_reason`` (text, empty when run), one column per uncertain parameter (the sampled
values), then the headline outputs (NaN where the event did not happen or the sample was
refused).  Optional sidecars with the same stem: ``RESULTS.bands.csv`` (column ``t``, then
``<channel>_p5, _p25, _p50, _p75, _p95`` for roll_deg, pitch_deg, roll_rate_deg) and
``RESULTS.meta.json`` (samples, refused, method, seed, uncertain distributions, vehicle,
ramp, sheetsim_version).

Spreads are taken over the samples that were run and where the event happened: mean,
sample standard deviation (ddof = 1), and the 5th/50th/95th percentiles with numpy's
default (linear) interpolation.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import SheetsimError
from ..params import PARAM_BY_NAME
from ..params.paramset import unknown_message

OUTPUTS = ("ramp_exit_time_s", "rear_exit_time_s", "roll_at_exit_deg", "roll_rate_at_exit_deg_s",
           "peak_roll_rate_on_ramp_deg_s", "ground_contact_time_s", "roll_at_contact_deg", "pitch_at_contact_deg",
           "max_wheel_speed_m_s")
BAND_CHANNELS = ("roll_deg", "pitch_deg", "roll_rate_deg")
PERCENTILES = (5, 25, 50, 75, 95)
FIXED = ("sample", "refused", "refused_reason")


@dataclass
class UQResults:
    path: Path
    samples: pd.DataFrame
    params: list[str]                       # the uncertain parameters (sampled inputs)
    outputs: list[str]                      # headline outputs present
    bands: pd.DataFrame | None = None
    bands_path: Path | None = None
    meta: dict | None = None
    meta_path: Path | None = None
    warnings: list[str] = field(default_factory=list)

    @property
    def files(self) -> list[Path]:
        return [p for p in (self.path, self.bands_path, self.meta_path) if p is not None]

    @property
    def run(self) -> pd.DataFrame:
        """The samples that were run (not refused)."""
        return self.samples[self.samples["refused"] == 0]

    def refused_reasons(self) -> dict[str, int]:
        refused = self.samples[self.samples["refused"] == 1]
        reasons = refused["refused_reason"].fillna("").astype(str).str.strip().replace("", "(no reason given)")
        return {k: int(v) for k, v in sorted(reasons.value_counts().items(), key=lambda kv: (-kv[1], kv[0]))}

    def spreads(self) -> list[dict]:
        """Per output: n (samples run where the event happened), mean, sd, p5, p50, p95."""
        out = []
        for name in self.outputs:
            v = self.run[name].to_numpy(dtype=float)
            v = v[np.isfinite(v)]
            row = {"output": name, "n": int(v.size), "mean": None, "sd": None, "p5": None, "p50": None, "p95": None}
            if v.size:
                p5, p50, p95 = np.percentile(v, [5, 50, 95])
                row.update(mean=float(np.mean(v)), sd=float(np.std(v, ddof=1)) if v.size > 1 else None,
                           p5=float(p5), p50=float(p50), p95=float(p95))
            out.append(row)
        return out


def sidecar(path: Path, suffix: str) -> Path:
    """RESULTS.csv -> RESULTS.bands.csv / RESULTS.meta.json."""
    return path.with_name(path.stem + suffix)


def read_uq(path, known_outputs=None) -> UQResults:
    """Read and check RESULTS (and its sidecars when present); every problem is a
    one-line SheetsimError naming the file and column."""
    path = Path(path)
    table = _read_table(path)
    cols = list(table.columns)
    missing = [c for c in FIXED + OUTPUTS if c not in cols]
    if missing:
        raise SheetsimError(f"{path}: --uq results lack the column{'s' if len(missing) > 1 else ''} "
                            f"{', '.join(missing)} (expected sample, refused, refused_reason, the uncertain "
                            f"parameters, then {', '.join(OUTPUTS)})")
    known_outputs = set(known_outputs or ()) | set(OUTPUTS)
    outputs = [c for c in cols if c in known_outputs]
    params = []
    for c in cols:
        if c in FIXED or c in known_outputs:
            continue
        if c not in PARAM_BY_NAME:
            raise SheetsimError(f"{path}: column {c!r} is neither a parameter nor a headline output "
                                f"({unknown_message('parameter', c, PARAM_BY_NAME)})")
        params.append(c)
    n = len(table)
    if n == 0:
        raise SheetsimError(f"{path}: no samples (expected one row per sample)")
    sample = _numeric(table, "sample", path)
    if not np.array_equal(sample, np.arange(n)):
        raise SheetsimError(f"{path}: column sample must count 0..{n - 1} in order, one row per sample")
    refused = _numeric(table, "refused", path)
    bad = np.flatnonzero(~np.isin(refused, (0.0, 1.0)))
    if bad.size:
        shown = _show(table["refused"].iloc[bad[0]])
        raise SheetsimError(f"{path}: row {bad[0] + 2} refused = {shown}; expected 0 or 1")
    table["refused"] = refused.astype(int)
    table["refused_reason"] = table["refused_reason"].fillna("").astype(str)
    for c in params + outputs:
        table[c] = _numeric(table, c, path, nan_ok=True)
    res = UQResults(path, table, params, outputs)
    bands_path = sidecar(path, ".bands.csv")
    if bands_path.exists():
        res.bands, res.bands_path = _read_bands(bands_path), bands_path
    meta_path = sidecar(path, ".meta.json")
    if meta_path.exists():
        res.meta, res.meta_path = _read_meta(meta_path), meta_path
        _check_meta(res)
    return res


def _read_table(path: Path) -> pd.DataFrame:
    if not path.exists():
        raise SheetsimError(f"--uq {path}: no such file")
    suffix = path.suffix.lower()
    if suffix == ".parquet":
        import importlib.util

        if importlib.util.find_spec("pyarrow") is None:
            raise SheetsimError(f"--uq {path}: reading .parquet needs pyarrow (pip install 'sheetsim[parquet]'), "
                                "or give the .csv results")
        try:
            return pd.read_parquet(path)
        except Exception as exc:            # pyarrow's own error types
            raise SheetsimError(f"--uq {path}: not a readable parquet file ({exc})") from None
    if suffix != ".csv":
        raise SheetsimError(f"--uq {path}: expected uncertainty results as .csv or .parquet")
    try:
        return pd.read_csv(path, keep_default_na=False, na_values=["", "nan", "NaN", "NA"],
                           dtype={"refused_reason": str})
    except (pd.errors.ParserError, UnicodeDecodeError, pd.errors.EmptyDataError) as exc:
        raise SheetsimError(f"--uq {path}: not a readable CSV file ({str(exc).splitlines()[0]})") from None


def _numeric(table, column, path, nan_ok=False) -> np.ndarray:
    values = pd.to_numeric(table[column], errors="coerce").to_numpy(dtype=float)
    raw = table[column]
    bad = np.flatnonzero(np.isnan(values) & raw.notna().to_numpy()) if nan_ok else np.flatnonzero(~np.isfinite(values))
    if bad.size:
        want = "a number or NaN" if nan_ok else "a finite number"
        raise SheetsimError(f"{path}: row {bad[0] + 2} column {column} = {_show(raw.iloc[bad[0]])}; expected {want}")
    return values


def _show(v) -> str:
    return repr(v) if isinstance(v, str) else str(v)


def _read_bands(path: Path) -> pd.DataFrame:
    try:
        bands = pd.read_csv(path)
    except (pd.errors.ParserError, UnicodeDecodeError, pd.errors.EmptyDataError) as exc:
        raise SheetsimError(f"{path}: not a readable CSV file ({str(exc).splitlines()[0]})") from None
    if "t" not in bands.columns:
        raise SheetsimError(f"{path}: the bands file needs a column t (time, s)")
    for ch in BAND_CHANNELS:
        have = [f"{ch}_p{p}" for p in PERCENTILES if f"{ch}_p{p}" in bands.columns]
        if have and len(have) != len(PERCENTILES):
            lack = [f"{ch}_p{p}" for p in PERCENTILES if f"{ch}_p{p}" not in bands.columns]
            raise SheetsimError(f"{path}: channel {ch} lacks {', '.join(lack)}")
    if not any(f"{ch}_p50" in bands.columns for ch in BAND_CHANNELS):
        raise SheetsimError(f"{path}: no band columns (expected e.g. roll_deg_p5 ... roll_deg_p95)")
    for c in bands.columns:
        bands[c] = pd.to_numeric(bands[c], errors="coerce")
    t = bands["t"].to_numpy(dtype=float)
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise SheetsimError(f"{path}: column t must be finite and increasing")
    return bands


def band_channels(bands: pd.DataFrame) -> list[str]:
    return [ch for ch in BAND_CHANNELS if f"{ch}_p50" in bands.columns]


def _read_meta(path: Path) -> dict:
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise SheetsimError(f"{path}: not valid JSON ({exc})") from None
    if not isinstance(meta, dict):
        raise SheetsimError(f"{path}: expected a JSON object {{\"samples\": N, ...}}")
    return meta


def _check_meta(res: UQResults):
    """Disagreements between the sidecar and the table become warnings in the report."""
    meta, n = res.meta, len(res.samples)
    k = int(res.samples["refused"].sum())
    if "samples" in meta and meta["samples"] != n:
        res.warnings.append(f"{res.meta_path.name} says {meta['samples']} samples; {res.path.name} has {n} rows")
    if "refused" in meta and meta["refused"] != k:
        res.warnings.append(f"{res.meta_path.name} says {meta['refused']} refused; {res.path.name} marks {k}")
    for group, spec in (meta.get("uncertain") or {}).items():
        members = spec.get("names", [group]) if isinstance(spec, dict) else [group]      # a joint entry: several
        for name in members:
            if name not in res.params:
                res.warnings.append(f"{res.meta_path.name} lists {name} as uncertain; {res.path.name} has no column "
                                    "for it")


def describe_dist(spec) -> str:
    """A distribution spec from the meta file as one short line."""
    if not isinstance(spec, dict):
        return str(spec)
    if spec.get("dist") == "joint_lognormal":
        names = spec.get("names", [])
        return (f"joint lognormal of {', '.join(names)} (sd of ln {', '.join(_short(v) for v in spec.get('sigma', []))}"
                ", correlated: the fit's covariance)")
    parts = [str(spec.get("dist", spec.get("type", "")))]
    parts += [f"{k} {_short(v)}" for k, v in spec.items() if k not in ("dist", "type")]
    return ", ".join(p for p in parts if p)


def joint_members(dists: dict) -> dict[str, str]:
    """{parameter: its distribution in words} for each parameter of a joint entry of the meta
    file's ``uncertain`` (keyed by the group's name, not the parameter's): its median, sd of
    ln and its correlation with the others."""
    out = {}
    for group, spec in dists.items():
        if not isinstance(spec, dict) or "names" not in spec:
            continue
        names = list(spec["names"])
        median, sigma, corr = spec.get("median", []), spec.get("sigma", []), spec.get("correlation", [])
        for j, name in enumerate(names):
            parts = [f"joint {str(spec.get('dist', '')).replace('joint_', '')} ({group})"]
            if j < len(median):
                parts.append(f"median {_short(float(median[j]))}")
            if j < len(sigma):
                parts.append(f"sd of ln {_short(float(sigma[j]))}")
            row = corr[j] if j < len(corr) else []
            with_others = [f"{float(row[k]):+.2f} with {other}" for k, other in enumerate(names)
                           if k != j and k < len(row)]
            if with_others:
                parts.append("r " + ", ".join(with_others))
            out[name] = ", ".join(parts)
    return out


def _short(v) -> str:
    if isinstance(v, float) and math.isfinite(v):
        return f"{v:.6g}"
    return json.dumps(v) if isinstance(v, (list, dict)) else str(v)
