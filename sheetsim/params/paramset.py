"""A complete set of inputs (scalars and tables) with where each value came from, and
the checks that turn a wrong value into a one-line error naming it."""
from __future__ import annotations

import copy
import difflib
import math
from dataclasses import dataclass, field

from ..errors import ParamError
from .checks import check_physics, rule_ok
from .schema import PARAM_BY_NAME, PARAMS, RETIRED, TABLE_BY_NAME

SIDE_WORDS = {"left": 1.0, "right": -1.0}


@dataclass
class ParamSet:
    values: dict[str, float]
    tables: dict[str, dict[str, list[float]]]
    notes: dict[str, str] = field(default_factory=dict)       # name -> source / estimate note
    origin: dict[str, str] = field(default_factory=dict)      # name -> "file:line" or "--set"
    vehicle: str = ""
    ramp: str = ""
    # an estimate's spread as its file gives it beside the value (``log_sd``: the sd of ln(value),
    # docs/uq.md), and the groups of those that vary together (``[correlation.NAME]``: names,
    # correlation, source); ``uq --init`` takes them in place of its default percentages
    spreads: dict[str, float] = field(default_factory=dict)
    correlated: dict[str, dict] = field(default_factory=dict)

    def copy(self) -> "ParamSet":
        return copy.deepcopy(self)

    def __getitem__(self, name: str) -> float:
        return self.values[name]

    def with_values(self, **values) -> "ParamSet":
        """A copy with some scalars changed (``ps.with_values(speed_kmh=70)``)."""
        new = self.copy()
        for name, value in values.items():
            new.set(name, value, origin="python")
        new.validate()
        return new

    def set(self, name: str, value, origin: str = "--set"):
        if name in TABLE_BY_NAME:
            raise ParamError(f"{name} is a table; edit its rows in the template or workbook ({origin})")
        if name not in PARAM_BY_NAME:
            raise ParamError(unknown_message("parameter", name, PARAM_BY_NAME) + f" ({origin})")
        self.values[name] = parse_value(name, value, origin)
        self.origin[name] = origin
        self.spreads.pop(name, None)       # a new value: the old one's spread does not describe it
        self.notes[name] = f"set by {origin}" if origin in ("--set", "python") else self.notes.get(name, "")

    def where(self, name: str) -> str:
        return self.origin.get(name, "template")

    def validate_changes(self, names) -> "ParamSet":
        """``validate`` for a copy of a valid set in which only ``names`` (scalars) changed:
        their rules and the checks that combine parameters; the tables are not re-read."""
        for name in names:
            _check_rule(PARAM_BY_NAME[name], self.values[name], self.where(name))
        check_physics(self)
        return self

    def validate(self) -> "ParamSet":
        for spec in PARAMS:
            if spec.name not in self.values:
                raise ParamError(f"parameter {spec.name} is missing ({spec.description}, {spec.unit})")
            _check_rule(spec, self.values[spec.name], self.where(spec.name))
        extra = sorted(set(self.values) - set(PARAM_BY_NAME))
        if extra:
            raise ParamError(unknown_message("parameter", extra[0], PARAM_BY_NAME) + f" ({self.where(extra[0])})")
        _check_tables(self)
        check_physics(self)
        return self


def unknown_message(kind: str, name: str, known) -> str:
    if kind == "parameter" and name in RETIRED:
        return f"parameter '{name}' no longer exists: {RETIRED[name]}"
    close = [k for k in known if k.startswith(name)] if name else []
    close = close or difflib.get_close_matches(name, list(known), n=1, cutoff=0.6)
    hint = f"; did you mean {close[0]}?" if close else ""
    return f"unknown {kind} '{name}'{hint}"


def parse_value(name: str, value, origin: str) -> float:
    spec = PARAM_BY_NAME[name]
    words = _words(spec)
    if words and isinstance(value, str) and value.strip().lower() in words:
        return words[value.strip().lower()]
    if isinstance(value, bool) or (isinstance(value, str) and not value.isascii()):
        # float() reads other scripts' digits ("٧٨.٩"); a parameter is written in ASCII digits
        raise ParamError(f"{name} = {value!r} ({origin}): expected a number in {spec.unit}")
    try:
        number = float(value)
    except (TypeError, ValueError, OverflowError):
        want = ("left, right, 1 or -1" if spec.rule == "side" else _want_words(words)) if words \
            else f"a number in {spec.unit}"
        raise ParamError(f"{name} = {value!r} ({origin}): expected {want}") from None
    if not math.isfinite(number):
        raise ParamError(f"{name} = {value!r} ({origin}): expected a finite number in {spec.unit}")
    return number


def _words(spec) -> dict[str, float]:
    """The words a parameter accepts for its numbers (files and --set; the workbook holds numbers)."""
    return SIDE_WORDS if spec.rule == "side" else dict(spec.words)


def _want_words(words: dict[str, float]) -> str:
    said = [f"{w} ({v:g})" for w, v in words.items()]
    return ", ".join(said[:-1]) + " or " + said[-1]


def _check_rule(spec, value, where):
    if not rule_ok(spec, value):
        want = {"positive": "a number greater than 0", "nonnegative": "a number >= 0",
                "finite": "a finite number", "side": "1 (left) or -1 (right)", "switch": "1 (on) or 0 (off)",
                "factor": "a factor greater than 0", "choice": ""}[spec.rule]
        if spec.words:
            want = _want_words(dict(spec.words))
        elif abs(value) > spec.limit:        # the rule holds but not the magnitude: say the range
            low = -spec.limit if spec.rule in ("finite",) else 0
            want = f"a number from {low:g} to {spec.limit:g}"
        raise ParamError(f"{spec.name} = {value:g} ({where}): expected {want} ({spec.unit}; {spec.description})")


# rows a table may have; a point table's points are columns (about 10 a body point, 2 a rear
# point: 1000 of each is some 12,500 columns, of Excel's 16,384), its sums and lowest point
# formulas over 50 points at a time (model.reductions)
MAX_TABLE_ROWS = 1000
MAX_ROWS = {"rear_points": 1000, "body_points": 1000}
TABLE_LIMIT = 1e12                     # any table value's magnitude (forces in N, lengths in m)


def _finite(v) -> bool:
    """A finite number within TABLE_LIMIT; a 400-digit integer too (float() would overflow)."""
    return abs(v) <= TABLE_LIMIT and math.isfinite(v)


def _check_tables(ps: ParamSet):
    for name, spec in TABLE_BY_NAME.items():
        table = ps.tables.get(name)
        where = ps.where(name)
        if table is None:
            raise ParamError(f"table {name} is missing ({spec.description})")
        lengths = {f: len(table.get(f, [])) for f in spec.fields}
        if len(set(lengths.values())) != 1:
            raise ParamError(f"table {name} ({where}): columns {', '.join(spec.fields)} must have the same "
                             f"number of rows, got {lengths}")
        n = next(iter(lengths.values()))
        most = MAX_ROWS.get(name, MAX_TABLE_ROWS)
        if n > most:                   # refused before the model's formulas are built from it
            raise ParamError(f"table {name} ({where}): {n} rows; at most {most} are allowed")
        if n < 2 if name == "ramp_profile" else n < 1:
            raise ParamError(f"table {name} ({where}): needs at least {2 if name == 'ramp_profile' else 1} rows")
        for f in spec.fields:
            for i, v in enumerate(table[f], 1):
                if isinstance(v, bool) or not isinstance(v, (int, float)) or not _finite(v):
                    text = repr(v) if len(repr(v)) <= 40 else repr(v)[:37] + "..."
                    raise ParamError(f"table {name} ({where}) row {i} {f} = {text}: expected a finite number "
                                     f"of magnitude at most {TABLE_LIMIT:g}")
    pitch = ps.tables["aero"]["pitch_deg"]
    if len(pitch) < 2 or any(not b > a for a, b in zip(pitch, pitch[1:])):
        raise ParamError(f"table aero ({ps.where('aero')}): needs at least 2 rows with pitch_deg increasing")
    dist = ps.tables["ramp_profile"]["distance"]
    where = ps.where("ramp_profile")
    if dist[0] != 0:
        raise ParamError(f"table ramp_profile ({where}) row 1 distance = {dist[0]:g}: the toe must be at distance 0")
    for i in range(1, len(dist)):
        if not dist[i] > dist[i - 1]:
            raise ParamError(f"table ramp_profile ({where}) row {i + 1} distance = {dist[i]:g}: distances must "
                             f"increase (row {i} is {dist[i - 1]:g})")
    if any(h < 0 for h in ps.tables["ramp_profile"]["height"]):
        raise ParamError(f"table ramp_profile ({where}): heights must be >= 0")
    for name, key, what in (("spring_table_f", "deflection", "deflection"), ("spring_table_r", "deflection", "deflection"),
                            ("damper_table_f", "velocity", "velocity"), ("damper_table_r", "velocity", "velocity")):
        _check_curve(ps, name, key, what)


def _check_curve(ps: ParamSet, name: str, key: str, what: str):
    """A spring or damper table: at least two rows, the key strictly increasing and spanning
    0 (ride height, or no speed), the force never falling as the key rises."""
    table, where = ps.tables[name], ps.where(name)
    keys, forces = table[key], table["force"]
    if len(keys) < 2:
        raise ParamError(f"table {name} ({where}): needs at least 2 rows ({key} and force)")
    for i in range(1, len(keys)):
        if not keys[i] > keys[i - 1]:
            raise ParamError(f"table {name} ({where}) row {i + 1} {key} = {keys[i]:g}: the {key} must increase "
                             f"(row {i} is {keys[i - 1]:g})")
        if forces[i] < forces[i - 1]:
            raise ParamError(f"table {name} ({where}) row {i + 1} force = {forces[i]:g}: the force must not fall as "
                             f"the {what} rises (row {i} is {forces[i - 1]:g}); a falling force is a negative "
                             "stiffness or damping, unstable in the explicit scheme")
    if not keys[0] <= 0 <= keys[-1]:
        zero = "ride height (deflection 0)" if key == "deflection" else "zero speed"
        raise ParamError(f"table {name} ({where}): its {key} runs from {keys[0]:g} to {keys[-1]:g}; it must include "
                         f"{zero}, as the model takes its forces relative to the table's force there")
