"""What friction and yaw cost the batch kernel (issue 31, acceptance; figures, not a test).

Instruction counts, not wall-clock (the machine is shared): each configuration's
simulate_batch of N = 32 and N = 544 variants of the convertible runs under
``valgrind --tool=callgrind``, and a run's cost is the difference over 512 (start-up, loading
the compiled loop and the first variants cancel).  The row loop's compile is counted the same
way, as one cold compile (an empty SHEETSIM_CACHE) of ``simulate``.

    .venv/bin/python benchmarks/bench_friction_cost.py [--tree DIR]   # DIR: another checkout

``--tree`` measures an older checkout (``git archive COMMIT | tar -x -C DIR``) with this
venv, for the "within 5 % of before" comparison.

``--wall`` also times the configurations in this process, in turn (off, on, off, on, ...),
each over the same 1024 variants, and prints the ratios pair by pair: instructions are not
time (a libm call's latency is more than its count says), and pairing keeps the ratio
meaningful while the machine's speed drifts.
"""
from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

DRIVER = """
import sys
sys.path.insert(0, {tree!r})
import numpy as np
from sheetsim.engine import simulate_batch
from sheetsim.params import load_params
what, n, sets = sys.argv[1], int(sys.argv[2]), dict(a.split("=") for a in sys.argv[3:])
base = load_params("convertible").with_values(**{{k: float(v) for k, v in sets.items()}})
if what == "compile":
    import sheetsim
    sheetsim.simulate(base.with_values(t_end=0.01), engine="compiled")
else:
    rows = [{{"I_pitch": float(base["I_pitch"] * f)}} for f in np.random.default_rng(0).uniform(0.85, 1.15, n)]
    simulate_batch(rows, base, engine="compiled", progress=False)
"""


def instructions(tree: str, args: list[str], cache: str) -> int:
    with tempfile.TemporaryDirectory() as tmp:
        script, out = Path(tmp) / "drive.py", Path(tmp) / "cg.out"
        script.write_text(DRIVER.format(tree=tree))
        env = dict(os.environ, SHEETSIM_CACHE=cache)
        subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", sys.executable, str(script), *args],
                       check=True, env=env, capture_output=True)
        return int(re.search(r"^summary: (\d+)", out.read_text(), re.M).group(1))


def per_run(tree: str, sets: list[str], cache: str) -> float:
    subprocess.run([sys.executable, "-c", DRIVER.format(tree=tree), "batch", "4", *sets], check=True,
                   env=dict(os.environ, SHEETSIM_CACHE=cache))          # compile outside the count
    # and once under valgrind, uncounted: its first run there compiled again (the N = 32 count
    # came out above the N = 544 one without it), likely the emulated CPU missing the cache
    instructions(tree, ["batch", "4", *sets], cache)
    small, large = (instructions(tree, ["batch", str(n), *sets], cache) for n in (32, 544))
    return (large - small) / 512


def wall(configs: dict, names: list[str], rounds: int = 9, n: int = 1024):
    """Each configuration's simulate_batch over the same n variants, in turn, ``rounds``
    times; per run, and each configuration over the first, pair by pair (median)."""
    import statistics
    import time

    import numpy as np

    from sheetsim.engine import simulate_batch
    from sheetsim.params import load_params

    factors = np.random.default_rng(0).uniform(0.85, 1.15, n)
    bases = {name: load_params("convertible").with_values(**{k: float(v) for k, v in
                                                             (a.split("=") for a in configs[name])})
             for name in names}
    rows = [{"I_pitch": float(bases[names[0]]["I_pitch"] * f)} for f in factors]
    for base in bases.values():
        simulate_batch(rows[:8], base, engine="compiled", progress=False)       # compiled, loaded
    times = {name: [] for name in names}
    for _ in range(rounds):
        for name, base in bases.items():
            t0 = time.perf_counter()
            simulate_batch(rows, base, engine="compiled", progress=False)
            times[name].append((time.perf_counter() - t0) / n)
    first = names[0]
    for name in names:
        ratios = [a / b for a, b in zip(times[name], times[first])]
        print(f"wall: {name}: {statistics.median(times[name]) * 1e3:.4f} ms a run (median of {rounds}); "
              f"/ {first}: {' '.join(f'{r:.2f}' for r in ratios)} (median {statistics.median(ratios):.3f})",
              flush=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--tree", default=str(Path(__file__).resolve().parents[1]))
    ap.add_argument("--configs", default="off,on")
    ap.add_argument("--compile", action="store_true", help="also count one cold compile of the row loop")
    ap.add_argument("--wall", action="store_true", help="also time the configurations in turn, in this process")
    args = ap.parse_args()
    configs = {"off": [], "friction": ["friction_on=1"], "yaw": ["yaw_on=1"], "on": ["friction_on=1", "yaw_on=1"]}
    with tempfile.TemporaryDirectory() as cache:
        for name in args.configs.split(","):
            print(f"{args.tree}: {name}: {per_run(args.tree, configs[name], cache):,.0f} instructions a run", flush=True)
    if args.wall:
        wall(configs, args.configs.split(","))
    if args.compile:
        with tempfile.TemporaryDirectory() as cold:
            print(f"{args.tree}: cold compile: {instructions(args.tree, ['compile', '0'], cold):,} instructions",
                  flush=True)


if __name__ == "__main__":
    main()
