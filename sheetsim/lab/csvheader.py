"""A CSV's header comments: ``#`` lines above the column names.  ``# cfc = N`` states the filter
class the file's channels already have (N one of the classes an ISO channel code names, or 0:
unfiltered), so that a comparison can filter the model alike; other comment lines are read
past.  A ``# cfc`` line that says anything else is an error: a class silently dropped would
compare filtered data with an unfiltered model again.
"""
from __future__ import annotations

import re
from dataclasses import dataclass

from ..errors import SheetsimError
from .codes import FILTERED_CFC
from .filterclass import FilterClass

# 0 (ISO filter class 0: unfiltered) and the classes an ISO code's 16th character names
KNOWN_CFC = (0, *sorted(set(FILTERED_CFC.values())))
_CFC_KEY = re.compile(r"^#\s*cfc\b", re.IGNORECASE)
_CFC_LINE = re.compile(r"^#\s*cfc\s*=\s*(.*?)\s*$", re.IGNORECASE)


@dataclass(frozen=True)
class Stated:
    """What a CSV's header comments say: the filter class (None: not stated; 0: unfiltered)
    and its line."""

    cfc: float | None = None
    line: int | None = None

    def filter_class(self) -> FilterClass:
        """As sheetsim.lab.filterclass reads a channel's class, for ``plan``."""
        if self.cfc is None:
            return FilterClass("unknown", None, "filter class unknown (no '# cfc = N' line)")
        where = f"# cfc = {self.cfc:g}, line {self.line}"
        if self.cfc == 0:
            return FilterClass("unfiltered", None, f"unfiltered ({where})")
        return FilterClass("cfc", self.cfc, f"CFC {self.cfc:g} ({where})", "", where)


def read_comments(lines: list[str], path) -> tuple[int, Stated]:
    """(the number of leading ``#`` lines, what they state)."""
    stated, n = Stated(), 0
    for n, line in enumerate(lines):
        # a spreadsheet saves a comment row padded with separators: '# cfc = 60;;;;'
        text = line.strip().rstrip(",;\t ")
        if not text.startswith("#"):
            break
        if not _CFC_KEY.match(text):
            continue
        where = f"{path}:{n + 1}"
        if stated.cfc is not None:
            raise SheetsimError(f"{where}: a second '# cfc' line (line {stated.line} says {stated.cfc:g}); "
                                "expected one")
        stated = Stated(_class(_CFC_LINE.match(text), text, where), n + 1)
    else:
        n = len(lines)
    return n, stated


def _class(m, text: str, where: str) -> float:
    known = ", ".join(str(c) for c in KNOWN_CFC)
    expected = f"expected '# cfc = N' with N one of {known} (0: unfiltered)"
    if m is None:
        raise SheetsimError(f"{where}: {text!r}: {expected}")
    try:
        value = float(m.group(1))
    except ValueError:
        raise SheetsimError(f"{where}: '# cfc = {m.group(1)}' is not a filter class; {expected}") from None
    if value not in KNOWN_CFC:
        raise SheetsimError(f"{where}: '# cfc = {m.group(1)}' is not a filter class sheetsim knows; {expected}")
    return value
