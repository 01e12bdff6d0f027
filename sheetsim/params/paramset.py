"""A complete set of inputs (scalars and tables) with where each value came from, and
the checks that turn a wrong value into a one-line error naming it."""
from __future__ import annotations

import copy
import difflib
import math
from dataclasses import dataclass, field

from ..errors import ParamError
from .schema import PARAM_BY_NAME, PARAMS, TABLE_BY_NAME

SIDE_WORDS = {"left": 1.0, "right": -1.0}


@dataclass
class ParamSet:
    values: dict[str, float]
    tables: dict[str, dict[str, list[float]]]
    notes: dict[str, str] = field(default_factory=dict)       # name -> source / estimate note
    origin: dict[str, str] = field(default_factory=dict)      # name -> "file:line" or "--set"
    vehicle: str = ""
    ramp: str = ""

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
        self.notes[name] = f"set by {origin}" if origin in ("--set", "python") else self.notes.get(name, "")

    def where(self, name: str) -> str:
        return self.origin.get(name, "template")

    def validate_changes(self, names) -> "ParamSet":
        """``validate`` for a copy of a valid set in which only ``names`` (scalars) changed:
        their rules and the checks that combine parameters; the tables are not re-read."""
        for name in names:
            _check_rule(PARAM_BY_NAME[name], self.values[name], self.where(name))
        _check_physics(self)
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
        _check_physics(self)
        return self


def unknown_message(kind: str, name: str, known) -> str:
    close = [k for k in known if k.startswith(name)] if name else []
    close = close or difflib.get_close_matches(name, list(known), n=1, cutoff=0.6)
    hint = f"; did you mean {close[0]}?" if close else ""
    return f"unknown {kind} '{name}'{hint}"


def parse_value(name: str, value, origin: str) -> float:
    spec = PARAM_BY_NAME[name]
    words = _words(spec)
    if words and isinstance(value, str) and value.strip().lower() in words:
        return words[value.strip().lower()]
    if isinstance(value, bool):
        raise ParamError(f"{name} = {value!r} ({origin}): expected a number in {spec.unit}")
    try:
        number = float(value)
    except (TypeError, ValueError):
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
    bad = {
        "positive": value <= 0,
        "nonnegative": value < 0,
        "finite": False,
        "side": value not in (1.0, -1.0),
        "switch": value not in (0.0, 1.0),
        "factor": value <= 0,
        "choice": value not in dict(spec.words).values(),
    }[spec.rule]
    if not math.isfinite(value):
        bad = True
    if bad:
        want = {"positive": "a number greater than 0", "nonnegative": "a number >= 0",
                "finite": "a finite number", "side": "1 (left) or -1 (right)", "switch": "1 (on) or 0 (off)",
                "factor": "a factor greater than 0", "choice": ""}[spec.rule]
        if spec.words:
            want = _want_words(dict(spec.words))
        raise ParamError(f"{spec.name} = {value:g} ({where}): expected {want} ({spec.unit}; {spec.description})")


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
        if n < 2 if name == "ramp_profile" else n < 1:
            raise ParamError(f"table {name} ({where}): needs at least {2 if name == 'ramp_profile' else 1} rows")
        for f in spec.fields:
            for i, v in enumerate(table[f], 1):
                if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                    raise ParamError(f"table {name} ({where}) row {i} {f} = {v!r}: expected a finite number")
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


def steepest_segment(ps: ParamSet, name: str) -> tuple[int, float]:
    """(1-based segment, slope) of a spring or damper table's steepest segment: the largest
    stiffness or damping it applies (its end segments extend beyond the table)."""
    table = ps.tables[name]
    key = "deflection" if "deflection" in table else "velocity"
    x, f = table[key], table["force"]
    slopes = [(f[i + 1] - f[i]) / (x[i + 1] - x[i]) for i in range(len(x) - 1)]
    i = max(range(len(slopes)), key=lambda k: slopes[k])
    return i + 1, slopes[i]


def _check_physics(ps: ParamSet):
    v = ps.values
    if not v["a_cg"] < v["wheelbase"]:
        raise ParamError(f"a_cg = {v['a_cg']:g} ({ps.where('a_cg')}): expected less than wheelbase = {v['wheelbase']:g} m")
    wheels = 2 * v["m_wheel_f"] + 2 * v["m_wheel_r"]
    if not v["mass"] > wheels:
        raise ParamError(f"mass = {v['mass']:g} ({ps.where('mass')}): expected more than the four wheels "
                         f"({wheels:g} kg)")
    i_roll_wheels = 2 * v["m_wheel_f"] * (v["track_f"] / 2) ** 2 + 2 * v["m_wheel_r"] * (v["track_r"] / 2) ** 2
    if not v["I_roll"] > i_roll_wheels:
        raise ParamError(f"I_roll = {v['I_roll']:g} ({ps.where('I_roll')}): expected more than the wheels' "
                         f"share {i_roll_wheels:.4g} kg m^2")
    b = v["wheelbase"] - v["a_cg"]
    i_pitch_wheels = 2 * v["m_wheel_f"] * v["a_cg"] ** 2 + 2 * v["m_wheel_r"] * b ** 2
    if not v["I_pitch"] > i_pitch_wheels:
        raise ParamError(f"I_pitch = {v['I_pitch']:g} ({ps.where('I_pitch')}): expected more than the wheels' "
                         f"share {i_pitch_wheels:.4g} kg m^2")
    if v["t_end"] < v["dt"]:
        raise ParamError(f"t_end = {v['t_end']:g} ({ps.where('t_end')}): expected at least one timestep dt = {v['dt']:g} s")
    rows = int(v["t_end"] / v["dt"]) + 3
    if rows > 1_048_576:
        raise ParamError(f"t_end/dt = {rows - 3} rows ({ps.where('t_end')}): a worksheet holds at most 1048573 timesteps")
    # explicit stability of a wheel on its stiffest spring line plus its tyre, with its
    # largest damping: the scheme is stable for k dt^2/m + 2 c dt/m < 4
    for axle, label in (("f", "front"), ("r", "rear")):
        stiff_name, k_spring, stiff_culprit = _stiffest_spring(ps, axle)
        tyre_name, k_tyre = f"k_tyre_{axle}", v[f"k_tyre_{axle}"]
        if v["tyre_limit"] > 0 and v[f"k_rim_{axle}"] > k_tyre:     # beyond p_max the rim contact's stiffness
            tyre_name, k_tyre = f"k_rim_{axle}", v[f"k_rim_{axle}"]
        damp_name, c, damp_culprit = _largest_damping(ps, axle)
        mass, dt = v[f"m_wheel_{axle}"], v["dt"]
        k_total = k_spring + k_tyre
        if k_total * dt * dt / mass + 2 * c * dt / mass >= 4:
            limit = 4 * mass / (c + math.sqrt(c * c + 4 * mass * k_total))   # root of the condition in dt
            if k_total * dt * dt / mass >= 2 * c * dt / mass:
                culprit = stiff_culprit if k_spring >= k_tyre else tyre_name
            else:
                culprit = damp_culprit
            tyre = (f"k_tyre_{axle}" if tyre_name.startswith("k_tyre") else f"{tyre_name} = {k_tyre:g} N/m (tyre_limit stiff)")
            raise ParamError(
                f"dt = {dt:g} s ({ps.where('dt')}) is beyond explicit stability for the {label} wheel: "
                f"{stiff_name} = {k_spring:g} N/m plus {tyre}, damping {damp_name} = {c:g} N s/m, "
                f"on m_wheel_{axle} = {mass:g} kg need dt < {limit:.4g} s (lower dt or {culprit})")
        if c * dt / mass >= 1:
            where = "" if "(" in damp_name else f" ({ps.where(damp_name)})"
            raise ParamError(
                f"{damp_name} = {c:g} N s/m{where} on m_wheel_{axle} = {mass:g} kg reverses the "
                f"travel speed every step at dt = {dt:g} s: needs {damp_culprit} < {mass / dt:.4g} N s/m or a smaller dt")


def _stiffest_spring(ps: ParamSet, axle: str) -> tuple[str, float, str]:
    """(what is named, stiffness, what to lower) of an axle's stiffest spring line: the
    trilinear curve's lines, or with spring_tables_on the table's steepest segment."""
    v = ps.values
    if v["spring_tables_on"] > 0:
        name = f"spring_table_{axle}"
        i, k = steepest_segment(ps, name)
        return f"{name} segment {i} (rows {i}-{i + 1}, {ps.where(name)})", k, f"{name} segment {i}"
    k_ride = v["k_s_f"] if axle == "f" else v["k_s_r"] * v["arb_factor_r"]
    ride_name = "k_s_f" if axle == "f" else "k_s_r x arb_factor_r"
    springs = {f"k_e_{axle}": v[f"k_e_{axle}"], f"k_t_{axle}": v[f"k_t_{axle}"], ride_name: k_ride}
    stiff = max(springs, key=springs.get)
    return stiff, springs[stiff], stiff


def _largest_damping(ps: ParamSet, axle: str) -> tuple[str, float, str]:
    """(what is named, damping, what to lower) of an axle's largest damping coefficient: the
    linear coefficients, or with damper_tables_on the table's steepest segment (plus, at the
    front, the stop's extra c_t_f - c_n_f)."""
    v = ps.values
    if v["damper_tables_on"] > 0:
        name = f"damper_table_{axle}"
        i, c = steepest_segment(ps, name)
        extra = max(0.0, v["c_t_f"] - v["c_n_f"]) if axle == "f" else 0.0
        label = (f"{name} segment {i} (rows {i}-{i + 1}, {ps.where(name)})"
                 + (" plus c_t_f - c_n_f on the stop" if extra > 0 else ""))
        return label, c + extra, f"{name} segment {i}"
    dampers = {"c_n_f": v["c_n_f"], "c_t_f": v["c_t_f"]} if axle == "f" else {"c_n_r": v["c_n_r"]}
    damp = max(dampers, key=dampers.get)
    return damp, dampers[damp], damp
