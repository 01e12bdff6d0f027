"""A study's folder of finished chunks (``RESULTS.parts``) belongs to the study that writes
it: a lock file beside it holds that study's pid and an ``flock`` the system releases when
the process ends, however it ends.  A second study on the same output, with ``--force`` or
``--resume`` or neither, refuses while the first runs instead of deleting its work."""
from __future__ import annotations

import contextlib
import os
import shutil
from pathlib import Path

from ..errors import CannotWrite, SheetsimError
from ..outputs import reason

try:
    import fcntl
except ImportError:                     # not POSIX: the pid alone says whether the owner runs
    fcntl = None


def lock_path(folder) -> Path:
    folder = Path(folder)
    return folder.with_name(f".{folder.name}.lock")


@contextlib.contextmanager
def owned(folder, start_over: bool = False):
    """Hold ``folder`` for this study while the block runs (``start_over``: remove what an
    earlier, finished or killed, study kept there first); the lock file goes at the end.
    ``folder`` None: nothing to hold."""
    if folder is None:
        yield
        return
    folder = Path(folder)
    path = lock_path(folder)
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    if not _lock(fd):
        owner = _owner(fd)
        os.close(fd)                     # the lock file is the running study's: left as it is
        raise SheetsimError(f"{folder} belongs to a study still running ({owner}); wait for it to end "
                            "or stop it: neither --force nor --resume takes it over")
    try:
        try:
            os.ftruncate(fd, 0)
            os.write(fd, f"{os.getpid()}\n".encode())
        except OSError as exc:           # a full disk: the lock file goes in the finally below
            raise CannotWrite(f"cannot write {path}: {reason(exc)}") from None
        if start_over and folder.exists():
            shutil.rmtree(folder)
        yield
    finally:
        with contextlib.suppress(OSError):
            if _mine(path, fd):
                os.unlink(path)
        os.close(fd)


def _lock(fd: int) -> bool:
    if fcntl is not None:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return True
        except BlockingIOError:
            return False
    pid = _pid(fd)
    return pid is None or pid == os.getpid() or not _alive(pid)


def _pid(fd: int) -> int | None:
    try:
        return int(os.pread(fd, 32, 0).decode().strip() or "x")
    except (OSError, ValueError, UnicodeDecodeError):
        return None


def _owner(fd: int) -> str:
    pid = _pid(fd)
    return f"pid {pid}" if pid is not None else "pid unknown"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _mine(path: Path, fd: int) -> bool:
    """The file at ``path`` is still the one this study locked (not a newer study's)."""
    a, b = os.stat(path), os.fstat(fd)
    return (a.st_dev, a.st_ino) == (b.st_dev, b.st_ino)
