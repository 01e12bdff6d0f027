"""One rule for every numeric option: each declares its range where it is added
(``type=Number(...)``), and a value outside it (NaN and inf always are) is refused while
the command line is parsed, before any work: one line naming the option, the value and the
range, exit 2.  Also here: the Dask scheduler address (checked without importing Dask) and
the most samples a study may hold in this machine's memory."""
from __future__ import annotations

import argparse
import math
import os
import re

from ..errors import SheetsimError

# A type's message starts with this mark; Parser.error then prints it as it is, named by the
# option ("--cfc 1e-09: expected ..."), not as argparse's "argument --cfc: ...".
MARK = "\x00"

# What one sample of a study holds while it runs, estimated: its row of inputs as a dict
# (about 0.6 kB with 10 uncertain inputs), the kernel's summary row and the results frame
# (about 0.5 kB) and the copies pandas makes joining chunks; rounded up to 4 kB for margin.
BYTES_PER_SAMPLE = 4096


class Number:
    """An argparse ``type``: a finite number (``integer``: a whole one) from ``lo`` to ``hi``
    (either end open with ``lo_open``/``hi_open``; None: unbounded on that side)."""

    def __init__(self, lo=None, hi=None, *, integer: bool = False, lo_open: bool = False, hi_open: bool = False,
                 why: str = ""):
        self.lo, self.hi, self.integer, self.lo_open, self.hi_open, self.why = lo, hi, integer, lo_open, hi_open, why
        self.__name__ = "whole number" if integer else "number"      # argparse's fallback message uses it
        self.option = "value"                                       # set by Parser when the option is added

    def range_text(self) -> str:
        kind = "a whole number" if self.integer else "a number"
        lo, hi = (None if b is None else _Shown(b) for b in self.bounds())
        if lo is not None and hi is not None:
            if not (self.lo_open or self.hi_open):
                text = f"{kind} from {lo:g} to {hi:g}"
            else:
                text = (f"{kind} {'greater than' if self.lo_open else 'at least'} {lo:g} and "
                        f"{'below' if self.hi_open else 'at most'} {hi:g}")
        elif lo is not None:
            text = f"{kind} greater than {lo:g}" if self.lo_open else f"{kind} of at least {lo:g}"
        elif hi is not None:
            text = f"{kind} below {hi:g}" if self.hi_open else f"{kind} of at most {hi:g}"
        else:
            text = f"a finite {kind[2:]}"
        return text + (f" ({self.why})" if self.why else "")

    def bounds(self):
        return (self.lo() if callable(self.lo) else self.lo), (self.hi() if callable(self.hi) else self.hi)

    def inside(self, v) -> bool:
        lo, hi = self.bounds()
        if isinstance(v, float) and not math.isfinite(v):
            return False
        if lo is not None and (v <= lo if self.lo_open else v < lo):
            return False
        return hi is None or (v < hi if self.hi_open else v <= hi)

    def __call__(self, text):
        try:
            value = int(text, 10) if self.integer else float(text)
        except (TypeError, ValueError):
            raise argparse.ArgumentTypeError(f"{MARK}{self.option} {text}: expected {self.range_text()}") from None
        if not self.inside(value):
            raise argparse.ArgumentTypeError(f"{MARK}{self.option} {text}: expected {self.range_text()}")
        return value


class _Shown(float):
    """A bound as the message shows it: whole numbers in full (4294967295, not 4.29e+09)."""

    def __format__(self, spec):
        return str(int(self)) if self == int(self) and abs(self) < 1e15 else format(float(self), spec)


class CfcOrWord(Number):
    """--cfc-model: a class in the CFC range, or one of ``words`` (same, none)."""

    def __init__(self, words, **kw):
        super().__init__(**kw)
        self.words = tuple(words)

    def range_text(self) -> str:
        return f"{super().range_text()}, or {' or '.join(self.words)}"

    def __call__(self, text):
        if str(text).strip().lower() in self.words:
            return str(text).strip().lower()
        return super().__call__(text)


def memory_bytes() -> int:
    """This machine's physical memory (bytes); 4 GB when it cannot be told."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, OSError, ValueError):
        return 4 << 30


def max_samples() -> int:
    """The most samples a study may hold: half this machine's memory at BYTES_PER_SAMPLE each."""
    return max(2, memory_bytes() // 2 // BYTES_PER_SAMPLE)


def samples_type(what: str = "samples") -> Number:
    gb = memory_bytes() / 2 ** 30
    return Number(2, max_samples, integer=True,
                  why=f"{what}; each holds about {BYTES_PER_SAMPLE // 1024} kB while the study runs, and the "
                      f"study may take half of the {gb:.3g} GB of memory here")


# cfc: the classes of SAE J211-1 and ISO 6487 are 60, 180, 600 and 1000; other classes up to
# 10 kHz are allowed (the filter is defined for any), below 1 the Butterworth design is singular
CFC = dict(lo=1, hi=10000, why="the standard classes are 60, 180, 600 and 1000")

SEED_MAX = 2 ** 32 - 1
ROLL = dict(lo=-3600, hi=3600, why="degrees")
SPEED = dict(lo=0, hi=500, lo_open=True, why="km/h")

SCHEMES = ("tcp", "tls", "ucx", "ws", "wss", "inproc")
_HOST_PORT = re.compile(r"^(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.\-]+):(\d{1,5})$")


def address_problem(address: str) -> str | None:
    """Why ``address`` is not one a Dask client connects to (None: it is): ``host:port`` or
    ``SCHEME://host:port`` with SCHEME one of Dask's transports, or ``inproc://...``."""
    text = str(address).strip()
    scheme, sep, rest = text.partition("://")
    if not sep:
        scheme, rest = "tcp", text
    if scheme.lower() not in SCHEMES:
        return f"the scheme {scheme + '://'!r} is not one of Dask's ({', '.join(s + '://' for s in SCHEMES)})"
    if scheme.lower() == "inproc":
        return None if rest else "inproc:// needs the scheduler's name after it"
    m = _HOST_PORT.match(rest)
    if m is None:
        return "expected HOST:PORT after the scheme, e.g. tcp://10.0.0.5:8786"
    if not 1 <= int(m.group(2)) <= 65535:
        return f"port {m.group(2)} is not from 1 to 65535"
    return None


def window_type(text):
    """argparse ``type`` of --window (compare.window: T0:T1 or all), refused while parsing."""
    from ..compare.window import parse_window       # here: a command without --window needs no compare

    try:
        return parse_window(text)
    except SheetsimError as exc:
        raise argparse.ArgumentTypeError(f"{MARK}{exc}") from None


WINDOW_HELP = ("the model times the errors are over: T0:T1 (s), or all for the whole test; default while the "
               "model applies (the run's model_valid = 1, up to first ground contact)")


def add_window_arg(p, default_help: str = WINDOW_HELP):
    p.add_argument("--window", type=window_type, metavar="T0:T1|all", help=default_help)


def scheduler_address(text):
    """argparse ``type`` of --scheduler."""
    problem = address_problem(text)
    if problem:
        raise argparse.ArgumentTypeError(f"{MARK}--scheduler {text!r}: not a Dask scheduler address; {problem}")
    return str(text).strip()
