"""Engine benchmarks (figures, not tests): what a new user waits for, measured as whole
processes in one run on this machine.

- a cold first ``sheetsim run`` (empty compiled-loop cache) against a warm one (cache
  filled), wall time of the process; target: cold within 3x warm;
- the compile time of numba's row loop and batch kernel (a process that only compiles,
  empty cache), specialised on the paper configuration's switches against the generic loop
  (every extension's code kept), whose figure the first sessions measured;
- the first batch of 1000 runs on a cold cache (compile included) against the same batch
  warm.
Run:  .venv/bin/python benchmarks/bench_engine.py [REPEATS]
"""
from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

BIN = Path(sys.executable).parent
SHEETSIM = str(BIN / "sheetsim")

COMPILE = """
import sys, time
from sheetsim.engine import loops_for, loops_of
from sheetsim.model import model_of
from sheetsim.params import load_params
ps = load_params()
loops = loops_of(ps) if sys.argv[1] == "specialised" else loops_for(model_of(ps))
build = (lambda: loops.rows("numba")) if sys.argv[2] == "rows" else (lambda: loops.kernel("numba"))
t0 = time.perf_counter(); build(); print(time.perf_counter() - t0)
"""

BATCH = """
import time
import sheetsim
base = sheetsim.load_params()
variants = [{"I_pitch": base["I_pitch"] * (0.85 + 0.3 * i / 999)} for i in range(1000)]
t0 = time.perf_counter(); sheetsim.simulate_batch(variants, base, progress=False); print(time.perf_counter() - t0)
"""


def wall(cmd, cache):
    env = dict(os.environ, SHEETSIM_CACHE=cache)
    env.pop("SHEETSIM_ENGINE", None)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env)
    seconds = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"{cmd}: {proc.stderr}")
    return seconds, proc


def main():
    repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 3
    run = [SHEETSIM, "run", "--json"]
    cold, warm, batch_cold, batch_warm = [], [], [], []
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as cache:
            cold.append(wall(run, cache)[0])
    compile_of = {}
    for loop in ("rows", "kernel"):
        for kind in ("generic", "specialised"):
            with tempfile.TemporaryDirectory() as cache:
                compile_of[kind, loop] = float(wall([sys.executable, "-c", COMPILE, kind, loop], cache)[1].stdout)
    with tempfile.TemporaryDirectory() as cache:
        wall([sys.executable, "-c", COMPILE, "specialised", "rows"], cache)
        for _ in range(repeats):
            warm.append(wall(run, cache)[0])
    with tempfile.TemporaryDirectory() as cache:
        _, proc = wall([sys.executable, "-c", BATCH], cache)
        batch_cold.append(float(proc.stdout))
        for _ in range(repeats):
            batch_warm.append(float(wall([sys.executable, "-c", BATCH], cache)[1].stdout))
    med = statistics.median
    print(f"sheetsim run, cold cache (Python loop):  {med(cold):6.2f} s   (runs: {', '.join(f'{x:.2f}' for x in cold)})")
    print(f"sheetsim run, warm cache (numba loop):   {med(warm):6.2f} s   (runs: {', '.join(f'{x:.2f}' for x in warm)})")
    print(f"  cold / warm:                           {med(cold) / med(warm):6.2f} x  (target <= 3)")
    for loop in ("rows", "kernel"):
        g, s = compile_of["generic", loop], compile_of["specialised", loop]
        print(f"numba compile, {loop:6s} generic / paper's switches: {g:6.1f} s / {s:6.1f} s   ratio {s / g:.2f}")
    print(f"first 1000-run batch, cold cache:        {batch_cold[0]:6.1f} s   (compile included)")
    print(f"1000-run batch, warm cache:              {med(batch_warm):6.2f} s")
    print(f"  cold batch / warm batch:               {batch_cold[0] / med(batch_warm):6.1f} x")


if __name__ == "__main__":
    main()
