"""Units of test channels and how they convert to the model's columns.

A unit string is read from the channel's ``Unit`` header (or a mapping file); it is
normalised (case of the prefix kept, spaces dropped, ``°`` = deg, ``²`` = ^2, ``sec`` = s,
``µ`` = u)
and must be one of the units below. An unknown unit is an error, never a guess.
"""
from __future__ import annotations

import math
import re

from ..errors import SheetsimError

STANDARD_GRAVITY = 9.80665          # m/s^2, the "g" of accelerometer channels (ISO 80000-3)

# quantity -> {normalised unit: factor to the quantity's SI unit}
_UNITS = {
    "angular velocity": {"rad/s": 1.0, "deg/s": math.pi / 180.0, "rpm": 2.0 * math.pi / 60.0},
    "angle": {"rad": 1.0, "deg": math.pi / 180.0},
    # um: NHTSA chest deflections; in, ft: US labs (exact, by the 1959 yard)
    "length": {"m": 1.0, "mm": 1e-3, "cm": 1e-2, "um": 1e-6, "in": 0.0254, "ft": 0.3048},
    "acceleration": {"m/s^2": 1.0, "g": STANDARD_GRAVITY, "mm/s^2": 1e-3},
    "angular acceleration": {"rad/s^2": 1.0, "deg/s^2": math.pi / 180.0},
    "velocity": {"m/s": 1.0, "km/h": 1.0 / 3.6, "mm/s": 1e-3},
    "time": {"s": 1.0, "ms": 1e-3},
    "force": {"N": 1.0, "kN": 1e3, "lbf": 4.4482216152605},     # lbf: 0.45359237 kg x standard gravity
    "voltage": {"V": 1.0, "mV": 1e-3},
    "dimensionless": {"1": 1.0, "-": 1.0},
}
_QUANTITY = {u: q for q, units in _UNITS.items() for u in units}
# beyond these (SI) no channel of a vehicle test is a measurement: 1e6 deg/s, 1e5 deg, 10 km,
# 1e5 g, ...; such a value is a corrupt or mis-scaled channel, refused rather than compared
PHYSICAL = {"angular velocity": 1e6 * math.pi / 180.0, "angle": 1e5 * math.pi / 180.0, "length": 1e4,
            "acceleration": 1e5 * STANDARD_GRAVITY, "angular acceleration": 1e9, "velocity": 1e4, "time": 1e6,
            "force": 1e9, "voltage": 1e6, "dimensionless": 1e12}
_ALIASES = {
    "deg/sec": "deg/s", "degree/s": "deg/s", "degrees/s": "deg/s", "degs": "deg/s", "dps": "deg/s",
    "rad/sec": "rad/s", "1/min": "rpm", "u/min": "rpm",
    "degree": "deg", "degrees": "deg",
    "m/s/s": "m/s^2", "m/(s*s)": "m/(s^2)", "m/s**2": "m/s^2", "m/s2": "m/s^2", "m/(s^2)": "m/s^2",
    "m*s^-2": "m/s^2", "ms^-2": "m/s^2", "G": "g",
    "rad/(s*s)": "rad/s^2", "rad/s/s": "rad/s^2", "rad/s2": "rad/s^2", "rad/(s^2)": "rad/s^2",
    "deg/(s*s)": "deg/s^2", "deg/s/s": "deg/s^2", "deg/s2": "deg/s^2",
    "sec": "s", "msec": "ms", "kph": "km/h",
    "micron": "um", "microns": "um", "inch": "in", "inches": "in", "foot": "ft", "feet": "ft",
}


def normalise(unit: str | None) -> str | None:
    """The canonical spelling of ``unit`` or None when it is not one sheetsim knows."""
    if unit is None:
        return None
    u = str(unit).strip().replace(" ", "").replace("\u00b0", "deg").replace("\u00ba", "deg")
    u = u.replace("\u00b2", "^2").replace("\u2212", "-")
    u = re.sub("^[\u00b5\u03bc]", "u", u)               # micro sign or Greek mu: um
    u = re.sub(r"(?i)^deg(rees?)?", "deg", u)
    u = re.sub(r"(?i)sec$", "s", u) if u.lower() not in ("sec", "msec") else u
    for candidate in (u, u.lower()):
        candidate = _ALIASES.get(candidate, candidate)
        candidate = _ALIASES.get(candidate, candidate)
        if candidate in _QUANTITY:
            return candidate
    if u == "G":
        return "g"
    return None


def quantity(unit: str) -> str | None:
    u = normalise(unit)
    return None if u is None else _QUANTITY[u]


def factor(from_unit: str, to_unit: str, *, g: float = STANDARD_GRAVITY, where: str = "") -> float:
    """The number to multiply values in ``from_unit`` by to get ``to_unit``. ``g`` is the
    gravity the *target* column divides by (the model's own ``g`` parameter for ``az_g``);
    a channel in g is standard gravity, 9.80665 m/s^2."""
    prefix = f"{where}: " if where else ""
    a, b = normalise(from_unit), normalise(to_unit)
    if a is None:
        raise SheetsimError(f"{prefix}unit {from_unit!r} is not one sheetsim converts ({known_units()}); "
                            "give the channel's unit in a --channels mapping file (unit = \"...\")")
    if b is None:
        raise SheetsimError(f"{prefix}the model column's unit {to_unit!r} is not one sheetsim converts")
    if _QUANTITY[a] != _QUANTITY[b]:
        raise SheetsimError(f"{prefix}unit {from_unit!r} ({_QUANTITY[a]}) cannot be converted to {to_unit!r} "
                            f"({_QUANTITY[b]})")
    si_from = _UNITS[_QUANTITY[a]][a]
    si_to = g if b == "g" else _UNITS[_QUANTITY[b]][b]
    return si_from / si_to


def physical_limit(unit: str) -> tuple[float, str]:
    """(the largest magnitude a measured ``unit`` value may have, in ``unit``; the quantity)."""
    u = normalise(unit)
    q = _QUANTITY[u]
    return PHYSICAL[q] / _UNITS[q][u], q


def known_units() -> str:
    return "; ".join(f"{q}: {', '.join(units)}" for q, units in _UNITS.items())
