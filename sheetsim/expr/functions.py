"""The one function table: per function, its Excel spelling and argument order, and the
Python callables the evaluator uses (scalar ``math`` for the row loop, numpy for arrays).

Adding a function means adding a row here; ``tests/test_functions.py`` walks every row
through both back ends and LibreOffice.  Only functions LibreOffice 7.4 and Excel
share are listed.
"""
from __future__ import annotations

import math
from functools import reduce
from dataclasses import dataclass
from typing import Callable

import numpy as np

from .exprerror import ExprError


@dataclass(frozen=True)
class FunctionSpec:
    name: str                      # our name (also the Excel name unless `excel` says otherwise)
    excel: str                     # Excel / LibreOffice spelling
    min_args: int
    max_args: int | None           # None: variadic
    arg_kind: str                  # "num", "bool", or "if" (bool, num, num)
    result_kind: str               # "num" or "bool"
    excel_order: tuple[int, ...] | None = None   # permutation of args for Excel; None = same
    scalar: Callable | None = None  # row-loop callable (math-module semantics)
    array: Callable | None = None   # numpy callable for batched evaluation
    note: str = ""                 # where Excel differs from the obvious


FUNCTIONS: dict[str, FunctionSpec] = {
    f.name: f
    for f in [
        # IF is lazy in both back ends: the Python printer emits `a if c else b`; the dead
        # branch may be an error in Excel (e.g. SQRT of a negative) and that is harmless.
        FunctionSpec("IF", "IF", 3, 3, "if", "num", note="lazy: dead branch not evaluated"),
        FunctionSpec("AND", "AND", 1, None, "bool", "bool", array=lambda *a: reduce(np.logical_and, a)),
        FunctionSpec("OR", "OR", 1, None, "bool", "bool", array=lambda *a: reduce(np.logical_or, a)),
        FunctionSpec("NOT", "NOT", 1, 1, "bool", "bool", array=np.logical_not),
        FunctionSpec("MIN", "MIN", 1, None, "num", "num", scalar=lambda *a: min(a), array=lambda *a: reduce(np.minimum, a),
                     note="per cell: np.minimum, never np.min"),
        FunctionSpec("MAX", "MAX", 1, None, "num", "num", scalar=lambda *a: max(a), array=lambda *a: reduce(np.maximum, a)),
        FunctionSpec("ABS", "ABS", 1, 1, "num", "num", scalar=abs, array=np.abs),
        FunctionSpec("SQRT", "SQRT", 1, 1, "num", "num", scalar=math.sqrt, array=np.sqrt,
                     note="negative argument is an error (Err:502 / #NUM!)"),
        FunctionSpec("PI", "PI", 0, 0, "num", "num", scalar=lambda: math.pi, array=lambda: np.pi,
                     note="a constant written as a function, so no literal is rounded on save"),
        FunctionSpec("SIN", "SIN", 1, 1, "num", "num", scalar=math.sin, array=np.sin),
        FunctionSpec("COS", "COS", 1, 1, "num", "num", scalar=math.cos, array=np.cos),
        FunctionSpec("ATAN2", "ATAN2", 2, 2, "num", "num", excel_order=(1, 0),
                     scalar=math.atan2, array=np.arctan2,
                     note="Excel ATAN2(x, y) = atan2(y, x); ours is atan2(y, x)"),
    ]
}


def check_call(name: str, args) -> str:
    """Validate a call against the table; return the result kind."""
    spec = FUNCTIONS.get(name)
    if spec is None:
        raise ExprError(f"unknown function {name}; known: {', '.join(sorted(FUNCTIONS))}")
    n = len(args)
    if n < spec.min_args or (spec.max_args is not None and n > spec.max_args):
        raise ExprError(f"{name} takes {spec.min_args}..{spec.max_args or 'many'} arguments, got {n}")
    kinds = ["bool", "num", "num"] if spec.arg_kind == "if" else [spec.arg_kind] * n
    for i, (arg, kind) in enumerate(zip(args, kinds), 1):
        if getattr(arg, "kind", None) != kind:
            want = "a number" if kind == "num" else "a condition"
            raise ExprError(f"{name} argument {i} must be {want}, got {arg!r}")
    return spec.result_kind
