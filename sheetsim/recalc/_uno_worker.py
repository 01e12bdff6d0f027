"""Worker run by Debian's /usr/bin/python3 (the only interpreter with `uno`).

Standard library + uno only: the project's own Python cannot import uno, and
this interpreter cannot import the project.  Usage:

    /usr/bin/python3 -I _uno_worker.py REQUEST.json RESULT.json

REQUEST keys: soffice, workdir, input (a private copy, inside workdir),
overrides {name or name[i]: float}, sheets [names], save_as (path or null), timeout (s),
pidfile (the soffice process-group id is written there, so the parent can
kill soffice even if this worker dies).

RESULT: {"ok": true, "sheets": {name: rows}, "timings": {...}} or
        {"ok": false, "error": "one line"}.
Values: float, str, None (empty cell), or "#ERR:<code>" for error cells
(LibreOffice error codes: 502 invalid argument, 503 #NUM!, 525 #NAME?,
532 #DIV/0!, 32767 #N/A, ...).  json.dump writes floats with repr(), which
round-trips every double exactly.
"""

import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
import uuid
from pathlib import Path

import uno
from com.sun.star.beans import PropertyValue
from com.sun.star.connection import NoConnectException
from com.sun.star.sheet.FormulaResult import ERROR as FORMULA_ERROR
from com.sun.star.table.CellContentType import FORMULA as CELL_FORMULA

ERROR_PREFIX = "#ERR:"
XLSX_FILTER = "Calc MS Excel 2007 XML"


class WorkerError(Exception):
    """Expected failure; its message goes to the caller as-is."""


def _props(**kw):
    out = []
    for name, value in kw.items():
        p = PropertyValue()
        p.Name, p.Value = name, value
        out.append(p)
    return tuple(out)


class Office:
    """One private soffice process: unique pipe name and user profile."""

    def __init__(self, soffice, workdir, pidfile, timeout):
        self.log_path = Path(workdir) / "soffice.log"
        self.timed_out = False
        pipe = "sheetsim_" + uuid.uuid4().hex
        profile = (Path(workdir) / "profile").as_uri()
        cmd = [soffice, "--headless", "--invisible", "--norestore", "--nologo",
               "--nodefault", "--nolockcheck",
               "--accept=pipe,name=%s;urp;" % pipe,
               "-env:UserInstallation=" + profile]
        # its own temporary files (lu*.tmp) inside the private folder too, removed with it
        temp = Path(workdir) / "tmp"
        temp.mkdir(exist_ok=True)
        env = dict(os.environ, TMPDIR=str(temp))
        with open(self.log_path, "wb") as log:
            # Own process group: oosplash and soffice.bin (its child) can be
            # killed together with one killpg.
            self.proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=log,
                                         stderr=subprocess.STDOUT, start_new_session=True, env=env)
        Path(pidfile).write_text(str(self.proc.pid))
        _OFFICES.append(self)
        # Watchdog: killing soffice makes any blocked UNO call raise here.
        self.watchdog = threading.Timer(timeout, self._expire)
        self.watchdog.daemon = True
        self.watchdog.start()
        self.pipe = pipe
        self.desktop = None

    def connect(self):
        self.desktop = self._connect(self.pipe)

    def _expire(self):
        self.timed_out = True
        self.kill()

    def _connect(self, pipe):
        local = uno.getComponentContext()
        resolver = local.ServiceManager.createInstanceWithContext(
            "com.sun.star.bridge.UnoUrlResolver", local)
        url = "uno:pipe,name=%s;urp;StarOffice.ComponentContext" % pipe
        while True:
            try:
                ctx = resolver.resolve(url)
                break
            except NoConnectException:
                # oosplash stays alive while soffice runs (it also handles the
                # first-start restart, exit 81), so its exit means failure.
                if self.proc.poll() is not None:
                    raise WorkerError("soffice exited with code %s before accepting a "
                                      "connection%s" % (self.proc.returncode, self._log_tail()))
                if self.timed_out:
                    raise WorkerError("timed out")
                time.sleep(0.05)
        return ctx.ServiceManager.createInstanceWithContext("com.sun.star.frame.Desktop", ctx)

    def _log_tail(self):
        try:
            lines = [l for l in self.log_path.read_text(errors="replace").splitlines()
                     if l.strip() and "javaldx" not in l]
        except OSError:
            return ""
        return ": " + lines[-1].strip()[:200] if lines else ""

    def kill(self):
        try:
            os.killpg(self.proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass

    def close(self):
        """Ask soffice to quit; kill it if it does not within 10 s."""
        self.watchdog.cancel()
        if self.desktop is not None and self.proc.poll() is None and not self.timed_out:
            try:
                self.desktop.terminate()
            except Exception:  # the bridge is torn down mid-call: expected
                pass
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                pass
        self.kill()  # no-op when the whole group is gone already
        self.proc.wait()


def _set_overrides(doc, overrides):
    """Set each defined name's value cell; "NAME[i]" sets the i-th cell (1-based, in
    reading order) of a defined name that refers to a range, e.g. a table column."""
    names = doc.NamedRanges
    by_lower = {n.lower(): n for n in names.getElementNames()}
    for key, value in overrides.items():
        name, index = key, None
        if key.endswith("]") and "[" in key:
            name, _, rest = key[:-1].partition("[")
            try:
                index = int(rest)
            except ValueError:
                raise WorkerError("override %r: expected NAME[i] with a whole number i" % key)
        real = by_lower.get(name.lower())
        if real is None:
            raise WorkerError("defined name %r not found (workbook names: %s)"
                              % (name, ", ".join(sorted(by_lower.values())) or "none"))
        named = names.getByName(real)
        content = named.getContent()
        cells = named.getReferredCells()  # None for constants/formulas like =0.981
        if cells is None:
            raise WorkerError("defined name %r is %r, not a cell reference" % (real, content))
        a = cells.getRangeAddress()
        width, height = a.EndColumn - a.StartColumn + 1, a.EndRow - a.StartRow + 1
        if index is None:
            if width != 1 or height != 1:
                raise WorkerError("defined name %r refers to a range %s, not a single cell (use %s[i])"
                                  % (real, content, real))
            cell = cells.getCellByPosition(0, 0)
        else:
            if not 1 <= index <= width * height:
                raise WorkerError("override %r: %s has %d cells" % (key, real, width * height))
            cell = cells.getCellByPosition((index - 1) % width, (index - 1) // width)
        if cell.getType() == CELL_FORMULA:
            raise WorkerError("defined name %r refers to formula cell %s; only value "
                              "cells can be overridden" % (real, content))
        cell.setValue(float(value))


def _dump_sheet(doc, name):
    if not doc.Sheets.hasByName(name):
        raise WorkerError("sheet %r not found (sheets: %s)"
                          % (name, ", ".join(doc.Sheets.getElementNames())))
    sheet = doc.Sheets.getByName(name)
    cursor = sheet.createCursor()
    cursor.gotoEndOfUsedArea(False)
    end = cursor.getRangeAddress()
    area = sheet.getCellRangeByPosition(0, 0, end.EndColumn, end.EndRow)
    # One bulk call for all values (exact doubles); getDataArray gives "" for
    # empty cells and None for error cells, so fix those two up from queries.
    rows = [list(r) for r in area.getDataArray()]
    for a in area.queryEmptyCells().getRangeAddresses():
        for r in range(a.StartRow, a.EndRow + 1):
            for c in range(a.StartColumn, a.EndColumn + 1):
                rows[r][c] = None
    for a in area.queryFormulaCells(FORMULA_ERROR).getRangeAddresses():
        for r in range(a.StartRow, a.EndRow + 1):
            for c in range(a.StartColumn, a.EndColumn + 1):
                rows[r][c] = ERROR_PREFIX + str(sheet.getCellByPosition(c, r).getError())
    return rows


def run(req):
    timings = {}
    t = time.perf_counter()

    def lap(key):
        nonlocal t
        now = time.perf_counter()
        timings[key] = now - t
        t = now

    office = None
    try:
        office = Office(req["soffice"], req["workdir"], req["pidfile"], req["timeout"])
        office.connect()
        lap("start")
        src = Path(req["input"])
        doc = office.desktop.loadComponentFromURL(src.as_uri(), "_blank", 0,
                                                  _props(Hidden=True))
        if doc is None or not hasattr(doc, "Sheets"):
            raise WorkerError("LibreOffice could not load it as a spreadsheet")
        lap("load")
        # Autocalc off while setting, so no setValue recomputes dependents on its
        # own: calculateAll below recomputes everything once anyway.
        doc.enableAutomaticCalculation(False)
        _set_overrides(doc, req["overrides"])
        lap("set")
        # LibreOffice does not recalculate xlsx on load and calculate() only
        # touches dirty cells: only a hard recalc replaces every cached value.
        doc.calculateAll()
        doc.enableAutomaticCalculation(True)  # restore the document's normal state
        lap("recalc")
        sheets = {name: _dump_sheet(doc, name) for name in req["sheets"]}
        lap("dump")
        if req.get("save_as"):
            out = Path(req["save_as"])
            doc.storeToURL(out.as_uri(), _props(FilterName=XLSX_FILTER, Overwrite=True))
            lap("save")
        doc.close(True)
        return {"ok": True, "sheets": sheets, "timings": timings}
    except Exception as e:
        if office is not None and office.timed_out:  # the watchdog killed soffice
            raise WorkerError("timed out after %g s" % req["timeout"]) from None
        if isinstance(e, WorkerError):
            raise
        # UNO exceptions carry their text in .Message
        raise WorkerError("%s: %s" % (type(e).__name__, getattr(e, "Message", "") or e)) from None
    finally:
        if office is not None:
            t = time.perf_counter()
            office.close()
            lap("shutdown")


_OFFICES = []          # the soffice started here, for the signal handler and the parent watch


def _end(code):
    """soffice's whole group killed and the private folder (its profile) removed, then exit:
    the parent is gone or asked us to stop, and no one else would clean up."""
    for office in _OFFICES:
        office.kill()
    os._exit(code)


def _gone(pgid):
    try:
        os.killpg(pgid, 0)
    except (ProcessLookupError, PermissionError):
        return True
    return False


def _guard(workdir):
    """SIGTERM or SIGHUP ends soffice too; so does the parent's death, even by SIGKILL (a
    thread watching os.getppid()), the private folder then removed as the parent cannot."""
    parent = os.getppid()
    for s in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(s, lambda signum, frame: _end(128 + signum))

    def watch():
        while os.getppid() == parent:
            time.sleep(0.5)
        for office in _OFFICES:
            office.kill()
        for _ in range(50):      # killed soffice may still be writing its profile for a moment
            if all(_gone(office.proc.pid) for office in _OFFICES):
                break
            time.sleep(0.1)
        shutil.rmtree(workdir, ignore_errors=True)
        os._exit(1)

    threading.Thread(target=watch, daemon=True).start()


def main():
    req_path, out_path = sys.argv[1], sys.argv[2]
    with open(req_path) as f:
        req = json.load(f)
    _guard(req["workdir"])
    parent = os.getppid()
    try:
        result = run(req)
    except WorkerError as e:
        result = {"ok": False, "error": " ".join(str(e).split())}
    if os.getppid() != parent:      # orphaned: the watch removes the folder, write nothing into it
        shutil.rmtree(req["workdir"], ignore_errors=True)
        os._exit(1)
    tmp = out_path + ".part"
    with open(tmp, "w") as f:
        json.dump(result, f)
    os.replace(tmp, out_path)  # the parent never sees a half-written result


if __name__ == "__main__":
    main()
