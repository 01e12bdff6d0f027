"""Writing an ISO-MME test (ISO/TS 13499 layout): ``<TEST>.mme``, ``Channel/<TEST>.chn`` and
one ``Channel/<TEST>.NNN`` per channel, header keys left-justified to 28 characters with
the colon in column 29, CR LF line ends. Used for the shipped example test and to turn a
model run into "lab data" for tests; any lab tool that reads ISO-MME reads these files.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import SheetsimError


@dataclass
class ChannelData:
    code: str
    name: str
    unit: str
    values: np.ndarray               # NaN is written as NOVALUE
    dt: float
    t_first: float
    status: str = "ok"
    cfc: int | None = None           # "Channel frequency class" (None: NOVALUE)
    extra: dict = field(default_factory=dict)


def header_line(key: str, value) -> str:
    value = "NOVALUE" if value is None else value
    return f"{key:<28}:{value}"


def write_isomme(folder, test_name: str, channels: list[ChannelData], test_header: dict | None = None,
                 newline: str = "\r\n", encoding: str = "utf-8", value_format: str = "%.6E",
                 force: bool = False) -> Path:
    """Write the test into ``folder`` (created; refused when it holds a test unless ``force``)."""
    folder = Path(folder)
    mme = folder / f"{test_name}.mme"
    if mme.exists() and not force:
        raise SheetsimError(f"{mme} exists; use --force to overwrite it (force=True from Python)")
    (folder / "Channel").mkdir(parents=True, exist_ok=True)
    header = {"Data format": "ISO-MME", "Version": "1.6", "Test number": test_name,
              "Number of test objects": 1, **(test_header or {})}
    lines = []
    for key, value in header.items():
        for v in (value if isinstance(value, (list, tuple)) else [value]):
            lines.append(header_line(key, v))
    _write(mme, lines, newline, encoding)
    chn = [header_line("Instrumentation standard", "ISO/TS 13499"),
           header_line("Number of channels", len(channels))]
    for k, ch in enumerate(channels, 1):
        chn.append(header_line(f"Name of channel {k:03d}", f"{ch.code} / {ch.name}"))
        values = np.asarray(ch.values, dtype=float)
        finite = values[np.isfinite(values)]
        body = [
            header_line("Name of the channel", ch.name),
            header_line("Laboratory channel code", ch.code),
            header_line("Customer channel code", ch.code),
            header_line("Channel code", ch.code),
            header_line("Test object number", ch.code[0]),
            header_line("Location", ch.code[2:12]),
            header_line("Dimension", ch.code[12:14]),
            header_line("Direction", ch.code[14]),
            header_line("Channel frequency class", ch.cfc),
            header_line("Unit", ch.unit),
            header_line("Reference system", "local"),
            header_line("Transducer type", None),
            header_line("Pre-filter type", None),
            header_line("Cut off frequency", None),
            header_line("Channel amplitude class", None),
            header_line("Sampling interval", f"{ch.dt:.6E}"),
            header_line("Bit resolution", 16),
            header_line("Time of first sample", f"{ch.t_first:.6E}"),
            header_line("Number of samples", values.size),
            header_line("Reference channel", "implicit"),
            header_line("Data source", "transducer"),
            header_line("First global maximum value", f"{finite.max():.6E}" if finite.size else None),
            header_line("First global minimum value", f"{finite.min():.6E}" if finite.size else None),
            *(header_line(k2, v2) for k2, v2 in ch.extra.items()),
            header_line("Data status", ch.status),
        ]
        data = [("NOVALUE" if not np.isfinite(v) else value_format % v) for v in values]
        _write(folder / "Channel" / f"{test_name}.{k:03d}", body + data, newline, encoding)
    _write(folder / "Channel" / f"{test_name}.chn", chn, newline, encoding)
    return folder


def _write(path: Path, lines, newline, encoding):
    try:
        path.write_bytes((newline.join(lines) + newline).encode(encoding))
    except UnicodeEncodeError as exc:
        raise SheetsimError(f"{path}: cannot write in {encoding} ({exc})") from None
