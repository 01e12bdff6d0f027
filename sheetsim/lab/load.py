"""A lab test's channels as the model's columns want them, on the test's own time base:
mapped, converted to the columns' units and sheetsim's signs, CFC filtered where asked, and
time zero found (the ramp toe).  Putting them onto a run's time base, and comparing, is
``sheetsim.compare``'s job; this room knows column names and units, not the model.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import SheetsimError
from . import units
from .cfc import STANDARDS, check_cfc, cfc_filter
from .filterclass import FilterClass, filter_class, plan
from .isomme import Channel, LabTest
from .mapping import Mapping
from .timezero import first_crossing, parse_t0, parse_t0_from

STANDARD_NAMES = {"J211": "SAE J211-1", "ISO6487": "ISO 6487"}


@dataclass
class Processed:
    channel: Channel
    column: str
    t: np.ndarray                      # test time (s)
    y: np.ndarray                      # in the column's unit and sign
    raw: np.ndarray                    # the channel's own unit, filtered if filtered
    provenance: dict


@dataclass
class ProcessedTest:
    """A lab test's mapped channels on its own time base, with what was done to them."""

    channels: list                     # Processed, one per mapped model column
    notes: list                        # channels left out and why
    t0: float                          # test time of the ramp toe (s)
    t0_how: str
    cfc: float | None                  # the class the channels were filtered to, if any
    standard: str                      # J211 or ISO6487


def standard_key(standard) -> str:
    key = str(standard or "J211").upper().replace(" ", "").replace("-", "").replace("_", "")
    if key not in STANDARDS:
        raise SheetsimError(f"CFC standard {standard!r}: expected J211 or ISO6487")
    return key


def process(lab: LabTest, units_of: dict, g: float, *, mapping: Mapping | None = None, cfc=None,
            standard: str = "J211", t0=None, t0_from=None) -> ProcessedTest:
    """Every mapped channel of ``lab`` in its model column's unit (``units_of``: column name
    -> unit) and sheetsim's signs, CFC filtered where asked, and time zero, on the test's own
    time base; putting it onto a run's is ``sheetsim.compare``'s job."""
    mapping = mapping or Mapping.default()
    standard = standard_key(standard)
    if cfc is not None:
        cfc = check_cfc(cfc, None, standard)          # a number; checked against each channel's dt below
    if t0 is not None and t0_from is not None:
        raise SheetsimError("give --t0 or --t0-from, not both")
    notes, processed, by_column = list(lab.notes), [], {}
    for ch in lab.channels:
        if ch.error is not None:
            entry = mapping.resolve(ch.code)
            if entry is not None and entry.column is not None:     # a mapped channel must be read
                raise SheetsimError(f"{ch.error} (channel {ch.code}, mapped to {entry.column}; CODE = false in a "
                                    "--channels mapping file leaves it out)")
            notes.append(f"{ch.code}: left out, cannot be read: {ch.error}")
            continue
        if not ch.ok:
            notes.append(f"{ch.code}: left out, Data status {ch.status!r} ({ch.file})")
            continue
        if is_time_channel(lab, ch):
            notes.append(f"{ch.code}: a time channel (the time axis of others)")
            continue
        entry = mapping.resolve(ch.code)
        if entry is None:
            notes.append(f"{ch.code}: not mapped to a model column ({ch.name or 'no name'})")
            continue
        if entry.column is None:
            notes.append(f"{ch.code}: left out by {entry.source}")
            continue
        if entry.column in by_column:
            other = by_column[entry.column]
            raise SheetsimError(f"{ch.file}: channels {other.channel.code} and {ch.code} both map to {entry.column} "
                                f"({other.provenance['mapping']}, {entry.source}); choose one with a --channels "
                                "mapping file (CODE = false leaves one out)")
        p = _process(ch, entry, units_of[entry.column], g, cfc, standard)
        if p.provenance["warning"]:
            notes.append(f"{ch.code}: warning: {p.provenance['warning']}")
        processed.append(p)
        by_column[entry.column] = p
    used = {id(mapping.resolve(ch.code)) for ch in lab.channels}
    for entry in mapping.entries:
        if entry.source != "built-in" and id(entry) not in used:
            notes.append(f"warning: {entry.source}: {entry.pattern!r} matches no channel of the test (codes: "
                         f"{', '.join(ch.code for ch in lab.channels[:6])}{', ...' if len(lab.channels) > 6 else ''})")
    if not processed:
        raise SheetsimError(f"{lab.path}: no channel maps to a model column ({len(lab.channels)} channels; see "
                            "'sheetsim lab info' and give a --channels mapping file)")
    t0_value, t0_how = _time_zero(lab, processed, t0, t0_from, cfc, standard, g)
    for p in processed:
        p.provenance.update(t0=t0_value, t0_how=t0_how)
    if t0 is None and t0_from is None:
        notes.append("t0 not given: test time 0 is taken as the moment the front ramp-side wheel reaches the toe "
                     "(give --t0 SECONDS or --t0-from CODE:LEVEL)")
    return ProcessedTest(processed, notes, t0_value, t0_how, cfc, standard)


def is_time_channel(lab: LabTest, ch: Channel) -> bool:
    """A channel of times (dimension TI, or the reference of an explicit channel)."""
    if ch.iso is not None and ch.iso.dimension == "TI":
        return True
    refs = {c.get("Reference channel name", "").strip().upper() for c in lab.channels if c.reference == "explicit"}
    return bool(refs & {ch.code.strip().upper(), ch.name.strip().upper()} - {""})


def _series(ch: Channel):
    """(t, y, note): the samples with NOVALUE gaps filled linearly, missing ends dropped."""
    t, y = ch.t(), np.array(ch.values, dtype=float)
    good = np.isfinite(y)
    if y.size == 0:
        raise SheetsimError(f"{ch.file}: channel {ch.code} has 0 samples")
    if not good.any():
        raise SheetsimError(f"{ch.file}: channel {ch.code} has no values (all {y.size} samples NOVALUE)")
    first, last = int(np.argmax(good)), int(len(y) - 1 - np.argmax(good[::-1]))
    t, y, good = t[first:last + 1], y[first:last + 1], good[first:last + 1]
    note = ""
    if not good.all():
        y[~good] = np.interp(t[~good], t[good], y[good])
        note = f"{int((~good).sum())} NOVALUE samples interpolated"
    if first or last < len(ch.values) - 1:
        note = ", ".join(filter(None, [note, f"{first + len(ch.values) - 1 - last} NOVALUE samples at the ends dropped"]))
    return t, y, note


def _physical(ch: Channel, unit: str):
    """Refuse a channel holding a value no measurement of its quantity reaches (1e308 deg/s):
    compared, it would print an RMS error of inf."""
    limit, quantity = units.physical_limit(unit)
    with np.errstate(invalid="ignore"):
        beyond = np.flatnonzero(np.abs(ch.values) > limit)
    if beyond.size:
        k = int(beyond[0])
        raise SheetsimError(f"{ch.file}:{ch.data_line + k}: channel {ch.code}: {ch.values[k]:g} {unit} is beyond any "
                            f"measured {quantity} (at most {limit:.4g} {unit} in size; {beyond.size} such samples); a "
                            "corrupt or mis-scaled channel (leave it out with a --channels mapping: CODE = false)")


def _filter(ch: Channel, t, y, cfc, standard):
    """(y, text, warning): the channel filtered to ``cfc`` as sheetsim.lab.filterclass says."""
    fc = channel_filter_class(ch)
    run, text, warning = plan(fc, cfc, STANDARD_NAMES[standard])
    if fc.conflict:
        text += f"; {fc.conflict}"
    if not run:
        return y, text, warning
    dt = float(np.median(np.diff(t)))
    steps = np.diff(t)
    if steps.size and (steps.max() - steps.min()) > 0.01 * dt:
        raise SheetsimError(f"{ch.file}: channel {ch.code}: the sampling interval varies ({steps.min():.6g} to "
                            f"{steps.max():.6g} s); CFC filtering needs evenly spaced samples")
    check_cfc(cfc, dt, standard, what=f"channel {ch.code} (sampling interval {dt:.6g} s)")
    try:
        filtered = cfc_filter(y, dt, cfc, standard)
    except SheetsimError as exc:             # "50 samples are too few": say which channel
        raise SheetsimError(f"{ch.file}: channel {ch.code}: {exc}") from None
    return filtered, text, warning


def channel_filter_class(ch: Channel) -> FilterClass:
    """The filter class ``lab info`` shows and the loader acts on (one function for both)."""
    return filter_class(ch.code, ch.get("Channel frequency class"))


def _process(ch: Channel, entry, col_unit: str, g: float, cfc, standard) -> Processed:
    column = entry.column
    unit = entry.unit or ch.unit
    if unit is None:
        raise SheetsimError(f"{ch.file}: channel {ch.code} has no Unit; give unit = \"...\" for it in a --channels "
                            "mapping file")
    factor = units.factor(unit, col_unit, g=g, where=f"{ch.file}: channel {ch.code} -> {column}")
    _physical(ch, unit)
    iso = ch.iso
    if entry.axes == "sheetsim":
        axes_sign, reason = 1, "already in sheetsim's signs (axes = sheetsim)"
    elif iso is None:
        axes_sign, reason = 1, "no ISO direction: sign as recorded"
    else:
        axes_sign, reason = iso.sign_to_sheetsim()
    t, y, gap_note = _series(ch)
    raw, filter_text, warning = _filter(ch, t, y, cfc, standard)
    sign = entry.sign * axes_sign
    values = sign * entry.scale * factor * raw + entry.offset
    provenance = {
        "column": column, "unit": col_unit, "file": ch.file, "code": ch.code, "name": ch.name,
        "unit_from": unit, "factor": factor, "sign": sign, "sign_reason": reason + (
            "; sign = -1 in the mapping" if entry.sign == -1 else ""),
        "scale": entry.scale, "offset": entry.offset, "mapping": entry.source, "filter": filter_text,
        "samples": int(ch.values.size), "dt": ch.dt, "t_first": float(t[0]), "note": gap_note,
        "warning": warning,
    }
    return Processed(ch, column, t, values, raw, provenance)


def _time_zero(lab, processed, t0, t0_from, cfc, standard, g):
    if t0 is not None:
        value = parse_t0(t0)
        return value, f"--t0 {value:g}"
    if t0_from is None:
        return 0.0, "not given (test time 0)"
    spec = parse_t0_from(t0_from)
    match = next((p for p in processed if p.column == spec.target), None)
    if match is not None:
        t, y, unit, what = match.t, match.y, match.provenance["unit"], f"column {spec.target}"
    else:
        ch = lab.channel(spec.target)
        if ch is None:
            raise SheetsimError(f"--t0-from {t0_from}: {spec.target!r} is neither a channel of {lab.path} nor a mapped "
                                f"model column (mapped: {', '.join(p.column for p in processed)})")
        if ch.error is not None:
            raise SheetsimError(f"--t0-from {t0_from}: channel {ch.code} cannot be read: {ch.error}")
        if not ch.ok:
            raise SheetsimError(f"--t0-from {t0_from}: channel {ch.code} has Data status {ch.status!r}")
        done = next((p for p in processed if p.channel is ch), None)
        if done is not None:
            t, y = done.t, done.raw
        else:
            t, y, _ = _series(ch)
            y = _filter(ch, t, y, cfc, standard)[0]
        unit, what = ch.unit, f"channel {ch.code}"
    level = spec.level
    if spec.unit:
        if unit is None:
            raise SheetsimError(f"--t0-from {t0_from}: {what} has no unit to convert {spec.unit!r} to")
        level *= units.factor(spec.unit, unit, g=g, where=f"--t0-from {t0_from}")
    crossing = first_crossing(t, y, level)
    if crossing is None:
        raise SheetsimError(f"--t0-from {t0_from}: {what} never crosses {level:g} {unit or ''} (it runs from "
                            f"{np.min(y):.4g} to {np.max(y):.4g})".replace("  ", " "))
    return crossing, f"--t0-from {t0_from}: first crossing of {level:g} {unit or ''} on {what}".replace("  ", " ")


def describe(p: dict) -> str:
    """One line of provenance, for the command line and the workbook."""
    conv = f"{p['unit_from']} -> {p['unit']}" + (f" (x{p['factor']:.6g})" if p["factor"] != 1 else "")
    extra = []
    if p["scale"] != 1:
        extra.append(f"scale {p['scale']:g}")
    if p["offset"] != 0:
        extra.append(f"offset {p['offset']:g}")
    if p.get("note"):
        extra.append(p["note"])
    return (f"{p['column']} <- {p['code']} '{p['name']}': {conv}, sign {p['sign']:+d} ({p['sign_reason']}); "
            f"filter: {p['filter']}" + (f"; {', '.join(extra)}" if extra else ""))
