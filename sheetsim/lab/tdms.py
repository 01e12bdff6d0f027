"""A TDMS file (NI DIAdem, LabVIEW) as a lab test, read with npTDMS (the ``sheetsim[tdms]``
extra, imported only when a TDMS file is read).

Every numeric channel of every group is a channel named by its TDMS name (``group/name`` when
two groups use one name), so a mapping file maps it by name or pattern, and a name that is an
ISO channel code maps by the built-in mapping. Its unit is the ``unit_string`` property; its
time base the waveform properties (t = ``wf_start_offset`` + i ``wf_increment``, in s) or,
without them, a time channel of its group (named ``t``, ``time`` or ``Time [ms]``; see
sheetsim.lab.dialect). A channel with neither cannot be read: it is left out unless mapped, and
a file where no channel has a time base is an error.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import SheetsimError
from . import units
from .channels import Channel, LabTest, norm
from .dialect import time_column


def read_tdms(path) -> LabTest:
    path = Path(path)
    try:
        from nptdms import TdmsFile       # optional and slow to import: only here
    except ImportError:
        raise SheetsimError(f"{path}: reading TDMS files needs npTDMS; install it with: "
                            "pip install sheetsim[tdms]") from None
    try:
        tdms = TdmsFile.read(path)
    except Exception as exc:              # npTDMS has no error class of its own (ValueError, struct.error, ...)
        raise SheetsimError(f"{path}: not a TDMS file npTDMS can read ({type(exc).__name__}: {exc})") from None
    groups = tdms.groups()
    counts = {}
    for g in groups:
        for c in g.channels():
            counts[c.name] = counts.get(c.name, 0) + 1
    channels, notes = [], []
    for g in groups:
        found = [(c, _time_unit(c)) for c in g.channels()]
        times = [(c, unit) for c, unit in found if unit is not None and _numeric(c[:])]
        for c, _ in times:
            notes.append(f"{g.name}/{c.name}: the time channel of group {g.name!r}")
        for c, _ in found:
            if any(c is tc for tc, _ in times):
                continue
            name = c.name if counts[c.name] == 1 else f"{g.name}/{c.name}"
            channels.append(_channel(path, len(channels) + 1, name, g.name, c, times, notes))
    channels = [c for c in channels if c is not None]
    if not channels:
        raise SheetsimError(f"{path}: no numeric channels in the TDMS file ({len(groups)} groups)")
    if all(c.error for c in channels):
        raise SheetsimError(channels[0].error)
    test = LabTest(path, path.stem, {norm(k): str(v) for k, v in tdms.properties.items()}, channels, kind="TDMS")
    test.notes.extend(notes)
    return test


def _time_unit(c) -> str | None:
    """The unit of a time channel (its name's, else its unit_string, else s); None: no time channel."""
    unit = time_column(c.name)
    if unit is not None and not any(b in c.name for b in "[("):
        unit = c.properties.get("unit_string") or unit
    return unit


def _numeric(data) -> bool:
    return isinstance(data, np.ndarray) and data.ndim == 1 and data.dtype.kind in "fiu"


def _channel(path, number, name, group, c, times, notes) -> Channel | None:
    data = c[:]
    if not _numeric(data):
        notes.append(f"{name}: not numeric ({getattr(data, 'dtype', type(data))}): left out")
        return None
    props = dict(c.properties)
    where = f"{path} channel {group}/{c.name}"
    ch = Channel(number=number, code=name, name=c.name, unit=props.get("unit_string") or None, file=where,
                 header={norm(k): (str(v), 0) for k, v in props.items()}, values=np.asarray(data, dtype=float))
    ch.missing = int(np.isnan(ch.values).sum())
    if np.isinf(ch.values).any():
        ch.status, ch.error = "unreadable", f"{where}: infinite values; expected finite samples (NaN for missing)"
    elif "wf_increment" in props:
        dt, t_first = float(props["wf_increment"]), float(props.get("wf_start_offset", 0.0))
        if not (np.isfinite(dt) and dt > 0 and np.isfinite(t_first)):
            ch.status, ch.error = "unreadable", (f"{where}: wf_increment = {props['wf_increment']!r}, "
                                                 f"wf_start_offset = {t_first!r}; expected a positive interval (s)")
        ch.dt, ch.t_first = dt, t_first
    elif times and len(times[0][0]) == len(data):
        time_ch, unit = times[0]
        t = np.asarray(time_ch[:], dtype=float) * units.factor(unit or "s", "s", where=f"{where} (time channel)")
        if not np.all(np.diff(t) > 0):
            ch.status, ch.error = "unreadable", f"{path} channel {group}/{time_ch.name}: the times must increase"
        else:
            ch.time, ch.t_first, ch.dt, ch.reference = t, float(t[0]), float(np.median(np.diff(t))), "explicit"
    else:
        ch.status, ch.error = "unreadable", (
            f"{where}: no time base; expected the waveform properties wf_increment (s) and wf_start_offset, or a "
            f"time channel (t, time, Time [s]) of {len(data)} samples in group {group!r}")
    return ch
