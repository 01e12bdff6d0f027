"""Error-budget benchmark (figures, not a test), measured on this machine, as ratios against
a baseline in the same run:

- the timestep part: dt, dt/2, dt/4 as one batch-kernel call (``dt_study``) against the same
  three runs made as single ``simulate`` + ``summarize`` calls (the baseline), with the
  Python engine (a first run on a machine) and with numba's compiled loops;
- the whole budget (timestep, and the calibration of a three-value fit) against one single
  run: what ``run --budget`` adds to ``run``.
Run:  .venv/bin/python benchmarks/bench_budget.py
"""
from __future__ import annotations

import os
import statistics
import time

import sheetsim
from sheetsim.params import load_params
from sheetsim.params.fit import FitBlock
from sheetsim.studies.budget import budget
from sheetsim.studies.dt_study import dt_study

REPEAT = 3
FIT = FitBlock(("c_t_f", "k_t_f", "k_t_r"), (8000.0, 2e6, 2.5e5), (0.01, 0.01, 0.01),
               ((1.0, 0.3, 0.1), (0.3, 1.0, 0.4), (0.1, 0.4, 1.0)))


def timed(fn, repeat=REPEAT):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times), statistics.median(times)


def singles(ps):
    for k in range(3):
        sheetsim.summarize(sheetsim.simulate(ps.with_values(dt=ps["dt"] / 2 ** k)))


def main():
    ps = load_params("convertible")
    for engine in ("python", "compiled"):
        os.environ["SHEETSIM_ENGINE"] = engine
        if engine == "compiled":                      # compile (or load) both loops first
            singles(ps)
            dt_study(ps)
        base = timed(lambda: singles(ps))
        kernel = timed(lambda: dt_study(ps))
        one = timed(lambda: sheetsim.summarize(sheetsim.simulate(ps)))
        whole = timed(lambda: budget(ps, fit=FIT))
        print(f"{engine:>6}: dt, dt/2, dt/4 as single runs {base[0]:.3f} s (median {base[1]:.3f}); "
              f"one kernel call {kernel[0]:.3f} s (median {kernel[1]:.3f}): ratio {kernel[0] / base[0]:.2f}")
        print(f"{'':>6}  one run {one[0]:.3f} s; the whole budget with a 3-value fit {whole[0]:.3f} s "
              f"(x{whole[0] / one[0]:.1f} a single run)")


if __name__ == "__main__":
    main()
