"""Which engine to use, and what a compile costs on this machine: the rule ``Loops`` applies
(see sheetsim.engine.loops).  ``SHEETSIM_ENGINE`` (compiled or python) wins over ``auto``.
"numba", the compiled engine's name from when numba compiled it, is accepted for one
release with a deprecation notice."""
from __future__ import annotations

import math
import os
import sys
import warnings

from ..errors import SheetsimError
from ..expr.to_python import cache_dir

ENGINES = ("auto", "compiled", "python")
DEPRECATED = {"numba": "compiled"}           # the old name: goes in the next release
_told: set = set()
# measured here (benchmarks/bench_engine.py, 2 shared cores): the first compile of the
# ~400-column row loop, IR built and compiled by LLVM, 1.5 s quiet to 4.7 s under load (the
# batch kernel 3.3-3.5 s; compiling the generated Python took 45-255 s), and the
# Python engine per row; the compile estimate is replaced by the last measured one
COMPILE_SECONDS = 4.0
PYTHON_SECONDS_PER_ROW = 1.2e-4
_LAST_COMPILE = "compile_seconds"


def resolve(engine: str) -> str:
    """auto, compiled or python (the deprecated "numba" is compiled, with a warning)."""
    if engine in DEPRECATED:
        warnings.warn(f"engine={engine!r} is the old name of engine={DEPRECATED[engine]!r}; it goes in the next "
                      f"release", DeprecationWarning, stacklevel=3)
        engine = DEPRECATED[engine]
    if engine not in ENGINES:
        raise SheetsimError(f"engine {engine!r}: expected one of {', '.join(ENGINES)}")
    forced = os.environ.get("SHEETSIM_ENGINE", "").strip().lower()
    if engine == "auto" and forced:
        if forced in DEPRECATED:
            if forced not in _told:          # once a process: a study resolves it per chunk
                _told.add(forced)
                print(f"sheetsim: SHEETSIM_ENGINE={forced} is the old name of SHEETSIM_ENGINE={DEPRECATED[forced]}; "
                      f"it goes in the next release", file=sys.stderr)
            forced = DEPRECATED[forced]
        if forced not in ENGINES[1:]:
            raise SheetsimError(f"SHEETSIM_ENGINE={forced!r}: expected compiled or python")
        engine = forced
    return engine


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
