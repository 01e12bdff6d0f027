"""An NHTSA test as downloaded in EV5 "ASCII X-Y" form (NHTSA Test Reference Guide, Volume I,
v5, section 2.2): a zip or folder of ``vNNNNN.EV5``, the specification file, and one signal
file per curve, ``vNNNNN.001`` ... (the curve number padded to three digits).

- The specification: optional ``#`` comment lines, ``----- EV5 -----``, record sets each
  opened by its key line (``----- TEST -----``, ``----- VEHICLE -----``, ...,
  ``----- INSTRUMENTATION -----``), ``----- END -----``. One record a line, fields split on
  ``|`` and stripped; a blank field is not available.
- Each INSTRUMENTATION record (20 fields) is a channel: named by sensor type, location,
  attachment and axis (sheetsim.lab.nhtsa_codes), its unit by YUNITS' code, its time axis
  by NFP, NLP and DELT (microseconds: point i at i x DELT, i from NFP to NLP), its status by
  DASTAT (MN, CF: left out with the reason) and CHSTAT (R: redundant, named so).
- A signal file holds one point a line, Y only or X TAB Y (then X, in XUNITS, is the time).
- TEST's TSTTYP, TSTCFN and IMPANG, and VEHICLE's CARANG and VEHOR (the rollover cart's
  angle and the vehicle's orientation on it, fields 79 and 80 of 81), go into the test's
  header. A VEHICLE record of another count (the guide's own example has 80) has its CARANG
  and VEHOR not read, with a note: a position guessed could read a crab angle as a cart's.
Refused, one line each (file and line): a specification that is no EV5 file, lacks
INSTRUMENTATION or END, or has a record of the wrong field count or a bad number; a curve
stating more than 110,000 points; a signal file holding more points than its record states.
A signal file that is missing, short or holds a non-number makes its channel unreadable (left
out unless mapped, as an ISO-MME channel).
"""
from __future__ import annotations

import re
import zipfile
from pathlib import Path, PurePosixPath

import numpy as np

from ..errors import SheetsimError
from .archive import Refused
from .channels import Channel, LabTest, norm
from .isomme import TestFiles, decode
from .nhtsa_codes import NhtsaCode, field, status_of, test_kind, unit_of

MAX_POINTS = 110_000                 # the guide's limit for one channel
LINE_BYTES = 64                      # a point's line, X TAB Y at %.9E each, with room to spare
INSTRUMENTATION = ("VEHNO", "CURNO", "SENTYP", "SENLOC", "SENATT", "AXIS", "XUNITS", "YUNITS", "PREFIL", "INSMAN",
                   "CALDAT", "INSRAT", "CHLMAX", "INIVEL", "NFP", "NLP", "DELT", "DASTAT", "CHSTAT", "INSCOM")
TEST = ("VERNO", "TITLE", "TSTOBJ", "TSTDAT", "TSTPRF", "CONNO", "TSTREF", "TSTTYP", "TSTCFN", "TKSURF", "TKCOND",
        "TEMP", "RECTYP", "LINK", "CLSSPD", "IMPANG", "OFFSET", "IMPPNT", "TOTCRV", "TSTCOM")
VEHICLE_FIELDS, CARANG = 81, 78           # section 2.4: 81 fields, CARANG the 79th, VEHOR the 80th
SETS = ("TEST", "VEHICLE", "BARRIER", "OCCUPANT", "RESTRAINT", "INSTRUMENTATION", "INTRUSION", "HSVD")
_KEY = re.compile(r"-----\s*([A-Z0-9]+)\s*-----")
TIME_UNITS = {"SEC": 1.0, "MSC": 1e-3}


def is_ev5(path) -> bool:
    """A .EV5 file, a folder holding one (or one folder down), or a zip with one."""
    path = Path(path)
    if path.is_file():
        if path.suffix.lower() == ".ev5":
            return True
        return path.suffix.lower() == ".zip" and any(n.lower().endswith(".ev5") for n in _zip_names(path))
    if path.is_dir():
        try:
            return any(p.suffix.lower() == ".ev5" for p in (*path.iterdir(), *path.glob("*/*")) if p.is_file())
        except OSError:
            return False
    return False


def _zip_names(path: Path) -> list[str]:
    """A zip's member names (nothing inflated); none when it is no zip."""
    try:
        with zipfile.ZipFile(path) as z:
            return z.namelist()
    except (zipfile.BadZipFile, OSError):
        return []


def parse_spec(text: str, where: str) -> dict:
    """{record set: [(line, [fields])]} of an EV5 specification file."""
    sets, current, started, ended = {}, None, False, False
    for number, raw in enumerate(text.split("\n"), 1):
        line = raw.rstrip("\r")
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        key = _KEY.fullmatch(s)
        if not started:
            if not key or key.group(1) != "EV5":
                raise Refused(f"{where}:{number}: expected '----- EV5 -----' (an NHTSA EV5 specification file), "
                              f"got {s[:40]!r}")
            started = True
            continue
        if ended:
            raise Refused(f"{where}:{number}: text after '----- END -----' ({s[:40]!r}); a damaged EV5 file")
        if key:
            name = key.group(1)
            if name == "END":
                ended = True
            elif name not in SETS:
                raise Refused(f"{where}:{number}: record set {name!r}; expected one of {', '.join(SETS)} or END")
            else:
                current = sets.setdefault(name, [])
            continue
        if current is None:
            raise Refused(f"{where}:{number}: a record before any record set key line ('----- TEST -----', ...)")
        current.append((number, [f.strip() for f in line.split("|")]))
    if not started:
        raise Refused(f"{where}: empty; expected '----- EV5 -----' and record sets")
    if not ended:
        raise Refused(f"{where}: ends without '----- END -----' (truncated?)")
    if not sets.get("INSTRUMENTATION"):
        raise Refused(f"{where}: no INSTRUMENTATION records (the guide: it must be included)")
    return sets


def spec_header(sets: dict, where: str = "") -> tuple[dict, list]:
    """(the test's header: TEST's fields, the rollover vehicle's CARANG and VEHOR; notes)."""
    header, notes = {}, []
    for _, fields in sets.get("TEST", [])[:1]:
        named = dict(zip(TEST, fields))
        for key, name in (("TSTTYP", "test type"), ("TSTCFN", "test configuration"), ("TSTDAT", "test date"),
                          ("TSTREF", "test reference"), ("TITLE", "title"), ("IMPANG", "impact angle IMPANG (deg)")):
            if named.get(key):
                header[name] = named[key]
    for line, fields in sets.get("VEHICLE", []):
        if len(fields) != VEHICLE_FIELDS:        # the positions are the definition's, not guessed
            notes.append(f"{where}:{line}: a VEHICLE record of {len(fields)} fields ({VEHICLE_FIELDS} defined): its "
                         "CARANG and VEHOR are not read")
        elif fields[CARANG]:
            header["cart angle CARANG (deg)"] = fields[CARANG]
            header["orientation on cart VEHOR (deg)"] = fields[CARANG + 1] or None
            header["rollover vehicle"] = fields[0]
    return header, notes


def read_ev5(path) -> LabTest:
    path = Path(path)
    files = TestFiles(path)
    spec = _find_spec(files, path)
    where = files.show(spec)
    sets = parse_spec(decode(files.read(spec), where), where)
    folder, stem = PurePosixPath(spec).parent, PurePosixPath(spec).name.rsplit(".", 1)[0]
    channels, seen = [], {}
    for line, fields in sets["INSTRUMENTATION"]:
        record = _record(fields, where, line)
        curno = _int(record["CURNO"], where, line, "CURNO", 1, 999)
        if curno in seen:
            raise Refused(f"{where}:{line}: CURNO {curno} again (first at line {seen[curno]})")
        seen[curno] = line
        channels.append(_channel(files, record, curno, where, line, str(folder / f"{stem}.{curno:03d}")))
    header, notes = spec_header(sets, where)
    test = LabTest(path, stem, header, channels, kind="EV5", notes=notes)
    test.notes.insert(0, test_kind(header)[1])
    return test


def _find_spec(files: TestFiles, path: Path) -> str:
    if path.is_file() and path.suffix.lower() == ".ev5":
        return files.find(path.name) or path.name
    found = sorted(n for n in files.names if n.lower().endswith(".ev5"))
    if len(found) != 1:
        raise SheetsimError(f"{path}: {'no' if not found else str(len(found))} .EV5 files "
                            f"({', '.join(found[:4])}); give the .EV5 file of the test")
    return found[0]


def _record(fields, where, line) -> dict:
    if len(fields) != len(INSTRUMENTATION):
        raise Refused(f"{where}:{line}: an INSTRUMENTATION record of {len(fields)} fields; expected "
                      f"{len(INSTRUMENTATION)} ({' | '.join(INSTRUMENTATION[:4])} | ... | INSCOM)")
    return dict(zip(INSTRUMENTATION, fields))


def _int(text, where, line, name, lo, hi) -> int:
    try:
        value = int(text)
    except ValueError:
        raise Refused(f"{where}:{line}: {name} = {text!r}; expected an integer from {lo} to {hi}") from None
    if not lo <= value <= hi:
        raise Refused(f"{where}:{line}: {name} = {value}; expected {lo} to {hi}")
    return value


def _channel(files, r: dict, curno: int, where: str, line: int, signal: str) -> Channel:
    code = NhtsaCode(field(r["SENTYP"]), field(r["SENLOC"]), field(r["SENATT"]), field(r["AXIS"]),
                     redundant=field(r["CHSTAT"]) == "R")
    nfp = _int(r["NFP"], where, line, "NFP", -99_999, 0)
    nlp = _int(r["NLP"], where, line, "NLP", 0, 999_999)
    points = nlp - nfp + 1
    if points > MAX_POINTS:
        raise Refused(f"{where}:{line}: curve {curno}: NFP {nfp} to NLP {nlp} is {points:,} points; at most "
                      f"{MAX_POINTS:,} a channel (the guide's limit)")
    ch = Channel(number=curno, code=code.code, name=r["INSCOM"], unit=unit_of(r["YUNITS"]), file=files.show(signal),
                 header={norm(k): (v or None, line) for k, v in r.items()}, status=status_of(r["DASTAT"], r["INSCOM"]),
                 data_line=1, decoded=code)
    if not ch.ok:
        return ch
    try:
        _signal(files, ch, r, points, nfp, where, line, signal)
    except Refused:
        raise
    except SheetsimError as exc:          # this channel's file or numbers: this channel only
        ch.status, ch.error = "unreadable", str(exc)
    return ch


def _signal(files, ch: Channel, r: dict, points: int, nfp: int, where: str, line: int, signal: str):
    name = files.find(signal)
    if name is None:
        raise SheetsimError(f"{files.show(signal)}: no signal file for curve {ch.number} ({where}:{line})")
    limit = points * LINE_BYTES + 4096
    with files.open(name, limit, f"its record states {points} points ({where}:{line}); a zip bomb?") as f:
        raw = f.read()
    lines = raw.decode("iso-8859-1").split("\n")
    if lines and not lines[-1].strip():
        lines.pop()
    show = files.show(name)
    if len(lines) > points:
        raise Refused(f"{show}:{points + 1}: more points than the {points} its INSTRUMENTATION record states "
                      f"(NFP {r['NFP']} to NLP {r['NLP']}, {where}:{line})")
    if len(lines) < points:
        raise SheetsimError(f"{show}: {len(lines)} points; its record states {points} (NFP {r['NFP']} to "
                            f"NLP {r['NLP']}, {where}:{line})")
    table = _numbers(lines, show)
    if table.shape[1] == 1:
        delt = _delt(r["DELT"], where, line)
        ch.values, ch.dt, ch.t_first = table[:, 0], delt, nfp * delt
        return
    scale = TIME_UNITS.get(field(r["XUNITS"]))
    if scale is None:
        raise SheetsimError(f"{where}:{line}: XUNITS {r['XUNITS']!r} for an X-Y signal; expected SEC or MSC (time)")
    t = table[:, 0] * scale
    steps = np.diff(t)
    if np.any(steps <= 0):
        k = int(np.flatnonzero(steps <= 0)[0])
        raise SheetsimError(f"{show}:{k + 2}: X = {table[k + 1, 0]:g} does not increase from {table[k, 0]:g}")
    ch.values, ch.time, ch.reference = table[:, 1], t, "explicit"
    ch.dt, ch.t_first = float(np.median(steps)) if steps.size else None, float(t[0])


def _delt(text, where, line) -> float:
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not (np.isfinite(value) and 0 < value <= 1e7):
        raise SheetsimError(f"{where}:{line}: DELT = {text!r}; expected the time between points in microseconds "
                            "(100 for 10 kHz)")
    return value / 1e6


def _numbers(lines, where) -> np.ndarray:
    """Points as rows of 1 (Y) or 2 (X, Y) finite numbers; a bad line named."""
    width = len(lines[0].split())
    if width not in (1, 2):
        raise SheetsimError(f"{where}:1: {lines[0].strip()[:40]!r}; expected one number or X TAB Y a line")
    try:
        table = np.array([s.split() for s in lines], dtype=float) if width == 2 else \
            np.array(lines, dtype=float).reshape(-1, 1)
        if table.ndim == 2 and table.shape[1] == width and np.all(np.isfinite(table)):
            return table
    except ValueError:
        pass
    for k, s in enumerate(lines, 1):
        cells = s.split()
        try:
            ok = len(cells) == width and all(np.isfinite(float(c)) for c in cells)
        except ValueError:
            ok = False
        if not ok:
            raise SheetsimError(f"{where}:{k}: {s.strip()[:40]!r}; expected {'X TAB Y' if width == 2 else 'one number'} "
                                "a line (such as +1.23456E-01)")
    raise SheetsimError(f"{where}: expected one point a line, Y or X TAB Y")
