"""Any name in words with its unit, and a value to the precision that fits its unit: the one
place figures, the report, the workbook and the command line take them from, so they all
say the same ("Roll rate (deg/s)", "193.9 deg", an event time to 1 ms).

A label comes from the schema's own description (a Simulation column, a summary item, a
parameter), cut at its first qualifying clause; the unit is the schema's unit.
"""
from __future__ import annotations

import math
import re

from ..params import PARAM_BY_NAME

NOT_REACHED = "not reached"          # an event that did not happen within t_end, in words

# decimals a value of each unit is shown to: 1 ms, 0.1 deg, 1 mm, 0.01 g ...
DECIMALS = {"s": 3, "deg": 1, "deg/s": 1, "deg/s^2": 0, "m": 3, "mm": 1, "m/s": 2, "km/h": 1, "g": 2,
            "m/s^2": 2, "N": 0, "N/m": 0, "N s/m": 0, "kg": 1, "kg m^2": 1, "-": 0, "%": 1}
_CUT = re.compile(r" \(|: |; | while | in g$|, until ")


def decimals(unit: str) -> int:
    return DECIMALS.get(unit, 3)


def excel_format(unit: str) -> str:
    """The workbook number format of a value in ``unit`` ("0.000" for seconds)."""
    n = decimals(unit)
    return "0" if n == 0 else "0." + "0" * n


def fmt(value, unit: str, *, with_unit: bool = True) -> str:
    """``value`` to its unit's precision, with the unit; an event that did not happen in words."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return NOT_REACHED
    text = f"{float(value):.{decimals(unit)}f}"
    return f"{text} {unit}" if with_unit and unit not in ("-", "") else text


def sig_format(value: float, digits: int = 6) -> str:
    """A workbook number format showing ``value`` exactly to ``digits`` significant digits
    (parameter inputs vary from 1e-4 s to 2e6 N/m: one fixed format fits none of them)."""
    if not math.isfinite(value) or (value == int(value) and abs(value) < 1e9):
        return "0"
    text = f"{abs(value):.{digits}g}"
    if "e" in text:
        mantissa = text.split("e")[0]
        n = len(mantissa.split(".")[1]) if "." in mantissa else 0
        return ("0." + "0" * n if n else "0") + "E+00"
    n = len(text.split(".")[1]) if "." in text else 0
    return "0." + "0" * n if n else "0"


def words(description: str) -> str:
    """A schema description cut to a label: 'Suspension travel front left (+ bump, 0 at ride
    height)' -> 'Suspension travel front left'."""
    short = _CUT.split(description, maxsplit=1)[0].strip().rstrip(",.")
    return short[:1].upper() + short[1:] if not short.startswith("c.g.") else short


def label(name: str, model=None) -> str:
    """``name`` (a Simulation column, a summary key or a parameter) in words with its unit:
    'Roll rate (deg/s)'.  A name the schema does not know comes back as it is."""
    description, unit = describe(name, model)
    if description is None:
        return name
    return words(description) + ("" if unit in ("-", "") else f" ({unit})")


def describe(name: str, model=None) -> tuple[str | None, str]:
    """(description, unit) of ``name`` from the model (columns, summary items, derived values)
    or the parameter schema; (None, "") when neither knows it."""
    if model is not None:
        for c in model.columns:
            if c.name == name:
                return c.description, c.unit
        for item in model.summary:
            if item.key == name:
                return item.description, item.unit
        for d in model.derived:
            if d.name == name:
                return d.description, d.unit
    spec = PARAM_BY_NAME.get(name)
    if spec is not None:
        return spec.description, spec.unit
    return None, ""
