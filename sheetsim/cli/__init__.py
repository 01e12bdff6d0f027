"""The command line: a thin layer over the package's functions, one module per command
group (run, workbook, studies, tune, explain, report); each module's ``register`` adds its subcommands.

Exit codes: 0 ok, 1 a check failed (verify), 2 bad input (one-line message, no traceback),
130 interrupted (Ctrl-C or SIGHUP; a study says what it kept and how to resume), 143
terminated (SIGTERM), each after the temporary files are removed.
"""
from __future__ import annotations

import errno
import gc
import sys

from .. import signals
from .._version import __version__
from ..errors import CannotWrite, Interrupted, SheetsimError
from ..outputs import reason, remove_temporaries
from . import explain, fleet, lab, report, run, studies, tune, uq, workbook
from .common import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK, Parser

EXIT_INTERRUPTED = 130             # and 143 for SIGTERM (sheetsim.signals)
GROUPS = (run, workbook, studies, tune, uq, lab, fleet, explain, report)

__all__ = ["EXIT_BAD_INPUT", "EXIT_FAILED", "EXIT_OK", "build_parser", "main"]


def build_parser() -> Parser:
    parser = Parser(prog="sheetsim", description="Corkscrew-rollover model: live-formula workbook and evaluator")
    parser.add_argument("--version", action="version", version=f"sheetsim {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for group in GROUPS:
        group.register(sub)
    return parser


def main(argv=None) -> int:
    """The command line; Ctrl-C, SIGTERM and SIGHUP, an OS error (a full disk, a name too
    long) and an input too large for Python's numbers each end in one line, after every
    temporary file is removed."""
    old = signals.install()              # again here: main called from Python, not the script
    hook = sys.unraisablehook
    sys.unraisablehook = _quiet_close(hook)
    try:
        return _main(argv)
    finally:
        remove_temporaries()
        gc.collect()                     # a library's half-written file object, closed now, quietly
        sys.unraisablehook = hook
        signals.restore(old)


def _quiet_close(hook):
    """A file object a library left open when its write failed (xlsxwriter's zip on a full
    disk) fails again as it is collected, "Exception ignored ... OSError": the one line
    already said it."""
    def quiet(unraisable):
        if not isinstance(unraisable.exc_value, OSError):
            hook(unraisable)
    return quiet


def _main(argv) -> int:
    try:
        args = build_parser().parse_args(argv)
        return args.func(args)
    except SystemExit as exc:            # a refused option (exit 2) or --help (0): the code, in process too
        return exc.code if isinstance(exc.code, int) else EXIT_BAD_INPUT
    except Interrupted as exc:            # Ctrl-C in a study: what was kept and how to resume
        text = str(exc)
        if signals.received() is not None:
            text = text.replace("interrupted", signals.message(), 1)
        print(f"sheetsim: {text}", file=sys.stderr)
        return signals.exit_code()
    except CannotWrite as exc:            # the machine's part, in the words of an OSError below
        print(f"sheetsim: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except SheetsimError as exc:
        print(f"sheetsim: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt as exc:
        return _stopped(getattr(exc, "signum", None))
    except SystemError as exc:            # a C extension's wrapper around a Ctrl-C (is_interrupt)
        if not _interrupted(exc):
            raise
        return _stopped(signals.received())
    except BrokenPipeError:              # e.g. `sheetsim run | head`: the reader left, say nothing
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_OK
    except OSError as exc:                # the machine's part: a full disk, a read-only folder, a long name
        print(f"sheetsim: {_os_error(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except (OverflowError, RecursionError) as exc:     # a number or a nesting beyond what the checks caught
        what = "a number too large" if isinstance(exc, OverflowError) else "nesting too deep"
        print(f"sheetsim: error: the input holds {what} to compute with ({exc})", file=sys.stderr)
        return EXIT_BAD_INPUT


def _stopped(signum) -> int:
    print(f"sheetsim: {signals.message(signum)}", file=sys.stderr)
    return signals.exit_code(signum)


# errors that come of writing; any other names a file that could not be opened or read
_WRITING = {errno.ENOSPC, errno.EROFS, errno.EDQUOT, errno.EFBIG}


def _os_error(exc: OSError) -> str:
    name = exc.filename if exc.filename is not None else "a file"
    verb = "write" if exc.errno in _WRITING else "open"
    return f"cannot {verb} {name}: {reason(exc)}"


def _interrupted(exc) -> bool:
    while exc is not None:
        if isinstance(exc, KeyboardInterrupt):
            return True
        exc = exc.__cause__ or exc.__context__
    return False
