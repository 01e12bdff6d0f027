"""The command line: a thin layer over the package's functions, one module per command
group (run, workbook, studies, tune, explain, report); each module's ``register`` adds its subcommands.

Exit codes: 0 ok, 1 a check failed (verify), 2 bad input (one-line message, no traceback),
130 interrupted (Ctrl-C; a study says what it kept and how to resume).
"""
from __future__ import annotations

import sys

from .._version import __version__
from ..errors import Interrupted, SheetsimError
from . import explain, fleet, lab, report, run, studies, tune, uq, workbook
from .common import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK, Parser

EXIT_INTERRUPTED = 130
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
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:            # a refused option (exit 2) or --help (0): the code, in process too
        return exc.code if isinstance(exc.code, int) else EXIT_BAD_INPUT
    try:
        return args.func(args)
    except Interrupted as exc:            # Ctrl-C in a study: what was kept and how to resume
        print(f"sheetsim: {exc}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except SheetsimError as exc:
        print(f"sheetsim: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("sheetsim: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except SystemError as exc:            # a C extension's wrapper around a Ctrl-C (is_interrupt)
        if not _interrupted(exc):
            raise
        print("sheetsim: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:              # e.g. `sheetsim run | head`: the reader left, say nothing
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_OK


def _interrupted(exc) -> bool:
    while exc is not None:
        if isinstance(exc, KeyboardInterrupt):
            return True
        exc = exc.__cause__ or exc.__context__
    return False
