"""The fitted values' joint distribution, as ``sheetsim tune`` writes it into a tuned file:

    [fit]
    space = "log"                       # the space the fit worked in: ln(value)
    names = ["c_t_f", "k_t_f", "k_t_r"]
    value = [7942.0, 2.0e6, 2.5e5]      # the fitted values (the median of the distribution)
    log_sd = [0.011, 0.034, 0.012]      # headline standard errors of ln(value), widened
    log_sd_independent = [...]          # the same if the errors were independent row to row
    widening = [3.1, 2.8, 3.0]          # log_sd / log_sd_independent
    correlation = [[1, 0.8, -0.2], [0.8, 1, 0.1], [-0.2, 0.1, 1]]
    source = "tune to TEST: ..."

``read_fit(path)`` gives it back (None when the file has none), checked, every error naming
the file and line.  ``uq --init --params TUNED.toml`` turns it into one joint entry of the
``[uncertain]`` file, and ``run --budget`` propagates it as the calibration part.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ParamError
from .schema import PARAM_BY_NAME
from .toml import line_of, read_toml

SECTION = "fit"
_KEYS = ("space", "names", "value", "log_sd", "log_sd_independent", "widening", "correlation", "source")
_NEEDED = ("names", "value", "log_sd", "correlation")


@dataclass(frozen=True)
class FitBlock:
    names: tuple[str, ...]
    value: tuple[float, ...]
    log_sd: tuple[float, ...]
    correlation: tuple[tuple[float, ...], ...]
    log_sd_independent: tuple[float, ...] | None = None
    widening: tuple[float, ...] | None = None
    source: str = ""
    where: str = ""

    def covariance(self) -> np.ndarray:
        """Covariance of ln(value)."""
        sd = np.asarray(self.log_sd)
        return np.asarray(self.correlation) * np.outer(sd, sd)


def keys_problem(entry: dict, allowed, required) -> str:
    """"" when a TOML table holds only ``allowed`` keys and every ``required`` one; else
    "takes a, b; missing c; unknown d" (a joint entry's, a spread group's)."""
    unknown = sorted(set(entry) - set(allowed))
    missing = [k for k in required if k not in entry]
    if not (unknown or missing):
        return ""
    return (f"takes {', '.join(allowed)}" + (f"; missing {', '.join(missing)}" if missing else "")
            + (f"; unknown {', '.join(unknown)}" if unknown else ""))


def check_correlation(matrix, n: int, where: str, what: str = "correlation") -> np.ndarray:
    """A symmetric n x n matrix with a unit diagonal, entries in [-1, 1], positive
    semi-definite (a Cholesky factor exists after a rounding-size nudge)."""
    try:
        r = np.array(matrix, dtype=float)
    except (TypeError, ValueError):
        raise ParamError(f"{what} ({where}): expected {n} rows of {n} numbers") from None
    if r.shape != (n, n) or not np.isfinite(r).all():
        raise ParamError(f"{what} ({where}): expected {n} rows of {n} finite numbers, got shape "
                         f"{'x'.join(map(str, r.shape))}")
    if not np.allclose(r, r.T, atol=1e-9) or not np.allclose(np.diag(r), 1.0, atol=1e-9) or np.abs(r).max() > 1 + 1e-9:
        raise ParamError(f"{what} ({where}): expected a symmetric matrix with ones on the diagonal and every entry "
                         "between -1 and 1")
    if np.linalg.eigvalsh((r + r.T) / 2).min() < -1e-8:
        raise ParamError(f"{what} ({where}): not a correlation matrix (not positive semi-definite)")
    return (r + r.T) / 2


def cholesky(r: np.ndarray) -> np.ndarray:
    """Lower Cholesky factor of a correlation matrix; a singular one (|r| = 1, as for
    parameters the fit could not tell apart) is nudged by rounding size first."""
    try:
        return np.linalg.cholesky(r)
    except np.linalg.LinAlgError:
        return np.linalg.cholesky(r + 1e-10 * np.eye(len(r)))


def parse_fit(entry, where: str) -> FitBlock:
    if not isinstance(entry, dict):
        raise ParamError(f"[{SECTION}] ({where}): expected a table of names, value, log_sd, correlation")
    unknown = sorted(set(entry) - set(_KEYS))
    missing = [k for k in _NEEDED if k not in entry]
    if unknown or missing:
        raise ParamError(f"[{SECTION}] ({where}): takes {', '.join(_KEYS)}"
                         + (f"; missing {', '.join(missing)}" if missing else "")
                         + (f"; unknown {', '.join(unknown)}" if unknown else ""))
    if entry.get("space", "log") != "log":
        raise ParamError(f"[{SECTION}] ({where}): space = {entry['space']!r}, expected \"log\"")
    names = entry["names"]
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        raise ParamError(f"names ({where}): expected a list of parameter names in quotes")
    for n in names:
        if n not in PARAM_BY_NAME:
            raise ParamError(f"names ({where}): {n!r} is not a parameter")
    if len(set(names)) != len(names):
        raise ParamError(f"names ({where}): a parameter is named twice")
    k = len(names)

    def vector(key, positive):
        v = entry.get(key)
        if v is None:
            return None
        if (not isinstance(v, list) or len(v) != k
                or not all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in v)):
            raise ParamError(f"{key} ({where}): expected {k} finite numbers, one per name")
        if positive and not all(x > 0 for x in v):
            raise ParamError(f"{key} ({where}): expected numbers greater than 0")
        if not all(x >= 0 for x in v):
            raise ParamError(f"{key} ({where}): expected numbers of at least 0")
        return tuple(float(x) for x in v)

    value, log_sd = vector("value", True), vector("log_sd", False)
    r = check_correlation(entry["correlation"], k, where)
    return FitBlock(tuple(names), value, log_sd, tuple(map(tuple, r.tolist())),
                    vector("log_sd_independent", False), vector("widening", False), str(entry.get("source", "")), where)


def read_fit(path) -> FitBlock | None:
    """The ``[fit]`` block of a parameter file, or None when it has none."""
    path = Path(path)
    data = read_toml(path)
    if SECTION not in data:
        return None
    text = path.read_text(encoding="utf-8")
    match = next((i for i, line in enumerate(text.splitlines(), 1) if line.strip() == f"[{SECTION}]"), 0)
    block = parse_fit(data[SECTION], f"{path}:{match or line_of(text, SECTION)}")
    return block


def fit_toml(block: FitBlock) -> list[str]:
    """The ``[fit]`` section's lines."""
    def nums(v):
        return "[" + ", ".join(repr(float(x)) for x in v) + "]"

    lines = [f"[{SECTION}]",
             "# the fitted values' joint distribution (normal in ln(value)); 'sheetsim uq --init --params THIS.toml'",
             "# samples it with this correlation, 'sheetsim run --budget --params THIS.toml' propagates it",
             'space = "log"', f"names = {json.dumps(list(block.names))}", f"value = {nums(block.value)}",
             f"log_sd = {nums(block.log_sd)}"]
    if block.log_sd_independent is not None:
        lines.append(f"log_sd_independent = {nums(block.log_sd_independent)}   # if the errors were independent")
    if block.widening is not None:
        lines.append(f"widening = {nums(block.widening)}   # log_sd / log_sd_independent (correlated residuals)")
    lines.append("correlation = [" + ", ".join(nums(row) for row in block.correlation) + "]")
    if block.source:
        lines.append(f"source = {json.dumps(block.source, ensure_ascii=False)}")
    return lines
