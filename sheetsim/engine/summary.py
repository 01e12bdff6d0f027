"""A run's headline results from its rows: the model's summary items (first row an event
flag is 1, or the last row), as plain numbers, None where an event did not happen."""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..errors import SheetsimError
from ..model import Model

if TYPE_CHECKING:
    import pandas as pd


def summarize(frame: pd.DataFrame, model: Model | None = None) -> dict:
    """Headline results: plain numbers, None where an event did not happen."""
    import pandas as pd             # loaded already when ``frame`` is a DataFrame

    if model is None:
        model = frame.attrs.get("model") if isinstance(frame, pd.DataFrame) else None
        if model is None:
            raise SheetsimError(f"summarize: expected the table sheetsim.simulate returns (it names its model), got "
                                f"{'a DataFrame without it' if isinstance(frame, pd.DataFrame) else type(frame).__name__}")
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


def as_summary(row: dict, model: Model) -> dict:
    """A batch kernel's row as ``summarize`` gives it: None where an event did not happen
    (NaN in the kernel), then finished the same way."""
    out = {}
    for item in model.summary:
        v = row[item.key]
        out[item.key] = None if (item.kind != "last" and v != v) else float(v)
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
