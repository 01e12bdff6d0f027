"""Which engine runs a model's row loop: answer at once, compile only where it pays.

Both engines run the same loop, generated from the same expression tree, and give the same
numbers bit for bit (a test checks it).  The plain-Python loop (``expr.to_python``) is ready
at once and takes about a quarter of a second for a 1.5 s run; the compiled loop (LLVM IR
from ``expr.to_llvm``, compiled by ``engine.jit``) takes ~1 ms but costs a few seconds to
compile the first time on a machine (its on-disk cache makes later processes load it in a
moment).

``engine="auto"`` (the default everywhere) therefore takes:
- the compiled loop when it is compiled in this process or cached on disk;
- else compiles it now, with a one-line notice on stderr, when the work ahead is worth
  it: the runs a caller announces (a batch, a study, a tuning) or the Python time this
  process has already spent on the model, at the Python engine's speed, exceed the
  compile time;
- else the Python loop.
``engine="compiled"`` or ``"python"`` forces one; so does the environment
variable ``SHEETSIM_ENGINE``, which wins over ``auto``.

A loop is specialised on the run's switches (``switches_of``): the inputs that choose a
law or an extension (rule switch, choice or side) and the derived values resting on them
alone are fixed to their numbers, the comparisons of other inputs alone (``rr_coefficient >
0``: rolling resistance on or off) to their outcomes, and the branches they rule out are
removed (``expr.fold``), and the batch kernel computes only the columns its summary rests
on, so each compiles faster and runs no work an extension that is off would throw away;
each set of switches is its own loop (and cache entry), every value the same to the bit as
the generic loop's.
"""
from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field, replace
from functools import cached_property, lru_cache

import numpy as np

from ..expr import Col, Const, If, Match, Param, TableAt, TableRows, walk
from ..expr.fold import fold
from ..expr.nodes import Compare
from ..expr.to_llvm import loop_ir
from ..expr.to_llvm_lanes import WIDTH, kernel_ir
from ..expr.to_python import cache_dir, kernel_source, loop_source, python_function
from ..model import Model, model_of
from ..params import PARAMS
from ..params.schema import PARAM_BY_NAME
from .choice import PYTHON_SECONDS_PER_ROW, compile_estimate, resolve, save_compile_time
from .derived import derived_code, derived_env, model_derived_code
from .jit import jit_cached, jit_function
from .summary import summary_columns

SWITCH_RULES = ("switch", "choice", "side")
# the loops compiled in this process after a notice: a study compiles several (its batch
# kernel, the bands' recording kernel, a row loop), and one line says so for all of them
_NOTICED: list = []


@dataclass(eq=False)
class Loops:
    """A model's loop in both engines (the compiled one built when first wanted) and the
    quantities every call needs (parameter order, table order, derived-value code)."""

    model: Model
    switches: tuple                 # ((name or comparison, value or 1/0), ...) it is specialised on; () generic
    columns: list                   # the model's columns with those values folded in
    source: str
    param_names: tuple[str, ...]
    tables: tuple[tuple[str, str], ...]
    derived_code: object
    python: object
    compiled: object = None         # the compiled engine's rows (engine.jit.Rows)
    python_seconds: float = 0.0     # spent in the Python loop in this process
    python_rows_run: int = 0
    compiled_here: list = field(default_factory=list)   # seconds of each compile in this process
    _kernel: dict = field(default_factory=dict)         # the batch kernel: source, python, compiled
    _recording: dict = field(default_factory=dict)      # record -> a kernel also keeping those columns

    @property
    def input_names(self) -> tuple[str, ...]:
        """The inputs, in the order of ``param_names`` (which then has the derived values)."""
        return self.param_names[:len(PARAMS)]

    def kernel(self, engine: str = "auto", runs: int = 1, rows: int = 1501, record: tuple = ()):
        """The batch kernel ``summaries(PM, R, T, S, status, O=None)`` (every variant in one
        call, the summary only; PM the inputs, ``input_names``, one row per variant), by the
        same rule as ``rows``; it is compiled on its own.  ``record``: columns it also keeps
        row by row in O, up to each run's end (a kernel of its own)."""
        k = self._recording.setdefault(tuple(record), {}) if record else self._kernel
        if not k:
            m = self.model
            items = [(it.kind, it.flag, it.value) for it in m.summary]
            columns, order = _summary_closure(self.columns, m, record)
            # the kernel takes the inputs and computes the derived values itself, per variant
            derived = [(d.name, d.expr) for d in m.derived]
            args = (columns, order, list(self.input_names), list(self.tables), items)
            stop, record = m.summary_final_when_zero, list(record)
            k["source"] = kernel_source(*args, stop=stop, derived=derived, record=record)
            k["ir"] = lambda: kernel_ir(*args, stop=stop, derived=derived, record=record)
            k["python"], k["compiled"] = _python_kernel(k["source"]), None
        engine = resolve(engine)
        if engine == "python":
            return k["python"]
        if k["compiled"] is not None:
            return k["compiled"]
        cached = jit_cached("summaries", k["source"], lanes=WIDTH)
        if not (engine == "compiled" or cached or runs * rows * PYTHON_SECONDS_PER_ROW > compile_estimate()):
            return k["python"]
        k["compiled"] = self._compile("summaries", k["source"], k["ir"], cached, "batch kernel", lanes=WIDTH)
        k["compiled"].recorded = len(record)      # its O is checked: the compiled code writes blind
        return k["compiled"]

    def rows(self, engine: str = "auto", runs: int = 1, rows: int = 1501):
        """The ``rows(P, T, out)`` function to use for ``runs`` runs of ``rows`` rows."""
        engine = resolve(engine)
        if engine == "python":
            return self.python
        if self.compiled is not None:
            return self.compiled
        if engine == "compiled" or self._worth_compiling(runs, rows):
            return self._load_compiled()
        return self.python

    def run(self, rows_fn, p_vec, t_arrays, out):
        """Call a rows function; time the Python engine, whose cost decides when to compile.
        Should the Python loop raise (a square root of a negative number, say), the run is
        made again over IEEE_MATH, which gives NaN and inf there as the compiled loop does."""
        if rows_fn is not self.python:
            return rows_fn(p_vec, t_arrays, out)
        start = time.perf_counter()
        try:
            with np.errstate(all="ignore"):        # a division by zero is inf, found by the caller
                try:
                    return rows_fn(p_vec, t_arrays, out)
                except ARITHMETIC_ERRORS:
                    return self.python_ieee(p_vec, t_arrays, out)
        finally:
            self.python_seconds += time.perf_counter() - start
            self.python_rows_run += out.shape[0]

    @cached_property
    def python_ieee(self):
        return python_function(self.source, ieee=True)

    @cached_property
    def core(self) -> np.ndarray:
        """The indices (ascending) of the columns the state, the events and the summary rest
        on: where a run breaks down (engine.breakdown), and all the batch kernel computes."""
        names = {c.name for c in _summary_closure(self.columns, self.model)[0]}
        return np.array([k for k, c in enumerate(self.columns) if c.name in names], dtype=np.int64)

    def _worth_compiling(self, runs: int, rows: int) -> bool:
        if jit_cached("rows", self.source):
            return True
        per_row = (self.python_seconds / self.python_rows_run) if self.python_rows_run else PYTHON_SECONDS_PER_ROW
        return self.python_seconds + runs * rows * per_row > compile_estimate()

    def _load_compiled(self):
        args = (self.columns, self.model.order, list(self.param_names), list(self.tables))
        self.compiled = self._compile("rows", self.source, lambda: loop_ir(*args), jit_cached("rows", self.source),
                                      "row loop")
        return self.compiled

    def _compile(self, name: str, source: str, make_ir, cached: bool, what: str, lanes: int = 1):
        """The compiled function: loaded when cached, else compiled, the first compile in a
        process with a one-line notice that stands for the later ones; the compile time is
        kept as the next estimate.  The cache is keyed by the Python source (the same tree's
        other form), so checking it needs no IR."""
        if not cached:
            if not _NOTICED:
                print(f"sheetsim: compiling the {what} and any other loop this run needs, once for this model on "
                      f"this machine (about {compile_estimate():.0f} s each; cached in {cache_dir()})",
                      file=sys.stderr, flush=True)
            _NOTICED.append(what)
        start = time.perf_counter()
        fn, compiled_now = jit_function(name, source, make_ir, lanes=lanes)
        seconds = time.perf_counter() - start
        if compiled_now:
            self.compiled_here.append(seconds)
            save_compile_time(seconds)
        return fn


@lru_cache(maxsize=None)
def loops_for(model: Model, switches: tuple = ()) -> Loops:
    """The loops of ``model`` specialised on ``switches`` (``switches_of``; () generic)."""
    tables = tuple((t, f) for t, fields in model.tables.items() for f in fields)
    param_names = tuple(p.name for p in PARAMS) + tuple(d.name for d in model.derived)
    columns = model.columns
    if switches:
        values = dict(switches)
        outcomes = {text: values.pop(text) == 1.0 for text in _comparisons(model) if text in values}
        decided = {node: outcomes[text] for text in outcomes for node in _comparisons(model)[text]}
        columns = [replace(c, expr=fold(c.expr, values, decided),
                           init=None if c.init is None else fold(c.init, values, decided)) for c in model.columns]
    source = loop_source(columns, model.order, list(param_names), list(tables))
    return Loops(model, switches, columns, source, param_names, tables, model_derived_code(model),
                 _python_rows(source))


def loops_of(params, model: Model | None = None, varied=()) -> Loops:
    """The loops a run of ``params`` uses (a batch varying ``varied`` over it: those names
    stay parameters)."""
    model = model or model_of(params)
    return loops_for(model, switches_of(params, model, varied))


def switches_of(params, model: Model, varied=()) -> tuple:
    """The values a loop for ``params`` may be specialised on: each input whose rule is a
    switch, a choice or the ramp side, and each derived value that rests on such inputs
    alone (no table: editing a table needs no new loop), less the names ``varied`` (and
    what rests on them); then the outcome (1 or 0) of each comparison of other inputs alone,
    by its text: ``rr_coefficient > 0`` decides whether rolling resistance is on, and a loop
    for each outcome serves every value (one loop per value would compile for each)."""
    inputs, derived, code, comparisons = _switch_plan(model, frozenset(varied))
    values = {n: params.values[n] for n in inputs}
    exec(code, derived_env(), {"P": values, "T": {}})
    decided = []
    for text, node in comparisons:
        outcome = fold(If(node, 1, 0), {n: float(params.values[n]) for n in _names(node)})
        if isinstance(outcome, Const):          # else (a division by 0, say) it stays a comparison
            decided.append((text, outcome.value))
    return tuple((n, float(values[n])) for n in inputs + derived) + tuple(decided)


@lru_cache(maxsize=None)
def _switch_plan(model: Model, varied: frozenset):
    """(inputs, derived names, code computing those derived values from the inputs,
    ((text, a node), ...) of the comparisons of inputs alone that are not all fixed, none varied)."""
    inputs = tuple(n for n in _switch_inputs() if n not in varied)
    chosen, derived = set(inputs), []
    for d in model.derived:
        nodes = list(walk(d.expr))
        params = [n.name for n in nodes if isinstance(n, Param)]
        if (params and all(n in chosen for n in params)
                and not any(isinstance(n, (TableAt, Match, TableRows, Col)) for n in nodes)):
            chosen.add(d.name)
            derived.append(d)
    comparisons = tuple((text, nodes[0]) for text, nodes in sorted(_comparisons(model).items())
                        if not _names(nodes[0]) & varied and not _names(nodes[0]) <= chosen)
    return inputs, tuple(d.name for d in derived), derived_code(derived, "switches"), comparisons


@lru_cache(maxsize=None)
def _comparisons(model: Model) -> dict:
    """{text: its nodes} of the model's comparisons of inputs alone (no column, no table, no
    derived value), in its columns and their initial values."""
    found = {}
    for c in model.columns:
        for e in (c.expr, c.init):
            for n in walk(e) if e is not None else ():
                if isinstance(n, Compare) and _inputs_alone(n):
                    found.setdefault(repr(n), []).append(n)
    return {text: tuple(nodes) for text, nodes in found.items()}


def _inputs_alone(node) -> bool:
    nodes = list(walk(node))
    return (not any(isinstance(n, (TableAt, Match, TableRows, Col)) for n in nodes)
            and all(n.name in PARAM_BY_NAME for n in nodes if isinstance(n, Param)))


def _names(node) -> set:
    return {n.name for n in walk(node) if isinstance(n, Param)}


@lru_cache(maxsize=None)
def _switch_inputs() -> tuple[str, ...]:
    return tuple(p.name for p in PARAMS if PARAM_BY_NAME[p.name].rule in SWITCH_RULES)


def _summary_closure(columns, model: Model, record=()):
    """The columns the summary (and the early stop, and those recorded) rest on, this row or
    the previous, in the model's evaluation order: the batch kernel stores no other rows."""
    by_name = {c.name: c for c in columns}
    need = set(summary_columns(model)) | set(record)
    if model.summary_final_when_zero:
        need.add(model.summary_final_when_zero)
    stack = list(need)
    while stack:
        c = by_name[stack.pop()]
        for e in (c.expr, c.init):
            for n in walk(e) if e is not None else ():
                if isinstance(n, Col) and n.name not in need:
                    need.add(n.name)
                    stack.append(n.name)
    keep = [i for i, c in enumerate(columns) if c.name in need]
    position = {i: k for k, i in enumerate(keep)}
    return [columns[i] for i in keep], [position[i] for i in model.order if i in position]


# what Python's math and float operations raise where the C library gives NaN or inf
ARITHMETIC_ERRORS = (ValueError, OverflowError, ZeroDivisionError)


def _python_rows(source: str):
    """The Python row loop of ``source``, compiled at its first call: a run on the compiled
    engine never calls it (compiling the generated Python takes 50-70 ms)."""
    plain = None

    def rows(P, T, out):
        nonlocal plain
        plain = plain or python_function(source)
        return plain(P, T, out)
    return rows


def _python_kernel(source: str):
    """The Python batch kernel, compiled at its first call (as ``_python_rows``); should it
    raise, it is run again over IEEE_MATH (as ``Loops.run``), so its statuses are the
    compiled kernel's."""
    plain, ieee = None, None

    def summaries(PM, R, T, S, status, O=None):
        nonlocal plain, ieee
        plain = plain or python_function(source, "summaries")
        with np.errstate(all="ignore"):
            try:
                return plain(PM, R, T, S, status, O)
            except ARITHMETIC_ERRORS:
                ieee = ieee or python_function(source, "summaries", ieee=True)
                return ieee(PM, R, T, S, status, O)
    return summaries


def prepare(params, runs: int, rows: int, engine: str = "auto"):
    """Announce ``runs`` runs of ``params`` ahead (a study, a tuning): compiles now if that pays."""
    return loops_of(params).rows(engine, runs, rows)


