"""Many runs at once: parameter variants, their summaries and (on request) their series.

``simulate_batch`` takes a list of ParamSets, a list of override dicts, or a DataFrame whose
columns are parameter names (one row per variant) on a base parameter set.  Every variant
runs the same compiled row loop as ``simulate``; a variant equals its single run exactly.
"""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import SheetsimError, SimulationError
from ..expr.to_numpy import compile_vector_loop, vector_loop_source
from ..model import model_of
from ..params import ParamSet, load_params
from ..params.paramset import unknown_message
from .derived import derived_values
from .kernel import kernel_summaries
from .loops import loops_for, loops_of
from .run import as_frame, n_rows, run_rows
from .summary import summarize_array, summary_columns

if TYPE_CHECKING:
    import pandas as pd

INT_ITEMS = ("contact_point", "first_body_contact_point")      # a point's number


@dataclass
class BatchResult:
    summaries: pd.DataFrame           # one row per variant: the overrides, then the summary values
    series: list | None               # DataFrames (one per variant) when asked for
    variants: list[ParamSet]


def variants_from(spec, base: ParamSet | None = None) -> tuple[list[ParamSet], pd.DataFrame]:
    """ParamSets and a table of what each variant overrides."""
    import pandas as pd             # here, as in every function that makes a table: start-up

    base = base or load_params()
    rows = _variants(spec)
    sets, overrides = [], []
    for i, row in enumerate(rows):
        if isinstance(row, ParamSet):
            sets.append(row)
            overrides.append({})
            continue
        if not isinstance(row, dict):
            raise SheetsimError(f"variant {i}: expected a ParamSet or a dict of overrides, got {type(row).__name__}")
        ps = base.copy()
        for name, value in row.items():
            ps.set(name, value, origin=f"variant {i}")
        sets.append(ps.validate())
        overrides.append(dict(row))
    return sets, pd.DataFrame(overrides, index=pd.RangeIndex(len(sets), name="variant"))


def simulate_batch(spec, base: ParamSet | None = None, *, series=False, engine: str = "auto",
                   progress: bool | None = None) -> BatchResult:
    """Run every variant; summaries always; series when ``series``: True for every column,
    or a list of column names (``t`` is always first) to keep only those, e.g. the
    channels a fit compares, so that many variants fit in memory.

    The summaries are every item ``summarize`` gives a run alone (``stops_reached`` as text,
    "fl@0.31,rr@0.42"), then ``refused`` (0/1) and ``refused_reason``: a run that breaks
    down while the model applies is refused, with the words its run alone gives, and its
    series is None; every path (the kernel, the full rows, numpy) gives the same.  A
    variant whose parameters are wrong is an error naming it.

    progress: None shows a progress bar only on a terminal and for long batches; False never."""
    import pandas as pd

    spec = _variants(spec)                 # once: a generator is read once
    if not series and engine != "numpy":
        rows = _override_rows(spec)
        if rows is not None:             # scalar overrides on one base: the batch kernel
            return _kernel_batch(rows, base or load_params(), engine)
    sets, overrides = variants_from(spec, base)
    if not sets:
        raise SheetsimError("the batch is empty")
    if engine == "numpy":
        if series:
            raise SheetsimError("the numpy batch engine keeps summaries only; use engine='compiled' for series")
        return BatchResult(pd.concat([overrides, _table(_numpy_summaries(sets, engine), sets)], axis=1), None, sets)
    # the whole batch is announced to the engine once per model: the loop is compiled (with
    # a notice) when the batch's Python time would exceed the compile time
    work: dict = {}                   # the loops (a model and its switches) -> (runs, longest run's rows)
    loops = [loops_of(ps) for ps in sets]
    for ps, lp in zip(sets, loops):
        runs, rows = work.get(lp, (0, 0))
        work[lp] = (runs + 1, max(rows, n_rows(ps)))
    chosen = {lp: lp.rows(engine, runs, rows) for lp, (runs, rows) in work.items()}
    bar = _progress(len(sets), progress)
    summaries, frames = [], []
    for i, (ps, lp) in enumerate(zip(sets, loops)):
        model = model_of(ps)
        try:
            values, broke = run_rows(ps, model, engine, chosen[lp])
        except SimulationError as exc:
            summaries.append(_refused_row(model, f"variant {i}: {exc}"))
            frames.append(None)
        else:
            summaries.append(_row(summarize_array(values, model)))
            if series is True:                  # each run's rows are its own array: no copy
                frames.append(as_frame(values, model, broke))
            elif series:
                names = _series_columns(model, series)
                frame = pd.DataFrame(values[:, [model.column_names().index(n) for n in names]], columns=names)
                frame.attrs["model"], frame.attrs["breakdown"] = model, broke
                frames.append(frame)
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    table = pd.concat([overrides, _table(summaries, sets)], axis=1)
    return BatchResult(table, frames if series else None, sets)


def _variants(spec) -> list:
    """The batch's variants as a list: a DataFrame's rows as dicts, any other iterable's items."""
    import pandas as pd

    if isinstance(spec, pd.DataFrame):
        return spec.to_dict("records")
    if isinstance(spec, (str, bytes, dict, ParamSet)) or not hasattr(spec, "__iter__"):
        raise SheetsimError(f"the batch: expected a list of ParamSets or dicts of overrides, or a DataFrame with "
                            f"a column per parameter; got {type(spec).__name__}")
    return list(spec)


def _override_rows(rows: list) -> list[dict] | None:
    """The variants as dicts of overrides, or None when some are whole ParamSets."""
    return rows if all(isinstance(r, dict) for r in rows) else None


def _kernel_batch(rows: list[dict], base: ParamSet, engine: str) -> BatchResult:
    if not rows:
        raise SheetsimError("the batch is empty")
    import pandas as pd

    table = kernel_summaries(base, rows, engine=engine, on_breakdown="refuse")
    overrides = pd.DataFrame(rows, index=pd.RangeIndex(len(rows), name="variant"))
    out = pd.concat([overrides, _summary_rows(table, overrides.index, model_of(base))], axis=1)
    return BatchResult(out, None, _LazyVariants(base, rows))


def _keys(model) -> list[str]:
    return [item.key for item in model.summary]


def _typed(summaries: pd.DataFrame, model) -> pd.DataFrame:
    """A batch's summary columns as every path gives them (``_frame``), from rows of dicts."""
    return _frame({k: summaries[k].to_numpy(dtype=float) for k in _keys(model)}, summaries["stops_reached"].tolist(),
                  summaries["refused"].to_numpy(), summaries["refused_reason"].tolist(), summaries.index, model)


def _frame(items: dict, stops, refused, reasons, index, model) -> pd.DataFrame:
    """Floats, NaN where an event did not happen (also when no variant reached it), a
    point's number an int where every variant has one; then stops_reached, refused and
    refused_reason.  Built at once: a column set at a time cost more than a small batch's runs."""
    import pandas as pd

    columns = {}
    for k in _keys(model):
        v = items[k]
        columns[k] = v.astype(np.int64) if k in INT_ITEMS and not np.isnan(v).any() else v
    columns["stops_reached"] = stops
    columns["refused"] = np.asarray(refused, dtype=np.int64)
    columns["refused_reason"] = reasons
    return pd.DataFrame(columns, index=index)


def _table(rows: list[dict], sets: list[ParamSet]) -> pd.DataFrame:
    import pandas as pd

    return _typed(pd.DataFrame(rows, index=pd.RangeIndex(len(rows), name="variant")), model_of(sets[0]))


def _summary_rows(table: pd.DataFrame, index, model) -> pd.DataFrame:
    """``_row`` of every variant at once, from the kernel's table: the items (NaN where an
    event did not happen), and the stops reached in time order (as ``finish_summary``)."""
    items = {k: table[k].to_numpy(dtype=float) for k in _keys(model)}
    corners = [c for c in ("fl", "fr", "rl", "rr") if f"stop_time_{c}_s" in items]
    times = np.column_stack([items[f"stop_time_{c}_s"] for c in corners])
    stops = [""] * len(table)
    for i in np.flatnonzero(~np.isnan(times).all(axis=1)):      # few variants reach a stop
        reached = [(t, c) for t, c in zip(times[i], corners) if t == t]
        stops[i] = ",".join(f"{c}@{t:g}" for t, c in sorted(reached, key=lambda x: x[0]))
    return _frame(items, stops, table["refused"].to_numpy(), table["refused_reason"].tolist(), index, model)


class _LazyVariants(list):
    """The variants' ParamSets, made only when someone reads them (the kernel needs none)."""

    def __init__(self, base, rows):
        super().__init__()
        self._base, self._rows, self._made = base, rows, False

    def _make(self):
        if not self._made:
            self._made = True
            self.extend(variants_from(self._rows, self._base)[0])

    def __iter__(self):
        self._make()
        return super().__iter__()

    def __getitem__(self, i):
        self._make()
        return super().__getitem__(i)

    def __len__(self):
        self._make()
        return super().__len__()


def _series_columns(model, wanted) -> list[str]:
    names = model.column_names()
    unknown = [n for n in wanted if n not in names]
    if unknown:
        raise SheetsimError(unknown_message("Simulation column", unknown[0], names) + " (series=)")
    return ["t"] + [n for n in dict.fromkeys(wanted) if n != "t"]


def _row(summary: dict) -> dict:
    """A run's summary as a batch's row: None as NaN, the stops as text, not refused."""
    out = {k: (math.nan if v is None else v) for k, v in summary.items() if k != "stops_reached"}
    out["stops_reached"] = ",".join(f"{x['corner']}@{x['time_s']:g}" for x in summary["stops_reached"])
    return out | {"refused": 0, "refused_reason": ""}


def _refused_row(model, reason: str) -> dict:
    return {k: math.nan for k in _keys(model)} | {"stops_reached": "", "refused": 1, "refused_reason": reason}


_VECTOR_LOOPS: dict = {}


def _numpy_summaries(sets: list[ParamSet], engine: str, chunk: int = 2000) -> list[dict]:
    """All variants advanced together, one numpy operation per column per timestep
    (vectorised over the batch); only the columns the summary reads are kept, and the first
    row where a core column is not finite (engine.breakdown)."""
    rows_out: list[dict | None] = [None] * len(sets)
    groups: dict = {}
    for i, ps in enumerate(sets):
        # variants are stacked into arrays, so a group shares its table lengths too
        lengths = tuple(len(ps.tables[t][f]) for t, fields in model_of(ps).tables.items() for f in fields[:1])
        groups.setdefault((id(model_of(ps)), n_rows(ps), lengths), []).append(i)
    for (_, rows, _), members in groups.items():
        model = model_of(sets[members[0]])
        compiled = loops_for(model)
        keep_names = list(dict.fromkeys(summary_columns(model) + [model.summary_final_when_zero]))
        keep = [model.column_names().index(n) for n in keep_names]
        loop = _VECTOR_LOOPS.get(id(model))
        if loop is None:
            source = vector_loop_source(model.columns, model.order, list(compiled.param_names),
                                        list(compiled.tables), keep, check=list(compiled.core))
            loop = _VECTOR_LOOPS[id(model)] = compile_vector_loop(source)
        for start in range(0, len(members), chunk):
            part = members[start:start + chunk]
            derived = [derived_values(sets[i], model) for i in part]
            P = np.array([[d[n] for d in derived] for n in compiled.param_names], dtype=float)
            T = tuple(np.array([sets[i].tables[t][f] for i in part], dtype=float) for t, f in compiled.tables)
            out = np.empty((rows, len(keep), len(part)))
            bad = np.full(len(part), -1, dtype=np.int64)
            loop(P, T, out, bad)
            valid = keep_names.index(model.summary_final_when_zero)
            for j, i in enumerate(part):
                values = out[:, :, j]
                if bad[j] >= 0 and values[bad[j], valid] != 0.0:
                    rows_out[i] = _refused_row(model, _alone(sets[i], model, i, engine))
                    continue
                rows_out[i] = _row(summarize_array(values if bad[j] < 0 else values[:bad[j]], model, keep_names))
    return rows_out


def _alone(ps: ParamSet, model, i: int, engine: str) -> str:
    """A variant's breakdown in its run alone's words (a batch knows the row, not the column)."""
    try:
        run_rows(ps, model, engine if engine != "numpy" else "auto")
    except SimulationError as exc:
        return f"variant {i}: {exc}"
    return f"variant {i}: the numpy batch found a value not finite while the model applies, but its run alone did not"


def _progress(n, progress):
    if progress is False or (progress is None and (n < 200 or not sys.stderr.isatty())):
        return None
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    return tqdm(total=n, unit="run", file=sys.stderr, leave=False)


def grid(spec: str) -> tuple[str, np.ndarray]:
    """``NAME=START:STOP:COUNT`` (inclusive, evenly spaced) from the command line."""
    if "=" not in spec:
        raise SheetsimError(f"{spec!r}: expected NAME=START:STOP:COUNT, e.g. speed_kmh=60:100:41")
    name, rng = (x.strip() for x in spec.split("=", 1))
    parts = rng.split(":")
    try:
        if len(parts) != 3:
            raise ValueError
        start, stop, count = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise SheetsimError(f"{spec!r}: expected NAME=START:STOP:COUNT with numbers, e.g. speed_kmh=60:100:41") from None
    if count < 2 or not (math.isfinite(start) and math.isfinite(stop)):
        raise SheetsimError(f"{spec!r}: COUNT must be at least 2 and START, STOP finite")
    return name, np.linspace(start, stop, count)
