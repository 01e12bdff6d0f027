"""How a study stops: Ctrl-C ends it cleanly between chunks (finished chunks kept), and a
local worker process ends by itself when its parent dies, even by SIGKILL, which runs no
handler in the parent: Linux's parent-death signal (``prctl(PR_SET_PDEATHSIG)``) and, on
any system, a thread watching ``os.getppid()``."""
from __future__ import annotations

import ctypes
import ctypes.util
import os
import signal
import sys
import threading
import time

PR_SET_PDEATHSIG = 1
WATCH_SECONDS = 1.0


def die_with_parent(parent: int):
    """In a worker: end when ``parent`` (the study's process) is gone, and leave Ctrl-C to
    it (the parent stops the study and ends its workers)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for s in (signal.SIGTERM, signal.SIGHUP):        # the command line's handlers (sheetsim.signals), forked
        signal.signal(s, signal.SIG_DFL)             # here too, would wait for a kernel to return: end at once
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
            libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)
        except (OSError, AttributeError):
            pass                                     # the watchdog below still works
    if os.getppid() != parent:                       # the parent died before the line above
        os._exit(1)

    def watch():
        while os.getppid() == parent:
            time.sleep(WATCH_SECONDS)
        os._exit(1)

    threading.Thread(target=watch, name="sheetsim-parent-watch", daemon=True).start()


def is_interrupt(exc: BaseException) -> bool:
    """Ctrl-C, also when a C extension wrapped it in another exception (a SystemError
    "returned a result with an exception set": the KeyboardInterrupt is its cause)."""
    while exc is not None:
        if isinstance(exc, KeyboardInterrupt):
            return True
        exc = exc.__cause__ or exc.__context__
    return False


class Stops:
    """While a study runs: the first Ctrl-C asks it to stop after the chunk in hand (so no
    compiled kernel is interrupted halfway); a second one interrupts at once."""

    def __init__(self):
        self.asked, self._old = False, None

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            self._old = signal.signal(signal.SIGINT, self._ask)
        return self

    def _ask(self, signum, frame):
        self.asked = True
        signal.signal(signal.SIGINT, signal.default_int_handler)

    def __exit__(self, *exc):
        if self._old is not None:
            signal.signal(signal.SIGINT, self._old)
        return False
