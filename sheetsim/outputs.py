"""Writing output files: never over an existing file unless asked, never half a file."""
from __future__ import annotations

import glob
import math
import os
import sys
import tempfile
from pathlib import Path


from .csvtext import table_text
from .errors import SheetsimError

FIGURE_SUFFIXES = (".png", ".svg", ".pdf")          # report.plots.save (matplotlib) writes these
WORKBOOK_SUFFIXES = (".xlsx",)


def check_output(path, force: bool = False, suffixes: tuple[str, ...] | None = None) -> Path:
    """Refuse a missing or unwritable folder, an existing file (unless ``force``) or a wrong
    suffix: called before the work that makes the file, so a bad name costs nothing."""
    path = Path(path)
    if not path.parent.exists():
        raise SheetsimError(f"{path}: the folder {path.parent} does not exist")
    if not path.parent.is_dir():
        raise SheetsimError(f"{path}: {path.parent} is not a folder")
    if not os.access(path.parent, os.W_OK | os.X_OK):
        raise SheetsimError(f"{path}: cannot write in the folder {path.parent} (permission denied)")
    if path.is_dir():
        raise SheetsimError(f"{path} is a folder; expected a file name")
    if path.exists() and not force:
        raise SheetsimError(f"{path} exists; use --force to overwrite it (force=True from Python)")
    if suffixes and path.suffix.lower() not in suffixes:
        raise SheetsimError(f"{path}: expected a name ending in {' or '.join(suffixes)}")
    return path


def leftovers(path) -> list[Path]:
    """Temporary files ``atomic_write`` left for ``path`` when the process was killed while
    writing it (SIGKILL runs no clean-up): ``.<stem>.XXXXXXXX<suffix>.tmp`` beside it."""
    path = Path(path)
    if not path.parent.is_dir():
        return []
    return sorted(path.parent.glob(f".{glob.escape(path.stem)}.{'[!.]' * 8}{glob.escape(path.suffix)}.tmp"))


def atomic_write(path, write) -> Path:
    """``write(temporary_path)`` in the target folder, then rename over ``path``."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix + ".tmp", dir=path.parent)
    os.close(fd)
    try:
        write(tmp)
        # mkstemp makes the file private (0600); give it the mode any new file gets here
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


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
