"""The evaluator: the model's columns, run row by row by a loop generated from the same
expression tree the workbook formulas come from.

``simulate(params)`` returns a DataFrame with the Simulation sheet's columns;
``summarize(frame, model)`` the headline results (the Summary sheet's values).
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
import pandas as pd

from .engine import derived_env, loops_for, loops_of
from .errors import SimulationError
from .model import Model, build_model
from .params import ParamSet, load_params


@lru_cache(maxsize=None)
def model_for(n_rear_points: int, n_body_points: int = 12) -> Model:
    return build_model(n_rear_points, n_body_points)


def model_of(params: ParamSet) -> Model:
    """The model for a parameter set: its point tables' lengths are structure (columns per
    point); the ramp profile's length is not."""
    return model_for(len(params.tables["rear_points"]["x"]), len(params.tables["body_points"]["x"]))


def derived_values(params: ParamSet, model: Model | None = None, engine: str = "auto") -> dict[str, float]:
    # (engine is accepted for compatibility: derived values are plain Python either way)
    """Inputs plus derived parameters (the Parameters sheet's formula cells)."""
    model = model or model_of(params)
    values = dict(params.values)
    tables = {f"{t}.{f}": np.asarray(params.tables[t][f], dtype=float)
              for t, fields in model.tables.items() for f in fields}
    exec(loops_for(model).derived_code, derived_env(), {"P": values, "T": tables})
    return values


def n_rows(params: ParamSet) -> int:
    """Rows from t = 0 to t_end inclusive (t is step * dt, so rows are counted, not summed)."""
    return int(math.floor(params["t_end"] / params["dt"] + 1e-9)) + 1


def simulate(params: ParamSet | dict | None = None, *, engine: str = "auto", vehicle: str | None = None,
             ramp: str | None = None) -> pd.DataFrame:
    """Run the model; one row per timestep, columns as on the Simulation sheet.

    ``params`` is a ParamSet, or a dict of overrides on the template (vehicle, ramp).
    ``engine``: "auto" (numba's compiled loop when cached, else the Python loop, which
    gives the same numbers; see sheetsim.engine), "numba" or "python"."""
    params = _as_params(params, vehicle, ramp)
    model = model_of(params)
    values = run_array(params, model, engine)
    frame = pd.DataFrame(values, columns=model.column_names(), copy=False)   # a fresh array: no copy
    frame.attrs["model"] = model
    return frame


def run_array(params: ParamSet, model: Model, engine: str = "auto") -> np.ndarray:
    loops = loops_of(params, model)
    rows = n_rows(params)
    rows_fn = loops.rows(engine, runs=1, rows=rows)
    p_vec, t_arrays = loop_inputs(params, model)
    out = np.empty((rows, len(model.columns)), dtype=float)
    try:
        loops.run(rows_fn, p_vec, t_arrays, out)
    except (ZeroDivisionError, ValueError, OverflowError) as exc:
        raise SimulationError(f"the run broke down ({exc}); check the parameters") from None
    bad = ~np.isfinite(out)
    if bad.any():
        row, col = np.argwhere(bad)[0]
        raise SimulationError(f"column {model.columns[col].name} is not finite at t = {row * params['dt']:.4g} s "
                              f"(row {row}); check the parameters (dt, stiffnesses)")
    return out


def loop_inputs(params: ParamSet, model: Model) -> tuple[np.ndarray, tuple]:
    """The row loop's P vector (inputs then derived values) and T tuple (table columns)."""
    loops = loops_for(model)
    values = derived_values(params, model)
    p_vec = np.array([values[n] for n in loops.param_names], dtype=float)
    t_arrays = tuple(np.ascontiguousarray(params.tables[t][f], dtype=float) for t, f in loops.tables)
    return p_vec, t_arrays


def summarize(frame: pd.DataFrame, model: Model | None = None) -> dict:
    """Headline results: plain numbers, None where an event did not happen."""
    model = model or frame.attrs["model"]
    return summarize_array(frame.to_numpy(), model)


def summary_columns(model: Model) -> list[str]:
    """The columns the summary reads (t, event flags, values)."""
    names = ["t"] + [n for item in model.summary for n in (item.flag, item.value) if n]
    return list(dict.fromkeys(names))


def summarize_array(values: np.ndarray, model: Model, columns: list[str] | None = None) -> dict:
    """``summarize`` on a raw rows x columns array (no DataFrame: batches use it);
    ``columns`` names the array's columns when it holds only some (summary_columns)."""
    index = {n: k for k, n in enumerate(columns or model.column_names())}
    out: dict = {}
    for item in model.summary:
        if item.kind == "last":
            out[item.key] = float(values[-1, index[item.value]])
            continue
        hits = np.flatnonzero(values[:, index[item.flag]] == 1.0)
        if hits.size == 0:
            out[item.key] = None
        else:
            out[item.key] = float(values[hits[0], index[item.value]])
    return finish_summary(out)


def finish_summary(out: dict) -> dict:
    """The summary items as given to users: the contact point an int, and the stops
    reached in time order."""
    if out.get("contact_point") is not None:
        out["contact_point"] = int(out["contact_point"])
    if out.get("first_body_contact_point") is not None:            # a hull point's number
        out["first_body_contact_point"] = int(out["first_body_contact_point"])
    corners = [c for c in ("fl", "fr", "rl", "rr") if out.get(f"stop_time_{c}_s") is not None]
    out["stops_reached"] = [{"corner": c, "time_s": out[f"stop_time_{c}_s"]}
                            for c in sorted(corners, key=lambda c: out[f"stop_time_{c}_s"])]
    return out


def _as_params(params, vehicle, ramp) -> ParamSet:
    if isinstance(params, ParamSet):
        return params
    kwargs = {k: v for k, v in (("vehicle", vehicle), ("ramp", ramp)) if v}
    return load_params(sets=dict(params or {}), **kwargs)
