"""How each sheet prints: paper, orientation, fitted width, repeated header rows, a footer.

A wide sheet prints landscape; a sheet of names and descriptions (Parameters, Summary)
fits one page wide so no description spills onto a page of its own; a long sheet repeats
its header rows on every page.
"""
from __future__ import annotations

A4 = 9                      # xlsxwriter's paper code


def page_setup(ws, *, landscape: bool, wide: int | None, titles: tuple[int, int] | None):
    """How a sheet prints: A4, ``wide`` pages across (0 tall: as many as it takes), the
    header rows ``titles`` repeated on every page, the sheet name and page in the footer."""
    ws.set_paper(A4)
    ws.sheetsim_page_set = True
    if landscape:
        ws.set_landscape()
    else:
        ws.set_portrait()
    ws.set_margins(left=0.5, right=0.5, top=0.6, bottom=0.6)
    if wide:
        ws.fit_to_pages(wide, 0)
    if titles is not None:
        ws.repeat_rows(*titles)
    ws.set_footer("&L&A&Rpage &P of &N")


def page_setup_rest(wb):
    """Every sheet not set up by its writer: landscape, one page wide."""
    for ws in wb.worksheets():
        if not getattr(ws, "sheetsim_page_set", False):
            page_setup(ws, landscape=True, wide=1, titles=None)
