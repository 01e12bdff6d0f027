"""LLVM back end: the row loop as LLVM IR, straight from the expression tree (llvmlite
builds the text; ``engine.jit`` compiles it); ``to_llvm_lanes`` emits the batch kernel
with this module's emitter, several variants in a vector's lanes.

Every value is a double, so there is nothing to infer: the IR is emitted in one pass and
LLVM compiles it in seconds (compiling the generated Python took a minute).  The
functions mean exactly what ``to_python.loop_source`` and ``kernel_source`` generate,
operation for operation, so the numbers are the Python engine's to the bit:
- comparisons are ordered (NaN compares false) but ``<>``, which is unordered (NaN <> x);
- IF branches (blocks and a phi, never a select: the untaken branch may index a table out
  of range); AND and OR evaluate every argument, as Python's ``&`` and ``|``;
- MIN and MAX are Python's (the first argument kept unless a later one is strictly
  smaller / larger); ABS and SQRT are exact in IEEE arithmetic; SIN, COS, ATAN2 and ``^``
  call the C library's sin, cos, atan2 and pow, as Python's math module does, under names
  LLVM does not know (``LIBM``), so it neither folds nor rewrites them;
- a division by zero gives inf or NaN (numpy's error model; the Python engine
  raises, and a run's caller refuses a non-finite value either way);
- no fast-math flags and no contraction: every operation is rounded as Python rounds it.
"""
from __future__ import annotations

import importlib
import math
import os
from functools import cached_property

from .nodes import BinOp, Col, Compare, Const, Expr, ExprError, Func, Match, Neg, Param, TableAt, TableRows, walk


class _Module:
    """A module imported at the first name read from it."""

    def __init__(self, name: str):
        self._name = name

    def __getattr__(self, attr):
        value = getattr(importlib.import_module(self._name), attr)
        setattr(self, attr, value)              # read once
        return value


class _Types:
    """The IR types every function here uses, made at the first read."""

    F64 = cached_property(lambda self: ir.DoubleType())
    I64 = cached_property(lambda self: ir.IntType(64))
    I32 = cached_property(lambda self: ir.IntType(32))
    I1 = cached_property(lambda self: ir.IntType(1))
    PF64 = cached_property(lambda self: self.F64.as_pointer())
    PI64 = cached_property(lambda self: self.I64.as_pointer())


# llvmlite is imported when the first IR is built, to compile a loop: importing the engine
# (every command's start) loads none of it
ir = _Module("llvmlite.ir")
IRT = _Types()
# the C library's functions, by the names the JIT maps to their addresses (engine.jit)
LIBM = {"SIN": ("sin", 1), "COS": ("cos", 1), "ATAN2": ("atan2", 2), "^": ("pow", 2)}
# glibc's sincos(x) is its sin(x) and cos(x) to the bit (its own code, one range reduction:
# 40 % cheaper than the two; tests/test_llvm_sincos.py holds it to them): a column SIN(c) and
# a column COS(c) of the same column c are one call, where the C library is glibc
SINCOS = "sincos"


def _glibc() -> bool:
    try:
        return (os.confstr("CS_GNU_LIBC_VERSION") or "").startswith("glibc")
    except (AttributeError, ValueError, OSError):      # no confstr (Windows), or not that name
        return False


PAIRED_TRIG = _glibc()
_ORDERED = {"<": "<", "<=": "<=", ">": ">", ">=": ">=", "=": "=="}
_ARITH = {"+": "fadd", "-": "fsub", "*": "fmul", "/": "fdiv"}


def libm_symbol(name: str) -> str:
    return f"sheetsim_libm_{name}"


def loop_ir(columns, order, params, tables) -> str:
    """IR of ``void rows(double* P, double** T, i64* Tn, double* out, i64 n_rows,
    i64 n_columns)``: ``out`` (row-major) filled row by row, as ``loop_source``'s rows."""
    module, fn = _module("rows", [IRT.PF64, IRT.PF64.as_pointer(), IRT.PI64, IRT.PF64, IRT.I64, IRT.I64])
    P, T, Tn, out, n_rows, n_cols = fn.args
    e = _Emitter(module, fn, columns, order, tables)
    e.load_tables(T, Tn)
    e.params = {p: e.b.load(e.b.gep(P, [ir.Constant(IRT.I64, i)])) for i, p in enumerate(params)}
    position = {c.name: k for k, c in enumerate(columns)}

    def store(v, i):
        base = e.b.mul(i, n_cols)
        for name, k in position.items():
            e.b.store(v[name], e.b.gep(out, [e.b.add(base, ir.Constant(IRT.I64, k))]))

    v = e.row(True)
    store(v, ir.Constant(IRT.I64, 0))
    e.keep_lagged(v)
    with e.counted_loop(ir.Constant(IRT.I64, 1), lambda i: e.b.icmp_signed("<", i, n_rows)) as i:
        v = e.row(False)
        store(v, i)
        e.keep_lagged(v)
    return e.done()


def _module(name, arg_types):
    module = ir.Module(name=f"sheetsim_{name}")
    module.triple = ""                       # the JIT's target machine sets it
    fn = ir.Function(module, ir.FunctionType(ir.VoidType(), arg_types), name=name)
    for arg in fn.args:
        if isinstance(arg.type, ir.PointerType):
            arg.add_attribute("noalias")      # numpy arrays of their own
    fn.append_basic_block("entry")
    return module, fn


def constant(ty, x):
    """x as a constant of ``ty``: a double, or the same double in every lane of a vector."""
    return ir.Constant(ty, [x] * ty.count if isinstance(ty, ir.VectorType) else x)


def _intrinsic(b, name, *args, result=None):
    """A call of the LLVM intrinsic ``name`` overloaded on its arguments' type (and on
    ``result``'s when that differs): ``llvm.fabs.f64``, ``llvm.fabs.v4f64``, ..."""
    ty = args[0].type
    types = [result, ty] if result is not None else [ty]
    full = ".".join([name] + [_suffix(t) for t in types])
    fn = b.module.globals.get(full) or ir.Function(b.module, ir.FunctionType(result or ty, [ty] * len(args)),
                                                   name=full)
    return b.call(fn, args)


def _suffix(ty):
    if isinstance(ty, ir.VectorType):
        return f"v{ty.count}{_suffix(ty.element)}"
    return "f64" if ty == IRT.F64 else f"i{ty.width}"


class _Loop:
    """``for i in range(start, ...)`` as blocks: a header with the counter's phi, the body
    (whatever the ``with`` block emits), the exit block the builder is left at."""

    def __init__(self, e, start, test, exit_to):
        self.e, self.start, self.test, self.exit_to = e, start, test, exit_to

    def __enter__(self):
        b, fn = self.e.b, self.e.fn
        self.head = fn.append_basic_block("head")
        self.body = fn.append_basic_block("body")
        self.exit = self.exit_to or fn.append_basic_block("exit")
        before = b.block
        b.branch(self.head)
        b.position_at_end(self.head)
        self.i = b.phi(IRT.I64)
        self.i.add_incoming(self.start, before)
        b.cbranch(self.test(self.i), self.body, self.exit)
        b.position_at_end(self.body)
        return self.i

    def __exit__(self, *exc):
        if exc[0] is None:
            b = self.e.b
            self.i.add_incoming(b.add(self.i, ir.Constant(IRT.I64, 1)), b.block)
            b.branch(self.head)
            b.position_at_end(self.exit)
        return False


class _Emitter:
    def __init__(self, module, fn, columns, order, tables, ty=None):
        self.module, self.fn, self.columns, self.order = module, fn, columns, order
        self.ty = ty or IRT.F64                   # a value's type (lanes.Lanes: a vector of doubles)
        # the entry block holds the stack slots only (where mem2reg looks for them); the
        # code starts in the next block, branched to when the function is done
        self.allocas = ir.IRBuilder(fn.entry_basic_block)
        self.start = fn.append_basic_block("start")
        self.b = ir.IRBuilder(self.start)
        self.table_index = {key: i for i, key in enumerate(tables)}
        self.params = {}
        lagged = sorted({n.name for c in columns for e in (c.expr, c.init) if e is not None
                         for n in walk(e) if isinstance(n, Col) and n.lag})
        # the previous row's values live in stack slots LLVM turns into registers (mem2reg)
        self.lagged = {name: self.slot(self.ty) for name in lagged}
        for slot in self.lagged.values():
            self.b.store(self.const(math.nan), slot)
        self._match = None
        self.trig_pairs = _trig_pairs(columns, order) if PAIRED_TRIG else {}
        self._sincos_slots = None

    def slot(self, ty):
        return self.allocas.alloca(ty)

    def const(self, x):
        return constant(self.ty, x)

    def done(self) -> str:
        self.b.ret_void()
        self.allocas.branch(self.start)
        return str(self.module)

    def load_tables(self, T, Tn):
        b = self.b
        self.tables = [(b.load(b.gep(T, [ir.Constant(IRT.I64, i)])), b.load(b.gep(Tn, [ir.Constant(IRT.I64, i)])))
                       for i in range(len(self.table_index))]

    def when(self, cond, make, otherwise, ty):
        """``make()`` computed in a block of its own only where ``cond`` (an i1) holds, else
        ``otherwise``; the builder is left after the join, where the phi gives the value."""
        b = self.b
        run, skip, join = (self.fn.append_basic_block(x) for x in ("when", "otherwise", "joined"))
        b.cbranch(cond, run, skip)
        b.position_at_end(run)
        value = make()
        run_end = b.block
        b.branch(join)
        b.position_at_end(skip)
        b.branch(join)
        b.position_at_end(join)
        phi = b.phi(ty)
        phi.add_incoming(value, run_end)
        phi.add_incoming(otherwise, skip)
        return phi

    def counted_loop(self, start, test, exit_to=None):
        return _Loop(self, start, test, exit_to)

    def row(self, first: bool, after=None) -> dict:
        """One row's values by column name, in evaluation order (then ``after(values)``)."""
        self.prev = {name: self.b.load(slot) for name, slot in self.lagged.items()}
        self.begin_row(first)
        v, paired = {}, {}
        for k in self.order:
            c = self.columns[k]
            if c.name in paired:                # its partner's sincos gave it
                v[c.name] = paired.pop(c.name)
            elif c.name in self.trig_pairs:
                partner, is_sin = self.trig_pairs[c.name]
                sin, cos = self.sincos(self.expr(c.expr.args[0], v))
                v[c.name], paired[partner] = (sin, cos) if is_sin else (cos, sin)
            else:
                v[c.name] = self.expr(c.init if (first and c.init is not None) else c.expr, v)
            self.computed(c.name, v[c.name])
        if after is not None:
            after(v)
        return v

    def begin_row(self, first: bool):
        """Called before a row's columns (the lanes' kernel starts its finiteness test)."""

    def computed(self, name: str, value):
        """Called with each column's value as the row computes it."""

    def keep_lagged(self, v):
        for name, slot in self.lagged.items():
            self.b.store(v[name], slot)

    def table(self, table, field):
        key = (table, field)
        if key not in self.table_index:
            raise ExprError(f"unknown table column {table}.{field}")
        return self.tables[self.table_index[key]]

    def expr(self, node: Expr, v: dict):
        b = self.b
        if isinstance(node, Const):
            if not math.isfinite(node.value):
                raise ExprError(f"{node.value} cannot be evaluated as a constant")
            return self.const(float(node.value))
        if isinstance(node, Param):
            return self.params[node.name]
        if isinstance(node, Col):
            return self.prev[node.name] if node.lag else v[node.name]
        if isinstance(node, Neg):
            return b.fneg(self.expr(node.operand, v))
        if isinstance(node, BinOp):
            left, right = self.expr(node.left, v), self.expr(node.right, v)
            if node.op == "^":
                return self.libm("^", left, right)
            return getattr(b, _ARITH[node.op])(left, right)
        if isinstance(node, Compare):
            left, right = self.expr(node.left, v), self.expr(node.right, v)
            if node.op == "<>":
                return b.fcmp_unordered("!=", left, right)
            return b.fcmp_ordered(_ORDERED[node.op], left, right)
        if isinstance(node, Func):
            return self.func(node, v)
        if isinstance(node, Match):
            key, n = self.table(node.table, node.key)
            return b.call(self.match_fn(), [key, n, self.expr(node.x, v)])
        if isinstance(node, TableAt):
            data, n = self.table(node.table, node.field)
            index = b.sub(b.fptosi(self.expr(node.index, v), IRT.I64), ir.Constant(IRT.I64, 1))
            # a negative index counts from the end, as in Python
            index = b.select(b.icmp_signed("<", index, ir.Constant(IRT.I64, 0)), b.add(index, n), index)
            return b.load(b.gep(data, [index]))
        if isinstance(node, TableRows):
            return b.sitofp(self.table(node.table, node.field)[1], IRT.F64)
        raise ExprError(f"the LLVM back end cannot express {type(node).__name__}: {node!r}")

    def func(self, node: Func, v: dict):
        b, a, name = self.b, node.args, node.name
        if name == "IF":
            cond = self.expr(a[0], v)
            then, other, merge = (self.fn.append_basic_block(x) for x in ("then", "else", "endif"))
            b.cbranch(cond, then, other)
            results = []
            for block, arg in ((then, a[1]), (other, a[2])):
                b.position_at_end(block)
                results.append((self.expr(arg, v), b.block))
                b.branch(merge)
            b.position_at_end(merge)
            phi = b.phi(IRT.F64)
            for value, block in results:
                phi.add_incoming(value, block)
            return phi
        if name in ("AND", "OR"):
            values = [self.expr(x, v) for x in a]
            acc = values[0]
            for x in values[1:]:
                acc = b.and_(acc, x) if name == "AND" else b.or_(acc, x)
            return acc
        if name == "NOT":
            return b.not_(self.expr(a[0], v))
        if name in ("MIN", "MAX"):
            # Python's min/max: a later argument replaces the one kept only when strictly
            # smaller (larger), so NaN and ties behave as the Python engine's
            values = [self.expr(x, v) for x in a]
            acc = values[0]
            for x in values[1:]:
                acc = b.select(b.fcmp_ordered("<" if name == "MIN" else ">", x, acc), x, acc)
            return acc
        if name == "ABS":
            return _intrinsic(b, "llvm.fabs", self.expr(a[0], v))
        if name == "SQRT":
            return _intrinsic(b, "llvm.sqrt", self.expr(a[0], v))
        if name == "PI":
            return self.const(math.pi)
        if name in LIBM:
            return self.libm(name, *[self.expr(x, v) for x in a])
        raise ExprError(f"the LLVM back end has no form of {name}")

    def libm(self, name, *args):
        cname, arity = LIBM[name]
        symbol = libm_symbol(cname)
        fn = self.module.globals.get(symbol)
        if fn is None:
            fn = ir.Function(self.module, ir.FunctionType(IRT.F64, [IRT.F64] * arity), name=symbol)
            fn.attributes.add("nounwind")
        return self.b.call(fn, args)

    def sincos(self, x):
        """(sin x, cos x) of one call of the C library's sincos (``SINCOS``)."""
        symbol = libm_symbol(SINCOS)
        fn = self.module.globals.get(symbol)
        if fn is None:
            fn = ir.Function(self.module, ir.FunctionType(ir.VoidType(), [IRT.F64, IRT.PF64, IRT.PF64]), name=symbol)
            fn.attributes.add("nounwind")
        if self._sincos_slots is None:
            self._sincos_slots = (self.slot(IRT.F64), self.slot(IRT.F64))
        s, c = self._sincos_slots
        self.b.call(fn, [x, s, c])
        return self.b.load(s), self.b.load(c)

    def match_fn(self):
        """``_match(key, x)`` of the generated Python: x raised to key[0], the first i with
        key[i] > x (linear scan from 1), clamped to n - 1; as a double."""
        if self._match is not None:
            return self._match
        fn = ir.Function(self.module, ir.FunctionType(IRT.F64, [IRT.PF64, IRT.I64, IRT.F64]), name="sheetsim_match")
        fn.linkage = "internal"
        key, n, x = fn.args
        entry, head, test, step, done = (fn.append_basic_block(x) for x in ("entry", "head", "test", "step", "done"))
        b = ir.IRBuilder(entry)
        k0 = b.load(key)
        x1 = b.select(b.fcmp_ordered("<", x, k0), k0, x)
        b.branch(head)
        b.position_at_end(head)
        i = b.phi(IRT.I64)
        i.add_incoming(ir.Constant(IRT.I64, 1), entry)
        b.cbranch(b.icmp_signed("<", i, n), test, done)
        b.position_at_end(test)
        b.cbranch(b.fcmp_ordered("<=", b.load(b.gep(key, [i])), x1), step, done)
        b.position_at_end(step)
        i.add_incoming(b.add(i, ir.Constant(IRT.I64, 1)), step)
        b.branch(head)
        b.position_at_end(done)
        last = b.sub(n, ir.Constant(IRT.I64, 1))
        b.ret(b.sitofp(b.select(b.icmp_signed("<", last, i), last, i), IRT.F64))
        self._match = fn
        return fn


def _trig_pairs(columns, order) -> dict:
    """{column: (its partner, whether it is the SIN)} for each column SIN(c) with a column
    COS(c) of the same column c, neither with a first-row formula of its own (whole columns:
    computed at the row's top level, so the first of the two dominates the second)."""
    found = {}
    for k in order:
        c = columns[k]
        e = c.expr
        if (c.init is None and isinstance(e, Func) and e.name in ("SIN", "COS") and isinstance(e.args[0], Col)):
            found.setdefault((e.args[0].name, e.args[0].lag), {})[e.name] = c.name
    pairs = {}
    for both in found.values():
        if len(both) == 2:
            pairs[both["SIN"]] = (both["COS"], True)
            pairs[both["COS"]] = (both["SIN"], False)
    return pairs
