"""Spreads a parameter file carries beside its estimates (docs/uq.md "Spreads in a parameter file"):

    [params]
    I_roll  = { value = 566.3, estimate = true, log_sd = 0.094, source = "..." }
    I_pitch = { value = 2436.7, estimate = true, log_sd = 0.074, source = "..." }

    [correlation.fleet]          # these estimates' errors are correlated (one regression)
    names = ["I_roll", "I_pitch"]
    correlation = [[1.0, 0.21], [0.21, 1.0]]
    source = "NHTSA LVIPD fit on 52 unloaded cars ..."

``log_sd`` is the sd of ln(value): the estimate is lognormal with its value as the median.
``uq --init --params FILE`` samples each such estimate with its own spread instead of a default
percentage, and the names of a ``[correlation.NAME]`` group as one joint entry NAME.  Reading the
``log_sd`` fields is ``params.toml``; this module reads and writes the groups.
"""
from __future__ import annotations

import json

from ..errors import ParamError
from .fit import check_correlation, keys_problem
from .paramset import ParamSet
from .schema import PARAM_BY_NAME
from .toml import line_of

SECTION = "correlation"
_KEYS = ("names", "correlation", "source")


def read_correlations(ps: ParamSet, data: dict, text: str, label: str) -> ParamSet:
    """The file's ``[correlation.NAME]`` groups onto ``ps.correlated``, checked (each name a
    parameter the file gives a ``log_sd``; a correlation matrix)."""
    groups = data.get(SECTION)
    if groups is None:
        return ps
    at = f"{label}:{line_of(text, SECTION)}"
    if not isinstance(groups, dict) or not all(isinstance(g, dict) for g in groups.values()):
        raise ParamError(f"[{SECTION}] ({at}): expected [{SECTION}.NAME] sections with names and correlation")
    seen = {}
    for group, entry in groups.items():
        match = next((i for i, line in enumerate(text.splitlines(), 1)
                      if line.strip().replace(" ", "") == f"[{SECTION}.{group}]"), 0)
        where = f"{label}:{match}"
        problem = keys_problem(entry, _KEYS, ("names", "correlation"))
        if problem:
            raise ParamError(f"[{SECTION}.{group}] ({where}): {problem}")
        names = entry["names"]
        if not isinstance(names, list) or len(names) < 2 or not all(isinstance(n, str) for n in names):
            raise ParamError(f"[{SECTION}.{group}] ({where}): names = {names!r}, expected two or more parameter "
                             "names in quotes")
        for n in names:
            if n not in PARAM_BY_NAME:
                raise ParamError(f"[{SECTION}.{group}] ({where}): {n!r} is not a parameter")
            if n not in ps.spreads:
                raise ParamError(f"[{SECTION}.{group}] ({where}): {n} has no log_sd beside its value in this file; "
                                 "a correlation ties spreads the file gives")
            if n in seen:
                raise ParamError(f"[{SECTION}.{group}] ({where}): {n} is already in [{SECTION}.{seen[n]}]")
            seen[n] = group
        r = check_correlation(entry["correlation"], len(names), where, what=f"[{SECTION}.{group}] correlation")
        ps.correlated[group] = {"names": list(names), "correlation": r.tolist(), "source": str(entry.get("source", ""))}
    return ps


def live_groups(ps: ParamSet, leave_out=()) -> dict[str, dict]:
    """``ps.correlated`` narrowed to the names that still carry a spread (a value set since
    has none) and are not in ``leave_out``; a group left with fewer than two names is dropped."""
    out = {}
    for group, c in ps.correlated.items():
        keep = [i for i, n in enumerate(c["names"]) if n in ps.spreads and n not in leave_out]
        if len(keep) >= 2:
            out[group] = {"names": [c["names"][i] for i in keep],
                          "correlation": [[c["correlation"][i][j] for j in keep] for i in keep], "source": c["source"]}
    return out


def correlation_toml(group: str, names, correlation, source: str = "") -> list[str]:
    """The ``[correlation.NAME]`` section's lines."""
    def nums(v):
        return "[" + ", ".join(repr(round(float(x), 6)) for x in v) + "]"

    lines = [f"[{SECTION}.{group}]", f"names = {json.dumps(list(names))}",
             "correlation = [" + ", ".join(nums(row) for row in correlation) + "]"]
    if source:
        lines.append(f"source = {json.dumps(source, ensure_ascii=False)}")
    return lines
