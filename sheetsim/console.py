"""What the console script's own process sets before the libraries load (importing sheetsim
as a library changes neither): the signals' first handlers (``signals.install_early``) and
one thread for the linear algebra.

One BLAS thread: a study's parallelism is its worker processes, one a core.  OpenBLAS's
threads, started for one matrix product of the sampling (the correlated inputs' Cholesky
factor), spin on the cores for a while after it, taking them from the runs: 6 % of a
two-worker ``uq``'s processor time here, the results the same bytes.  A variable the user
set is kept."""
from __future__ import annotations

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
