"""Summaries of many variants in one call of the batch kernel: no rows kept, no
per-variant DataFrame, a run ends once its summary is settled.

Each variant is a dict of scalar overrides on one base parameter set.  A variant is
checked exactly as a single run's parameters are (ParamSet.validate); one that fails is
refused, with the reason, or raises, as the caller chooses.  The kernel computes the
columns the summary rests on in the row loop's order, specialised on the base's switches as
the row loop is (engine.loops.switches_of), so every value equals the single run's.
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..errors import ParamError, SheetsimError
from ..model import model_of
from ..params import ParamSet
from ..params.paramset import parse_value, unknown_message
from ..params.schema import PARAM_BY_NAME, TABLE_BY_NAME
from .derived import derived_env
from .loops import loops_of
from .run import n_rows


def kernel_summaries(base: ParamSet, overrides: list[dict], *, engine: str = "auto", on_invalid: str = "raise",
                     first_index: int = 0, varied=()) -> pd.DataFrame:
    """One row per variant: every summary item of the model (NaN where an event did not
    happen), then ``refused`` (0/1) and ``refused_reason`` ("" when it ran).

    on_invalid: "raise" (the first bad variant is an error naming it) or "refuse".
    first_index numbers the variants in messages (a chunk of a larger study); varied names
    parameters the study varies beyond these overrides (the kernel keeps them parameters)."""
    if on_invalid not in ("raise", "refuse"):
        raise SheetsimError(f"on_invalid {on_invalid!r}: expected raise or refuse")
    base.validate()                      # once: each variant then checks only what it changes
    model = model_of(base)
    # the kernel is specialised on the base's switches, less any a variant sets
    loops = loops_of(base, model, varied=set(varied) | {k for row in overrides if isinstance(row, dict) for k in row})
    keys = [item.key for item in model.summary]
    reasons = [""] * len(overrides)
    rows_p, rows_n, ran = [], [], []
    tables = _tables(base, model)
    for i, row in enumerate(overrides):
        try:
            ps = _variant(base, row, f"variant {first_index + i}")
        except ParamError as exc:
            if on_invalid == "raise":
                raise
            reasons[i] = str(exc)
            continue
        values = dict(ps.values)
        exec(loops.derived_code, derived_env(), {"P": values, "T": tables})
        rows_p.append([values[n] for n in loops.param_names])
        rows_n.append(n_rows(ps))
        ran.append(i)
    out = np.full((len(overrides), len(keys)), math.nan)
    if ran:
        PM = np.ascontiguousarray(rows_p, dtype=float)
        R = np.ascontiguousarray(rows_n, dtype=np.int64)
        T = tuple(np.ascontiguousarray(base.tables[t][f], dtype=float) for t, f in loops.tables)
        S = np.empty((len(ran), len(keys)))
        status = np.zeros(len(ran), dtype=np.int64)
        kernel = loops.kernel(engine, runs=len(ran), rows=max(rows_n))
        kernel(PM, R, T, S, status)
        for j in np.flatnonzero(status):
            i = ran[j]
            message = (f"variant {first_index + i}: the run broke down (a non-finite value at row {status[j] - 1}); "
                       "check its parameters")
            if on_invalid == "raise":
                raise SheetsimError(message)
            reasons[i] = message
            S[j] = math.nan
        out[ran] = S
    table = pd.DataFrame(out, columns=keys)
    table["refused"] = [1 if r else 0 for r in reasons]
    table["refused_reason"] = reasons
    return table


def _variant(base: ParamSet, row: dict, origin: str) -> ParamSet:
    """The base with ``row``'s scalars set, validated; tables shared, not copied (the
    kernel runs every variant on the base's tables)."""
    if not isinstance(row, dict):
        raise SheetsimError(f"{origin}: expected a dict of overrides, got {type(row).__name__}")
    values, origins = dict(base.values), dict(base.origin)
    for name, value in row.items():
        if name in TABLE_BY_NAME:
            raise ParamError(f"{name} is a table; a batch variant sets scalars only ({origin})")
        if name not in PARAM_BY_NAME:
            raise ParamError(unknown_message("parameter", name, PARAM_BY_NAME) + f" ({origin})")
        values[name] = parse_value(name, value, origin)
        origins[name] = origin
    ps = ParamSet(values=values, tables=base.tables, notes=base.notes, origin=origins, vehicle=base.vehicle,
                  ramp=base.ramp)
    return ps.validate_changes(row)


def _tables(ps: ParamSet, model) -> dict:
    return {f"{t}.{f}": np.asarray(ps.tables[t][f], dtype=float) for t, fields in model.tables.items() for f in fields}
