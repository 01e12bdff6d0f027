"""A joint entry of an ``[uncertain]`` file: parameters that vary together, as the values a
tuning fitted do (``uq --init --params TUNED.toml`` writes it from the tuned file's
``[fit]`` block):

    [uncertain.fit]
    dist = "joint_lognormal"              # normal in ln(value), with a correlation
    names = ["c_t_f", "k_t_f", "k_t_r"]
    median = [7942.0, 2.0e6, 2.5e5]
    sigma = [0.011, 0.034, 0.012]         # sd of ln(value)
    correlation = [[1, 0.8, -0.2], [0.8, 1, 0.1], [-0.2, 0.1, 1]]

It is sampled from the study's own quasi-random design: its columns of the Sobol' (or LHS)
uniforms go through the normal quantile and the correlation's Cholesky factor, never a
random generator of their own, so the study stays one design with one seed.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import SheetsimError
from ..params import PARAM_BY_NAME
from ..params.fit import FitBlock, check_correlation, cholesky, keys_problem

JOINT = "joint_lognormal"
_KEYS = ("dist", "names", "median", "sigma", "correlation", "source")


@dataclass(frozen=True)
class Joint:
    name: str                              # the group's name: its key in [uncertain]
    names: tuple[str, ...]
    median: tuple[float, ...]
    sigma: tuple[float, ...]               # sd of ln(value)
    correlation: tuple[tuple[float, ...], ...]
    source: str = ""
    where: str = ""
    dist: str = JOINT
    factor: np.ndarray = field(default=None, compare=False, repr=False)   # Cholesky factor

    @property
    def dim(self) -> int:
        return len(self.names)

    def transform(self, u: np.ndarray) -> dict[str, np.ndarray]:
        """Uniforms (n x dim, the study's own design) -> {name: values}."""
        from scipy.special import ndtri          # norm.ppf's own, without importing scipy.stats

        z = ndtri(np.clip(np.asarray(u, dtype=float), 1e-12, 1 - 1e-12)) + 0.0      # as norm.ppf: no -0.0
        x = z @ self.factor.T
        return {n: self.median[j] * np.exp(self.sigma[j] * x[:, j]) for j, n in enumerate(self.names)}

    def spec(self) -> dict:
        return {"dist": self.dist, "names": list(self.names), "median": list(self.median), "sigma": list(self.sigma),
                "correlation": [list(r) for r in self.correlation]}


def is_joint(entry) -> bool:
    return isinstance(entry, dict) and entry.get("dist") == JOINT


def parse_joint(name: str, entry: dict, base, where: str) -> Joint:
    if name in PARAM_BY_NAME:
        raise SheetsimError(f"{name} ({where}): a joint entry is named for its group (e.g. fit), not after a parameter")
    problem = keys_problem(entry, _KEYS, ("names", "median", "sigma", "correlation"))
    if problem:
        raise SheetsimError(f"{name} ({where}): a {JOINT} entry {problem}")
    names = entry["names"]
    if not isinstance(names, list) or len(names) < 1 or not all(isinstance(n, str) for n in names):
        raise SheetsimError(f"{name} ({where}): names = {names!r}, expected a list of parameter names")
    for n in names:
        if n not in PARAM_BY_NAME:
            raise SheetsimError(f"{name} ({where}): {n!r} is not a parameter")
        if PARAM_BY_NAME[n].rule in ("switch", "side", "choice"):
            raise SheetsimError(f"{name} ({where}): {n} is a {PARAM_BY_NAME[n].rule}, not a continuous parameter")
    if len(set(names)) != len(names):
        raise SheetsimError(f"{name} ({where}): a parameter is named twice in names")
    k = len(names)

    def vector(key, least):
        v = entry[key]
        if (not isinstance(v, list) or len(v) != k or not all(
                isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) and x >= least
                and (least > 0 or key != "median" or x > 0) for x in v)):
            what = "greater than 0" if key == "median" else "of at least 0"
            raise SheetsimError(f"{name} ({where}): {key} = {v!r}, expected {k} numbers {what}, one per name")
        return tuple(float(x) for x in v)

    median, sigma = vector("median", 1e-300), vector("sigma", 0.0)
    r = check_correlation(entry["correlation"], k, where, what=f"{name}: correlation")
    return Joint(name, tuple(names), median, sigma, tuple(map(tuple, r.tolist())), str(entry.get("source", "")), where,
                 factor=cholesky(r))


def from_fit(block: FitBlock, name: str = "fit", source: str = "") -> Joint:
    r = np.asarray(block.correlation)
    return Joint(name, block.names, block.value, block.log_sd, block.correlation, source or block.source,
                 block.where, factor=cholesky(r))


def joint_toml(j: Joint) -> list[str]:
    """The ``[uncertain.NAME]`` sub-table's lines."""
    def nums(v):
        return "[" + ", ".join(repr(float(x)) for x in v) + "]"

    lines = [f"[uncertain.{j.name}]", f'dist = "{JOINT}"', f"names = {json.dumps(list(j.names))}",
             f"median = {nums(j.median)}", f"sigma = {nums(j.sigma)}   # sd of ln(value)",
             "correlation = [" + ", ".join(nums(row) for row in j.correlation) + "]"]
    if j.source:
        lines.append(f"source = {json.dumps(j.source, ensure_ascii=False)}")
    return lines
