"""Engine benchmarks (figures, not tests): what a new user waits for, measured as whole
processes in one run on this machine, the compiled engine (LLVM IR from the expression
tree, compiled by llvmlite) against the one before issue 18 (numba compiling the generated
Python: commit 13936bd, the issue's "today's", exported from git into a temporary folder
and run from there).

- the cold compile of the row loop and of the batch kernel (a process that only compiles,
  empty cache), specialised on the paper configuration's switches and generic (every
  extension's code kept), each loop's run speed after it (ms per 1.5 s run, ms per variant
  of the kernel on 256 I_pitch variants); numba's specialised loops beside them (goal: each
  new compile <= 10 s);
- with an empty cache and SHEETSIM_ENGINE=numba, a single ``sheetsim run --json`` and a
  64-variant ``simulate_batch`` against the same warm (goal: at most 10 s more);
- a cold ``sheetsim run`` on the default engine (the Python loop, no compile) against warm;
- ``simulate_batch`` of 4096 I_pitch variants against one ``simulate`` + ``summarize``, both
  compiled and warm (cost per run; goal <= 0.2).
Run:  .venv/bin/python benchmarks/bench_engine.py [REPEATS] [--no-today] [--today-generic]
(numba is in the ``bench`` extra; without it, or with --no-today, today's figures only).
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
ROOT = Path(__file__).resolve().parents[1]
BEFORE = "13936bd"          # the commit the issue measured: numba's engine

# compile one loop in a fresh process, then time it warm; runs in either tree
COMPILE = """
import sys, time
import numpy as np
from sheetsim.engine import loops_for, loops_of
from sheetsim.params import load_params
try:
    from sheetsim.engine import loop_inputs, n_rows
except ImportError:                                   # the tree before issue 18
    from sheetsim.evaluator import loop_inputs, n_rows
ps = load_params()
special = loops_of(ps, varied=["I_pitch"])
loops = special if sys.argv[1] == "specialised" else loops_for(special.model)
t0 = time.perf_counter()
fn = loops.rows("numba") if sys.argv[2] == "rows" else loops.kernel("numba")
compile_s = time.perf_counter() - t0
p, T = loop_inputs(ps, loops.model)
rows = n_rows(ps)
if sys.argv[2] == "rows":
    out = np.empty((rows, len(loops.model.columns)))
    call, per = (lambda: fn(p, T, out)), 1
else:
    n = 256
    # the kernel takes the inputs and computes the derived values (the tree before: all)
    PM = np.repeat(p[None, :len(getattr(loops, "input_names", loops.param_names))], n, 0)
    PM[:, loops.param_names.index("I_pitch")] *= np.linspace(0.85, 1.15, n)
    R, S = np.full(n, rows, dtype=np.int64), np.empty((n, len(loops.model.summary)))
    status = np.zeros(n, dtype=np.int64)
    call, per = (lambda: fn(PM, R, T, S, status)), n
call()
times = []
for _ in range(7):
    t0 = time.perf_counter(); call(); times.append(time.perf_counter() - t0)
print(compile_s, min(times) / per * 1e3, len(loops.model.columns))
"""

BATCH = """
import sys, time
import sheetsim
base = sheetsim.load_params()
n = int(sys.argv[1])
variants = [{"I_pitch": base["I_pitch"] * (0.85 + 0.3 * i / max(n - 1, 1))} for i in range(n)]
t0 = time.perf_counter(); sheetsim.simulate_batch(variants, base, progress=False); print(time.perf_counter() - t0)
"""

RATIO = """
import time, statistics
import sheetsim
base = sheetsim.load_params()
variants = [{"I_pitch": base["I_pitch"] * (0.85 + 0.3 * i / 4095)} for i in range(4096)]
sheetsim.summarize(sheetsim.simulate(base, engine="numba"))
sheetsim.simulate_batch(variants[:64], base, engine="numba", progress=False)
singles = []
for _ in range(30):
    t0 = time.perf_counter(); sheetsim.summarize(sheetsim.simulate(base, engine="numba"))
    singles.append(time.perf_counter() - t0)
t0 = time.perf_counter(); sheetsim.simulate_batch(variants, base, engine="numba", progress=False)
batch = (time.perf_counter() - t0) / len(variants)
print(statistics.median(singles) * 1e3, batch * 1e3)
"""


def wall(cmd, cache, tree=None, engine=None):
    env = dict(os.environ, SHEETSIM_CACHE=cache)
    env.pop("SHEETSIM_ENGINE", None)
    if engine:
        env["SHEETSIM_ENGINE"] = engine
    if tree:
        env["PYTHONPATH"] = str(tree)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=tree or ROOT)
    seconds = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"{cmd}: {proc.stderr}")
    return seconds, proc


def compile_figures(kind, loop, cache, tree=None):
    """(compile seconds, or a load's on a filled cache; ms a run or a variant; columns)."""
    out = wall([sys.executable, "-c", COMPILE, kind, loop], cache, tree)[1].stdout.split()
    return float(out[0]), float(out[1]), int(out[2])


def export_before(folder: Path) -> Path:
    """Commit 13936bd's files, as ``git archive`` gives them (no worktree to clean up)."""
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", BEFORE], capture_output=True, check=True).stdout
    folder.mkdir(parents=True, exist_ok=True)
    subprocess.run(["tar", "-x", "-C", str(folder)], input=archive, check=True)
    return folder


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    repeats = int(args[0]) if args else 3
    try:
        import numba  # noqa: F401  (only today's tree needs it)
        today = "--no-today" not in sys.argv
    except ImportError:
        today = False
    med = statistics.median
    figures, caches = {}, {}
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        trees = {"new": None}
        if today:
            trees["numba"] = export_before(folder / "before")
        for engine, tree in trees.items():
            kinds = ("specialised", "generic") if engine == "new" or "--today-generic" in sys.argv else ("specialised",)
            for loop in ("rows", "kernel"):
                for kind in kinds:
                    cache = caches[engine, kind, loop] = folder / f"cache-{engine}-{kind}-{loop}"
                    cache.mkdir()
                    figures[engine, kind, loop] = compile_figures(kind, loop, str(cache), tree)
        # run speed: the warm loops again, the engines in turn (the machine's load varies)
        for _ in range(repeats):
            for key in figures:
                speed = compile_figures(key[1], key[2], str(caches[key]), trees[key[0]])[1]
                figures[key] = (figures[key][0], min(figures[key][1], speed), figures[key][2])
    print("cold compile (empty cache, a process that only compiles); the loop warm (best of the runs):")
    for (engine, kind, loop), (seconds, ms, columns) in figures.items():
        unit = "ms a 1.5 s run" if loop == "rows" else "ms a variant"
        name = "LLVM" if engine == "new" else f"numba ({BEFORE})"
        print(f"  {name:16s} {loop:6s} {kind:11s}: compile {seconds:6.1f} s   run {ms:6.3f} {unit}   "
              f"({columns} columns)")
    for loop in ("rows", "kernel"):
        if ("numba", "specialised", loop) in figures:
            new, old = figures["new", "specialised", loop][0], figures["numba", "specialised", loop][0]
            print(f"  {loop}: LLVM / numba compile {new / old:.3f} ({old / new:.0f}x faster; goal: new <= 10 s)")

    # what a user waits for with the compiled engine forced on an empty cache
    run = [SHEETSIM, "run", "--json"]
    cold_run, warm_run, cold_batch, warm_batch = [], [], [], []
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as cache:
            cold_run.append(wall(run, cache, engine="numba")[0])
            warm_run.append(wall(run, cache, engine="numba")[0])
        with tempfile.TemporaryDirectory() as cache:
            cold_batch.append(wall([sys.executable, "-c", BATCH, "64"], cache, engine="numba")[0])
            warm_batch.append(wall([sys.executable, "-c", BATCH, "64"], cache, engine="numba")[0])
    print("SHEETSIM_ENGINE=numba, empty cache then warm (whole processes):")
    print(f"  sheetsim run --json:      cold {med(cold_run):6.2f} s, warm {med(warm_run):6.2f} s, "
          f"+{med(cold_run) - med(warm_run):.2f} s (goal <= 10 s)")
    print(f"  64-variant simulate_batch: cold {med(cold_batch):6.2f} s, warm {med(warm_batch):6.2f} s, "
          f"+{med(cold_batch) - med(warm_batch):.2f} s (goal <= 10 s)")

    cold, warm = [], []
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as cache:
            cold.append(wall(run, cache)[0])
    with tempfile.TemporaryDirectory() as cache:
        wall([sys.executable, "-c", COMPILE, "specialised", "rows"], cache)
        for _ in range(repeats):
            warm.append(wall(run, cache)[0])
    print(f"default engine: sheetsim run cold (Python loop) {med(cold):.2f} s, warm (compiled, cached) "
          f"{med(warm):.2f} s, cold / warm {med(cold) / med(warm):.2f} (target <= 3)")

    with tempfile.TemporaryDirectory() as cache:
        single, batch = map(float, wall([sys.executable, "-c", RATIO], cache)[1].stdout.split())
    print(f"simulate_batch of 4096 I_pitch variants: {batch:.3f} ms a run against {single:.3f} ms for one "
          f"simulate + summarize: ratio {batch / single:.3f} (goal <= 0.2)")


if __name__ == "__main__":
    main()
