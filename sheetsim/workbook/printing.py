"""How each sheet prints: paper, orientation, scale or fitted width, repeated header rows and
columns, a header that says what the print holds, a footer.

No sheet is shrunk to fit: a wide sheet fitted one page wide printed its text at 3-4 pt.
Sheets of names and descriptions (Parameters, Summary, Columns) wrap their description
columns, narrow enough that one page across holds them at about full size; a sheet wider
than a page runs over more pages across at 100 %, its first column (or columns) repeated.
"""
from __future__ import annotations

A4 = 9                      # xlsxwriter's paper code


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
