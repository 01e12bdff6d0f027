"""The Simulation sheet's cells, streamed from the package, against the model's formulas.

openpyxl builds a cell object for each of the sheet's ~600,000 cells and expands every
shared formula through its translator, which took a minute for a 1501-row workbook.  The
timestep rows need neither: each row's cells are read straight from the sheet's XML, a
shared formula is compared once through its master (written relative to its own cell,
as the column's formula is), and a formula written out in full is compared as text, by
meaning only where the text differs (another client's spelling).  The result is the same
list of edits, by sheet and cell.
"""
from __future__ import annotations

import html
import posixpath
import re
import zipfile
from xml.sax.saxutils import escape

from ..errors import SheetsimError
from .formula_text import canon, col_index, col_letters, relative, same_formula, translate

_SHEET = re.compile(rb"<sheet\b[^>]*>")
_ATTR = re.compile(rb'([\w:]+)="([^"]*)"')
_REL = re.compile(rb"<Relationship\b[^>]*>")
_SI = re.compile(rb"<si>(.*?)</si>|<si/>", re.S)
_T = re.compile(rb"<t(?:\s[^>]*)?>([^<]*)</t>")
_F = re.compile(rb"<f(\s[^>]*)?(?:/>|>([^<]*)</f>)")
_V = re.compile(rb"<v>([^<]*)</v>")


def _attrs(tag: bytes) -> dict[bytes, bytes]:
    return dict(_ATTR.findall(tag))


def sheet_member(z: zipfile.ZipFile, sheet: str, path) -> str:
    """The package member holding the named worksheet (via workbook.xml and its rels)."""
    rid = None
    for tag in _SHEET.findall(z.read("xl/workbook.xml")):
        a = _attrs(tag)
        if html.unescape(a.get(b"name", b"").decode("utf-8", "replace")) == sheet:
            rid = a.get(b"r:id") or next((v for k, v in a.items() if k.endswith(b":id")), None)
    if rid is None:
        raise SheetsimError(f"{path}: no {sheet} sheet")
    try:
        rels = z.read("xl/_rels/workbook.xml.rels")
    except KeyError:
        raise SheetsimError(f"{path}: damaged package: no xl/_rels/workbook.xml.rels") from None
    for tag in _REL.findall(rels):
        a = _attrs(tag)
        if a.get(b"Id") == rid:
            target = a.get(b"Target", b"").decode("utf-8", "replace")
            member = target.lstrip("/") if target.startswith("/") else posixpath.normpath("xl/" + target)
            if member not in z.namelist():
                raise SheetsimError(f"{path}: damaged package: the {sheet} sheet's part {member} is missing")
            return member
    raise SheetsimError(f"{path}: damaged package: the {sheet} sheet has no relationship {rid.decode()}")


def shared_strings(z: zipfile.ZipFile) -> list[str]:
    try:
        xml = z.read("xl/sharedStrings.xml")
    except KeyError:
        return []
    return [html.unescape(b"".join(_T.findall(m.group(1) or b"")).decode("utf-8", "replace"))
            for m in _SI.finditer(xml)]


def _rows(xml: bytes, where: str = "the sheet"):
    """(Excel row, the row's inner XML) for each <row> of sheetData, in order.  Every step
    moves forward or stops: a tag or row without its end is "cut short at byte N"."""
    start = xml.find(b"<sheetData")
    if start < 0 or xml.startswith(b"<sheetData/>", start):
        return
    end = xml.find(b"</sheetData>", start)
    pos, prev = start, 0
    while True:
        i = xml.find(b"<row", pos, end if end >= 0 else None)
        if i < 0:
            if end < 0:
                raise SheetsimError(f"{where} is cut short at byte {len(xml)} (no </sheetData>)")
            return
        close = xml.find(b">", i)
        if close < 0:
            raise SheetsimError(f"{where} is cut short at byte {len(xml)} (a <row> tag not closed)")
        tag = xml[i:close + 1]
        r = _attrs(tag).get(b"r")
        try:
            prev = int(r) if r is not None else prev + 1
        except ValueError:
            raise SheetsimError(f"{where}: damaged: a row numbered {r[:20]!r} at byte {i}") from None
        if tag.endswith(b"/>"):
            pos = close + 1
            yield prev, b""
            continue
        j = xml.find(b"</row>", close)
        if j < 0:
            raise SheetsimError(f"{where} is cut short at byte {len(xml)} (row {prev} has no </row>)")
        yield prev, xml[close + 1:j]
        pos = j + 6


def _cells(row_xml: bytes):
    """(1-based column, cell attributes, inner XML) for each <c> of a row."""
    col = 0
    for piece in row_xml.split(b"<c")[1:]:
        if piece[:1] not in (b" ", b">", b"/", b"\t", b"\n", b"\r"):
            continue                       # another element that starts with "c"
        close = piece.find(b">")
        tag = piece[:close]
        a = _attrs(tag)
        ref = a.get(b"r")
        col = col_index(ref.rstrip(b"0123456789").decode()) if ref else col + 1
        inner = b"" if tag.endswith(b"/") else piece[close + 1:piece.rfind(b"</c>")]
        yield col, a, inner


def _value(a: dict, inner: bytes, strings: list[str]):
    """A cell's value as openpyxl would give it (None when empty)."""
    v = _V.search(inner)
    t = a.get(b"t", b"n")
    if t == b"inlineStr":
        return html.unescape(b"".join(_T.findall(inner)).decode("utf-8", "replace"))
    if v is None:
        return None
    text = html.unescape(v.group(1).decode("utf-8", "replace"))
    if t == b"s":
        try:
            return strings[int(text)]
        except (ValueError, IndexError):
            return text
    if t == b"b":
        return text == "1"
    if t in (b"str", b"e"):
        return text
    try:
        return float(text)
    except ValueError:
        return text


_VALUES = re.compile(rb"<v>[^<]*</v>|<v/>")
_SPACE = re.compile(rb">\s+<")
_NOISE = re.compile(rb' (?:s|aca|cm|vm|ph)="[^"]*"| t="(?:n|str|e|b)"')


def _bare(row_xml: bytes) -> bytes:
    """A row without its cached values, styles and value types: what is left is formulas."""
    bare = _NOISE.sub(b"", _VALUES.sub(b"", row_xml))
    return _SPACE.sub(b"><", bare).strip() if b"\n" in bare else bare      # Gnumeric indents its XML


class _Filler:
    """A template with {r} and {p} (this and the previous row) filled as bytes, by joins
    (several times faster than str.format on a row of 400 formulas)."""

    def __init__(self, template: str):
        self.parts = [[q.encode() for q in part.split("{p}")] for part in template.split("{r}")]

    def __call__(self, r: int) -> bytes:
        rb, pb = str(r).encode(), str(r - 1).encode()
        return rb.join(pb.join(part) for part in self.parts)


def _skeleton(letters, templates) -> _Filler:
    """A timestep row's cells as the bare XML of full formulas."""
    return _Filler("".join(f'<c r="{c}{{r}}"><f>{escape(t[1:])}</f></c>' for c, t in zip(letters, templates)))


def _child_skeleton(letters, shared, want_rel) -> _Filler | None:
    """A row of shared-formula cells, when every column's master is the model's formula."""
    si_of = {}
    for si, (_, _, col) in shared.master.items():
        if shared.rel[si] is not None and shared.rel[si] == want_rel[col - 1]:
            si_of[col - 1] = si.decode()
    if len(si_of) != len(letters):
        return None
    return _Filler("".join(f'<c r="{c}{{r}}"><f t="shared" si="{si_of[k]}"/></c>' for k, c in enumerate(letters)))


class _Shared:
    """Shared formulas by index: the master's text and cell, and its relative form."""

    def __init__(self):
        self.master: dict[bytes, tuple[str, int, int]] = {}
        self.rel: dict[bytes, str | None] = {}

    def add(self, si: bytes, text: str, row: int, col: int):
        self.master[si] = (text, row, col)
        self.rel[si] = relative(text, row, col)

    def formula(self, si: bytes, row: int, col: int) -> str | None:
        if si not in self.master:
            return None
        text, r0, c0 = self.master[si]
        return translate(text, row - r0, col - c0)


def data_rows(xml: bytes, first_row: int, where: str = "the Simulation sheet") -> int:
    """How many timestep rows the sheet holds: up to the last row whose column A has a
    formula or a value (a client may write empty, styled rows past it)."""
    n = 0
    for r, row_xml in _rows(xml, where):
        i = r - first_row
        if i < 0 or b"<c" not in row_xml:
            continue
        col, a, inner = next(_cells(row_xml), (0, None, b""))
        if col == 1 and (b"<f" in inner or b"<v>" in inner or b"<is>" in inner):
            n = i + 1
    return n


def scan(path, first: list[str], later: list[str], first_row: int, n_rows: int | None, limit: int | None):
    """Yield (Excel row, 0-based column, kind, found) for each Simulation cell in the
    timestep rows that is not the model's formula; the last item yielded is
    ("rows", n_data): how many timestep rows hold a time value.  ``n_rows`` None: as many
    timestep rows as the sheet holds (the row formulas do not depend on the count)."""
    n_cols = len(later)
    with zipfile.ZipFile(path) as z:
        member = sheet_member(z, "Simulation", path)
        try:
            xml = z.read(member)
        except (zipfile.BadZipFile, OSError) as exc:
            raise SheetsimError(f"{path}: damaged package: {member} ({exc})") from None
        if n_rows is None:
            n_rows = data_rows(xml, first_row, f"{path}: the Simulation sheet")
        strings = None

        def strings_():
            nonlocal strings
            if strings is None:
                strings = shared_strings(z)
            return strings

        # per column, the formula of the later rows relative to its own cell; None when it
        # is not the same in every row (then each cell is compared on its own)
        want_rel = []
        for k, tpl in enumerate(later):
            a = relative(tpl.format(r=first_row + 5, p=first_row + 4), first_row + 5, k + 1)
            b = relative(tpl.format(r=first_row + 6, p=first_row + 5), first_row + 6, k + 1)
            want_rel.append(a if a == b else None)
        joined_first, joined_later = "\x00".join(first), "\x00".join(later)
        letters = [col_letters(k + 1) for k in range(n_cols)]
        skeleton = [_skeleton(letters, first), _skeleton(letters, later)]
        child_skeleton = None
        shared = _Shared()
        n_data, found_edits = 0, 0
        expect_i = 0
        for r, row_xml in _rows(xml, f"{path}: the Simulation sheet"):
            i = r - first_row
            if i < 0:
                continue
            for gap in range(expect_i, min(i, n_rows)):     # rows missing altogether
                for kk in range(n_cols):
                    found_edits += 1
                    yield first_row + gap, kk, "value", None
                    if limit and found_edits >= limit:
                        return
            expect_i = max(expect_i, i + 1)
            if i < n_rows:
                # the row as a whole: its formulas (values and styles aside) as the model
                # writes them, in full or as our shared formulas; only a row that differs
                # is read cell by cell
                bare = _bare(row_xml)
                if bare == skeleton[i > 0](r) or (child_skeleton is not None and bare == child_skeleton(r)):
                    n_data = i + 1
                    continue
            want = None
            seen = 0
            time_cell = None
            for col, a, inner in _cells(row_xml):
                if col > n_cols:
                    continue
                k = col - 1
                f = _F.search(inner) if b"<f" in inner else None
                if k == 0:
                    time_cell = f is not None or _value(a, inner, strings_()) is not None
                if i >= n_rows:
                    continue
                seen += 1
                if seen != col:                   # cells missing before this one
                    for kk in range(seen - 1, k):
                        found_edits += 1
                        yield r, kk, "value", None
                    seen = col
                if f is None:
                    found_edits += 1
                    yield r, k, "value", _value(a, inner, strings_())
                    if limit and found_edits >= limit:
                        return
                    continue
                fa = _attrs(f.group(1) or b"")
                text = html.unescape(f.group(2).decode("utf-8", "replace")) if f.group(2) is not None else None
                si = fa.get(b"si") if fa.get(b"t") == b"shared" else None
                if want is None:
                    want = (joined_first if i == 0 else joined_later).format(r=r, p=r - 1).split("\x00")
                expected = want[k]
                if text:                          # a formula written out (a shared master, too)
                    if si is not None:
                        shared.add(si, text, r, col)
                    ok = text == expected[1:] or same_formula(text, expected)
                elif si is not None and shared.rel.get(si) is not None and i > 0 and want_rel[k] is not None:
                    ok = shared.rel[si] == want_rel[k]
                else:
                    text = shared.formula(si, r, col) if si is not None else None
                    ok = text is not None and same_formula(text, expected)
                if not ok:
                    found_edits += 1
                    yield r, k, "formula", "=" + (text if text is not None else "")
                    if limit and found_edits >= limit:
                        return
            if i < n_rows and seen < n_cols:      # cells missing at the end of the row
                for kk in range(seen, n_cols):
                    found_edits += 1
                    yield r, kk, "value", None
                    if limit and found_edits >= limit:
                        return
            if time_cell:
                n_data = i + 1
            if child_skeleton is None and i == 1:
                child_skeleton = _child_skeleton(letters, shared, want_rel)
    for gap in range(expect_i, n_rows):                   # rows missing at the end
        for kk in range(n_cols):
            found_edits += 1
            yield first_row + gap, kk, "value", None
            if limit and found_edits >= limit:
                return
    yield "rows", n_data, None, None


__all__ = ["scan", "data_rows", "sheet_member", "shared_strings", "canon", "col_letters"]
