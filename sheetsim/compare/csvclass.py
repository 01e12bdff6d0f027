"""The filter class of a CSV of Simulation columns, and what it does to a comparison.

A CSV's ``# cfc = N`` line (sheetsim.lab.csvheader) says its columns are already CFC N: by
default (``--cfc-model same``) the model's outputs are then filtered at N too, as a lab test's
are at its ``--cfc``, so like is compared with like. ``--cfc M`` with such a CSV filters its
columns as a lab channel's (sheetsim.lab.filterclass.plan: again at M when M is lower than N,
as is when equal, left with a warning when higher) and the model is filtered at M: the class
asked for wins. A CSV that states no class is compared as before, and a note says so.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..errors import SheetsimError
from ..lab.cfc import cfc_filter, check_cfc
from ..lab.csvheader import Stated
from ..lab.filterclass import plan
from ..lab.load import STANDARD_NAMES

if TYPE_CHECKING:
    import pandas as pd

NO_CLASS = "states no filter class (a '# cfc = N' line above the header)"


def refilter(test: pd.DataFrame, path, stated: Stated, cfc: float, standard: str) -> str:
    """``--cfc cfc`` on the columns of ``test`` (in place), as a lab channel's; what was done."""
    run, text, warning = plan(stated.filter_class(), cfc, STANDARD_NAMES[standard])
    if not run:
        return f"warning: {warning}" if warning else text
    t = test["t"].to_numpy()
    steps = np.diff(t)
    dt = float(np.median(steps))
    if steps.max() - steps.min() > 0.01 * dt:
        raise SheetsimError(f"{path}: --cfc {cfc:g}: the time steps vary ({steps.min():.6g} to {steps.max():.6g} s); "
                            "CFC filtering needs evenly spaced rows")
    check_cfc(cfc, dt, standard, what=f"{path} (time step {dt:.6g} s)")
    for column in test.columns[1:]:
        try:
            test[column] = cfc_filter(test[column].to_numpy(), dt, cfc, standard)
        except SheetsimError as exc:          # "50 samples are too few": say which file
            raise SheetsimError(f"{path}: column {column}: {exc}") from None
    return text


def stated_text(stated: Stated) -> str:
    """The class the CSV states, or that it states none."""
    return stated.filter_class().text if stated.cfc is not None else NO_CLASS


def stated_model_class(stated: Stated, dt: float, standard: str, notes: list) -> float | None:
    """The class the model's outputs are filtered at for a CSV stating ``stated`` (no --cfc,
    --cfc-model same). A class the model's step cannot filter at (CFC 1000 at 1 ms) holds
    nothing the model's outputs have: they are compared unfiltered, and a note says why."""
    if not stated.cfc:
        return None
    try:
        return check_cfc(stated.cfc, dt, standard, what=f"the model's outputs (dt {dt * 1000:g} ms)")
    except SheetsimError as exc:
        notes.append(f"note: the model's outputs are compared unfiltered: {exc}")
        return None


def class_notes(stated: Stated, test: str, cfc, cfc_model, standard: str) -> list[str]:
    """One line: what the test's columns are (``test``) and the model's filter; none for a CSV
    that says it is unfiltered and is compared so (nothing to say, as for a plain CSV)."""
    if stated.cfc == 0 and cfc is None and not cfc_model:
        return []
    if cfc_model:
        model = (f"the model's outputs are filtered CFC {cfc_model:g} ({STANDARD_NAMES[standard]}) for the comparison"
                 " (--cfc-model none compares them unfiltered)")
    else:
        model = "the model's outputs are compared unfiltered"
    return [f"{test}; {model}"]
