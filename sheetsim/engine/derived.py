"""Derived values: the Parameters sheet's formula cells, computed from the inputs in plain
Python (the same expressions the workbook writes), for a run, a batch variant and the
switch plan alike."""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from ..expr import ExprError, to_python
from ..expr.to_python import _HELPERS
from ..model import model_of

class DerivedNames:
    def param(self, name):
        return f"P[{name!r}]"

    def column(self, name, lag):
        raise ExprError(f"a derived parameter cannot read a column ({name})")

    def table(self, table, field):
        return f"T[{(table + '.' + field)!r}]"


def derived_code(derived, what: str = "derived"):
    """Code that computes ``derived`` (Derived items, in order) into the dict P."""
    names = DerivedNames()
    lines = [f"P[{d.name!r}] = {to_python(d.expr, names)}" for d in derived]
    return compile("\n".join(lines) or "pass", f"<sheetsim {what}>", "exec")


@lru_cache(maxsize=None)
def derived_env() -> dict:
    # derived parameters may look a value up in a table (a spring table's segment at 0); one
    # namespace for every call (the code only writes into its P): building it cost ~80 us
    env = {"math": math}
    exec(_HELPERS, env)
    return env


@lru_cache(maxsize=None)
def model_derived_code(model) -> object:
    """The compiled code of ``model``'s derived values (one per model, shared by every run)."""
    return derived_code(model.derived)


def derived_values(params, model=None, engine: str = "auto") -> dict[str, float]:
    # (engine is accepted for compatibility: derived values are plain Python either way)
    """Inputs plus derived parameters (the Parameters sheet's formula cells)."""
    model = model or model_of(params)
    values = dict(params.values)
    tables = {f"{t}.{f}": np.asarray(params.tables[t][f], dtype=float)
              for t, fields in model.tables.items() for f in fields}
    exec(model_derived_code(model), derived_env(), {"P": values, "T": tables})
    return values
