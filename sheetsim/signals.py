"""SIGTERM and SIGHUP handled as Ctrl-C: each raises an exception where the program is, so
every ``finally`` and context manager on the way out runs (temporary files removed,
LibreOffice ended, a study's chunks kept), and the command line says one line.

Only the command line installs these handlers (``install``, from the first instruction of
``main``); before that, while the console script imports the package (most of a second),
``install_early`` makes the three signals end it at once with the same line and code, there
being nothing yet to clean up.  Importing sheetsim as a library changes no signal handler.
"""
from __future__ import annotations

import os
import signal

from .console import is_console_script

# what each signal exits with: 130 as Ctrl-C for a hang-up (a closed terminal), 143 for SIGTERM
EXIT_CODES = {signal.SIGINT: 130, signal.SIGHUP: 130, signal.SIGTERM: 143}
NAMES = {signal.SIGINT: "interrupted", signal.SIGHUP: "interrupted (SIGHUP)", signal.SIGTERM: "terminated (SIGTERM)"}
_received: list[int] = []
_installed: set = set()                # signals handled here (an ignored one is left ignored)


class Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP arrived: a KeyboardInterrupt, so every path that stops cleanly on
    Ctrl-C (studies.stopping.is_interrupt) stops the same way."""

    def __init__(self, signum: int):
        super().__init__(NAMES.get(signum, f"signal {signum}"))
        self.signum = signum


def _raise(signum, frame):
    _received.append(signum)
    # one exception is enough: a second signal during the clean-up would cut it short
    for s in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(s, signal.SIG_IGN)
    raise Terminated(signum)


def _exit_now(signum, frame):
    os.write(2, f"sheetsim: {message(signum)}\n".encode())
    os._exit(exit_code(signum))


def install_early() -> None:
    """In the console script only (its ``__main__`` is the ``sheetsim`` script): a signal
    during the imports ends the program in one line, not a KeyboardInterrupt traceback."""
    if not is_console_script():
        return
    for s in (signal.SIGTERM, signal.SIGHUP, signal.SIGINT):
        if signal.getsignal(s) is not signal.SIG_IGN:
            signal.signal(s, _exit_now)
            _installed.add(s)


def install() -> dict:
    """SIGTERM and SIGHUP raise Terminated, SIGINT KeyboardInterrupt; returns the handlers
    they replace (``restore`` puts them back: ``main`` called in a test's process)."""
    old = {}
    for s in (signal.SIGTERM, signal.SIGHUP, signal.SIGINT):
        if signal.getsignal(s) is signal.SIG_IGN and s not in _installed:
            continue                         # ignored by who started us (nohup, a background job): kept so
        try:
            old[s] = signal.signal(s, _raise if s != signal.SIGINT else signal.default_int_handler)
            _installed.add(s)
        except (ValueError, OSError):        # not the main thread: leave them alone
            pass
    _received.clear()
    return old


def ignore() -> None:
    """SIGTERM, SIGHUP and Ctrl-C ignored from here: the command has done its work, and one
    arriving now would cut its clean-up short (a traceback), or end a finished command with
    143 after its output was written; ``restore`` then puts back the caller's handlers."""
    for s in _installed:
        try:
            signal.signal(s, signal.SIG_IGN)
        except (ValueError, OSError):        # not the main thread: install changed nothing either
            pass


def restore(old: dict) -> None:
    """The handlers ``install`` replaced, back: a Python caller's (a test's); the console
    script's handlers of its imports (``install_early``) stay ignored, their time past."""
    for s, handler in old.items():
        if handler is not _exit_now:
            signal.signal(s, handler if handler is not None else signal.SIG_DFL)


def received() -> int | None:
    """The signal that stopped the program (SIGTERM or SIGHUP), None for Ctrl-C or none."""
    return _received[0] if _received else None


def exit_code(signum: int | None = None) -> int:
    signum = signum if signum is not None else received()
    return EXIT_CODES.get(signum, 130)


def message(signum: int | None = None) -> str:
    signum = signum if signum is not None else received()
    return NAMES.get(signum, "interrupted")
