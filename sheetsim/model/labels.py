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

# parameters whose description cuts to no label ("Front: ride stiffness (line 2)" -> "Front")
LABELS = {
    "m_wheel_f": "Front unsprung mass, each wheel", "m_wheel_r": "Rear unsprung mass, each wheel",
    "k_tyre_f": "Front tyre vertical stiffness", "k_tyre_r": "Rear tyre vertical stiffness",
    "d_e_f": "Front extension travel to full extension", "d_e_r": "Rear extension travel to full extension",
    "d_t_f": "Front bump travel to the stop", "d_t_r": "Rear bump travel to the stop",
    "k_e_f": "Front stiffness beyond full extension", "k_e_r": "Rear stiffness beyond full extension",
    "k_s_f": "Front ride stiffness", "k_s_r": "Rear ride stiffness of the spring",
    "k_t_f": "Front suspension stop stiffness", "k_t_r": "Rear suspension stop stiffness",
    "aero_on": "Aerodynamics switch", "rr_coefficient": "Rolling resistance coefficient",
    "arch_on": "Wheel/arch contact switch", "grip_on": "Lateral tyre grip switch",
    "arm_on": "Front lower-arm/ramp contact switch", "slide_on": "Ground/sliding phase switch",
}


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
    text = LABELS.get(name) if name in PARAM_BY_NAME else None
    return (text or words(description)) + ("" if unit in ("-", "") else f" ({unit})")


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


def value_text(name: str, value: float, digits: int = 6) -> str:
    """A parameter's value as a reader wants it: a switch by its name ("stiff (1)", "off (0)"),
    a side by its side, any other number to ``digits`` significant digits."""
    spec = PARAM_BY_NAME.get(name)
    if spec is not None:
        word = next((w for w, v in spec.words if v == value), None)
        if word is None and spec.rule == "switch":
            word = "on" if value > 0 else "off"
        if word is None and spec.rule == "side":
            word = "left" if value > 0 else "right"
        if word is not None:
            return f"{word} ({value:g})"
    return f"{value:.{digits}g}"


def error_text(value, unit: str) -> str:
    """An error (RMS, peak) one decimal finer than its quantity, with the unit."""
    if value is None:
        return "no overlap"
    return f"{float(value):.{decimals(unit) + 1}f}" + ("" if unit in ("-", "") else f" {unit}")


def dt_decimals(dt: float) -> int:
    """The decimals that show a multiple of ``dt`` exactly: 3 for 1 ms, 5 for 0.25 ms."""
    for n in range(0, 13):
        if abs(round(dt, n) - dt) <= 1e-12 * max(abs(dt), 1e-300):
            return n
    return 12


def event_times(summary: dict, model, dt: float, row_events: bool) -> dict:
    """``summary`` with its event times free of float noise: a time read at a row (a multiple
    of dt, 51 x 0.001 = 0.051000000000000004) to dt's decimals; an instant interpolated
    within a step (step_events fraction: exit_t, contact_t, touch_t) left at its own
    precision unless ``row_events`` (then it too is a row's time)."""
    n = dt_decimals(dt)
    out = dict(summary)
    for item in model.summary:
        v = out.get(item.key)
        if item.kind == "first_time" and v is not None and (item.value == "t" or row_events):
            out[item.key] = round(float(v), n)
    if "stops_reached" in out:
        out["stops_reached"] = [{**x, "time_s": round(float(x["time_s"]), n)} for x in out["stops_reached"]]
    return out
