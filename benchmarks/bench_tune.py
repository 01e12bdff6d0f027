"""Tuning benchmark (figures, not a test), numba warm, on this machine:

- tuning the paper's three unknowns (c_t_f, k_t_f, k_t_r) to a noisy synthetic convertible
  test (four channels, 1 ms, 1.2 s) from the template values, with 256 Sobol starts and 4 local
  fits: the total time and how it divides between the global stage, the local fits and the
  uncertainty, with the model runs and simulate_batch calls of each;
- the same with t_offset free as well, and with 1024 starts;
- the cost per model run in the global stage (one batch) against the local stage (one point,
  or one Jacobian of n + 1 points, per batch).
Run:  .venv/bin/python benchmarks/bench_tune.py
"""
from __future__ import annotations

import time

import numpy as np
import pandas as pd

import sheetsim
from sheetsim.params import load_params
from sheetsim.studies import tune

FREE = ["c_t_f", "k_t_f", "k_t_r"]
TRUE = {"c_t_f": 2500.0, "k_t_f": 6e5, "k_t_r": 8e5}
NOISE = {"roll_rate_deg": 3.0, "pitch_rate_deg": 2.0, "s_fl": 0.003, "s_rr": 0.003}


def synthetic(base, shift=0.0, seed=0):
    run = sheetsim.simulate(base.with_values(**TRUE))
    values = run.to_numpy()
    t = np.arange(0.0, values[-1, 0] - shift + 1e-9, base["dt"])
    rng = np.random.default_rng(seed)
    test = pd.DataFrame({"t": t})
    for ch, sd in NOISE.items():
        test[ch] = np.interp(t + shift, values[:, 0], values[:, run.columns.get_loc(ch)]) + rng.normal(0, sd, t.size)
    return test


def runs_per_stage(base, test, free, starts, local):
    """Model runs of the global stage alone (the first batch) and of the whole tuning."""
    from sheetsim.studies.tune import problem

    sizes = []
    real = problem.simulate_batch

    def counting(spec, *args, **kwargs):
        sizes.append(len(spec))
        return real(spec, *args, **kwargs)

    problem.simulate_batch = counting
    try:
        tune(base, test, free, starts=starts, local=local)
    finally:
        problem.simulate_batch = real
    return sizes


def one(label, base, test, free, starts=256, local=4):
    t0 = time.perf_counter()
    r = tune(base, test, free, starts=starts, local=local)
    total = time.perf_counter() - t0
    sizes = runs_per_stage(base, test, free, starts, local)
    g, rest = sizes[0], sum(sizes[1:])
    s = r.seconds
    print(f"{label}: {total:.2f} s in all, {r.evaluations} model runs in {len(sizes)} simulate_batch calls")
    print(f"  global  {s['global']:.2f} s  ({100 * s['global'] / total:4.1f} %)  {g} runs in 1 batch  "
          f"({s['global'] / g * 1e3:.2f} ms per run)")
    print(f"  local   {s['local']:.2f} s  ({100 * s['local'] / total:4.1f} %)  {rest} runs in {len(sizes) - 1} batches "
          f"incl. the uncertainty's ({s['local'] / max(rest, 1) * 1e3:.2f} ms per run)")
    print(f"  uncertainty {s['uncertainty']:.3f} s; setup and result {total - sum(s.values()):.2f} s")
    errors = {n: f"{100 * (r.fitted[n] / TRUE[n] - 1):+.2f} %" for n in FREE}
    print(f"  fitted vs true: {errors}; local fits agree: {r.agree}")
    return r


def main():
    base = load_params("convertible").with_values(t_end=1.2)
    test = synthetic(base)
    tune(base, test, FREE, starts=16, local=1)           # compile or load numba's loop, warm everything
    one("3 parameters, 256 starts, 4 local fits", base, test, FREE)
    shifted = synthetic(base, shift=0.012)
    one("3 parameters + t_offset, 256 starts, 4 local fits", base, shifted, FREE + ["t_offset"])
    one("3 parameters, 1024 starts, 4 local fits", base, test, FREE, starts=1024)


if __name__ == "__main__":
    main()
