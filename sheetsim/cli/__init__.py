"""The command line: a thin layer over the package's functions, one module per command
group (run, workbook, studies, tune, uq, lab, fleet, explain, report).  ``COMMANDS`` names
each command's module and the function there that adds its arguments; a command's module
(and what it imports) is loaded only when that command is parsed, so ``--version``,
``--help`` and each command start without the others' libraries.

Exit codes: 0 ok, 1 a check failed (verify), 2 bad input (one-line message, no traceback),
130 interrupted (Ctrl-C or SIGHUP; a study says what it kept and how to resume), 143
terminated (SIGTERM), each after the temporary files are removed.
"""
from __future__ import annotations

import errno
import gc
import importlib
import os
import sys

from .. import console, signals
from .._version import __version__
from ..errors import CannotWrite, Interrupted, SheetsimError
from ..outputs import placed, reason, remove_temporaries
from .common import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK, Parser

EXIT_INTERRUPTED = 130             # and 143 for SIGTERM (sheetsim.signals)

# command -> (its module in sheetsim.cli, the function there that adds its arguments, its
# line in --help), in the order --help lists them
COMMANDS = {
    "templates": ("run", "templates_arguments", "list bundled vehicles and ramps"),
    "params": ("run", "params_arguments", "print parameters (name, value, unit, note)"),
    "run": ("run", "run_arguments", "run the evaluator and print the summary"),
    "workbook": ("workbook", "workbook_arguments", "write the live-formula workbook"),
    "regen": ("workbook", "regen_arguments",
              "write a fresh workbook from an edited one (parameters, notes, TestData kept)"),
    "verify": ("workbook", "verify_arguments", "recalculate a workbook in LibreOffice and compare with the evaluator"),
    "sweep": ("studies", "sweep_arguments", "headline results against one parameter (table and figure)"),
    "speed-for-roll": ("studies", "speed_for_roll_arguments",
                       "entry speed for a target roll angle at first ground contact"),
    "corridor": ("studies", "corridor_arguments", "envelope of each channel over varied estimated parameters"),
    "sensitivity": ("studies", "sensitivity_arguments", "which inputs matter: oat tornado (-X%%/+X%%), or Sobol' "
                                                        "indices / Morris screening over the uncertain inputs"),
    "plot": ("studies", "plot_arguments", "the paper's figure set with matplotlib"),
    "tune": ("tune", "tune_arguments",
             "fit free parameters to test data (global sample, local least squares, intervals)"),
    "uq": ("uq", "uq_arguments", "propagate the uncertain inputs to the headline outputs (sampling)"),
    "lab": ("lab", "lab_arguments", "crash-lab test data (ISO-MME): channels, codes, mapping"),
    "fleet": ("fleet", "fleet_arguments",
              "search NHTSA's measured fleet (mass, tracks, c.g., inertias of 495 measured configurations)"),
    "vehicle": ("fleet", "vehicle_arguments",
                "a new vehicle's parameter file from what you know, the rest from the measured fleet"),
    "explain": ("explain", "explain_arguments", "what a column, parameter or summary value is, computes and reads"),
    "report": ("report", "report_arguments",
               "the run as one self-contained HTML report (figures, parameters, provenance)"),
    "animate": ("report", "animate_arguments", "the roll as an animation (.gif, or .mp4 with sheetsim[mp4])"),
}

__all__ = ["COMMANDS", "EXIT_BAD_INPUT", "EXIT_FAILED", "EXIT_OK", "build_parser", "main"]


def build_parser(argv=None) -> Parser:
    """The parser: every command listed with its help line, and the arguments of every
    command (each module imported), or, given a command line ``argv``, of the command it
    names alone (its first word not an option; its module alone imported)."""
    parser = Parser(prog="sheetsim", description="Corkscrew-rollover model: live-formula workbook and evaluator")
    parser.add_argument("--version", action="version", version=f"sheetsim {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    chosen = None if argv is None else command_of(argv)
    for name, (module, arguments, text) in COMMANDS.items():
        p = sub.add_parser(name, help=text)
        if argv is None or name == chosen:
            getattr(importlib.import_module(f"{__name__}.{module}"), arguments)(p)
    return parser


def command_of(argv) -> str | None:
    """The command a command line names: its first word not an option (the top level's
    options, --help and --version, take no value), or None."""
    return next((str(a) for a in argv if not str(a).startswith("-")), None)


def main(argv=None) -> int:
    """The command line; Ctrl-C, SIGTERM and SIGHUP, an OS error (a full disk, a name too
    long) and an input too large for Python's numbers each end in one line, after every
    temporary file is removed."""
    old = signals.install()              # again here: main called from Python, not the script
    hook = sys.unraisablehook
    sys.unraisablehook = _quiet_close(hook)
    try:
        return _main(argv, len(placed()))
    finally:
        signals.ignore()                 # done: a signal now would only cut the clean-up short
        remove_temporaries()
        _cache_leftovers()
        gc.collect()                     # a library's half-written file object, closed now, quietly
        console.settled()                # the exit's own collections: nothing left to walk
        sys.unraisablehook = hook
        signals.restore(old)


def _cache_leftovers():
    """The compiled-loop cache's temporaries of this process (``NAME.PID.tmp``, left by a
    cache that could not be written, or a signal during the write): removed, when this
    command used the cache at all."""
    to_python = sys.modules.get("sheetsim.expr.to_python")
    if to_python is None:
        return
    try:
        for tmp in to_python.cache_dir().glob(f"*.{os.getpid()}.tmp"):
            tmp.unlink(missing_ok=True)
    except OSError:
        pass


def _quiet_close(hook):
    """A file object a library left open when its write failed (xlsxwriter's zip on a full
    disk) fails again as it is collected, "Exception ignored ... OSError": the one line
    already said it."""
    def quiet(unraisable):
        if not isinstance(unraisable.exc_value, OSError):
            hook(unraisable)
    return quiet


def _main(argv, before: int = 0) -> int:
    try:
        argv = sys.argv[1:] if argv is None else argv
        args = build_parser(argv).parse_args(argv)
        console.settled()                # the command's modules are in: the collector leaves them be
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
        return _stopped(getattr(exc, "signum", None), placed(before))
    except SystemError as exc:            # a C extension's wrapper around a Ctrl-C (is_interrupt)
        if not _interrupted(exc):
            raise
        return _stopped(signals.received(), placed(before))
    except BrokenPipeError:              # e.g. `sheetsim run | head`: the reader left, say nothing
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_OK
    except OSError as exc:                # the machine's part: a full disk, a read-only folder, a long name
        print(f"sheetsim: {_os_error(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except (OverflowError, RecursionError) as exc:     # a number or a nesting beyond what the checks caught
        what = "a number too large" if isinstance(exc, OverflowError) else "nesting too deep"
        print(f"sheetsim: error: the input holds {what} to compute with ({exc})", file=sys.stderr)
        return EXIT_BAD_INPUT


def _stopped(signum, written=()) -> int:
    """One line; a file the command had put in place whole before the signal is named (it
    stays: a whole file, and with --force the one it replaced is gone already)."""
    done = f"; {', '.join(written)} written whole before it" if written else ""
    print(f"sheetsim: {signals.message(signum)}{done}", file=sys.stderr)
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
