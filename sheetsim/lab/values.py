"""A channel file's sample values, streamed: one number a line, ``NOVALUE`` a missing
sample, read from the (counted) stream a few MB at a time by pandas' C parser, so a
10-million-sample channel takes seconds and little more than its values' memory, never a
Python object a line.  A block that does not parse as numbers (a bad value, a blank line) is
read again line by line, to name the first bad line."""
from __future__ import annotations

import csv
import io
import math
import warnings
from typing import TYPE_CHECKING

import numpy as np

from ..errors import SheetsimError

if TYPE_CHECKING:
    import pandas as pd

NOVALUE = "NOVALUE"
NOVALUES = ["NOVALUE", "novalue", "NoValue", "Novalue"]
BLOCK = 4 << 20
# one field a line: no separator, quote or comment character of a sample line means anything
_READ = dict(header=None, names=["v"], sep="\x1f", quoting=csv.QUOTE_NONE, engine="c", skip_blank_lines=False,
             keep_default_na=False)


def head_and_rest(stream, is_header, limit: int, where: str):
    """(header bytes, the first data bytes already read): the header is every line up to the
    first non-blank one that ``is_header`` refuses (at most ``limit`` bytes)."""
    buf, pos = b"", 0
    while True:
        nl = buf.find(b"\n", pos)
        if nl < 0:
            block = stream.read(1 << 16)
            if not block:                     # the file ends inside (or right after) the header
                line = buf[pos:]
                if line.strip() and not is_header(line.decode("iso-8859-1")):
                    return buf[:pos], buf[pos:]
                return buf, b""
            buf += block
            if len(buf) > limit and buf.find(b"\n", pos) < 0:
                raise SheetsimError(f"{where}: a header line longer than {limit} bytes")
            continue
        line = buf[pos:nl].decode("iso-8859-1")
        if line.strip() and not is_header(line):
            return buf[:pos], buf[pos:]
        pos = nl + 1
        if pos > limit:
            raise SheetsimError(f"{where}: the channel header runs past {limit} bytes")


def read_values(first: bytes, stream, where: str, first_line: int, most: int | None = None, declared: str = ""):
    """(values with NaN for NOVALUE, how many NOVALUE) of the data after a header, ``first``
    being the bytes of them already read: a block of whole lines at a time, each parsed by
    pandas' C parser, and a block that does not parse read again line by line, to name the
    bad line (so a bad value on the last line of 10 million is found as fast as the end).
    More than ``most`` values stop the reading at once (``declared`` says where that number
    was declared), so a file's memory stays what its header declared."""
    lines = _Lines(where, first_line)
    tail = first
    while True:
        block = stream.read(BLOCK)
        data = tail + block
        cut = len(data) if not block else data.rfind(b"\n") + 1
        if cut:
            lines.add(data[:cut], last=not block)
            if most is not None and lines.count > most:
                raise SheetsimError(f"{declared or where}: Number of samples says {most}, the file has more values "
                                    f"(reading stopped at line {lines.line})")
        tail = data[cut:]
        if not block:
            break
    values = np.concatenate(lines.parts) if lines.parts else np.empty(0)
    return values, int(np.isnan(values).sum())


class _Lines:
    def __init__(self, where: str, first_line: int):
        self.where, self.line, self.parts, self.pending = where, first_line, [], None   # pending: a blank run's line
        self.count = 0

    def add(self, chunk: bytes, last: bool):
        """The lines of ``chunk`` (whole lines; the last one may lack its line end)."""
        import pandas as pd

        n = chunk.count(b"\n") + (0 if chunk.endswith(b"\n") else 1)
        if self.pending is None:
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    values = pd.read_csv(io.BytesIO(chunk), dtype=np.float64, na_values=NOVALUES,
                                         skipinitialspace=True, **_READ)["v"].to_numpy()
                if values.size == n and not np.isinf(values).any():
                    self.parts.append(values)
                    self.count += n
                    self.line += n
                    return
            except (ValueError, pd.errors.ParserError, pd.errors.EmptyDataError):
                pass
        text = chunk.decode("iso-8859-1").split("\n")
        out = np.empty(n)
        k = 0
        for i, raw in enumerate(text[:n]):
            s = raw.strip()
            if not s:
                self.pending = self.pending or self.line + i
                continue
            if self.pending is not None:
                _bad(self.where, self.pending, "")           # blank lines, then more samples
            if s.upper() == NOVALUE:
                out[k] = np.nan
            else:
                try:
                    v = float(s)
                except ValueError:
                    v = math.nan
                if not math.isfinite(v):
                    _bad(self.where, self.line + i, s)
                out[k] = v
            k += 1
        self.parts.append(out[:k])
        self.count += k
        self.line += n




def _bad(where: str, line: int, text: str):
    what = "an empty line" if not text else repr(text[:40])
    raise SheetsimError(f"{where}:{line}: {what} is not a sample value; expected one number a line "
                        "(such as -6.774550E-4) or NOVALUE")
