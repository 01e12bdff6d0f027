"""Independent recalculation of a live-formula workbook in headless LibreOffice.

`uno` only imports in Debian's /usr/bin/python3, not in the project's Python,
so the LibreOffice side runs in `_uno_worker.py` under that interpreter; this
module only prepares a private temporary directory, runs the worker and reads
its JSON result (floats as repr(), so every double arrives bit for bit).

Returned cells are float, str, None (empty), or an error marker "#ERR:<code>"
(LibreOffice's error code, e.g. "#ERR:502" for SQRT(-1), "#ERR:532" #DIV/0!,
"#ERR:525" #NAME?, "#ERR:32767" #N/A); see `is_error`.
"""

from __future__ import annotations

import functools
import json
import os
import shutil
import signal
import subprocess
import tempfile
import time
from pathlib import Path

SOFFICE = os.environ.get("SHEETSIM_SOFFICE", "/usr/bin/soffice")
UNO_PYTHON = os.environ.get("SHEETSIM_UNO_PYTHON", "/usr/bin/python3")
WORKER = Path(__file__).with_name("_uno_worker.py")
ERROR_PREFIX = "#ERR:"
INSTALL_HINT = "run scripts/install-libreoffice.sh"


class RecalcError(RuntimeError):
    """LibreOffice is missing, the request is invalid, or the worker failed."""


def is_error(value) -> bool:
    """True for the marker that stands for an error cell (Err:502, #DIV/0!, ...)."""
    return isinstance(value, str) and value.startswith(ERROR_PREFIX)


@functools.lru_cache(maxsize=None)
def libreoffice_available() -> bool:
    """soffice is installed and the UNO interpreter can import uno."""
    if not (os.access(SOFFICE, os.X_OK) and os.access(UNO_PYTHON, os.X_OK)):
        return False
    try:
        return subprocess.run([UNO_PYTHON, "-I", "-c", "import uno"], timeout=60,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL).returncode == 0
    except (OSError, subprocess.TimeoutExpired):
        return False


def recalculate(path, overrides: dict[str, float] | None = None,
                sheets=("Simulation", "Summary"), timeout: float = 600,
                timings: dict | None = None) -> dict[str, list[list]]:
    """Load a private copy of the .xlsx in headless LibreOffice, set each defined
    name in `overrides` to its value (name lookup case-insensitive; "NAME[i]" sets the
    i-th cell of a range such as a table column, 1-based), calculateAll(),
    and return for each requested sheet its used area as a list of rows (row 0 =
    sheet row 1, column 0 = column A), cells as float, str, None (empty) or an
    error marker "#ERR:<code>".

    If `timings` is given it is filled with seconds for 'start' (soffice up and
    connected), 'load', 'set', 'recalc', 'dump', 'shutdown' and 'total' (the whole
    call, including the worker interpreter's start-up).

    Raises RecalcError (one-line message) if LibreOffice is missing, a defined
    name is unknown or not a single value cell, a sheet is missing, or the worker
    fails or times out.  The input file is never modified.
    """
    if isinstance(sheets, str):
        sheets = (sheets,)
    result = _run(path, overrides, list(sheets), None, timeout, timings)
    return result["sheets"]


def save_as(path, out_path, overrides: dict[str, float] | None = None,
            timeout: float = 600) -> Path:
    """Like `recalculate`, but store the recalculated workbook as xlsx
    ("Calc MS Excel 2007 XML") at `out_path` -- the file an analyst would get
    after editing parameters in LibreOffice.  Its cached values have only 15
    significant digits (a LibreOffice limitation); read values with
    `recalculate`, not from this file.  Returns out_path."""
    out_path = Path(out_path).resolve()
    if not out_path.parent.is_dir():
        raise RecalcError("output directory %s does not exist" % out_path.parent)
    with tempfile.TemporaryDirectory(prefix="sheetsim-save-") as tmp:
        # Store inside a private directory first: no half-written out_path on failure.
        staged = Path(tmp) / ("saved" + (out_path.suffix or ".xlsx"))
        _run(path, overrides, [], staged, timeout, None)
        shutil.move(str(staged), str(out_path))
    return out_path


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def _run(path, overrides, sheets, save_to, timeout, timings):
    t0 = time.perf_counter()
    src = Path(path)
    if not src.is_file():
        raise RecalcError("workbook %s not found" % src)
    if not libreoffice_available():
        raise RecalcError("LibreOffice with python3-uno not found (%s, %s); %s"
                          % (SOFFICE, UNO_PYTHON, INSTALL_HINT))
    try:
        overrides = {str(k): float(v) for k, v in (overrides or {}).items()}
    except (TypeError, ValueError) as e:
        raise RecalcError("override values must be numbers: %s" % _one_line(e)) from None

    # the folder (LibreOffice's profile, 9 MB) goes on any exit, a signal's included
    # (sheetsim.signals makes it an exception); soffice is killed first, in the finally below
    with tempfile.TemporaryDirectory(prefix="sheetsim-lo-", ignore_cleanup_errors=True) as tmp:
        work = Path(tmp)
        # Private copy: LibreOffice writes a lock file next to the document, and
        # two instances loading one file collide.  Keep the suffix for type detection.
        private = work / ("input" + (src.suffix or ".xlsx"))
        shutil.copyfile(src, private)
        pidfile, request, result_file = work / "soffice.pid", work / "request.json", work / "result.json"
        request.write_text(json.dumps({
            "soffice": SOFFICE, "workdir": str(work), "input": str(private),
            "overrides": overrides, "sheets": sheets, "timeout": timeout,
            "save_as": str(save_to) if save_to else None, "pidfile": str(pidfile),
        }))
        # -I: ignore PYTHONPATH/PYTHONHOME etc. inherited from the project's Python.
        # its own session: a Ctrl-C at the terminal reaches sheetsim alone, which ends the
        # worker and soffice's group (below) rather than leave soffice to a dying worker
        proc = subprocess.Popen([UNO_PYTHON, "-I", str(WORKER), str(request), str(result_file)],
                                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                stderr=subprocess.PIPE, start_new_session=True)
        try:
            # The worker enforces `timeout` itself (watchdog); this is a backstop.
            _, stderr = proc.communicate(timeout=timeout + 30)
        except subprocess.TimeoutExpired:
            raise RecalcError("LibreOffice worker timed out after %g s" % timeout) from None
        finally:
            if proc.poll() is None:   # interrupted, a signal or a timeout: the worker and soffice end
                proc.kill()
                proc.wait()
            if proc.returncode != 0:
                _kill_group(pidfile)  # soffice left behind by a killed/crashed worker
                _wait_gone(pidfile)

        if not result_file.is_file():
            lines = stderr.decode(errors="replace").strip().splitlines()
            how = ("killed by signal %d" % -proc.returncode if proc.returncode < 0
                   else "exit %d" % proc.returncode)
            raise RecalcError("LibreOffice worker failed (%s)%s"
                              % (how, ": " + _one_line(lines[-1]) if lines else ""))
        result = json.loads(result_file.read_text())
    if not result["ok"]:
        raise RecalcError("LibreOffice recalculation of %s failed: %s" % (src.name, result["error"]))
    if timings is not None:
        timings.update(result["timings"])
        timings["total"] = time.perf_counter() - t0
    return result


def _kill_group(pidfile: Path) -> None:
    try:
        pgid = int(pidfile.read_text())
    except (OSError, ValueError):
        return
    try:
        os.killpg(pgid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass


def _wait_gone(pidfile: Path, seconds: float = 5.0) -> None:
    """Until soffice's group has ended (killed, it stops writing to its profile at once, but
    the processes take a moment to go), so the folder removed next stays removed."""
    try:
        pgid = int(pidfile.read_text())
    except (OSError, ValueError):
        return
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        try:
            os.killpg(pgid, 0)
        except (ProcessLookupError, PermissionError):
            return
        time.sleep(0.05)
