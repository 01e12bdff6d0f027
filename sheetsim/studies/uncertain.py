"""Uncertain inputs as data: a TOML file with one distribution per parameter, sampled with
scrambled Sobol' points by default (``sobol_points``: scipy.stats.qmc's, without importing
it) and mapped through the marginals' quantiles (``marginals``: scipy.stats', the same bits).

    [uncertain]
    I_pitch = { pct = 15 }                                   # uniform +-15 % around the base value
    mass    = { dist = "normal", mean = 1380, sd = 20 }      # optionally low/high: truncated
    h_cg    = { dist = "triangular", low = 0.22, mode = 0.25, high = 0.30 }
    c_t_f   = { dist = "uniform", low = 5000, high = 12000 }
    k_t_f   = { dist = "lognormal", median = 2e6, sigma = 0.4 }   # sigma of ln(value)

Every entry may carry ``source = "..."`` (why this spread).  Parameters that vary together
(the values a tuning fitted) are one joint entry named for their group (``studies.joint``):

    [uncertain.fit]
    dist = "joint_lognormal"
    names = ["c_t_f", "k_t_f", "k_t_r"]
    median = [7942.0, 2.0e6, 2.5e5]
    sigma = [0.011, 0.034, 0.012]
    correlation = [[1, 0.8, -0.2], [0.8, 1, 0.1], [-0.2, 0.1, 1]]

Errors name the file, line and parameter.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..engine.variants import ColumnRows
from ..errors import SheetsimError
from ..params import PARAM_BY_NAME, ParamSet
from ..params.paramset import unknown_message
from ..params.toml import line_of, read_toml
from . import marginals
from .joint import Joint, is_joint, parse_joint
from .sobol_points import scrambled_sobol

DISTS = ("uniform", "normal", "triangular", "lognormal")
_KEYS = {"uniform": ("low", "high"), "normal": ("mean", "sd"), "triangular": ("low", "mode", "high"),
         "lognormal": ("median", "sigma")}
_OPTIONAL = {"normal": ("low", "high"), "lognormal": (), "uniform": (), "triangular": ()}
METHODS = ("sobol", "lhs", "random")


@dataclass(frozen=True)
class Uncertain:
    """One parameter's distribution (its quantile function in ``marginal``)."""

    name: str
    dist: str
    args: dict
    source: str = ""
    where: str = ""
    marginal: marginals.Marginal = field(default=None, compare=False, repr=False)

    def ppf(self, u):
        return self.marginal.ppf(u)

    def spec(self) -> dict:
        return {"dist": self.dist, **self.args}


def load_uncertain(path, base: ParamSet) -> list[Uncertain]:
    """The ``[uncertain]`` entries of a TOML file, checked against the base parameters."""
    path = Path(path)
    if not path.exists():
        raise SheetsimError(f"{path}: no such file")
    data = read_toml(path)
    text = path.read_text(encoding="utf-8")
    table = data.get("uncertain")
    if not isinstance(table, dict) or not table:
        raise SheetsimError(f"{path}: expected an [uncertain] section with one entry per parameter, "
                            "e.g. I_pitch = { pct = 15 }")
    entries, seen = [], {}
    for name, entry in table.items():
        where = f"{path}:{line_of(text, name) or _table_line(text, name)}"
        e = parse_joint(name, entry, base, where) if is_joint(entry) else parse_entry(name, entry, base, where)
        for n in getattr(e, "names", (e.name,)):
            if n in seen:
                raise SheetsimError(f"{n} ({where}): already uncertain in {seen[n]}; give each parameter one spread")
            seen[n] = f"{name} ({where})"
        entries.append(e)
    return entries


def _table_line(text: str, name: str) -> int:
    """The line of an ``[uncertain.NAME]`` header."""
    for i, line in enumerate(text.splitlines(), 1):
        if line.strip().replace(" ", "") == f"[uncertain.{name}]":
            return i
    return 0


def input_count(entries) -> int:
    """The uncertain inputs as every command counts them: one per entry of the file (a joint
    entry, such as a fit's correlated values, is one input however many parameters it holds)."""
    return len(entries)


def columns_of(entries) -> list[str]:
    """The sampled parameters, in the design's column order (a joint entry gives several)."""
    return [n for e in entries for n in getattr(e, "names", (e.name,))]


def transform(entries, u: np.ndarray) -> dict[str, np.ndarray]:
    """The design's uniforms (n x columns) as parameter values: each marginal through its
    quantile function, each joint entry through the normal quantile and its Cholesky factor."""
    out, k = {}, 0
    for e in entries:
        if isinstance(e, Joint):
            out.update(e.transform(u[:, k:k + e.dim]))
            k += e.dim
        else:
            out[e.name] = np.asarray(e.ppf(u[:, k]), dtype=float)
            k += 1
    return out


def parse_entry(name: str, entry, base: ParamSet, where: str) -> Uncertain:
    if name not in PARAM_BY_NAME:
        raise SheetsimError(unknown_message("parameter", name, PARAM_BY_NAME) + f" ({where})")
    rule = PARAM_BY_NAME[name].rule
    if rule in ("switch", "side", "choice"):
        raise SheetsimError(f"{name} ({where}): a {rule} is not a continuous parameter and cannot be uncertain")
    if not isinstance(entry, dict):
        raise SheetsimError(f"{name} ({where}): expected {{ dist = \"uniform\", low = ..., high = ... }} or {{ pct = 10 }}")
    source = str(entry.get("source", ""))
    entry = {k: v for k, v in entry.items() if k != "source"}
    if "pct" in entry:
        if set(entry) != {"pct"}:
            raise SheetsimError(f"{name} ({where}): pct stands alone (uniform +-pct % around the base value)")
        pct = _number(name, "pct", entry["pct"], where)
        if not 0 < pct < 100:
            raise SheetsimError(f"{name} ({where}): pct = {pct:g}, expected between 0 and 100")
        value = base[name]
        if value == 0:
            raise SheetsimError(f"{name} ({where}): the base value is 0, so a percentage spread is empty; "
                                "give dist = \"uniform\", low = ..., high = ...")
        lo, hi = sorted((value * (1 - pct / 100), value * (1 + pct / 100)))
        dist, args = "uniform", {"low": lo, "high": hi, "pct": pct}
    else:
        dist = entry.get("dist")
        if dist not in DISTS:
            raise SheetsimError(f"{name} ({where}): dist = {dist!r}, expected one of {', '.join(DISTS)} (or pct = ...)")
        need, optional = _KEYS[dist], _OPTIONAL[dist]
        extra = sorted(set(entry) - {"dist"} - set(need) - set(optional))
        missing = [k for k in need if k not in entry]
        if missing or extra:
            raise SheetsimError(f"{name} ({where}): a {dist} spread takes {', '.join(need + optional)}"
                                + (f"; missing {', '.join(missing)}" if missing else "")
                                + (f"; unknown {', '.join(extra)}" if extra else ""))
        args = {k: _number(name, k, entry[k], where) for k in need + optional if k in entry}
    entry_ = Uncertain(name, dist, args, source, where, _marginal(name, dist, args, where))
    _check_physical(entry_, rule, where)
    return entry_


def _number(name, key, value, where):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise SheetsimError(f"{name} ({where}): {key} = {value!r}, expected a finite number")
    return float(value)


def _marginal(name, dist, a, where) -> marginals.Marginal:
    if dist == "uniform":
        if not a["low"] < a["high"]:
            raise SheetsimError(f"{name} ({where}): low = {a['low']:g} must be below high = {a['high']:g}")
        return marginals.uniform(a["low"], a["high"])
    if dist == "triangular":
        if not a["low"] <= a["mode"] <= a["high"] or not a["low"] < a["high"]:
            raise SheetsimError(f"{name} ({where}): expected low <= mode <= high and low < high")
        return marginals.triangular(a["low"], a["mode"], a["high"])
    if dist == "lognormal":
        if not (a["median"] > 0 and a["sigma"] > 0):
            raise SheetsimError(f"{name} ({where}): a lognormal needs median > 0 and sigma > 0")
        return marginals.lognormal(a["median"], a["sigma"])
    if not a["sd"] > 0:
        raise SheetsimError(f"{name} ({where}): sd = {a['sd']:g}, expected greater than 0")
    lo, hi = a.get("low", -math.inf), a.get("high", math.inf)
    if not lo < hi:
        raise SheetsimError(f"{name} ({where}): low = {lo:g} must be below high = {hi:g}")
    return marginals.normal(a["mean"], a["sd"], lo, hi)


def _check_physical(u: Uncertain, rule: str, where: str):
    """The spread must keep the value physical: a positive parameter never <= 0 (beyond
    one chance in a billion), a non-negative one never < 0."""
    lowest = float(u.ppf(1e-9))
    bad = {"positive": lowest <= 0, "factor": lowest <= 0, "nonnegative": lowest < 0}.get(rule, False)
    if bad:
        hint = "; truncate it with low = ..." if u.dist == "normal" else ""
        raise SheetsimError(f"{u.name} ({where}): this {u.dist} spread reaches {lowest:.4g}, but {u.name} must be "
                            f"{'>= 0' if rule == 'nonnegative' else '> 0'} ({PARAM_BY_NAME[u.name].unit}){hint}")


def sample(entries: list[Uncertain], n: int, method: str = "sobol", seed: int | None = 0) -> ColumnRows:
    """``n`` samples (dicts name -> value): independent marginals, and each joint entry with its
    correlation, all from one quasi-random design."""
    if method not in METHODS:
        raise SheetsimError(f"--method {method!r}: expected one of {', '.join(METHODS)}")
    if n < 2:
        raise SheetsimError(f"--samples {n}: expected at least 2")
    d = len(columns_of(entries))
    if method == "sobol":
        if n & (n - 1):
            raise SheetsimError(f"--samples {n}: a Sobol sample needs a power of 2 (e.g. {1 << n.bit_length() - 1} "
                                f"or {1 << n.bit_length()}), or --method lhs/random")
        u = scrambled_sobol(d, n, seed)
    elif method == "lhs":
        from scipy.stats import qmc

        u = qmc.LatinHypercube(d, seed=seed).random(n)
    else:
        u = np.random.default_rng(seed).random((n, d))
    return as_rows(transform(entries, u), columns_of(entries))


def as_rows(values: dict[str, np.ndarray], names) -> ColumnRows:
    """The samples as a study's overrides: a column each, read as one dict of floats a sample."""
    return ColumnRows({name: np.asarray(values[name], dtype=float) for name in names})
