"""The filter class a channel already has, and what ``--cfc N`` does with it.

One answer for ``lab info`` and the loader: the channel header's ``Channel frequency class``
(the lab's statement) if it gives one, else the 16th character of the channel code (0
unfiltered, A-H and L a CFC, P prefiltered above CFC 1000, others). With ``--cfc N``
(SAE J211-1 / ISO 6487 allow filtering a recorded channel to a lower class, and comparisons
with simulations are made that way):

- unfiltered (or a name that is no ISO code): filtered at N;
- a higher class than N: filtered again at N, and the provenance says so;
- N: left as is;
- a lower class than N: left as is with a warning (filtering cannot restore what is gone);
- filtered otherwise (FIR 100, film analysis, a constant, special): left as is.
"""
from __future__ import annotations

import re
from dataclasses import dataclass

from .codes import ChannelCode

_CFC_TEXT = re.compile(r"^\s*(?:CFC)?\s*([0-9]+(?:\.[0-9]*)?)\s*(?:Hz)?\s*$", re.IGNORECASE)


@dataclass(frozen=True)
class FilterClass:
    kind: str                 # "unfiltered", "cfc", "other" or "unknown" (no ISO code, no header)
    cfc: float | None         # the class, when kind is "cfc"
    text: str                 # what it is and where that was read
    conflict: str = ""        # header and code disagree: said in the provenance
    source: str = ""          # where a CFC was read ("filter class D", "Channel frequency class")

    @property
    def short(self) -> str:
        """For a table column: 'CFC 1000', 'unfiltered', 'unknown', 'FIR 100'."""
        if self.kind in ("cfc", "unknown"):
            return f"CFC {self.cfc:g}" if self.kind == "cfc" else "unknown"
        return self.text.split(" (")[0]


def header_cfc(text) -> float | None:
    """``Channel frequency class`` as a number (``1000``, ``CFC 60``); None when absent or 0."""
    m = _CFC_TEXT.match(str(text)) if text is not None else None
    value = float(m.group(1)) if m else None
    return value if value else None


def filter_class(code: str, header_value=None) -> FilterClass:
    """The filter class of a channel with this code and ``Channel frequency class`` header."""
    iso = ChannelCode.parse(code)
    stated = header_cfc(header_value)
    letter = iso.filter_class if iso else None
    if stated is not None:
        conflict = ""
        if iso is not None and (iso.filtered_cfc not in (None, stated) or letter == "0"):
            conflict = (f"the code's filter letter {letter} says {iso.filter_text()}, the header CFC {stated:g}: "
                        "the header (the lab's statement) is taken")
        about = f"; code letter {letter}: {iso.filter_text()}" if iso is not None and not conflict else ""
        source = f"Channel frequency class{about}"
        return FilterClass("cfc", stated, f"CFC {stated:g} ({source})", conflict, source)
    if iso is None:
        return FilterClass("unknown", None, "filter class unknown (not an ISO code)")
    if iso.filtered_cfc is not None:
        source = f"filter class {letter}"
        return FilterClass("cfc", float(iso.filtered_cfc), f"CFC {iso.filtered_cfc} ({source})", "", source)
    if iso.unfiltered:
        return FilterClass("unfiltered", None, iso.filter_text())
    return FilterClass("other", None, f"{iso.filter_text()} (filter class {letter})")


def plan(fc: FilterClass, cfc, standard_name: str) -> tuple[bool, str, str]:
    """(filter at ``cfc``?, the provenance text, a warning or ""), for ``--cfc cfc`` (None:
    not asked)."""
    if cfc is None:
        if fc.kind in ("unfiltered", "unknown"):
            state = "unfiltered" if fc.kind == "unfiltered" else fc.text
            return False, f"none ({state}; --cfc 60 would filter it)", ""
        return False, f"as in the test: {fc.text}", ""
    by = f"CFC {cfc:g} ({standard_name}) by sheetsim"
    if fc.kind == "unfiltered":
        return True, f"{by} (unfiltered in the test)", ""
    if fc.kind == "unknown":
        return True, f"{by} ({fc.text})", ""
    if fc.kind == "other":
        return False, f"already filtered in the test: {fc.text}: left as is (no CFC to compare with {cfc:g})", ""
    already = f"already CFC {fc.cfc:g} in the test ({fc.source})"
    if fc.cfc > cfc:
        return True, (f"{by}, filtered again: {already} (SAE J211-1 filters a channel to a lower class "
                      "this way)"), ""
    if fc.cfc == cfc:
        return False, f"{already}: left as is (the class asked for)", ""
    warning = (f"{already}, a lower class than --cfc {cfc:g}: left as is, since filtering cannot restore what "
               f"CFC {fc.cfc:g} removed")
    return False, warning, warning
