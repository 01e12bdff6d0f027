"""What a test may make sheetsim read: every file is read through a counted stream with a
limit, so a zip bomb or a runaway file is refused while it inflates, not after memory runs
out (docs/lab.md, "Limits").

- A channel file may hold its header (at most ``MAX_HEADER_BYTES``) and then what its own
  header allows: ``Number of samples`` x ``MAX_LINE_BYTES`` (the longest plausible sample
  line, ``-1.2345678901234567E-308`` and CR LF, with room to spare).  A ratio alone would
  refuse real tests: a constant 20k-sample channel compresses 480:1.
- A channel holds at most ``MAX_SAMPLES`` samples; the ``.mme`` and ``.chn`` files at most
  ``MAX_TEXT_BYTES``.
- All members of a zip together inflate to at most ``MAX_ARCHIVE_BYTES`` (declared sizes
  are checked before inflating, and the bytes are counted while inflating, since a zip's
  declared sizes can lie).
- An encrypted member, one compressed by a method Python cannot inflate (Deflate64, ...)
  and a corrupt one are each a one-line error naming the member.
"""
from __future__ import annotations

import zipfile
import zlib

from ..errors import SheetsimError

MAX_LINE_BYTES = 32
MAX_HEADER_BYTES = 1 << 20
MAX_TEXT_BYTES = 16 << 20
MAX_SAMPLES = 20_000_000
MAX_ARCHIVE_BYTES = 1 << 30
READABLE = {zipfile.ZIP_STORED: "stored", zipfile.ZIP_DEFLATED: "Deflate", zipfile.ZIP_BZIP2: "bzip2",
            zipfile.ZIP_LZMA: "LZMA"}
METHODS = {9: "Deflate64", 12: "bzip2", 14: "LZMA", 93: "Zstandard", 95: "XZ", 97: "WavPack", 98: "PPMd"}


class Refused(SheetsimError):
    """A file the test must not make sheetsim read (a limit passed, an encrypted, unsupported
    or corrupt member): the whole test is refused, never just the one channel left out."""


def mb(n: int) -> str:
    return f"{n / 2 ** 20:.3g} MB"


class Budget:
    """The bytes a whole zip may still inflate to."""

    def __init__(self, path, total: int | None = None):
        total = MAX_ARCHIVE_BYTES if total is None else total
        self.path, self.left, self.total = path, total, total

    def take(self, n: int, where: str):
        self.left -= n
        if self.left < 0:
            raise Refused(f"{where}: refused: the archive {self.path} inflates to more than "
                                f"{mb(self.total)} (a zip bomb?)")


def check_archive(zf: zipfile.ZipFile, path) -> Budget:
    """Refuse, before inflating anything, a zip whose members declare more than the cap."""
    declared = sum(i.file_size for i in zf.infolist())
    if declared > MAX_ARCHIVE_BYTES:
        raise Refused(f"{path}: refused: its members declare {mb(declared)} inflated, more than the "
                            f"{mb(MAX_ARCHIVE_BYTES)} a test may hold (a zip bomb?)")
    return Budget(path)


def check_member(info: zipfile.ZipInfo, where: str):
    """An encrypted member or one Python cannot inflate: refused by name."""
    if info.flag_bits & 0x1:
        raise Refused(f"{where}: the member is encrypted (password protected); unzip it with its password "
                            "and give the folder")
    if info.compress_type not in READABLE:
        method = METHODS.get(info.compress_type, f"method {info.compress_type}")
        raise Refused(f"{where}: the member is compressed with {method}, which sheetsim cannot inflate; "
                            "re-zip the test with Deflate (the usual zip compression) or give the folder")


def check_declared(info: zipfile.ZipInfo, limit: int, where: str, why: str):
    if info.file_size > limit:
        raise Refused(f"{where}: refused: the member declares {info.file_size} bytes inflated, more than "
                            f"{limit} ({why})")


class Bounded:
    """A binary stream that counts what it gives and refuses more than ``limit`` bytes; a
    member that cannot be inflated (corrupt data, a bad CRC) is a SheetsimError naming it."""

    def __init__(self, raw, where: str, limit: int, why: str, budget: Budget | None = None):
        self.raw, self.where, self.limit, self.why, self.budget = raw, where, limit, why, budget
        self.count = 0

    def read(self, n: int = -1) -> bytes:
        want = self.limit - self.count + 1 if n is None or n < 0 else min(n, self.limit - self.count + 1)
        try:
            data = self.raw.read(max(want, 0))
        except (zlib.error, zipfile.BadZipFile, EOFError, OSError, NotImplementedError, RuntimeError) as exc:
            raise Refused(f"{self.where}: cannot read: corrupt or truncated ({exc})") from None
        self.count += len(data)
        if self.count > self.limit:
            raise Refused(f"{self.where}: refused: more than {self.limit} bytes ({self.why})")
        if self.budget is not None:
            self.budget.take(len(data), self.where)
        return data

    def readable(self) -> bool:
        return True

    def close(self):
        self.raw.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def channel_limit(header_bytes: int, samples: int, where: str, line: int) -> int:
    """What a channel file may hold after a header of ``header_bytes``: its declared
    samples at the longest plausible line each (MAX_SAMPLES at most)."""
    if samples > MAX_SAMPLES:
        raise Refused(f"{where}:{line}: Number of samples = {samples}; at most {MAX_SAMPLES:,} a channel "
                            "(docs/lab.md, Limits)")
    return header_bytes + samples * MAX_LINE_BYTES + 4096
