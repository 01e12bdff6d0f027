"""NHTSA's UDS-1992 binary curve files (one curve a file, e.g. ``v08555_007.uds``): a file, or
a folder or zip of them (a test's curves).

The layout: 512-byte records. Record 1, the file and test header: FILEVER ``UDS-1992``
(bytes 0-11), NCHAN (int32 at 12), FILEFORM (``Y`` or ``X-Y``, 16-27), NUMFORM (28-39), DIMSYS
(40-51), test source (52-63), number (int32 at 64), name (68-79), title (80-139), test type
(164-175) and configuration (176-187). An optional ``CMP-2 HDR`` record, then the
``CURVE HDR`` record (offsets within it): channel number (int32 at 12), CHANFORM (16-27),
CURNO (int32 at 28), curve name (32-51), sensor attachment (52-63), location (64-75), axis
(80-91), Y units (104-115), X units (128-139), status (140-151), description (164-233),
sensor type (234-245), NFP and NLP (int32 at 278, 282) and DEL (float32 at 286, seconds): file
bytes 790, 794 and 798 without CMP-2. Then data records: a 12-byte tag (``Y DATA``; an X-Y
curve's ``X DATA`` records first) and 125 float32 values; the last record's unused values are
padding. Text is ASCII, blank padded. The numbers are in NUMFORM's form: ``SUN`` big-endian
IEEE, ``PC`` little-endian IEEE; any other (VAX floating point) is refused.

What nhtsa-formats.md (../shared/reference/nhtsa) states is FILEVER, the record size, the
offsets of NFP, NLP and DEL, and the data records; the other offsets are sheetsim's reading,
to be checked against a real file when one is at hand (docs/lab.md says so).
Refused, one line each (file and byte): a file that is not whole 512-byte records, a FILEVER
that is not UDS-1992, a NUMFORM that is not SUN or PC, FILEFORM not equal to CHANFORM, a
record without its tag, NFP to NLP beyond the limit or not the points the data records hold.
"""
from __future__ import annotations

import struct
import zipfile
from pathlib import Path, PurePosixPath

import numpy as np

from .archive import MAX_SAMPLES, Refused
from .channels import Channel, LabTest, norm
from .isomme import TestFiles
from .nhtsa_codes import NhtsaCode, field, status_of, test_kind, unit_of

RECORD, PER_RECORD, TAG = 512, 125, 12
NUMFORMS = {"SUN": ">", "PC": "<"}
HEADER = {"FILEVER": (0, 12), "FILEFORM": (16, 12), "NUMFORM": (28, 12), "DIMSYS": (40, 12), "TSTSRC": (52, 12),
          "TSTNAM": (68, 12), "TITLE": (80, 60), "TSTTYP": (164, 12), "TSTCFN": (176, 12)}
CURVE = {"TAG": (0, 12), "CHANFORM": (16, 12), "CURNAM": (32, 20), "SENATT": (52, 12), "SENLOC": (64, 12),
         "AXIS": (80, 12), "YUNITS": (104, 12), "XUNITS": (128, 12), "STATUS": (140, 12), "CURDSC": (164, 70),
         "SENTYP": (234, 12)}
NFP_AT, NLP_AT, DEL_AT, CURNO_AT = 278, 282, 286, 28


def is_uds(path) -> bool:
    """A .uds file or one starting UDS-1992; a folder or zip of .uds files."""
    path = Path(path)
    if path.is_file():
        if path.suffix.lower() == ".uds":
            return True
        if path.suffix.lower() == ".zip":
            try:
                with zipfile.ZipFile(path) as z:
                    return any(n.lower().endswith(".uds") for n in z.namelist())
            except (zipfile.BadZipFile, OSError):
                return False
        try:
            with path.open("rb") as f:
                return f.read(8) == b"UDS-1992"
        except OSError:
            return False
    if path.is_dir():
        try:
            return any(p.suffix.lower() == ".uds" for p in path.iterdir() if p.is_file())
        except OSError:
            return False
    return False


def read_uds(path) -> LabTest:
    path = Path(path)
    files = TestFiles(path)
    if path.is_file() and path.suffix.lower() != ".zip":
        names = [files.find(path.name) or path.name]
    else:
        names = sorted(n for n in files.names if n.lower().endswith(".uds"))
        if not names:
            raise Refused(f"{path}: no .uds files")
    channels, header = [], {}
    for k, name in enumerate(names, 1):
        ch, head = _curve(files, name, k)
        channels.append(ch)
        header = header or head
    test = LabTest(path, PurePosixPath(names[0]).name.rsplit(".", 1)[0] if len(names) == 1 else path.stem, header,
                   channels, kind="UDS-1992")
    test.notes.insert(0, test_kind(header)[1])
    return test


def _text(raw: bytes, at: int, size: int) -> str:
    return raw[at:at + size].decode("ascii", errors="replace").replace("\x00", " ").strip()


def _curve(files: TestFiles, name: str, number: int):
    where = files.show(name)
    limit = 3 * RECORD + 2 * RECORD * -(-MAX_SAMPLES // PER_RECORD)
    with files.open(name, limit, f"a curve holds at most {MAX_SAMPLES:,} points") as f:
        raw = f.read()
    if len(raw) < 3 * RECORD or len(raw) % RECORD:
        raise Refused(f"{where}: {len(raw)} bytes; a UDS-1992 file is whole {RECORD}-byte records, at least 3 "
                      "(header, CURVE HDR, data)")
    head = {k: _text(raw, at, size) for k, (at, size) in HEADER.items()}
    if head["FILEVER"] != "UDS-1992":
        raise Refused(f"{where}:byte 0: FILEVER {head['FILEVER'][:12]!r}; expected 'UDS-1992' (a UDS-1992 file)")
    order = NUMFORMS.get(head["NUMFORM"].upper())
    if order is None:
        raise Refused(f"{where}:byte 28: NUMFORM {head['NUMFORM']!r}; sheetsim reads SUN (big-endian IEEE) and "
                      "PC (little-endian IEEE), not VAX floating point")
    at = RECORD
    if _text(raw, at, TAG).upper() == "CMP-2 HDR":             # a second component's record: skipped
        at += RECORD
    curve = {k: _text(raw, at + o, size) for k, (o, size) in CURVE.items()}
    if curve["TAG"].upper() != "CURVE HDR":
        raise Refused(f"{where}:byte {at}: {curve['TAG']!r}; expected the 'CURVE HDR' record")
    if curve["CHANFORM"].upper() != head["FILEFORM"].upper() or head["FILEFORM"].upper() not in ("Y", "X-Y"):
        raise Refused(f"{where}:byte {at + 16}: CHANFORM {curve['CHANFORM']!r} with FILEFORM {head['FILEFORM']!r}; "
                      "expected both Y or both X-Y")
    curno, nfp, nlp = (struct.unpack_from(order + "i", raw, at + o)[0] for o in (CURNO_AT, NFP_AT, NLP_AT))
    delta = struct.unpack_from(order + "f", raw, at + DEL_AT)[0]
    points = nlp - nfp + 1
    if not (nfp <= 0 <= nlp and 1 < points <= MAX_SAMPLES):
        raise Refused(f"{where}:byte {at + NFP_AT}: NFP {nfp}, NLP {nlp}; expected NFP <= 0 <= NLP and at most "
                      f"{MAX_SAMPLES:,} points (wrong NUMFORM {head['NUMFORM']!r}?)")
    xy = head["FILEFORM"].upper() == "X-Y"
    per = -(-points // PER_RECORD)
    data = at + RECORD
    want = data + RECORD * per * (2 if xy else 1)
    if len(raw) != want:
        raise Refused(f"{where}: {len(raw)} bytes; NFP {nfp} to NLP {nlp} is {points} points, "
                      f"{per * (2 if xy else 1)} data records, {want} bytes")
    blocks = [_block(raw, data + RECORD * per * k, per, points, order, tag, where)
              for k, tag in enumerate(("X DATA", "Y DATA") if xy else ("Y DATA",))]
    code = NhtsaCode(field(curve["SENTYP"]), field(curve["SENLOC"]), field(curve["SENATT"]), field(curve["AXIS"]))
    ch = Channel(number=curno or number, code=code.code, name=curve["CURDSC"] or curve["CURNAM"],
                 unit=unit_of(curve["YUNITS"]), file=where, header={norm(k): (v or None, 0) for k, v in curve.items()},
                 status=status_of(curve["STATUS"], curve["CURDSC"]), decoded=code)
    ch.values = blocks[-1].astype(float)
    if xy:
        t = blocks[0].astype(float) * (1e-3 if field(curve["XUNITS"]) == "MSC" else 1.0)
        if not np.all(np.diff(t) > 0):
            raise Refused(f"{where}: the X DATA (times) do not increase")
        ch.time, ch.reference, ch.dt, ch.t_first = t, "explicit", float(np.median(np.diff(t))), float(t[0])
    else:
        if not (np.isfinite(delta) and 1e-9 <= delta <= 10.0):
            raise Refused(f"{where}:byte {at + DEL_AT}: DEL {delta!r}; expected the time between points in seconds")
        ch.dt, ch.t_first = float(delta), nfp * float(delta)
    if not np.all(np.isfinite(ch.values)):
        k = int(np.flatnonzero(~np.isfinite(ch.values))[0])
        ch.status, ch.error = "unreadable", f"{where}: point {k + 1} is {ch.values[k]!r}, not a finite number"
    header = {"test type": head["TSTTYP"], "test configuration": head["TSTCFN"], "title": head["TITLE"],
              "test name": head["TSTNAM"], "number form": head["NUMFORM"]}
    return ch, {k: v for k, v in header.items() if v}


def _block(raw, at, records, points, order, tag, where) -> np.ndarray:
    """``records`` data records from byte ``at``, each checked for its tag."""
    out = np.empty(records * PER_RECORD, dtype=order + "f4")
    for k in range(records):
        start = at + k * RECORD
        if _text(raw, start, TAG).upper() != tag:
            raise Refused(f"{where}:byte {start}: {_text(raw, start, TAG)!r}; expected a {tag!r} record")
        out[k * PER_RECORD:(k + 1) * PER_RECORD] = np.frombuffer(raw, order + "f4", PER_RECORD, start + TAG)
    return out[:points]
