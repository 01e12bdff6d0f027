"""Any name of the model explained: a Simulation column, an input parameter, a derived
parameter, a summary item or a table.

``explain(name, params)`` says what it is (description, unit, the paper's step), how it is
computed (the Excel formula as in one row of the workbook, the same as Python), what it
reads and what reads it; with ``at`` (a time) its value and the values it was computed
from.  ``chain`` walks from a name down to the inputs it rests on, ``path`` finds the
shortest chain between two names (both in ``reads``), so an auditor can go from a
summary value to the parameters behind it one cell at a time.

The references come from the expression trees themselves (``walk``), the Excel text from
the workbook's own reference printer (``sheetsim.workbook.layout``), the Python text from
the Python back end: what is explained is exactly what the workbook and evaluator compute.
"""
from __future__ import annotations

import math

import numpy as np
from xlsxwriter.utility import xl_rowcol_to_cell

from ..engine import derived_values, n_rows, simulate, summarize
from ..errors import SheetsimError
from ..expr import to_excel, to_python
from ..expr.to_python import _HELPERS
from ..model import STEPS, model_of
from ..params import load_params
from ..workbook import layout as L
from ..workbook.layout import PARAM_SHEET, SUMMARY_SHEET, FormulaNames, Layout
from ..workbook.writer import summary_formula
from .reads import Index, _index, _names, _typed, all_names, chain, inputs_of, path, references, summary_reads

__all__ = ["Index", "KINDS", "all_names", "chain", "explain", "inputs_of", "path", "python_eval", "python_text",
           "references", "summary_reads"]

KINDS = ("column", "parameter", "derived", "summary", "table")
DEFAULT_ROW = 100        # the Excel row whose formula is shown unless asked otherwise


# -- printers --------------------------------------------------------------------------

class _PythonNames:
    """Columns as arrays indexed by the row i (0 at t = 0), parameters by the workbook's
    defined names, table columns as T[defined name] (a table column's name, aero_cl say, may
    also be a Simulation column's)."""

    def param(self, name):
        return name

    def column(self, name, lag):
        return f"{name}[i-1]" if lag else f"{name}[i]"

    def table(self, table, field):
        return f"T[{table + '_' + field!r}]"


def python_text(expr) -> str:
    return to_python(expr, _PythonNames())


def python_eval(text: str, frame, values: dict, tables: dict, i: int) -> float:
    """Evaluate ``python_text`` at row ``i`` (columns from ``frame``, parameters from
    ``values``, tables as ``{table_field: array}``): the check that the text is the model."""
    env = {"math": math, "np": np, "i": i}
    exec(_HELPERS, env)
    env.update(values)
    env["T"] = tables
    values_2d = frame.to_numpy()          # one array (a column each would copy the frame's attrs)
    env.update({c: values_2d[:, k] for k, c in enumerate(frame.columns)})
    return float(eval(text, env))


def _layout(model, params):
    return Layout.plan(model, params, n_rows(params))


# -- explain ----------------------------------------------------------------------------

def explain(name: str, params=None, at: float | None = None, row: int | None = None) -> dict:
    """What ``name`` is, computes, reads and is read by (see the module docstring).

    ``params``: a ParamSet (default the default vehicle on the default ramp); ``row``: the
    Excel row of the Simulation sheet whose formula is shown (default 100, or the row of
    ``at``); ``at``: a time (s): the value then and the values it was computed from."""
    params = load_params() if params is None else params
    model = model_of(params)
    index = _index(model)
    kind = index.lookup(name)
    lay = _layout(model, params)
    first_row = L.SIM_FIRST_ROW + 1                          # Excel row of t = 0
    i = None if at is None else _row_of(at, params)
    if row is None:
        row = DEFAULT_ROW if i is None else first_row + i
    elif not first_row <= row <= lay.last_row + 1:
        raise SheetsimError(f"--row {row}: expected a Simulation row from {first_row} (t = 0) to "
                            f"{lay.last_row + 1} (t_end = {params['t_end']:g} s)")
    elif i is not None and row != first_row + i:
        raise SheetsimError(f"--row {row} and --at {at:g} name different rows (t = {at:g} s is row {first_row + i}); "
                            "give one of them")
    row = min(row, lay.last_row + 1)
    out = {"name": name, "kind": kind, "unit": None, "description": None, "step": None, "excel": None,
           "python": None, "reads": [], "read_by": list(index.read_by[name])}
    out["read_by_detail"] = [{"name": n, "kind": index.kind[n]} for n in index.read_by[name]]
    values = derived_values(params, model)
    if kind == "column":
        _explain_column(out, index.columns[name], lay, row, first_row, params)
    elif kind in ("parameter", "derived"):
        _explain_scalar(out, name, kind, index, lay, params, values)
    elif kind == "summary":
        _explain_summary(out, index.summary[name], lay)
    else:
        _explain_table(out, name, index, params)
    if kind == "summary":
        if at is not None:
            raise SheetsimError(f"--at: {name} is a summary value, read at one row of the run; --at applies to "
                                "Simulation columns and parameters")
        out["at"] = _summary_at(index.summary[name], params, model)
    elif at is not None:
        out["at"] = _at(out, kind, name, i, params, model, values)
    return out


def _row_of(at: float, params) -> int:
    t_end, dt = params["t_end"], params["dt"]
    if not (isinstance(at, (int, float)) and math.isfinite(at)) or at < -1e-12 or at > t_end + 1e-9:
        raise SheetsimError(f"--at {at:g}: expected a time from 0 to t_end = {t_end:g} s")
    return min(int(round(at / dt)), n_rows(params) - 1)


def _detail(refs, index, lay, excel_row=None):
    out = []
    for r in refs:
        d = dict(r)
        kind = d["kind"]
        if kind == "column":
            c = index.columns[d["name"]]
            d.update(unit=c.unit, description=c.description, excel_column=lay.col_letter(d["name"]))
            if excel_row is not None:
                d["excel"] = f"{d['excel_column']}{excel_row + d['offset']}"
        elif kind == "derived":
            dv = index.derived[d["name"]]
            d.update(unit=dv.unit, description=dv.description)
        elif kind == "parameter":
            spec = index.inputs[d["name"]]
            d.update(unit=spec.unit, description=spec.description)
        else:
            spec = index.tables[d["name"]]
            d.update(unit=", ".join(spec.units), description=spec.description)
        out.append(d)
    return out


def _explain_column(out, c, lay, row, first_row, params):
    names = FormulaNames(lay)
    index = _index(lay.model)
    expr = c.init if (row == first_row and c.init is not None) else c.expr
    refs = _typed(references(expr), index.derived)
    out.update(unit=c.unit, description=c.description, step=STEPS[c.step], section=f"docs/model.md §3.{c.step}",
               excel_column=lay.col_letter(c.name), row=row, t=(row - first_row) * params["dt"],
               excel="=" + to_excel(expr, names).format(r=row, p=row - 1), python=python_text(expr),
               reads=_names(refs), reads_detail=_detail(refs, index, lay, row))
    if c.init is not None:
        # a state column: its first row starts the state, every later row advances it
        other = c.expr if expr is c.init else c.init
        other_row = first_row + 1 if expr is c.init else first_row
        other_refs = _typed(references(other), index.derived)
        key = "later_rows" if expr is c.init else "first_row"
        out[key] = {"row": other_row, "excel": "=" + to_excel(other, names).format(r=other_row, p=other_row - 1),
                    "python": python_text(other), "reads": _names(other_refs)}


def _explain_scalar(out, name, kind, index, lay, params, values):
    cell = f"{PARAM_SHEET}!{xl_rowcol_to_cell(lay.param_rows[name], 1, True, True)}"
    out.update(value=values[name], cell=cell)
    if kind == "parameter":
        spec = index.inputs[name]
        note = params.notes.get(name, "")
        out.update(unit=spec.unit, description=spec.description, source=note,
                   estimate=note.startswith("Estimate:"), origin=params.where(name), rule=spec.rule,
                   excel=f"{cell} (the input cell, defined name {name})", python=f"params[{name!r}]")
    else:
        d = index.derived[name]
        refs = index.reads[name]
        text = to_excel(d.expr, FormulaNames(lay)).replace("{r}", "").replace("{p}", "")
        out.update(unit=d.unit, description=d.description, excel="=" + text, python=python_text(d.expr),
                   reads=_names(refs), reads_detail=_detail(refs, index, lay))


def _explain_summary(out, item, lay):
    index = _index(lay.model)
    if item.kind == "last":
        py = f"{item.value}[np.flatnonzero({lay.model.summary_final_when_zero} == 1.0)[-1]]  # the last row where the model applies"
    else:
        target = item.value
        py = f"{target}[np.flatnonzero({item.flag} == 1.0)[0]]  # None when {item.flag} never becomes 1"
    refs = index.reads[item.key]
    out.update(unit=item.unit, description=item.description, summary_kind=item.kind,
               cell=f"{SUMMARY_SHEET}!$B${lay.summary_rows[item.key] + 1}", excel=summary_formula(item, lay, lay.model),
               python=py, reads=_names(refs), reads_detail=_detail(refs, index, lay))


def _explain_table(out, name, index, params):
    spec = index.tables[name]
    note = params.notes.get(name, "")
    out.update(unit=", ".join(f"{f} {u}" for f, u in zip(spec.fields, spec.units)), description=spec.description,
               fields=list(spec.fields), source=note, estimate=note.startswith("Estimate:"),
               origin=params.where(name), value={f: list(params.tables[name][f]) for f in spec.fields},
               excel=", ".join(f"{name}_{f}" for f in spec.fields) + " (defined names of the table columns)",
               python=", ".join(f"{name}_{f}" for f in spec.fields))


def _at(out, kind, name, i, params, model, values) -> dict:
    if kind in ("parameter", "derived", "table"):
        return {"t": i * params["dt"], "value": out["value"]}
    frame = _plain(simulate(params))
    inputs = []
    for r in out["reads_detail"]:
        v = dict(name=r["name"], kind=r["kind"])
        if r["kind"] == "column":
            v.update(offset=r["offset"], value=float(frame[r["name"]].iloc[i + r["offset"]]))
        elif r["kind"] == "table":
            v["value"] = {f: list(params.tables[r["name"]][f]) for f in model.tables[r["name"]]}
        else:
            v["value"] = values[r["name"]]
        inputs.append(v)
    tables = {f"{t}_{f}": np.asarray(params.tables[t][f], dtype=float)
              for t, fields in model.tables.items() for f in fields}
    return {"t": float(frame["t"].iloc[i]), "index": i, "value": float(frame[name].iloc[i]), "reads": inputs,
            "python_value": python_eval(out["python"], frame, values, tables, i)}


def _summary_at(item, params, model) -> dict:
    frame = simulate(params)
    value = summarize(frame)[item.key]
    frame = _plain(frame)
    if item.kind == "last":             # the last row where the model applies, as the sheet reads it
        i = int(np.flatnonzero(frame[model.summary_final_when_zero].to_numpy() == 1.0)[-1])
    else:
        hits = np.flatnonzero(frame[item.flag].to_numpy() == 1.0)
        if hits.size == 0:
            return {"t": None, "index": None, "value": None,
                    "note": f"{item.flag} never becomes 1 by t_end = {params['t_end']:g} s"}
        i = int(hits[0])
    reads = [{"name": n, "kind": "column", "offset": 0, "value": float(frame[n].iloc[i])} for n in summary_reads(item, model)]
    return {"t": float(frame["t"].iloc[i]), "index": i, "value": value, "reads": reads}


def _plain(frame):
    """The run without its model in attrs (pandas deep-copies attrs into every column read)."""
    frame.attrs = {}
    return frame
