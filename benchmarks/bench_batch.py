"""Batch benchmarks (figures, not tests), measured in one run on this machine:

- a 1000-variant batch of the convertible (1.5 s simulated) against 1000 single runs,
- how the batch grows with N (10, 100, 1000, 10000) and with t_end (1.5, 3, 6 s),
- the compiled (numba) batch against the vectorised numpy batch,
- peak memory of an N = 10000 summaries-only batch.
Run:  .venv/bin/python benchmarks/bench_batch.py
"""
from __future__ import annotations

import resource
import sys
import time
import tracemalloc

import numpy as np

import sheetsim
from sheetsim.engine import simulate_batch
from sheetsim.params import load_params


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def variants(base, n, seed=0):
    rng = np.random.default_rng(seed)
    return [{"I_pitch": float(base["I_pitch"] * f)} for f in rng.uniform(0.85, 1.15, n)]


def main():
    base = load_params("convertible")
    simulate_batch(variants(base, 4), base, engine="compiled", progress=False)    # compile/load once
    simulate_batch(variants(base, 4), base, engine="numpy", progress=False)
    v1000 = variants(base, 1000)
    t_batch, _ = timed(lambda: simulate_batch(v1000, base, progress=False))
    t_single, _ = timed(lambda: [sheetsim.summarize(sheetsim.simulate(base.with_values(**v))) for v in v1000])
    t_numpy, _ = timed(lambda: simulate_batch(v1000, base, engine="numpy", progress=False))
    print(f"N = 1000, t_end 1.5 s: batch (numba) {t_batch:.2f} s; 1000 single runs {t_single:.2f} s "
          f"(x{t_single / t_batch:.1f}); numpy vectorised batch {t_numpy:.2f} s (numba x{t_numpy / t_batch:.1f} faster)")
    print("growth with N (t_end 1.5 s):")
    for n in (10, 100, 1000, 10000):
        t, _ = timed(lambda: simulate_batch(variants(base, n), base, progress=False))
        print(f"  N = {n:>5}: {t:7.2f} s  ({t / n * 1e3:.2f} ms per run)")
    print("growth with t_end (N = 1000):")
    for t_end in (1.5, 3.0, 6.0):
        b = base.with_values(t_end=t_end)
        t, _ = timed(lambda: simulate_batch(variants(b, 1000), b, progress=False))
        tn, _ = timed(lambda: simulate_batch(variants(b, 1000), b, engine="numpy", progress=False))
        print(f"  t_end = {t_end:>3g} s: numba {t:6.2f} s, numpy {tn:6.2f} s")
    tracemalloc.start()
    t, result = timed(lambda: simulate_batch(variants(base, 10000), base, progress=False))
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"N = 10000 summaries only: {t:.2f} s, peak traced Python memory {peak / 1e6:.1f} MB "
          f"(summary table {result.summaries.memory_usage(deep=True).sum() / 1e6:.1f} MB; process max RSS {rss:.0f} MB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
