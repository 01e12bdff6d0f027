"""A lab test and its channels as read, whatever the file format (ISO-MME, a CSV, TDMS,
MDF): one channel a series of samples with its code or name, unit, header and time axis.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .codes import ChannelCode
from .csvheader import Stated


@dataclass
class Channel:
    number: int                      # the entry in the channel list (1-based)
    code: str
    name: str
    unit: str | None
    file: str                        # where it was read from, for messages
    header: dict                     # normalised key -> (value or None, line)
    status: str = "ok"
    values: np.ndarray | None = None  # NaN for NOVALUE; None when not read (status not ok)
    dt: float | None = None
    t_first: float | None = None
    time: np.ndarray | None = None    # explicit time axis (s); None: implicit
    reference: str = "implicit"
    data_line: int = 0
    missing: int = 0
    error: str | None = None          # why it cannot be read (timing, values): left out unless mapped
    decoded: object | None = None     # what the code says, when a reader decodes it (NHTSA's records)

    @property
    def ok(self) -> bool:
        return self.error is None and self.status.strip().lower() == "ok"

    @property
    def iso(self) -> ChannelCode | None:
        """The decoded code (dimension, direction -> sheetsim sign, describe): an ISO code's, or
        what the reader decoded (sheetsim.lab.nhtsa_codes.NhtsaCode has the same face)."""
        return self.decoded if self.decoded is not None else ChannelCode.parse(self.code)

    @property
    def n_samples(self) -> int:
        return 0 if self.values is None else int(self.values.size)

    def t(self) -> np.ndarray:
        """The channel's time axis (s), test time."""
        if self.time is not None:
            return self.time
        return self.t_first + np.arange(self.n_samples) * self.dt

    def get(self, key, default=None):
        v = self.header.get(norm(key))
        return default if v is None or v[0] is None else v[0]


@dataclass
class LabTest:
    path: Path
    name: str
    header: dict = field(default_factory=dict)
    channels: list[Channel] = field(default_factory=list)
    kind: str = "ISO-MME"
    notes: list[str] = field(default_factory=list)   # how it was read (the provenance says it)
    stated: Stated = field(default_factory=Stated)   # the filter class the whole file states (a CSV's '# cfc = N')

    def channel(self, key: str) -> Channel | None:
        """A channel by code (case-insensitive), entry number or name."""
        k = str(key).strip()
        for ch in self.channels:
            if ch.code.upper() == k.upper():
                return ch
        if k.isdigit():
            for ch in self.channels:
                if ch.number == int(k):
                    return ch
        for ch in self.channels:
            if ch.name.strip().lower() == k.lower():
                return ch
        return None


def norm(key: str) -> str:
    return " ".join(key.strip().lower().split())


