"""The workbook write in process (figures, not a test), on the convertible (1501 rows, 413
columns), best of 5, wall and CPU, in one run:
- ``write_workbook`` as shipped (the Simulation rows compressed at zlib level 2);
- the same with the rows at level 6, as before issue 18 item 4 (the baseline), and the
  files' sizes;
- where the time goes: the cached run, the rows' XML, the package.
The issue's goal: the write at most 2 s.
Run:  .venv/bin/python benchmarks/bench_write.py
"""
from __future__ import annotations

import tempfile
import time
import zipfile
from pathlib import Path

import sheetsim
from sheetsim.engine import run_array
from sheetsim.model import model_of
from sheetsim.workbook import sheetdata
from sheetsim.workbook import layout as L
from sheetsim.workbook.writer import _templates, write_workbook


def best(fn, n=5):
    times = []
    for _ in range(n):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        times.append((time.perf_counter() - t0, time.process_time() - c0))
    return min(times)


def main():
    ps = sheetsim.load_params("convertible")
    model = model_of(ps)
    sheetsim.simulate(ps, engine="compiled")                    # the compiled row loop, loaded
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder) / "w.xlsx"
        shipped = best(lambda: write_workbook(ps, out, force=True))
        size = out.stat().st_size
        original = zipfile.ZipFile.writestr

        def level_6(self, info, data, compress_type=None, compresslevel=None):
            return original(self, info, data, compress_type=compress_type, compresslevel=6)

        zipfile.ZipFile.writestr = level_6
        try:
            before = best(lambda: write_workbook(ps, out, force=True))
            size_before = out.stat().st_size
        finally:
            zipfile.ZipFile.writestr = original
        values = run_array(ps, model)
        names = L.FormulaNames(L.Layout.plan(model, ps, values.shape[0]))
        first, later = _templates(model, names)
        run = best(lambda: run_array(ps, model))
        xml = best(lambda: sheetdata.rows_xml(first, later, values, L.SIM_FIRST_ROW + 1))
    print(f"write_workbook, convertible ({values.shape[0]} rows, {values.shape[1]} columns):")
    print(f"  shipped (rows at zlib level 2): {shipped[0]:.2f} s wall, {shipped[1]:.2f} s CPU, {size / 1e6:.1f} MB "
          "(goal <= 2 s)")
    print(f"  baseline (rows at level 6):     {before[0]:.2f} s wall, {before[1]:.2f} s CPU, {size_before / 1e6:.1f} MB; "
          f"shipped / baseline {shipped[0] / before[0]:.2f}")
    print(f"  of it: the cached run {run[0]:.2f} s, the rows' XML {xml[0]:.2f} s, the package the rest")


if __name__ == "__main__":
    main()
