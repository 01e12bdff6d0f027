"""Foundation benchmarks, measured in one run on this machine (figures, not tests).

- evaluator time for one convertible run (numba loop, and the plain-Python engine),
- LibreOffice recalculation of the same workbook (calculateAll only, and its whole call),
- workbook write time,
- how each grows with t_end (1.5, 3, 6 s).

Ratios are against a baseline measured in the same process.  Run:
    .venv/bin/python benchmarks/bench_foundation.py
"""
from __future__ import annotations

import statistics
import sys
import tempfile
import time
from pathlib import Path

import sheetsim
from sheetsim.engine import run_array
from sheetsim.model import model_of
from sheetsim.params import load_params
from sheetsim.recalc import recalculate
from sheetsim.workbook import write_workbook


def best(fn, repeat=5):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times), statistics.median(times)


def main(t_ends=(1.5, 3.0, 6.0)):
    base = load_params("convertible")
    model = model_of(base)
    run_array(base, model)                       # compile / load the numba loop once
    run_array(base, model, engine="python")
    print(f"{'t_end':>6} {'rows':>6} {'cells':>9} {'eval numba':>11} {'eval python':>12} {'write':>8} "
          f"{'LO recalc':>10} {'LO call':>9} {'recalc/eval':>12} {'call/eval':>10}")
    with tempfile.TemporaryDirectory() as tmp:
        for t_end in t_ends:
            ps = base.with_values(t_end=t_end)
            rows = int(t_end / ps["dt"] + 1e-9) + 1
            cells = rows * len(model.columns)
            ev, _ = best(lambda: run_array(ps, model), 20)
            ev_py, _ = best(lambda: run_array(ps, model, engine="python"), 3)
            frame_time, _ = best(lambda: sheetsim.simulate(ps), 5)
            path = Path(tmp) / f"bench_{t_end}.xlsx"

            def write():
                write_workbook(ps, path, force=True)
            wr, _ = best(write, 3)
            timings: dict = {}
            recalculate(path, timings=timings)
            recalc, call = timings["recalc"], timings["total"]
            print(f"{t_end:>6g} {rows:>6} {cells:>9} {ev * 1e3:>9.2f}ms {ev_py * 1e3:>10.1f}ms {wr:>7.2f}s "
                  f"{recalc:>9.3f}s {call:>8.2f}s {recalc / ev:>11.0f}x {call / ev:>9.0f}x")
            print(f"{'':>6} simulate() with DataFrame: {frame_time * 1e3:.2f} ms; "
                  f"python engine / numba: {ev_py / ev:.0f}x; LibreOffice {cells / recalc / 1e6:.2f} M cells/s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
