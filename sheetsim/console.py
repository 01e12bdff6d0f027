"""What the console script's own process sets for itself (importing sheetsim as a library
changes none of it): the signals' first handlers (``signals.install_early``), one thread for
the linear algebra, and the collector's long-lived objects set aside (``settled``).

One BLAS thread: a study's parallelism is its worker processes, one a core.  OpenBLAS's
threads, started for one matrix product of the sampling (the correlated inputs' Cholesky
factor), spin on the cores for a while after it, taking them from the runs: 6 % of a
two-worker ``uq``'s processor time here, the results the same bytes.  A variable the user
set is kept."""
from __future__ import annotations

import gc
import os
import sys

SCRIPTS = ("sheetsim", "sheetsim.exe", "sheetsim-script.py")
BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "OMP_NUM_THREADS")


def is_console_script() -> bool:
    """This process is the ``sheetsim`` command (its ``__main__`` is the console script)."""
    main = sys.modules.get("__main__")
    return os.path.basename(getattr(main, "__file__", None) or "") in SCRIPTS


def one_blas_thread() -> None:
    """In the console script only, before numpy is imported: BLAS on one thread."""
    if is_console_script() and "numpy" not in sys.modules:
        for name in BLAS_THREADS:
            os.environ.setdefault(name, "1")


def settled() -> None:
    """In the console script only: every object alive now lives to the exit (the modules, their
    functions, the parser), so the cyclic collector stops walking them (``gc.freeze``).  Called
    once the command's modules are imported and again after the last collection: each full
    collection had walked the libraries' 80,000 objects (0.03 s here, 2 % of a ``uq``), and
    the interpreter's own collections at exit took 0.13 s of a 3 s study."""
    if is_console_script():
        gc.freeze()
