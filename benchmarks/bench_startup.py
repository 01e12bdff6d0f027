"""Start-up benchmark (figures, not a test): the commands as a user types them, each a whole
process from its start to its exit, against two baselines measured in the same run:

- ``python -c pass`` (the interpreter alone) and ``python -c "import numpy"`` (what every
  command needs at least); beside them ``import scipy.stats``, what ``uq`` needed before its
  first runs until its Sobol' design and quantiles were computed without it
  (``studies.sobol_points``, ``studies.marginals``);
- ``sheetsim --version``, ``sheetsim --help`` (the start-up and the parser);
- ``sheetsim run --no-budget`` (one run) and ``sheetsim run`` (with its timestep parts: dt/2
  and dt/4 in one batch-kernel call);
- ``sheetsim uq --uncertain U.toml --samples 64 -o RESULTS.csv --force`` over ``uq --init``'s
  27 estimates (goal of issue 35 for run and uq: start in under 0.5 s), and the time until
  its first chunk of runs begins.

Each round runs every command once, in turn (this machine's speed drifts: a round shares
it), after one warm-up round (the compiled loops are in the cache by then); the figures are
the medians of ``--repeats`` rounds (default 9), in seconds, then each median over the two
baselines'.  Also printed: the heavy libraries each command leaves in ``sys.modules``.
sheetsim's bytecode is compiled first, as ``pip install`` and a first import do: with
PYTHONDONTWRITEBYTECODE set (as here) a checkout's modules would be compiled from source at
every start, a cost no installed sheetsim has.
Run:  .venv/bin/python benchmarks/bench_startup.py  [--repeats N]
"""
from __future__ import annotations

import argparse
import compileall
import importlib.util
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HEAVY = ("pandas", "matplotlib", "scipy", "SALib", "openpyxl", "xlsxwriter", "jinja2", "dask", "llvmlite", "pyarrow")
# printed at exit by every Python process started with it in PYTHONPATH (sitecustomize)
HOOK = ("import atexit, sys\n"
        "def _heavy():\n"
        "    found = sorted({m.split('.')[0] for m in sys.modules} & set(%r))\n"
        "    sys.__stderr__.write('heavy: ' + ','.join(found) + '\\n')\n"
        "atexit.register(_heavy)\n" % (HEAVY,))


def commands(tmp: Path) -> dict[str, list[str]]:
    python = sys.executable
    script = str(Path(python).with_name("sheetsim"))
    return {
        "python -c pass": [python, "-c", "pass"],
        "python -c 'import numpy'": [python, "-c", "import numpy"],
        "python -c 'import scipy.stats'": [python, "-c", "import numpy, scipy.stats"],
        "sheetsim --version": [script, "--version"],
        "sheetsim --help": [script, "--help"],
        "sheetsim run --no-budget": [script, "run", "--no-budget"],
        "sheetsim run": [script, "run"],
        "sheetsim uq --samples 64": [script, "uq", "--uncertain", str(tmp / "U.toml"), "--samples", "64",
                                     "-o", str(tmp / "results.csv"), "--force"],
    }


# uq as the console script runs it, its clock started as the interpreter starts its code: the
# seconds until the study's first runs begin (what "uq starts in" means): the bands' series or
# a chunk, whichever comes first
FIRST_CHUNK = (
    "import time; t0 = time.perf_counter()\n"
    "import sys, sheetsim.studies.executors as ex, sheetsim.studies.uq as uq\n"
    "from sheetsim.cli import main\n"
    "seen, task, series = [], ex._chunk_task, uq.kernel_series\n"
    "def mark():\n"
    "    if not seen:\n"
    "        seen.append(time.perf_counter() - t0)\n"
    "def chunk(*a, **k):\n"                 # module-level: the workers' pool pickles it
    "    mark()\n"
    "    return task(*a, **k)\n"
    "def bands(*a, **k):\n"
    "    mark()\n"
    "    return series(*a, **k)\n"
    "ex._chunk_task, uq.kernel_series = chunk, bands\n"
    "main(sys.argv[1:])\n"
    "sys.stderr.write(f'first chunk: {seen[0]:.4f}\\n')\n")


def first_chunk(argv) -> float:
    """Seconds from the interpreter's start of ``argv``'s code (``sheetsim ...`` without the
    script) to the study's first chunk, read from its stderr."""
    done = subprocess.run([sys.executable, "-c", FIRST_CHUNK, *argv], capture_output=True, text=True, timeout=300,
                          check=True)
    return float(done.stderr.rsplit("first chunk: ", 1)[1].split()[0])


def wall(argv, env=None) -> float:
    t0 = time.perf_counter()
    subprocess.run(argv, env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=300)
    return time.perf_counter() - t0


def heavy(argv, tmp: Path) -> str:
    """The heavy libraries ``argv`` has imported when it exits."""
    hook = tmp / "hook"
    hook.mkdir(exist_ok=True)
    (hook / "sitecustomize.py").write_text(HOOK)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(hook), os.environ.get("PYTHONPATH")])))
    done = subprocess.run(argv, env=env, capture_output=True, text=True, timeout=300)
    lines = [x for x in done.stderr.splitlines() if x.startswith("heavy: ")]
    if not lines:
        return "?"
    return lines[-1][len("heavy: "):] or "none"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=9, help="rounds counted (default 9, at least 7 for a median)")
    args = parser.parse_args()
    package = importlib.util.find_spec("sheetsim").submodule_search_locations[0]
    compileall.compile_dir(package, quiet=1)
    with tempfile.TemporaryDirectory() as folder:
        tmp = Path(folder)
        cmds = commands(tmp)
        subprocess.run([cmds["sheetsim --version"][0], "uq", "--init", "-o", str(tmp / "U.toml")], check=True,
                       capture_output=True)
        for argv in cmds.values():                     # warm-up: caches, the compiled loops
            wall(argv)
        times = {name: [] for name in cmds}
        starts = []
        for _ in range(args.repeats):
            for name, argv in cmds.items():
                times[name].append(wall(argv))
            starts.append(first_chunk(cmds["sheetsim uq --samples 64"][1:]))
        loaded = {name: heavy(argv, tmp) for name, argv in cmds.items() if name.startswith("sheetsim")}
    med = {name: statistics.median(ts) for name, ts in times.items()}
    bare, numpy = med["python -c pass"], med["python -c 'import numpy'"]
    print(f"start-up, whole processes, median of {args.repeats} rounds (min-max), {os.cpu_count()} cores; "
          f"PYTHONDONTWRITEBYTECODE {'set' if os.environ.get('PYTHONDONTWRITEBYTECODE') else 'unset'}, "
          f"sheetsim's bytecode compiled ({package}):")
    print(f"  {'command':<32}{'seconds':>9}  {'min-max':<13}{'/ python':>9}{'/ numpy':>9}  heavy libraries loaded")
    for name, ts in times.items():
        print(f"  {name:<32}{med[name]:>9.3f}  {min(ts):.3f}-{max(ts):.3f}  {med[name] / bare:>8.2f}x"
              f"{med[name] / numpy:>8.2f}x  {loaded.get(name, '')}")
    # pair by pair within a round too: the ratio keeps when the machine's speed drifts
    for name in ("sheetsim --version", "sheetsim run", "sheetsim uq --samples 64"):
        ratios = [a / b for a, b in zip(times[name], times["python -c 'import numpy'"])]
        print(f"  {name} / import numpy, round by round: median {statistics.median(ratios):.2f}x "
              f"({min(ratios):.2f}-{max(ratios):.2f})")
    print(f"  uq --samples 64: its first chunk of runs starts {statistics.median(starts):.3f} s "
          f"({min(starts):.3f}-{max(starts):.3f}) after the interpreter starts its code, plus the "
          f"interpreter's own start ({bare:.3f} s): {statistics.median(starts) + bare:.3f} s (goal < 0.5)")


if __name__ == "__main__":
    main()
