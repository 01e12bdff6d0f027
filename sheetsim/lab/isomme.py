"""Reading an ISO-MME test (ISO/TS 13499): a folder, its ``.mme`` file, or a ``.zip`` of it.

- The test: ``<TEST>.mme`` (test header) and ``Channel/<TEST>.chn`` (the channel list:
  ``Name of channel NNN :CODE / text``), one file per channel, ``<TEST>.NNN``. Names and
  extensions match case-insensitively; the folder may sit one level down in a zip.
- Header lines are ``key :value``, split on the first colon and stripped (the colon in
  column 29, or a tab before or after it); keys compare case- and space-insensitively.
  Lines end in CR LF or LF; text is UTF-8, else Windows-1252 (ISO-8859-1 for its five
  unassigned bytes). ``NOVALUE`` is missing. Free text (``Comments``) may repeat: a list.
- A channel file's data start at its first line that is not ``key :value``: one number a
  line, ``NOVALUE`` a missing sample. ``Reference channel :implicit`` (or none): time =
  ``Time of first sample + i x Sampling interval``; ``explicit``: the times are the channel
  named by ``Reference channel name`` (its code or name), in s or ms.
- A channel whose ``Data status`` is not ``ok`` is kept, with status, but its data are not
  read (it is reported and left out by the loader). So is one whose timing or values cannot
  be read (``Channel.error``): the loader fails only when it is mapped.
Everything malformed is a SheetsimError naming the file and line.
"""
from __future__ import annotations

import re
import zipfile
from pathlib import Path, PurePosixPath

import numpy as np

from ..errors import SheetsimError
from . import units
from .archive import (MAX_HEADER_BYTES, MAX_LINE_BYTES, MAX_SAMPLES, MAX_TEXT_BYTES, Bounded, Refused, channel_limit,
                      check_archive, check_declared, check_member)
from .channels import Channel, LabTest, norm as _norm
from .values import head_and_rest, read_values

NOVALUE = "NOVALUE"
FREE_TEXT = {"comments", "comment", "remarks", "remark", "notes", "note"}   # keys that may repeat: kept as a list
MIN_DT, MAX_DT = 1e-9, 10.0          # a sampling interval outside 1 ns .. 10 s is a mistake, not a test


def decode(raw: bytes, where: str = "") -> str:
    """UTF-8 (a BOM dropped), else Windows-1252 (what Windows tools write: the euro sign and
    dashes in 0x80-0x9F), else ISO-8859-1 (which decodes any byte); UTF-16 is refused by
    name (read as a single-byte code it would be every other byte NUL)."""
    return decode_as(raw, where)[0]


def decode_as(raw: bytes, where: str = "") -> tuple[str, str]:
    """(text, the encoding that decoded it)."""
    if raw[:2] in (b"\xff\xfe", b"\xfe\xff") or (len(raw) > 1 and raw[:200].count(b"\x00") * 3 > len(raw[:200])):
        raise SheetsimError(f"{where or 'the file'}: UTF-16 text; save it as UTF-8 (or Windows-1252), as ISO/TS "
                            "13499 files are")
    for encoding, name in (("utf-8-sig", "UTF-8"), ("cp1252", "Windows-1252")):
        try:
            return raw.decode(encoding), name
        except UnicodeDecodeError:
            pass
    return raw.decode("iso-8859-1"), "ISO-8859-1"


def text_lines(raw: bytes, where: str = "") -> list[str]:
    """Lines of a CR LF or LF text; only LF splits (a stray byte is never a line break)."""
    return [line[:-1] if line.endswith("\r") else line for line in decode(raw, where).split("\n")]


def split_header(line: str):
    """(key, value) of a ``key :value`` line, or None. Values NOVALUE or empty -> None."""
    if ":" not in line:
        return None
    key, value = line.split(":", 1)
    key, value = key.strip(), value.strip()
    if not key:
        return None
    return key, (None if value == "" or value.upper() == NOVALUE else value)


class TestFiles:
    """The files of a test: a folder or a zip, looked up case-insensitively."""

    def __init__(self, path: Path):
        self.path = path
        self.zip = None
        if path.is_file() and zipfile.is_zipfile(path):
            try:
                self.zip = zipfile.ZipFile(path)
            except (zipfile.BadZipFile, OSError) as exc:
                raise SheetsimError(f"{path}: cannot open the zip file ({exc})") from None
            self.names = [n for n in self.zip.namelist() if not n.endswith("/")]
            self.root = PurePosixPath("")
            self.budget = check_archive(self.zip, path)
        else:
            self.root = path.parent if path.is_file() else path
            self.names = [p.relative_to(self.root).as_posix() for p in _walk(self.root, 4)]
        self.by_lower = {}
        for n in self.names:
            self.by_lower.setdefault(n.lower(), n)

    def open(self, name: str, limit: int, why: str, declared: int | None = None) -> Bounded:
        """The file as a counted stream refusing more than ``limit`` bytes (archive.py); a
        zip member declaring more than ``declared`` (default ``limit``) is refused unread."""
        where = self.show(name)
        try:
            if self.zip is not None:
                info = self.zip.getinfo(name)
                check_member(info, where)
                check_declared(info, limit if declared is None else declared, where, why)
                return Bounded(self.zip.open(name), where, limit, why, self.budget)
            path = Path(self.root) / name
            real, root = path.resolve(), Path(self.root).resolve()
            if real != root and root not in real.parents:
                raise Refused(f"{where}: a link to {real}, outside the test folder {root}; refused (copy the "
                                    "file into the test instead)")
            return Bounded(path.open("rb"), where, limit, why)
        except (OSError, KeyError, zipfile.BadZipFile, RuntimeError, NotImplementedError) as exc:
            raise SheetsimError(f"{where}: cannot read ({exc})") from None

    def read(self, name: str) -> bytes:
        with self.open(name, MAX_TEXT_BYTES, f"a test's header files hold at most {MAX_TEXT_BYTES} bytes") as f:
            return f.read()

    def show(self, name: str) -> str:
        if self.zip is not None:
            return f"{self.path}!{name}"
        return str(Path(self.root) / name)

    def find(self, name: str) -> str | None:
        return self.by_lower.get(name.lower())


def _walk(root: Path, depth: int, top: bool = True):
    try:
        entries = sorted(root.iterdir())
    except OSError as exc:
        if not top:                          # an unreadable folder beside the test is none of its files
            return
        raise SheetsimError(f"{root}: cannot list the folder ({exc})") from None
    for p in entries:
        if p.is_file():
            yield p
        elif p.is_dir() and depth > 0:
            yield from _walk(p, depth - 1, top=False)


def looks_like_isomme(path) -> bool:
    """A folder, a .mme file or a .zip: what read_isomme takes."""
    path = Path(path)
    return path.is_dir() or path.suffix.lower() in (".mme", ".zip")


def read_isomme(path) -> LabTest:
    """The test at ``path`` (folder, .mme file or .zip) with every channel's header, and the
    data of every channel whose status is ok."""
    path = Path(path)
    if not path.exists():
        raise SheetsimError(f"{path}: no such file or folder")
    files = TestFiles(path)
    mme = _find_mme(files, path)
    mme_dir = PurePosixPath(mme).parent
    mme_lines = text_lines(files.read(mme), files.show(mme))
    if not any(line.strip() for line in mme_lines):
        raise SheetsimError(f"{files.show(mme)}: empty; expected the test header ('Data format :ISO-MME', ...)")
    header, _ = _header_block(mme_lines, files.show(mme), whole=True)
    chn = _find_chn(files, mme, mme_dir)
    chn_lines = text_lines(files.read(chn), files.show(chn))
    chn_header, _ = _header_block(chn_lines, files.show(chn), whole=True)
    entries = []
    for key, (value, line) in chn_header.items():
        m = re.fullmatch(r"name of channel (\d+)", key)
        if m:
            entries.append((int(m.group(1)), m.group(1), value, line))
    entries.sort()
    count = chn_header.get(_norm("Number of channels"))
    if count is not None:
        n = _int(count[0], files.show(chn), count[1], "Number of channels")
        if n != len(entries):
            raise SheetsimError(f"{files.show(chn)}:{count[1]}: Number of channels says {n}, the list names "
                                f"{len(entries)} ('Name of channel NNN :CODE' lines)")
    if not entries:
        raise SheetsimError(f"{files.show(chn)}: no channels ('Name of channel 001 :CODE' lines)")
    channels = []
    chn_stem = PurePosixPath(chn).name.rsplit(".", 1)[0]
    for number, digits, value, line in entries:
        code_text = (value or "").split("/", 1)[0].strip()
        name = None
        for ext in dict.fromkeys((digits, f"{number:03d}")):
            name = files.find(str(PurePosixPath(chn).parent / f"{chn_stem}.{ext}"))
            if name:
                break
        if name is None:
            raise SheetsimError(f"{files.show(chn)}:{line}: channel {digits} ({code_text or 'no code'}) has no "
                                f"file {chn_stem}.{digits} in {files.show(str(PurePosixPath(chn).parent))}")
        try:
            channels.append(_read_channel(files, name, number, code_text))
        except Refused:                      # a hostile or damaged file: the whole test
            raise
        except SheetsimError as exc:          # one channel's timing or values: that channel only
            channels.append(_unreadable(files.show(name), number, code_text, value, str(exc)))
    test = LabTest(path, PurePosixPath(mme).name.rsplit(".", 1)[0],
                   {k: v[0] for k, v in header.items()}, channels)
    _explicit_times(test)
    return test


def _find_mme(files: TestFiles, path: Path) -> str:
    if path.is_file() and files.zip is None:
        if path.suffix.lower() != ".mme":
            raise SheetsimError(f"{path}: expected an ISO-MME test (a folder, its .mme file or a .zip)")
        return path.name
    found = [n for n in files.names if n.lower().endswith(".mme")]
    if not found:
        raise SheetsimError(f"{path}: no .mme file; expected an ISO-MME test (<TEST>.mme and Channel/<TEST>.chn)")
    depth = min(n.count("/") for n in found)
    top = [n for n in found if n.count("/") == depth]
    if len(top) > 1:
        raise SheetsimError(f"{path}: holds several tests ({', '.join(sorted(top))}); name the .mme file")
    return top[0]


def _find_chn(files: TestFiles, mme: str, mme_dir: PurePosixPath) -> str:
    prefix = (str(mme_dir / "channel") + "/").lower() if str(mme_dir) not in ("", ".") else "channel/"
    found = [n for n in files.names if n.lower().startswith(prefix) and n.lower().endswith(".chn")
             and "/" not in n[len(prefix):]]
    if not found:
        raise SheetsimError(f"{files.show(mme)}: no channel list Channel/*.chn next to it")
    if len(found) > 1:
        stem = PurePosixPath(mme).name.rsplit(".", 1)[0].lower()
        same = [n for n in found if PurePosixPath(n).name.rsplit(".", 1)[0].lower() == stem]
        if len(same) != 1:
            raise SheetsimError(f"{files.show(mme)}: several channel lists ({', '.join(sorted(found))})")
        found = same
    return found[0]


def _header_block(lines, where, whole=False):
    """({normalised key: (value, line)}, index of the first data line). With ``whole``,
    every non-empty line must be a header line."""
    header = {}
    for i, line in enumerate(lines):
        if not line.strip():
            continue
        kv = split_header(line)
        if kv is None:
            if whole:
                raise SheetsimError(f"{where}:{i + 1}: {line.strip()[:40]!r} is not a 'key :value' line")
            return header, i
        key = _norm(kv[0])
        if key in FREE_TEXT:                 # may repeat: every line kept, in order
            if kv[1] is not None:
                header.setdefault(key, ([], i + 1))[0].append(kv[1])
            continue
        if key in header and header[key][0] != kv[1]:   # two values for one thing: which is meant?
            raise SheetsimError(f"{where}:{i + 1}: {kv[0].strip()} = {kv[1]!r} repeats line {header[key][1]}, which "
                                f"says {header[key][0]!r}; a key may appear once (only Comments and the like repeat)")
        header.setdefault(key, (kv[1], i + 1))
    return header, len(lines)


def _int(text, where, line, what) -> int:
    try:
        value = int(str(text).strip())
    except (TypeError, ValueError):
        raise SheetsimError(f"{where}:{line}: {what} = {text!r}; expected a whole number") from None
    if value < 0:
        raise SheetsimError(f"{where}:{line}: {what} = {value}; expected a positive number")
    return value


def _float(text, where, line, what) -> float:
    try:
        value = float(str(text).strip())
    except (TypeError, ValueError):
        raise SheetsimError(f"{where}:{line}: {what} = {text!r}; expected a number such as 1.0E-4") from None
    if not np.isfinite(value):
        raise SheetsimError(f"{where}:{line}: {what} = {text!r}; expected a finite number")
    return value


def _read_channel(files: TestFiles, name: str, number: int, chn_code: str) -> Channel:
    where = files.show(name)
    stream = files.open(name, MAX_HEADER_BYTES, f"a channel holds at most {MAX_SAMPLES:,} samples of at most "
                        f"{MAX_LINE_BYTES} bytes a line; a zip bomb?", declared=channel_limit(MAX_HEADER_BYTES, MAX_SAMPLES, where, 0))
    head, rest = head_and_rest(stream, lambda line: split_header(line) is not None, MAX_HEADER_BYTES, where)
    header, _ = _header_block(text_lines(head, where), where)
    start = head.count(b"\n")

    def value(key):
        return header.get(_norm(key), (None, 0))

    code = value("Channel code")[0] or chn_code
    ch = Channel(number=number, code=code.strip(), name=(value("Name of the channel")[0] or "").strip(),
                 unit=value("Unit")[0], file=where, header=header,
                 status=(value("Data status")[0] or "ok").strip(), data_line=start + 1)
    ch.reference = (value("Reference channel")[0] or "implicit").strip().lower()
    if ch.reference not in ("implicit", "explicit"):
        raise SheetsimError(f"{where}:{value('Reference channel')[1]}: Reference channel = {ch.reference!r}; "
                            "expected implicit or explicit")
    if not ch.ok:
        stream.close()
        return ch
    n_text, n_line = value("Number of samples")
    if n_text is None:
        raise SheetsimError(f"{where}: no 'Number of samples' header line")
    n = _int(n_text, where, n_line, "Number of samples")
    if ch.reference == "implicit":
        for key in ("Sampling interval", "Time of first sample"):
            if value(key)[0] is None:
                raise SheetsimError(f"{where}{':' + str(value(key)[1]) if value(key)[1] else ''}: "
                                    f"'{key}' is needed for the time axis (Reference channel implicit)")
        ch.dt = _float(value("Sampling interval")[0], where, value("Sampling interval")[1], "Sampling interval")
        if not MIN_DT <= ch.dt <= MAX_DT:
            raise SheetsimError(f"{where}:{value('Sampling interval')[1]}: Sampling interval = {ch.dt:g}; "
                                f"expected a positive number of seconds from {MIN_DT:g} to {MAX_DT:g}")
        ch.t_first = _float(value("Time of first sample")[0], where, value("Time of first sample")[1],
                            "Time of first sample")
    stream.limit = channel_limit(len(head), n, where, n_line)
    stream.why = f"its header declares {n} samples, at most {MAX_LINE_BYTES} bytes a line; a zip bomb?"

    if files.zip is not None:
        check_declared(files.zip.getinfo(name), stream.limit, where, stream.why)
    with stream:
        ch.values, ch.missing = read_values(rest, stream, where, start + 1, n, f"{where}:{n_line}")
    if ch.values.size != n:
        last = start + ch.values.size
        raise SheetsimError(f"{where}:{n_line}: Number of samples says {n}, the file has {ch.values.size} values "
                            f"(lines {start + 1}-{last})")
    return ch


def _unreadable(where, number, code, chn_value, error) -> Channel:
    name = (chn_value or "").split("/", 1)[1].strip() if "/" in (chn_value or "") else ""
    return Channel(number=number, code=code, name=name, unit=None, file=where, header={}, status="unreadable",
                   error=error)


def _explicit_times(test: LabTest):
    for ch in test.channels:
        if not ch.ok or ch.reference != "explicit":
            continue
        try:
            _explicit_time(test, ch)
        except SheetsimError as exc:
            ch.status, ch.error = "unreadable", str(exc)


def _explicit_time(test: LabTest, ch: Channel):
    """The times of an explicit channel from its reference (time) channel."""
    ref, line = ch.header.get(_norm("Reference channel name"), (None, 0))
    where = f"{ch.file}:{line}" if line else ch.file
    if ref is None:
        raise SheetsimError(f"{where}: Reference channel explicit needs 'Reference channel name' (the time channel)")
    time_ch = test.channel(ref)
    if time_ch is None or time_ch is ch:
        raise SheetsimError(f"{where}: Reference channel name {ref!r} is no other channel of the test")
    if not time_ch.ok or time_ch.values is None:
        raise SheetsimError(f"{where}: the time channel {ref!r} has Data status {time_ch.status!r}")
    if time_ch.values.size != ch.values.size:
        raise SheetsimError(f"{where}: the time channel {ref!r} has {time_ch.values.size} samples, this channel "
                            f"{ch.values.size}")
    scale = units.factor(time_ch.unit or "s", "s", where=f"{time_ch.file} (time channel)")
    t = time_ch.values * scale
    if np.any(~np.isfinite(t)) or np.any(np.diff(t) <= 0):
        bad = int(np.flatnonzero(~(np.diff(t) > 0))[0]) + 1 if np.any(~(np.diff(t) > 0)) else 0
        raise SheetsimError(f"{time_ch.file}:{time_ch.data_line + bad}: the times must increase")
    ch.time = t
    ch.t_first = float(t[0])
    steps = np.diff(t)
    ch.dt = float(np.median(steps)) if steps.size else None
