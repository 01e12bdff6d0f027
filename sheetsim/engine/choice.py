"""Which engine to use, and what a compile costs on this machine: the rule ``Loops`` applies
(see sheetsim.engine.loops).  ``SHEETSIM_ENGINE`` (numba, compiled or python) wins over
``auto``; "compiled" is another name of "numba", the compiled engine."""
from __future__ import annotations

import math
import os

from ..errors import SheetsimError
from ..expr.to_python import cache_dir

ENGINES = ("auto", "numba", "compiled", "python")
# measured here (benchmarks/bench_engine.py, 2 shared cores): the first compile of the
# ~400-column row loop, IR built and compiled by LLVM, 1.5 s quiet to 4.7 s under load (the
# batch kernel 3.3-3.5 s; numba's took 70-255 s and 45-145 s in the same runs), and the
# Python engine per row; the compile estimate is replaced by the last measured one
COMPILE_SECONDS = 4.0
PYTHON_SECONDS_PER_ROW = 1.2e-4
_LAST_COMPILE = "compile_seconds"


def resolve(engine: str) -> str:
    """auto, numba or python ("compiled" is numba)."""
    if engine not in ENGINES:
        raise SheetsimError(f"engine {engine!r}: expected one of {', '.join(ENGINES)}")
    forced = os.environ.get("SHEETSIM_ENGINE", "").strip().lower()
    if engine == "auto" and forced:
        if forced not in ENGINES[1:]:
            raise SheetsimError(f"SHEETSIM_ENGINE={forced!r}: expected numba, compiled or python")
        engine = forced
    return "numba" if engine == "compiled" else engine


def compile_estimate() -> float:
    """The last compile's duration on this machine, or the default when none is known."""
    try:
        seconds = float((cache_dir() / _LAST_COMPILE).read_text())
    except (OSError, ValueError):
        return COMPILE_SECONDS
    return seconds if math.isfinite(seconds) and seconds > 0.0 else COMPILE_SECONDS


def save_compile_time(seconds: float):
    path = cache_dir() / _LAST_COMPILE
    tmp = path.with_suffix(f".{os.getpid()}.tmp")
    try:
        tmp.write_text(f"{seconds:.1f}\n")
        os.replace(tmp, path)
    except OSError:
        pass
