"""How each sheet prints: paper, orientation, scale or fitted width, repeated header rows and
columns, a header that says what the print holds, a footer.

No sheet is shrunk to fit: a wide sheet fitted one page wide printed its text at 3-4 pt.
Sheets of names and descriptions (Parameters, Summary, Columns) wrap their description
columns, narrow enough that one page across holds them at about full size; a sheet wider
than a page runs over more pages across at 100 %, its first column (or columns) repeated.
"""
from __future__ import annotations

import re

A4 = 9                      # xlsxwriter's paper code
LINE_PT = 15.0              # a line of 11 pt text: Excel's default row height


def page_setup(ws, *, landscape: bool, wide: int | None, titles: tuple[int, int] | None,
               columns: tuple[int, int] | None = None, header: str | None = None):
    """How a sheet prints: A4, ``wide`` pages across (0 tall: as many as it takes) or, with
    ``wide`` None, at 100 % over as many pages as it takes; the header rows ``titles`` and
    the columns ``columns`` repeated on every page; ``header`` at the top of each page; the
    sheet name and page in the footer."""
    ws.set_paper(A4)
    ws.sheetsim_page_set = True
    if landscape:
        ws.set_landscape()
    else:
        ws.set_portrait()
    ws.set_margins(left=0.5, right=0.5, top=0.6, bottom=0.6)
    if wide:
        ws.fit_to_pages(wide, 0)
    else:
        ws.set_print_scale(100)
    if titles is not None:
        ws.repeat_rows(*titles)
    if columns is not None:
        ws.repeat_columns(*columns)
    if header:
        ws.set_header("&C" + header.replace("&", "&&"))
    ws.set_footer("&L&A&Rpage &P of &N")


def page_setup_rest(wb):
    """Every sheet not set up by its writer: landscape at 100 %, column A on every page."""
    for ws in wb.worksheets():
        if not getattr(ws, "sheetsim_page_set", False):
            page_setup(ws, landscape=True, wide=None, titles=None, columns=(0, 0))


def wrapped_lines(text: str, width: float) -> int:
    """Lines a wrapped cell ``width`` characters wide takes for ``text`` in Excel: the width
    of a character is Calibri's, in its digits (the unit of a column's width), and a line
    breaks after a space or a hyphen, inside a word only when it is longer than a line.
    LibreOffice's columns come out a third wider and its font (DejaVu Sans) only a fifth, so
    it needs at most as many; it breaks a long word (a formula) where it may, not at the
    line's end, so such a cell is given a line more."""
    room = max(width - 0.5, 1.0)
    lines = 0
    for part in str(text).split("\n"):
        n, used = 1, 0.0
        for token in _BREAKS.findall(part):
            size = _width(token.rstrip())
            if used and used + size > room:
                n, used = n + 1, 0.0
            if size > room:                      # a word longer than a line
                n += 1 + int(size // room)
                used, size = 0.0, size % room
            used += size + _width(token[len(token.rstrip()):])
        lines += n
    return lines


_BREAKS = re.compile(r"[^ -]*[ -]*")
# Calibri's advance widths in its digit's (2048 units an em: a digit is 1038)
_CLASSES = (("ijlI.,:;'!|", 0.48), (" ", 0.45), ("ftr()[]{}-", 0.64), ("/", 0.77), ("sczxvyk", 0.85),
            ("aeg", 0.96), ("mw", 1.5), ("MW", 1.72), ("ABCDGHKNOQRUVX", 1.2))
_WIDTH = {ch: w for chars, w in _CLASSES for ch in chars}


def _width(text: str) -> float:
    return sum(_WIDTH.get(ch, 1.0) for ch in text)


def fit_row(ws, row: int, cells):
    """Give ``row`` the height its wrapped cells need (``cells``: (text, width in characters)),
    the tallest asked for so far.  Neither LibreOffice nor Excel makes a wrapped row taller
    when it opens a file that gives no height: the lines would print over the next row."""
    lines = max((wrapped_lines(text, width) for text, width in cells), default=1)
    heights = ws.__dict__.setdefault("sheetsim_heights", {})
    if lines > 1 and lines * LINE_PT > heights.get(row, 0):
        heights[row] = lines * LINE_PT
        ws.set_row(row, lines * LINE_PT)
