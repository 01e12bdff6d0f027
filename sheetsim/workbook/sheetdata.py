"""Fast timestep rows for the Simulation sheet, as shared formulas.

A column's formula is the same in every row after the first, which is what OOXML's
shared formulas express: the formula text once per column, then a reference per cell.
Writing the rows this way (rather than one xlsxwriter call per cell) keeps the write of a
250,000-cell sheet well under a second and makes the file several times smaller, which
also speeds up loading in LibreOffice and Excel.  xlsxwriter writes everything else; we
add our rows to its Simulation sheet before closing the package.
"""
from __future__ import annotations

import re
import shutil
import zipfile
from xml.sax.saxutils import escape

import numpy as np
from xlsxwriter.utility import xl_col_to_name

from ..outputs import temporary


def rows_xml(first: list[str], later: list[str], values: np.ndarray, first_row: int, row_shift: int = 0) -> str:
    """<row> elements for the timesteps; ``first``/``later`` are formula templates with
    {r} and {p} (this and the previous Excel row), ``first_row`` the 1-based row of t = 0.
    ``row_shift``: the templates' {r} is the Excel row plus this (a block that reads another
    sheet's rows at another height).  A NaN value is cached as the error #N/A."""
    n_rows, n_cols = values.shape
    letters = [xl_col_to_name(k) for k in range(n_cols)]
    last_row = first_row + n_rows - 1
    span = f"1:{n_cols}"
    out = []
    cached = [[repr(v) for v in row] for row in values.tolist()]
    errors = np.isnan(values).any(axis=1)

    def cell(k, r, formula, v):
        if v == "nan":
            return f'<c r="{letters[k]}{r}" t="e">{formula}<v>#N/A</v></c>'
        return f'<c r="{letters[k]}{r}">{formula}<v>{v}</v></c>'

    r = first_row
    cells = "".join(cell(k, r, f"<f>{escape(first[k].format(r=r + row_shift, p=r + row_shift - 1)[1:])}</f>",
                         cached[0][k]) for k in range(n_cols))
    out.append(f'<row r="{r}" spans="{span}">{cells}</row>')
    if n_rows > 1:
        r = first_row + 1
        cells = "".join(
            cell(k, r, f'<f t="shared" ref="{letters[k]}{r}:{letters[k]}{last_row}" si="{k}">'
                       f'{escape(later[k].format(r=r + row_shift, p=r + row_shift - 1)[1:])}</f>', cached[1][k])
            for k in range(n_cols))
        out.append(f'<row r="{r}" spans="{span}">{cells}</row>')
        shared = [f'"><f t="shared" si="{k}"/><v>' for k in range(n_cols)]
        for i in range(2, n_rows):
            r = first_row + i
            row_values = cached[i]
            if errors[i]:
                cells = "".join(cell(k, r, f'<f t="shared" si="{k}"/>', row_values[k]) for k in range(n_cols))
            else:
                cells = "".join(f'<c r="{letters[k]}{r}{shared[k]}{row_values[k]}</v></c>' for k in range(n_cols))
            out.append(f'<row r="{r}" spans="{span}">{cells}</row>')
    return "".join(out)


def inject_rows(xlsx_path: str, sheet_index: int, rows: str, n_cols: int, last_row: int):
    """Append ``rows`` to the sheetData of worksheet ``sheet_index`` (1-based) in place,
    keeping every other member byte for byte (and the package's fixed timestamps)."""
    inject_sheets(xlsx_path, {sheet_index: (rows, n_cols, last_row)})


def inject_sheets(xlsx_path: str, injections: dict[int, tuple[str, int, int]]):
    """``inject_rows`` for several worksheets in one pass over the package:
    sheet index (1-based) -> (rows, n_cols, last_row)."""
    members = {f"xl/worksheets/sheet{k}.xml": v for k, v in injections.items()}
    tmp = temporary(xlsx_path)                 # the output's own temporary name, cleaned as it is
    with zipfile.ZipFile(xlsx_path) as src, zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as dst:
        for info in src.infolist():
            data = src.read(info.filename)
            if info.filename in members:
                rows, n_cols, last_row = members[info.filename]
                xml = data.decode("utf-8")
                xml = re.sub(r'<dimension ref="[^"]*"/>',
                             f'<dimension ref="A1:{xl_col_to_name(n_cols - 1)}{last_row}"/>', xml, count=1)
                if "</sheetData>" not in xml:
                    raise RuntimeError("internal: Simulation sheet has no sheetData to extend")
                xml = xml.replace("</sheetData>", rows + "</sheetData>", 1)
                data = xml.encode("utf-8")
            # the rows (38 MB of XML for the convertible) at zlib level 2: 8.0 MB in 0.35 s,
            # where level 6 gave 6.7 MB in 0.88 s (benchmarks/bench_report.py's write)
            level = 2 if info.filename in members else 6
            dst.writestr(info, data, compress_type=zipfile.ZIP_DEFLATED, compresslevel=level)
    shutil.move(tmp, xlsx_path)
