"""Summaries of many variants in one call of the batch kernel: no rows kept, no
per-variant DataFrame, a run ends once its summary is settled.

Each variant is a dict of scalar overrides on one base parameter set.  The batch is
checked in one numpy pass with the checks a single run's parameters get (``params.checks``):
each overridden value against its parameter's rule, then the checks combining parameters.
Only a variant that fails there (or whose values are not plain numbers) is checked alone,
as ``ParamSet.validate`` checks it, for its message: it is refused, with the reason, or
raises, as the caller chooses.  The kernel takes the inputs, computes each variant's
derived values and the columns the summary rests on in the row loop's order, specialised on
the base's switches as the row loop is (engine.loops.switches_of), so every value equals
the single run's.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from numbers import Real
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ParamError, SheetsimError, SimulationError
from ..model import model_of
from ..params import ParamSet
from ..params.checks import physics_ok, rule_ok
from ..params.paramset import parse_value, unknown_message
from ..params.schema import PARAM_BY_NAME, TABLE_BY_NAME
from .loops import loops_of
from .run import n_rows, rows_of, run_rows
from .variants import ColumnRows

if TYPE_CHECKING:
    import pandas as pd


def kernel_summaries(base: ParamSet, overrides: list[dict], *, engine: str = "auto", on_invalid: str = "raise",
                     first_index: int = 0, varied=(), on_breakdown: str | None = None) -> pd.DataFrame:
    """One row per variant: every summary item of the model (NaN where an event did not
    happen), then ``refused`` (0/1) and ``refused_reason`` ("" when it ran).

    on_invalid: "raise" (the first bad variant is an error naming it) or "refuse";
    on_breakdown: the same for a run that breaks down while the model applies (by default
    as on_invalid).  A breakdown after the model's window is no refusal: its summary stands.
    first_index numbers the variants in messages (a chunk of a larger study); varied names
    parameters the study varies beyond these overrides (the kernel keeps them parameters)."""
    return summary_arrays(base, overrides, engine=engine, on_invalid=on_invalid, first_index=first_index,
                          varied=varied, on_breakdown=on_breakdown).frame()


@dataclass
class SummaryArrays:
    """``kernel_summaries``' numbers before they are a table: the items' values (variants x
    items), refused (0/1) and the reasons; what a study's chunk sends back and keeps."""

    keys: tuple
    values: np.ndarray
    refused: np.ndarray
    reasons: list

    def frame(self) -> pd.DataFrame:
        import pandas as pd         # the arrays need none: only the table does

        # one table at once (adding columns one by one took as long as a small chunk's runs)
        columns = {key: self.values[:, k] for k, key in enumerate(self.keys)}
        columns["refused"] = self.refused
        columns["refused_reason"] = self.reasons
        return pd.DataFrame(columns)

    @staticmethod
    def joined(parts: list) -> "SummaryArrays":
        """The parts one after the other (a study's chunks, in order)."""
        return SummaryArrays(parts[0].keys, np.concatenate([p.values for p in parts]),
                             np.concatenate([p.refused for p in parts]), [r for p in parts for r in p.reasons])


def summary_arrays(base: ParamSet, overrides: list[dict], *, engine: str = "auto", on_invalid: str = "raise",
                   first_index: int = 0, varied=(), on_breakdown: str | None = None) -> SummaryArrays:
    """``kernel_summaries`` as arrays."""
    _check_choice(on_invalid, on_breakdown)
    job = _Job(base, overrides, on_invalid, first_index, varied, on_breakdown)
    keys = tuple(item.key for item in job.model.summary)
    out = np.full((len(overrides), len(keys)), math.nan)
    if job.ran.size:
        S, _ = job.run(engine)
        out[job.ran] = S
    refused = np.array([1 if r else 0 for r in job.reasons], dtype=np.int64)
    return SummaryArrays(keys, out, refused, list(job.reasons))


def kernel_series(base: ParamSet, overrides: list[dict], record, *, engine: str = "auto",
                  on_invalid: str = "raise") -> np.ndarray:
    """The columns ``record`` names, row by row, for every variant (variants x rows x
    columns), up to the row where its summary is settled (``model_valid`` falls to 0) and
    NaN after it: the rows a band over the runs while the model applies needs, at the batch
    kernel's speed.  A bad variant is an error naming it, or with on_invalid="refuse" all
    NaN."""
    _check_choice(on_invalid, None)
    job = _Job(base, overrides, on_invalid, 0, ())
    record = tuple(record)
    unknown = [n for n in record if n not in job.model.column_names()]
    if unknown:
        raise SheetsimError(unknown_message("Simulation column", unknown[0], job.model.column_names()))
    O = np.full((len(overrides), int(job.R.max()) if job.ran.size else 0, len(record)), math.nan)
    if job.ran.size:
        job.run(engine, record, O)
    return O


def _check_choice(on_invalid, on_breakdown):
    for name, value in (("on_invalid", on_invalid), ("on_breakdown", on_breakdown or on_invalid)):
        if value not in ("raise", "refuse"):
            raise SheetsimError(f"{name} {value!r}: expected raise or refuse")


class _Job:
    """A batch made ready for the kernel: the variants checked (``reasons``: "" for each one
    that runs), the inputs of those that run (``ran``) one row each, their rows, the tables."""

    def __init__(self, base, overrides, on_invalid, first_index, varied, on_breakdown=None):
        columnar = isinstance(overrides, ColumnRows)          # dicts by construction
        for i, row in enumerate(() if columnar else overrides):
            if not isinstance(row, dict):
                raise SheetsimError(f"variant {first_index + i}: expected a dict of overrides, got "
                                    f"{type(row).__name__}")
        base.validate()                  # once: each variant then checks only what it changes
        self.base, self.overrides = base, overrides
        self.model = model_of(base)
        self.on_invalid, self.first_index = on_invalid, first_index
        self.on_breakdown = on_breakdown or on_invalid
        names = overrides.names() if columnar else list(dict.fromkeys(k for row in overrides for k in row))
        # the kernel is specialised on the base's switches, less any a variant sets
        self.loops = loops = loops_of(base, self.model, varied=set(varied) | set(names))
        self.reasons = [""] * len(overrides)
        columns, ok = _columns(base, overrides, names)
        ok &= physics_ok(columns, base)
        for i in np.flatnonzero(~ok):    # alone, for the message (in order: the first raises)
            try:
                ps = _variant(base, overrides[i], f"variant {first_index + i}")
            except ParamError as exc:
                if on_invalid == "raise":
                    raise
                self.reasons[i] = str(exc)
                continue
            ok[i] = True                 # should the two checks differ, the single set's decides
            for name in columns:
                columns[name][i] = ps.values[name]
        self.ran = ran = np.flatnonzero(ok)
        position = {name: k for k, name in enumerate(loops.input_names)}
        self.PM = np.repeat(np.array([[base.values[p] for p in loops.input_names]]), ran.size, axis=0)
        for name, values in columns.items():
            self.PM[:, position[name]] = values[ran]
        R = np.broadcast_to(rows_of(_at(columns, base, "t_end", ran), _at(columns, base, "dt", ran)), ran.shape)
        self.R = np.ascontiguousarray(R, dtype=np.int64)
        self.T = tuple(np.ascontiguousarray(base.tables[t][f], dtype=float) for t, f in loops.tables)

    def run(self, engine, record=(), O=None):
        """(summaries of the variants that ran, their statuses); a run that broke down is
        refused (its summary NaN) or raises.  O (all variants) receives what is recorded."""
        S = np.empty((self.ran.size, len(self.model.summary)))
        status = np.zeros(self.ran.size, dtype=np.int64)
        kernel = self.loops.kernel(engine, runs=self.ran.size, rows=int(self.R.max()), record=record)
        mine = None if O is None else np.ascontiguousarray(O[self.ran])
        kernel(self.PM, self.R, self.T, S, status, mine)
        if O is not None:
            O[self.ran] = mine
        broken = np.flatnonzero(status)
        for j in broken:
            i = self.ran[j]
            message = self._breakdown(i, int(status[j]) - 1, engine, broken.size)
            if self.on_breakdown == "raise":
                raise SimulationError(message)
            self.reasons[i] = message
            S[j] = math.nan
            if O is not None:
                O[i] = math.nan
        return S, status

    def _breakdown(self, i: int, row: int, engine: str, runs: int) -> str:
        """The variant's breakdown in the words its run alone gives (the kernel knows the
        row, not the column): it is run alone, the loop compiled when the batch's broken
        runs make it pay."""
        origin = f"variant {self.first_index + i}"
        ps = _variant(self.base, self.overrides[i], origin)
        loops = loops_of(ps, self.model)
        try:
            run_rows(ps, self.model, engine, loops.rows(engine, runs=runs, rows=n_rows(ps)))
        except SimulationError as exc:
            return f"{origin}: {exc}"
        return (f"{origin}: the batch kernel found a value not finite at row {row}, while the model applies, "
                f"but its run alone did not; please report it")


def _columns(base: ParamSet, overrides: list[dict], names: list[str]) -> tuple[dict, np.ndarray]:
    """({name: one value per variant (the base's where a variant does not set it)}, which
    variants passed their values' rules).  A value that is not a plain number (a word, a
    string, a bool), an unknown name or a table leaves its variant to be checked alone."""
    ok = np.ones(len(overrides), dtype=bool)
    columns = {}
    if isinstance(overrides, ColumnRows):
        return _given_columns(overrides, ok)
    for name in names:
        has = np.array([name in row for row in overrides])
        spec = PARAM_BY_NAME.get(name)
        if spec is None or name in TABLE_BY_NAME:
            ok &= ~has
            continue
        default = base.values[name]
        raw = [row.get(name, default) for row in overrides]
        plain = np.array([type(x) in (float, int) or (isinstance(x, Real) and not isinstance(x, bool)) for x in raw])
        try:
            values = np.array([x if p else math.nan for x, p in zip(raw, plain)], dtype=float)
        except (OverflowError, TypeError, ValueError):     # an int beyond any double: one by one
            values = np.full(len(raw), math.nan)
            plain[:] = False
        for i in np.flatnonzero(~plain):
            try:                         # a word ("left") or a number in a string
                values[i] = parse_value(name, raw[i], "variant")
                plain[i] = True
            except ParamError:
                pass
        ok &= plain & (rule_ok(spec, values) | ~has)
        columns[name] = values
    return columns, ok


def _given_columns(overrides: ColumnRows, ok: np.ndarray) -> tuple[dict, np.ndarray]:
    """``_columns`` of variants given as columns: every value a float already, set by every
    variant (the list path's arrays, without reading each value back)."""
    columns = {}
    for name, values in overrides.columns.items():
        spec = PARAM_BY_NAME.get(name)
        if spec is None or name in TABLE_BY_NAME:
            ok[:] = False
            continue
        ok &= rule_ok(spec, values)
        columns[name] = values.copy()          # the caller fills in the values of variants checked alone
    return columns, ok


def _at(columns: dict, base: ParamSet, name: str, rows):
    return columns[name][rows] if name in columns else base.values[name]


def _variant(base: ParamSet, row: dict, origin: str) -> ParamSet:
    """The base with ``row``'s scalars set, validated as a single run's would be; tables
    shared, not copied (the kernel runs every variant on the base's tables)."""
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
