"""Uncertainty-at-scale benchmarks (figures, not tests), measured in one run here:

- the batch kernel's cost per run (1.5 s simulated) against a single ``simulate`` call in
  the same process (goal: at most 0.2 of it per core);
- ``--workers 2`` against ``--workers 1`` on the same 4000 runs (about 1 s of work: worker
  start-up shows);
- a Dask LocalCluster of 2 workers against 1;
- ``uq --samples 4096`` as the library runs it (``run_uq``: sampling, the runs, the bands'
  256 series runs, the statistics; no CLI imports) against the kernel's own time for the
  same runs (goal: within 1.5x), and on 2 local workers against 1 in wall time, worker
  start-up included (goal: at least 1.6x; runs of 1, 2, 2 and 1 workers), beside this machine's own 2-core scaling: the
  compiled kernel alone, the same runs in 2 processes at once against 1 (its two cores
  are virtual: with both busy each runs slower);
- a 100,000-run study (Sobol' indices over 10 parameters, N = 8192 base samples, so
  8192 x 12 = 98,304 runs) on 2 local workers (goal: at most 7 s, issue 35), 3 times, each beside its
  physical limit measured just before it: the runs over the cores' rates, one compiled run's
  cost measured on each core (this machine's speed drifts by a third, and its two cores
  differ); peak memory.
- first, ``sheetsim uq`` end to end as a user runs it (``cli``: start-up and writing
  included) against ``simulate_batch`` alone in the same run, and its ratios.
Run:  .venv/bin/python benchmarks/bench_uq.py  (--cli: that part alone)
"""
from __future__ import annotations

import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import sheetsim
from sheetsim.engine import loops_of, simulate_batch
from sheetsim.studies.executors import run_variants
from sheetsim.studies.global_sensitivity import analyse, model_evaluator
from sheetsim.studies.uncertain import load_uncertain, parse_entry, sample
from sheetsim.studies.uq import run_uq

PARAMS_10 = ("mass", "I_roll", "I_pitch", "h_cg", "a_cg", "k_s_f", "k_t_f", "k_t_r", "c_t_f", "d_t_f")


def timed(fn, repeats=1):
    """(the best wall time of ``repeats`` calls, the last call's result): this machine's
    speed drifts by a third from minute to minute, so short figures take the best of 3."""
    best = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        seconds = time.perf_counter() - t0
        best = seconds if best is None else min(best, seconds)
    return best, out


class Timed:
    """The compiled kernel with the seconds spent inside it counted."""

    def __init__(self, fn):
        self.fn, self.seconds, self.runs = fn, 0.0, 0

    def __call__(self, PM, *args):
        t0 = time.perf_counter()
        try:
            return self.fn(PM, *args)
        finally:
            self.seconds += time.perf_counter() - t0
            self.runs += len(PM)


def _kernel_on(job, start, done):
    """Wait for ``start``, run the kernel over ``job``'s variants, put the end time."""
    S = np.empty((job.ran.size, len(job.model.summary)))
    status = np.zeros(job.ran.size, dtype=np.int64)
    fn = job.loops.kernel("compiled")
    while time.time() < start:
        time.sleep(0.0005)
    fn(job.PM, job.R, job.T, S, status, None)
    done.put(time.time())


def two_core_scaling(base, rows, rounds=5):
    """The compiled kernel over ``rows`` in 1 process and in 2 at once (forked, started
    together), in turn ``rounds`` times: the median of 2 x t(1) / t(2), the most 2 workers
    can gain over 1 on this machine."""
    import multiprocessing as mp

    from sheetsim.engine.kernel import _Job

    job = _Job(base, rows, "refuse", 0, ())
    job.loops.kernel("compiled")
    ctx = mp.get_context("fork")
    ratios = []
    for _ in range(rounds):
        times = {}
        for n in (1, 2):
            done, start = ctx.Queue(), time.time() + 0.2
            procs = [ctx.Process(target=_kernel_on, args=(job, start, done)) for _ in range(n)]
            for p in procs:
                p.start()
            ends = [done.get() for _ in procs]
            for p in procs:
                p.join()
            times[n] = max(ends) - start
        ratios.append(2 * times[1] / times[2])
    return sorted(ratios)[len(ratios) // 2]


def timed_kernel(base, varied):
    """A counting wrapper around the compiled kernel of ``base`` varying ``varied``, its
    counts at 0 (variants varying other non-switch inputs share the kernel)."""
    loops = loops_of(base, varied=varied)
    fn = loops.kernel("compiled")
    counter = loops._kernel["compiled"] = fn if isinstance(fn, Timed) else Timed(fn)
    counter.seconds, counter.runs = 0.0, 0
    return counter


def main():
    base = sheetsim.load_params("convertible")
    loops = loops_of(base, varied=PARAMS_10 + ("speed_kmh",))
    loops.kernel("compiled")
    loops.rows("compiled")
    rng = np.random.default_rng(0)
    rows = [{"I_pitch": float(base["I_pitch"] * f), "speed_kmh": float(s)}
            for f, s in zip(rng.uniform(0.85, 1.15, 4000), rng.uniform(70, 90, 4000))]
    sheetsim.simulate(base)
    # the best of 5 rounds of 100 single runs: the baseline at its fastest
    t_single = min(timed(lambda: [sheetsim.simulate(base) for _ in range(100)])[0] for _ in range(5)) / 100
    counter = timed_kernel(base, ("I_pitch", "speed_kmh"))
    t_batch, _ = timed(lambda: run_variants(base, rows, workers=1, progress=False), 3)
    per_run, kernel_run = t_batch / len(rows), counter.seconds / counter.runs
    print(f"single simulate():              {t_single * 1e3:7.3f} ms")
    print(f"batch per run (1 core, best):   {per_run * 1e3:7.3f} ms   ratio {per_run / t_single:.3f} (goal <= 0.2); "
          f"the kernel {kernel_run * 1e3:.3f} ms a run (the mean of the 3 rounds)")
    t_two, _ = timed(lambda: run_variants(base, rows, workers=2, progress=False), 3)
    print(f"4000 runs, --workers 1: {t_batch:6.2f} s; --workers 2: {t_two:6.2f} s   speed-up {t_batch / t_two:.2f}x")
    from dask.distributed import Client, LocalCluster

    dask_times = {}
    for n in (1, 2):
        with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                          host="127.0.0.1") as cluster, Client(cluster) as client:
            run_variants(base, rows[:200], executor=client, progress=False)              # warm the workers
            dask_times[n], _ = timed(lambda: run_variants(base, rows, executor=client, progress=False), 3)
    print(f"Dask LocalCluster, 1 worker: {dask_times[1]:6.2f} s; 2 workers: {dask_times[2]:6.2f} s   "
          f"speed-up {dask_times[1] / dask_times[2]:.2f}x")

    entries = [parse_entry(n, {"pct": 10}, base, "bench") for n in PARAMS_10]
    run_uq(base, entries, 64, workers=1, progress=False)        # the bands' kernel (it records rows) loaded
    counter = timed_kernel(base, PARAMS_10)        # (the bands' kernel is not counted)
    t_uq, result = timed(lambda: run_uq(base, entries, 4096, workers=1, progress=False))
    print(f"uq --samples 4096 (run_uq, 1 worker): {t_uq:5.2f} s; the kernel's own time for its {counter.runs} runs "
          f"{counter.seconds:5.2f} s: study / kernel {t_uq / counter.seconds:.2f} (goal <= 1.5); "
          f"{result.refused} refused")
    # 1, 2, 2 and 1 workers in turn, 5 times (the machine's speed drifts from minute to
    # minute; the order cancels a steady drift): the median of the 5 ratios of sums
    # each quad followed by this machine's own 2-core scaling, measured in the same minute
    rows_4096 = [dict(zip(PARAMS_10, x)) for x in zip(*(result.results[n] for n in PARAMS_10))]
    pairs, scalings = [], []
    for _ in range(5):
        one = timed(lambda: run_uq(base, entries, 4096, workers=1, progress=False))[0]
        two = [timed(lambda: run_uq(base, entries, 4096, workers=2, progress=False))[0] for _ in range(2)]
        one += timed(lambda: run_uq(base, entries, 4096, workers=1, progress=False))[0]
        pairs.append((one / 2, sum(two) / 2))
        scalings.append(two_core_scaling(base, rows_4096[:2048], rounds=1))
    ratios = [a / b for a, b in pairs]
    median = sorted(ratios)[2]
    print(f"uq --samples 4096, 1, 2, 2 and 1 workers in turn, 5 times (workers started inside): 2 workers "
          f"{median:.2f}x one, the median (goal >= 1.6x); each quad's means of 1 and 2 workers, their ratio, "
          "and beside it this machine's 2-core scaling then (the kernel alone, 2 processes at once against 1):")
    for (a, b), r, sc in zip(pairs, ratios, scalings):
        print(f"  {a:.2f}/{b:.2f} s = {r:.2f}x; the cores {sc:.2f}x; uq reaches {r / sc:.0%} of it")

    # the study 3 times, each beside its physical limit measured just before it (one
    # compiled run's cost on 4096 of these samples, in this process, times the runs, over 2)
    figures = []
    for _ in range(3):
        # this machine's two cores differ (the kernel runs 0.35 ms a run on one, 0.44 on the
        # other, in the same minute): a run's cost on each, and the limit as their sum of rates
        cores = sorted(os.sched_getaffinity(0))
        costs = []
        for core in cores[:2]:
            os.sched_setaffinity(0, {core})
            counter = timed_kernel(base, PARAMS_10)
            run_variants(base, rows_4096, workers=1, progress=False)
            costs.append(counter.seconds / counter.runs)
        os.sched_setaffinity(0, set(cores))
        t_big, indices = timed(lambda: analyse(entries, model_evaluator(base, workers=2), 8192, seed=0, workers=2))
        figures.append((t_big, 98_304 / sum(1 / c for c in costs), costs))
    peak_self = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    peak_children = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    print("Sobol' over 10 parameters, 98,304 runs on 2 workers (goal <= 7 s), 3 times:")
    for t_big, limit, costs in figures:
        print(f"  {t_big:6.1f} s; physical limit 98,304 runs at {' and '.join(f'{c * 1e3:.3f}' for c in costs)} ms a "
              f"run on the 2 cores = {limit:.1f} s ({t_big / limit:.2f}x it)")
    print(f"  median {sorted(f[0] for f in figures)[1]:.1f} s; peak RSS {peak_self:.0f} MB here, "
          f"{peak_children:.0f} MB in the largest worker")
    top = sorted(indices["roll_at_contact_deg"].items(), key=lambda kv: -kv[1]["ST"])[:4]
    print("  roll at contact, largest total indices: " + ", ".join(f"{n} {v['ST']:.2f}+-{v['ST_conf']:.2f}"
                                                                   for n, v in top))


def _cli_time(argv, env) -> float:
    t0 = time.perf_counter()
    subprocess.run(argv, env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=900)
    return time.perf_counter() - t0


def cli(repeats: int = 3):
    """The command as a user runs it, end to end (start-up, sampling, the runs, the bands,
    writing RESULTS.csv): ``sheetsim uq`` over ``uq --init``'s 27 estimates, at 4096 and
    32768 samples, on 1 and 2 local workers and a 2-process Dask LocalCluster, each config
    in turn ``repeats`` times (interleaved: the machine's speed drifts), beside
    ``simulate_batch`` alone over 8192 of the same samples in this process, measured
    between them.  Ratios: the marginal cost a sample on 1 worker (32768 less 4096) over the
    kernel's cost a run (goal <= 1.3); 2 workers against 1 at 32768 (goal >= 1.7), beside
    this machine's own 2-core scaling measured after each round; Dask against 2 local
    workers (goal <= 1.15)."""
    from dask.distributed import LocalCluster

    script = str(Path(sys.executable).with_name("sheetsim"))
    env = dict(os.environ, SHEETSIM_PROGRESS="0")
    base = sheetsim.load_params("convertible")
    with tempfile.TemporaryDirectory() as tmp:
        u = Path(tmp) / "U.toml"
        subprocess.run([script, "uq", "--init", "-o", str(u)], env=env, check=True, capture_output=True)
        entries = load_uncertain(u, base)
        rows = sample(entries, 8192, "sobol", 0)
        simulate_batch(rows[:64], base)                          # the kernel loaded
        configs = {(n, w): [script, "uq", "--uncertain", str(u), "--samples", str(n), "--workers", str(w),
                            "-o", str(Path(tmp) / f"r{n}_{w}.csv"), "--force"]
                   for n in (4096, 32768) for w in (1, 2)}
        times = {key: [] for key in [*configs, (32768, "dask")]}
        kernel, cores = [], []
        for _ in range(repeats):
            # the local runs with no cluster on the machine: an idle LocalCluster's scheduler and
            # workers (heartbeats, their event loops) took 0.1-0.3 s of the cores from them
            for key, argv in configs.items():
                times[key].append(_cli_time(argv, env))
            t0 = time.perf_counter()
            simulate_batch(rows, base)
            kernel.append((time.perf_counter() - t0) / len(rows))
            cores.append(two_core_scaling(base, rows[:4096], rounds=3))
            # a standing cluster, as its users keep one: up and past a first small study (its
            # workers have imported sheetsim and loaded the kernel), then the study timed; 2
            # workers, each with a thread: the CLI's local runs are 2 processes of one thread
            with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                              host="127.0.0.1") as cluster:
                def dask(n):
                    return [script, "uq", "--uncertain", str(u), "--samples", str(n), "--scheduler",
                            cluster.scheduler_address, "-o", str(Path(tmp) / "rdask.csv"), "--force"]
                subprocess.run(dask(64), env=env, check=True, capture_output=True)
                times[(32768, "dask")].append(_cli_time(dask(32768), env))
        same = (Path(tmp) / "r32768_1.csv").read_bytes() == (Path(tmp) / "r32768_2.csv").read_bytes() == (
            Path(tmp) / "rdask.csv").read_bytes()
    print(f"sheetsim uq end to end (writing results), each {repeats} times interleaved; simulate_batch over 8192 "
          f"samples in this process between them: {' '.join(f'{k * 1e3:.3f}' for k in kernel)} ms a run")
    for key, ts in times.items():
        print(f"  {key[0]:>6} samples, {key[1]} workers: {' '.join(f'{t:5.2f}' for t in ts)} s")
    marginal = [(b - a) / (32768 - 4096) for a, b in zip(times[(4096, 1)], times[(32768, 1)])]
    ratios = [m / k for m, k in zip(marginal, kernel)]
    print(f"  1 worker, marginal cost a sample / the kernel's a run: {' '.join(f'{r:.2f}' for r in ratios)} "
          f"(median {statistics.median(ratios):.2f}; goal <= 1.3)")
    print(f"  1 worker at 4096, the whole command / its runs in the kernel: "
          f"{' '.join(f'{a / (4096 * k):.2f}' for a, k in zip(times[(4096, 1)], kernel))}")
    two = [a / b for a, b in zip(times[(32768, 1)], times[(32768, 2)])]
    print(f"  32768: 2 workers / 1: {' '.join(f'{r:.2f}x' for r in two)} (median {statistics.median(two):.2f}x; "
          "goal >= 1.7)")
    print(f"  this machine's own 2-core scaling then (the kernel alone, 2 processes at once against 1): "
          f"{' '.join(f'{c:.2f}x' for c in cores)}; uq reaches {' '.join(f'{r / c:.0%}' for r, c in zip(two, cores))} "
          "of it")
    dask = [a / b for a, b in zip(times[(32768, "dask")], times[(32768, 2)])]
    print(f"  32768: Dask 2 processes / 2 local workers: {' '.join(f'{r:.2f}' for r in dask)} "
          f"(median {statistics.median(dask):.2f}; goal <= 1.15); results the same bytes: {same}")


if __name__ == "__main__":
    cli()
    if "--cli" not in sys.argv:
        main()
