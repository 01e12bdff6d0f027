"""What openpyxl cannot say in one line: a defined name given twice (openpyxl keeps one,
LibreOffice may use the other, and verify then differs everywhere with no hint why), and the
cell a damaged sheet breaks at (a number cell holding NaN, inf or a word, which openpyxl
reports as ``invalid literal for int()``; a sheet cut short, reported as ``unclosed token``).
Both read the package's XML straight, as the Simulation scanner does."""
from __future__ import annotations

import html
import math
import re
import zipfile

from ..errors import SheetsimError
from .formula_text import col_letters
from .simscan import _V, _attrs, _cells, _rows, sheet_member

_DEFINED = re.compile(rb"<definedName\b([^>]*)>([^<]*)</definedName>")


def duplicate_names(path) -> None:
    """Refuse a workbook in which one defined name (names ignore case) is given twice in the
    same scope, naming both of its definitions."""
    with zipfile.ZipFile(path) as z:
        xml = z.read("xl/workbook.xml")
    seen = {}
    for m in _DEFINED.finditer(xml):
        a = _attrs(m.group(1))
        name = a.get(b"name", b"").decode("utf-8", "replace")
        key = (name.lower(), a.get(b"localSheetId"))
        target = html.unescape(m.group(2).decode("utf-8", "replace"))
        if key in seen:
            raise SheetsimError(f"{path}: the defined name {name} is given twice ({seen[key]} and {target}); "
                                "delete one (sheetsim and LibreOffice could each use a different one)")
        seen[key] = target


def bad_cell(path, sheet: str, names: dict, exc: Exception) -> SheetsimError:
    """The error for a sheet openpyxl failed on (``exc``): the first number cell whose value
    is not a finite number, with its parameter's name from ``names`` ((row, col) -> name),
    or where the sheet is cut short; else openpyxl's words in one line."""
    try:
        with zipfile.ZipFile(path) as z:
            xml = z.read(sheet_member(z, sheet, path))
        for r, row_xml in _rows(xml, f"{path}: the {sheet} sheet"):
            for col, a, inner in _cells(row_xml):
                v = _V.search(inner)
                if a.get(b"t", b"n") != b"n" or v is None:
                    continue
                text = v.group(1).decode("utf-8", "replace")
                if not _finite(text):
                    name = names.get((r, col))
                    what = f"{name} at " if name else ""
                    return SheetsimError(f"{path}: {what}{sheet}!{col_letters(col)}{r} holds {text[:40]!r}; "
                                         "expected a finite number")
    except SheetsimError as found:
        return found
    except (KeyError, zipfile.BadZipFile, OSError):
        pass
    first = str(exc).splitlines()[0] if str(exc) else ""
    return SheetsimError(f"{path}: the {sheet} sheet is damaged ({type(exc).__name__}: {first[:200]})")


def _finite(text: str) -> bool:
    try:
        return math.isfinite(float(text))
    except ValueError:
        return False


_CALLS_OUT = re.compile(rb"(?i)\b(WEBSERVICE|FILTERXML|RTD|CALL|REGISTER\.ID)\s*\(")
_ROW_NUMBER = re.compile(rb'<row\b[^>]*?\br="(\d+)"')
_WIDE_CELL = re.compile(rb'<c\b[^>]*?\br="([A-Z]{3})\d+"')


def recalc_hazards(path, limits: dict[str, tuple[int, int]]) -> None:
    """Refuse, before LibreOffice starts, what would make it take minutes: a formula that
    calls out (WEBSERVICE waits on the network; 120 s and more) on any sheet, and a cell far
    outside the model's on a sheet it returns (``limits``: sheet -> (rows, columns); a cell at
    XFD1048576 makes it return the whole area)."""
    with zipfile.ZipFile(path) as z:
        members = {n: n for n in z.namelist() if n.startswith("xl/worksheets/") and n.endswith(".xml")}
        named = {}
        for sheet in limits:
            try:
                named[sheet_member(z, sheet, path)] = sheet
            except SheetsimError:
                pass
        for member in members:
            xml = z.read(member)
            sheet = named.get(member, member.rsplit("/", 1)[-1])
            m = _CALLS_OUT.search(xml)
            if m:
                start = xml.rfind(b'<c r="', 0, m.start())
                cell = xml[start + 6:xml.find(b'"', start + 6)].decode() if start >= 0 else "?"
                raise SheetsimError(f"{path}: {sheet}!{cell} calls {m.group(1).decode().upper()}, which reaches "
                                    "outside the workbook; remove it before verify (the model calls no such function)")
            if member not in named:
                continue
            rows, cols = limits[named[member]]
            last = max((int(r) for r in _ROW_NUMBER.findall(xml)), default=0)
            wide = _WIDE_CELL.search(xml)
            if last > rows or (wide and _col(wide.group(1)) > cols):
                where = f"row {last}" if last > rows else f"column {wide.group(1).decode()}"
                raise SheetsimError(f"{path}: the {sheet} sheet has cells at {where}, far outside the model's "
                                    f"(rows to {rows}, columns to {col_letters(cols)}); delete them before verify")


def _col(letters: bytes) -> int:
    n = 0
    for ch in letters:
        n = n * 26 + ch - 64
    return n
