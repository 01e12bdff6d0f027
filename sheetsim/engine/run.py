"""A single run: the model's columns, row by row, by the loop generated from the same
expression tree the workbook formulas come from.

``simulate(params)`` returns a DataFrame with the Simulation sheet's columns;
``summarize(frame)`` (engine.summary) the headline results (the Summary sheet's values).
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..errors import SimulationError
from ..model import Model, model_of
from ..params import ParamSet, load_params
from .breakdown import Breakdown, find_breakdown
from .derived import derived_values
from .loops import loops_for, loops_of

if TYPE_CHECKING:
    import pandas as pd


def n_rows(params: ParamSet) -> int:
    """Rows from t = 0 to t_end inclusive (t is step * dt, so rows are counted, not summed)."""
    return int(rows_of(params["t_end"], params["dt"]))


def rows_of(t_end, dt):
    """``n_rows`` of numbers, or of arrays (one element per variant of a batch)."""
    return np.floor(np.divide(t_end, dt) + 1e-9).astype(np.int64) + 1


def simulate(params: ParamSet | dict | None = None, *, engine: str = "auto", vehicle: str | None = None,
             ramp: str | None = None) -> pd.DataFrame:
    """Run the model; one row per timestep, columns as on the Simulation sheet.

    ``params`` is a ParamSet, or a dict of overrides on the template (vehicle, ramp).
    ``engine``: "auto" (the compiled loop when cached, else the Python loop, which gives
    the same numbers; see sheetsim.engine.loops), "compiled" or "python".

    A run that breaks down (a value not finite) inside the model's window is refused
    (SimulationError); one that breaks down after it returns its rows up to the breakdown,
    with ``attrs["breakdown"]`` saying where and why the answer stands."""
    params = _as_params(params, vehicle, ramp)
    model = model_of(params)
    values, broke = run_rows(params, model, engine)
    return as_frame(values, model, broke)


def as_frame(values: np.ndarray, model: Model, broke: Breakdown | None = None) -> pd.DataFrame:
    """A run's rows as ``simulate`` gives them: the Simulation sheet's columns, the model in
    ``attrs["model"]``, and ``attrs["breakdown"]`` (None, or a breakdown after the model's
    window: the rows stop before it, and the answer stands)."""
    import pandas as pd             # here: a run's numbers need no pandas, only its table does

    frame = pd.DataFrame(values, columns=model.column_names(), copy=False)   # a fresh array: no copy
    frame.attrs["model"] = model
    frame.attrs["breakdown"] = broke
    return frame


def run_array(params: ParamSet, model: Model, engine: str = "auto") -> np.ndarray:
    """The run's rows; a run that breaks down inside the model's window is refused, one
    that breaks down after it keeps its rows up to the breakdown (``run_rows``)."""
    return run_rows(params, model, engine)[0]


def run_rows(params: ParamSet, model: Model, engine: str = "auto", rows_fn=None
             ) -> tuple[np.ndarray, Breakdown | None]:
    """(the rows, the breakdown after the model's window or None).  Raises SimulationError
    for a breakdown inside the window, with the message every path gives (engine.breakdown).
    rows_fn: the loop chosen for a batch (``Loops.rows``), else chosen here."""
    loops = loops_of(params, model)
    rows = n_rows(params)
    rows_fn = rows_fn or loops.rows(engine, runs=1, rows=rows)
    p_vec, t_arrays = loop_inputs(params, model)
    out = np.empty((rows, len(model.columns)), dtype=float)
    loops.run(rows_fn, p_vec, t_arrays, out)
    broke = find_breakdown(out, model, loops.core, params["dt"])
    if broke is None:
        return out, None
    if broke.refuses:
        raise SimulationError(broke.message())
    return out[:broke.row], broke
def loop_inputs(params: ParamSet, model: Model) -> tuple[np.ndarray, tuple]:
    """The row loop's P vector (inputs then derived values) and T tuple (table columns)."""
    loops = loops_for(model)
    values = derived_values(params, model)
    p_vec = np.array([values[n] for n in loops.param_names], dtype=float)
    t_arrays = tuple(np.ascontiguousarray(params.tables[t][f], dtype=float) for t, f in loops.tables)
    return p_vec, t_arrays


def _as_params(params, vehicle, ramp) -> ParamSet:
    if isinstance(params, ParamSet):
        return params
    kwargs = {k: v for k, v in (("vehicle", vehicle), ("ramp", ramp)) if v}
    return load_params(sets=dict(params or {}), **kwargs)
