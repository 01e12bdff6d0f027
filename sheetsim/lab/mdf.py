"""An ASAM MDF file (MDF 4, and MDF 3; data loggers) as a lab test, read with asammdf (the
``sheetsim[mdf]`` extra, imported only when an MDF file is read).

Every numeric channel that is not a master (time) channel is a channel named by its MDF name
(``name [group N]`` when two groups use one name), so a mapping file maps it by name or
pattern. Its unit is the signal's unit; its time base the master channel of its channel group
(seconds). A group without a master channel has no time base: its channels cannot be read
(left out unless mapped), and a file where no channel has one is an error.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import SheetsimError
from .channels import Channel, LabTest


def read_mdf(path) -> LabTest:
    path = Path(path)
    try:
        from asammdf import MDF           # optional and slow to import (seconds): only here
    except ImportError:
        raise SheetsimError(f"{path}: reading MDF files needs asammdf; install it with: "
                            "pip install sheetsim[mdf]") from None
    try:
        mdf = MDF(path)
    except Exception as exc:              # asammdf raises MdfException and others (struct.error, OSError)
        raise SheetsimError(f"{path}: not an MDF file asammdf can read ({type(exc).__name__}: {exc})") from None
    try:
        return _read(path, mdf)
    finally:
        mdf.close()


def _read(path, mdf) -> LabTest:
    masters = mdf.masters_db
    names = [(gi, ci, ch.name) for gi, group in enumerate(mdf.groups) for ci, ch in enumerate(group.channels)
             if masters.get(gi) != ci]
    counts = {}
    for _, _, name in names:
        counts[name] = counts.get(name, 0) + 1
    channels, notes = [], []
    for gi, ci, name in names:
        sig = mdf.get(group=gi, index=ci)
        samples = np.asarray(sig.samples)
        code = name if counts[name] == 1 else f"{name} [group {gi}]"
        where = f"{path} channel {name} (group {gi})"
        if samples.ndim != 1 or samples.dtype.kind not in "fiu":
            notes.append(f"{code}: not numeric ({samples.dtype}): left out")
            continue
        ch = Channel(number=len(channels) + 1, code=code, name=name, unit=sig.unit or None, file=where,
                     header={}, values=samples.astype(float), reference="explicit")
        ch.missing = int(np.isnan(ch.values).sum())
        t = np.asarray(sig.timestamps, dtype=float)
        if masters.get(gi) is None:
            ch.status, ch.error = "unreadable", (f"{where}: no time base; expected a master (time) channel in its "
                                                 "channel group")
        elif samples.size < 2:
            ch.status, ch.error = "unreadable", f"{where}: {samples.size} samples; expected at least two"
        elif t.size != samples.size or not np.all(np.diff(t) > 0):
            ch.status, ch.error = "unreadable", f"{where}: the master channel's times must increase"
        elif np.isinf(ch.values).any():
            ch.status, ch.error = "unreadable", f"{where}: infinite values; expected finite samples (NaN for missing)"
        else:
            ch.time, ch.t_first, ch.dt = t, float(t[0]), float(np.median(np.diff(t)))
        channels.append(ch)
    if not channels:
        raise SheetsimError(f"{path}: no numeric channels in the MDF file ({len(mdf.groups)} channel groups)")
    if all(c.error for c in channels):
        raise SheetsimError(channels[0].error)
    test = LabTest(path, path.stem, {}, channels, kind=f"MDF {mdf.version}")
    test.notes.extend(notes)
    return test
