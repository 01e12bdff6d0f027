"""Writing output files: never over an existing file unless asked, never half a file."""
from __future__ import annotations

import glob
import math
import os
import signal
import stat
import sys
import tempfile
from pathlib import Path

from .csvtext import array_text, table_text
from .errors import CannotWrite, SheetsimError

FIGURE_SUFFIXES = (".png", ".svg", ".pdf")          # report.plots.save (matplotlib) writes these
WORKBOOK_SUFFIXES = (".xlsx",)
_checked: dict[str, bool] = {}      # output (absolute) -> the force check_output was given
_live: dict[str, str] = {}          # temporary -> the output it is written for
_placed: list[str] = []             # outputs put in place whole, in order (``placed``)
# a signal between putting a file in place and noting it would leave a whole file unnamed
_DEFERRED = {getattr(signal, n) for n in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, n)}


def check_output(path, force: bool = False, suffixes: tuple[str, ...] | None = None) -> Path:
    """Refuse a missing or unwritable folder, an existing file (unless ``force``), anything
    but a regular file (never, even with ``force``) or a wrong suffix: called before the work
    that makes the file, so a bad name costs nothing.  What ``force`` was is remembered for
    ``atomic_write``, which checks again as it puts the file in place."""
    path = Path(path)
    try:
        if not path.parent.exists():
            raise SheetsimError(f"{path}: the folder {path.parent} does not exist")
        if not path.parent.is_dir():
            raise SheetsimError(f"{path}: {path.parent} is not a folder")
        if not os.access(path.parent, os.W_OK | os.X_OK):
            raise SheetsimError(f"{path}: cannot write in the folder {path.parent} (permission denied)")
        if path.is_dir():
            raise SheetsimError(f"{path} is a folder; expected a file name")
        if os.path.lexists(path):
            _refuse_special(path)
            if not force:
                raise SheetsimError(f"{path} exists; use --force to overwrite it (force=True from Python)")
    except OSError as exc:                       # a name too long, a loop of links
        raise CannotWrite(f"cannot write {path}: {reason(exc)}") from None
    if suffixes and path.suffix.lower() not in suffixes:
        raise SheetsimError(f"{path}: expected a name ending in {' or '.join(suffixes)}")
    _checked[os.path.abspath(path)] = force
    return path


def reason(exc: OSError) -> str:
    """An OS error in words, as a clause: "no space left on device"."""
    text = os.strerror(exc.errno) if exc.errno else str(exc)
    return text[:1].lower() + text[1:]


def _refuse_special(path: Path):
    """A device, a pipe, a socket or a link to nothing is never replaced by a file: with the
    real /dev/null as root that would break the system."""
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        raise SheetsimError(f"{path} is a symbolic link to nothing; sheetsim does not replace it") from None
    if not stat.S_ISREG(mode):
        raise SheetsimError(f"{path} is not a regular file (a device, pipe or socket); sheetsim never replaces "
                            "one, even with --force")


def leftovers(path) -> list[Path]:
    """Temporary files sheetsim left for ``path`` when the process was killed while writing
    it (SIGKILL runs no clean-up): ``.<stem>.XXXXXXXX<suffix>.tmp`` beside it, the one
    pattern of every temporary name (``temporary``)."""
    path = Path(path)
    if not path.parent.is_dir():
        return []
    return sorted(path.parent.glob(f".{glob.escape(path.stem)}.{'[!.]' * 8}{glob.escape(path.suffix)}.tmp"))


def temporary(path) -> str:
    """A new empty temporary file for ``path``, beside it, named as ``leftovers`` finds it;
    given another temporary, one more for the same output (a second stage of its writing).
    Every one is removed on the way out of ``atomic_write`` or by ``remove_temporaries``."""
    path = Path(_live.get(str(path), path))
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix + ".tmp", dir=path.parent)
    os.close(fd)
    _live[tmp] = str(path)
    return tmp


def remove_temporaries(output=None) -> None:
    """Remove the temporaries still on disk (those of ``output`` only, if given): what a
    signal or an error left of a write."""
    for tmp, out in list(_live.items()):
        if output is None or out == str(output):
            try:
                os.unlink(tmp)
            except FileNotFoundError:
                pass
            except OSError:
                continue
            _live.pop(tmp, None)


def atomic_write(path, write, force: bool | None = None) -> Path:
    """``write(temporary_path)`` in the target folder, then put it in place: over ``path``
    only with ``force`` (by default what ``check_output`` was told for it, else True), and
    never over anything but a regular file (a link to one: its target).  Without ``force``
    the file is linked into place, which fails if something appeared there meanwhile (an
    analyst's file is never lost to a check made seconds before).  An OS error (a full
    disk, a name too long) is one SheetsimError naming ``path``, the temporaries removed."""
    path = Path(path)
    if force is None:
        force = _checked.get(os.path.abspath(path), True)
    target = Path(os.path.realpath(path)) if path.is_symlink() else path
    try:
        tmp = temporary(target)
        write(tmp)
        # mkstemp makes the file private (0600); give it the mode any new file gets here
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        _place_noted(tmp, target, path, force)
    except Exception as exc:
        cause = _os_cause(exc)
        if cause is None:
            raise
        raise CannotWrite(f"cannot write {path}: {reason(cause)}") from None
    finally:
        remove_temporaries(target)
    return path


def _os_cause(exc: BaseException) -> OSError | None:
    """The OS error behind ``exc``: itself, or the one a library wrapped (xlsxwriter's
    FileCreateError holds it as its argument, others chain it)."""
    seen = 0
    while exc is not None and seen < 10 and not isinstance(exc, SheetsimError):   # ours says it already
        if isinstance(exc, OSError):
            return exc
        inner = exc.args[0] if exc.args and isinstance(exc.args[0], OSError) else None
        chained = exc.__cause__ or (None if exc.__suppress_context__ else exc.__context__)
        exc, seen = inner or chained, seen + 1
    return None


def placed(since: int = 0) -> list[str]:
    """The outputs this process put in place whole (``since``: from that many on): what a
    command stopped by a signal had finished, and says so."""
    return _placed[since:]


def _place_noted(tmp: str, target: Path, path: Path, force: bool):
    """``_place`` and its note in ``_placed`` as one step: a signal arriving meanwhile is
    held until both are done (then raised as ever), so no whole file goes unnamed."""
    blocking = hasattr(signal, "pthread_sigmask")
    held = signal.pthread_sigmask(signal.SIG_BLOCK, _DEFERRED) if blocking else None
    try:
        _place(tmp, target, path, force)
        _placed.append(str(path))
    finally:
        if blocking:
            signal.pthread_sigmask(signal.SIG_SETMASK, held)


def _place(tmp: str, target: Path, path: Path, force: bool):
    if force:
        if os.path.lexists(target):
            _refuse_special(target)
        os.replace(tmp, target)
        return
    try:
        os.link(tmp, target)                     # fails if the name exists: check and write in one step
    except FileExistsError:
        raise SheetsimError(f"{path} appeared while sheetsim was writing it; kept it (use --force to "
                            "overwrite it)") from None
    except OSError:                              # a file system without hard links: check right before
        if os.path.lexists(target):
            raise SheetsimError(f"{path} appeared while sheetsim was writing it; kept it (use --force to "
                                "overwrite it)") from None
        os.replace(tmp, target)


def wrote(path, detail: str = "") -> Path:
    """Name a file a command wrote, on stderr (stdout stays the answer, JSON included): every
    command's files go through here, so each is named once, in the same words."""
    print(f"sheetsim: wrote {path}" + (f": {detail}" if detail else ""), file=sys.stderr, flush=True)
    return Path(path)


def number_text(value) -> str:
    """A float as the shortest text that reads back as the same double (repr's), with no
    ``.0`` on a whole number and 0 for -0.0; not-a-number and infinities as repr has them."""
    value = float(value)
    if value == 0.0:
        return "0"
    text = repr(value)
    return text[:-2] if text.endswith(".0") and math.isfinite(value) else text


def write_table(path, table) -> Path:
    """A table as CSV, atomically, every float as ``number_text`` (an empty field for a missing
    value, as pandas reads it back): the text pandas' ``to_csv(float_format=number_text)``
    gives, to the byte, a column at a time (pandas called number_text once a value: 2.3 s
    for a 32768-sample study's results, this a fraction of it; csvtext)."""
    text = table_text(table)
    if text is None:                      # a column kind the fast path does not know: pandas
        return atomic_write(path, lambda tmp: table.to_csv(tmp, index=False, float_format=number_text))
    return atomic_write(path, lambda tmp: Path(tmp).write_text(text, encoding="utf-8", newline=""))


def write_array(path, values, names) -> Path:
    """A rows x columns float array under ``names`` as ``write_table`` writes its DataFrame,
    to the byte, without pandas (csvtext.array_text)."""
    text = array_text(values, names)
    return atomic_write(path, lambda tmp: Path(tmp).write_text(text, encoding="utf-8", newline=""))
