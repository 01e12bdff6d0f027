"""The console script's process keeps the linear algebra on one thread (its workers are the
parallelism) and sets its long-lived objects aside from the collector; sheetsim imported as a
library, or a thread count the user set, is left alone."""
from __future__ import annotations

import os
import subprocess
import sys

PROBE = """import os
import sheetsim                                 # first, as the console script imports it
import numpy as np
import gc
a = np.ones((400, 400)); a @ a                  # OpenBLAS starts its threads for this
sheetsim.console.settled()
print(os.environ.get("OPENBLAS_NUM_THREADS"), len(os.listdir("/proc/self/task")), gc.get_freeze_count())
"""


def _probe(tmp_path, name: str, **env) -> tuple[str, int, int]:
    script = tmp_path / name
    script.write_text(PROBE)
    clean = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                                                             "OMP_NUM_THREADS")}
    out = subprocess.run([sys.executable, str(script)], env={**clean, **env}, capture_output=True, text=True,
                         check=True, timeout=120).stdout.split()
    return out[0], int(out[1]), int(out[2])


def test_the_console_script_runs_blas_on_one_thread_and_a_library_user_is_left_alone(tmp_path):
    assert os.cpu_count() >= 2, "the test machine has two cores: OpenBLAS would start a second thread"
    setting, threads, frozen = _probe(tmp_path, "sheetsim")
    assert setting == "1"
    kept, more, _ = _probe(tmp_path, "sheetsim", OPENBLAS_NUM_THREADS="2")
    assert kept == "2" and more > threads            # the user's setting kept, and it is what starts them
    library, _, untouched = _probe(tmp_path, "notebook.py")
    assert library == "None"
    # the console script's long-lived objects set aside from the collector; a library's left alone
    assert frozen > 10_000 and untouched == 0
