"""Reading an edited workbook back, against writing it (figures, not a test).

On the convertible's 1501-row workbook (405 columns), all in one run:
- `sheetsim workbook` (the write) and `sheetsim run EDITED.xlsx --json`, where EDITED has two
  parameters changed inside the package's Parameters sheet, as Excel saves an edit (the CLI,
  start-up included); the issue's goal is the read at most 3x the write;
- the edit check alone (`find_edits`) on that file, on the same workbook saved by LibreOffice
  with two parameters changed, and converted by Gnumeric's ssconvert;
- the reader it replaced (openpyxl parses every cell and translates every shared formula), as
  the baseline, on our file.
Run:  .venv/bin/python benchmarks/bench_readback.py
"""
from __future__ import annotations

import json
import re
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

from openpyxl import load_workbook

from sheetsim.engine import n_rows
from sheetsim.model import model_of
from sheetsim.params import load_params
from sheetsim.recalc import save_as
from sheetsim.workbook import layout as L
from sheetsim.workbook.reader import find_edits, read_workbook
from sheetsim.workbook.writer import _templates

CLI = Path(sys.executable).with_name("sheetsim")


def timed(fn):
    t0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return time.perf_counter() - t0, time.process_time() - c0, out


def openpyxl_edits(path, params):
    """The replaced reader: every Simulation cell through openpyxl (read-only)."""
    model = model_of(params)
    lay = L.Layout.plan(model, params, n_rows(params))
    first, later = _templates(model, L.FormulaNames(lay))
    wb = load_workbook(path, read_only=True)
    n = 0
    for i, row in enumerate(wb["Simulation"].iter_rows(min_row=3, max_row=2 + lay.n_rows, values_only=True)):
        r = 3 + i
        for k, v in enumerate(row[:len(later)]):
            want = (first if i == 0 else later)[k].format(r=r, p=r - 1)
            norm = re.sub(r"\s+", "", str(v).lstrip("=")).upper().replace("$", "")
            n += norm != re.sub(r"\s+", "", want.lstrip("=")).upper().replace("$", "")
    wb.close()
    return n


def edit_in_package(src: Path, dst: Path, ps, values: dict):
    """Change parameter cells in the Parameters sheet's XML, every other member kept."""
    wb = load_workbook(src, read_only=True)
    cells = {k: wb.defined_names[k].attr_text.split("!")[1].replace("$", "") for k in values}
    wb.close()
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for info in zin.infolist():
            data = zin.read(info.filename)
            if info.filename == "xl/worksheets/sheet1.xml":
                xml = data.decode()
                for k, cell in cells.items():
                    xml, n = re.subn(rf'(<c r="{cell}"[^>]*>)<v>[^<]*</v>', rf"\g<1><v>{values[k]!r}</v>", xml)
                    assert n == 1, k
                data = xml.encode()
            zout.writestr(info, data)


def main():
    ps = load_params("convertible")
    values = {"I_pitch": 2300.0, "c_t_f": 9500.0}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        book = tmp / "book.xlsx"
        w_wall, w_cpu, _ = timed(lambda: subprocess.run([str(CLI), "workbook", "--vehicle", "convertible",
                                                          "-o", str(book)], check=True, capture_output=True))
        edited = tmp / "edited.xlsx"
        edit_in_package(book, edited, ps, values)
        r_wall, _, out = timed(lambda: subprocess.run([str(CLI), "run", str(edited), "--json"], check=True,
                                                       capture_output=True, text=True).stdout)
        sets = [a for k, v in values.items() for a in ("--set", f"{k}={v}")]
        want = subprocess.run([str(CLI), "run", "--vehicle", "convertible", "--json", *sets], check=True,
                              capture_output=True, text=True).stdout
        print(f"sheetsim workbook (write)           {w_wall:6.2f} s")
        print(f"sheetsim run EDITED.xlsx --json     {r_wall:6.2f} s   ratio to the write {r_wall / w_wall:.2f} "
              f"(goal <= 3); summary equals run --set: {json.loads(out) == json.loads(want)}")
        params = read_workbook(edited).params
        lo = save_as(book, tmp / "lo.xlsx", overrides=values)
        gn = tmp / "gnumeric.xlsx"
        subprocess.run(["/usr/bin/ssconvert", str(book), str(gn)], check=True, capture_output=True)
        for label, path in (("ours, edited in the package", edited), ("saved by LibreOffice", lo),
                            ("converted by Gnumeric", gn)):
            wall, cpu, edits = timed(lambda: find_edits(path, read_workbook(path).params))
            print(f"read_workbook + find_edits, {label:28s} {wall:6.2f} s wall {cpu:6.2f} s CPU, "
                  f"{len(edits)} edits")
        wall, cpu, n = timed(lambda: openpyxl_edits(edited, params))
        print(f"baseline: openpyxl reads every cell, ours        {wall:6.2f} s wall {cpu:6.2f} s CPU, {n} edits")


if __name__ == "__main__":
    main()
