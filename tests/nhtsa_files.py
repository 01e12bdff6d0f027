"""NHTSA test files written from the specifications, for the tests: EV5 "ASCII X-Y" (the Test
Reference Guide, Volume I, v5, section 2.2: the record sets, the 20-field INSTRUMENTATION
record, one point a line in %12.5E, Y only or X TAB Y) and UDS-1992 (512-byte records; the
offsets of ../shared/reference/nhtsa/nhtsa-formats.md written here as literal numbers, the
others those docs/lab.md gives, so the reader is checked against the layout, not against
itself)."""
from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np


@dataclass
class Curve:
    sentyp: str
    senatt: str
    axis: str
    yunits: str
    values: np.ndarray
    nfp: int = 0
    delt_us: float = 100.0            # DELT, microseconds
    senloc: str = "NA"
    dastat: str = "AM"
    chstat: str = "P"
    comment: str = "NO COMMENTS"
    x: np.ndarray | None = None       # an X-Y signal's X (s)


def ev5_record(vehno, curno, c: Curve) -> str:
    nlp = c.nfp + len(c.values) - 1
    fields = [vehno, curno, c.sentyp, c.senloc, c.senatt, c.axis, "SEC", c.yunits, 3000,
              "MFR: SHEETSIM, MODEL: SYNTHETIC", "01/JAN/2024", 2000, 999, "0.00", c.nfp, nlp, f"{c.delt_us:g}",
              c.dastat, c.chstat, c.comment]
    return "|".join(str(f) for f in fields)


def vehicle_record(vehno=1, carang="23", vehor="90") -> str:
    fields = [""] * 81                  # section 2.4: 81 fields, CARANG the 79th, VEHOR the 80th
    fields[:6] = [str(vehno), "49", "01", "2004", "SYNTH1", "2C"]
    fields[78], fields[79], fields[80] = carang, vehor, "SYNTHETIC ROLLOVER"
    return "|".join(fields)


def test_record(tsttyp="RSC", tstcfn="DOL", impang="") -> str:
    fields = ["V5", "SYNTHETIC DOLLY ROLLOVER", "SHEETSIM READER TEST", "01/JAN/2024", "SHS", "NONE", "SYN001",
              tsttyp, tstcfn, "CON", "DRY", "20", "DDA", "OTH", "48.0", impang, "", "", "", "NO COMMENTS"]
    return "|".join(fields)


def write_ev5(folder, name: str, curves, *, fmt: str = "%12.5E", vehicle: str | None = None,
              test: str | None = None) -> Path:
    """``folder/name.EV5`` and one signal file per curve (LF line ends, as the guide says)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    lines = ["# Source: sheetsim tests", "----- EV5 -----", "----- TEST -----", test or test_record(),
             "----- VEHICLE -----", vehicle or vehicle_record(), "----- INSTRUMENTATION -----"]
    for k, c in enumerate(curves, 1):
        lines.append(ev5_record(1, k, c))
        if c.x is None:
            text = "".join(fmt % v + "\n" for v in c.values)
        else:
            text = "".join(f"{fmt % x}\t{fmt % y}\n" for x, y in zip(c.x, c.values))
        (folder / f"{name}.{k:03d}").write_bytes(text.encode("ascii"))
    lines.append("----- END -----")
    spec = folder / f"{name}.EV5"
    spec.write_bytes(("\n".join(lines) + "\n").encode("ascii"))
    return spec


def _text(buf, offset, size, text):
    buf[offset:offset + size] = text.encode("ascii").ljust(size, b" ")[:size]


def write_uds(path, c: Curve, *, numform: str = "SUN", fileform: str | None = None, chanform: str | None = None,
              curno: int = 1, filever: str = "UDS-1992", tsttyp: str = "RSC", extra_records: int = 0) -> Path:
    """One curve as a UDS-1992 file: record 1 the file and test header, record 2 the CURVE
    HDR (NFP, NLP at file bytes 790, 794, DEL at 798), then "Y DATA" records of 125 float32
    (after as many "X DATA" ones for an X-Y curve)."""
    order = ">" if numform == "SUN" else "<"
    form = fileform or ("X-Y" if c.x is not None else "Y")
    n = len(c.values)
    blocks = [c.x, c.values] if c.x is not None else [c.values]
    records = sum(-(-n // 125) for _ in blocks) + extra_records
    buf = bytearray(512 * (2 + records))
    _text(buf, 0, 12, filever)
    struct.pack_into(order + "i", buf, 12, 1)                         # NCHAN
    _text(buf, 16, 12, form)
    _text(buf, 28, 12, numform)
    _text(buf, 40, 12, "MET")
    _text(buf, 52, 12, "SHEETSIM")
    struct.pack_into(order + "i", buf, 64, 1)
    _text(buf, 68, 12, "SYN001")
    _text(buf, 80, 60, "SYNTHETIC DOLLY ROLLOVER")
    _text(buf, 164, 12, tsttyp)
    _text(buf, 176, 12, "DOL")
    r = 512
    _text(buf, r, 12, "CURVE HDR")
    struct.pack_into(order + "i", buf, r + 12, curno)
    _text(buf, r + 16, 12, chanform or form)
    struct.pack_into(order + "i", buf, r + 28, curno)
    _text(buf, r + 32, 20, f"{c.sentyp} {c.senatt} {c.axis}")
    _text(buf, r + 52, 12, c.senatt)
    _text(buf, r + 64, 12, c.senloc)
    _text(buf, r + 80, 12, c.axis)
    _text(buf, r + 104, 12, c.yunits)
    _text(buf, r + 128, 12, "SEC")
    _text(buf, r + 140, 12, c.dastat)
    _text(buf, r + 164, 70, c.comment)
    _text(buf, r + 234, 12, c.sentyp)
    struct.pack_into(order + "i", buf, 790, c.nfp)
    struct.pack_into(order + "i", buf, 794, c.nfp + n - 1)
    struct.pack_into(order + "f", buf, 798, c.delt_us * 1e-6)
    at = 1024
    for tag, data in zip(("X DATA", "Y DATA") if c.x is not None else ("Y DATA",), blocks):
        for k in range(0, n, 125):
            _text(buf, at, 12, tag)
            chunk = np.asarray(data[k:k + 125], dtype=order + "f4")
            buf[at + 12:at + 12 + 4 * len(chunk)] = chunk.tobytes()
            at += 512
    for _ in range(extra_records):
        _text(buf, at, 12, "Y DATA")
        at += 512
    Path(path).write_bytes(bytes(buf))
    return Path(path)
