"""The batch kernel of the LLVM back end with several variants in a vector's lanes.

Every variant of a batch runs the same columns, so ``width`` of them (4: an AVX2 register
of doubles) are stepped together, each value a vector of one double per variant.  The
arithmetic is ``to_llvm``'s lane by lane, so every lane is the Python kernel's
(``to_python.kernel_source``) variant to the bit; what differs from one variant at a time
is how a lane leaves the others alone:
- an IF computes the branch each live lane needs and selects lane by lane; a branch of any
  size is skipped when no live lane needs it (a branch and a mask test), a small one is
  always computed (cheaper than the test);
- so a branch may be computed for a lane that does not take it: a table index is then
  saturated and clamped into the table (``llvm.fptosi.sat``: no poison from NaN), and the
  value read is thrown away;
- SIN, COS, ATAN2 and ``^`` are the scalar calls, lane by lane; MATCH scans the key
  column once for all lanes, each lane's count stopping where the scalar scan stops;
- the finiteness test looks at the columns ``expr.finite`` says it must, each as the row
  computes it (x * 0 added to a running total: 0 while every value is finite, NaN from the
  first that is not), so no value is kept alive to the row's end for the test;
- a lane whose run has ended (its rows done, a value not finite, the early stop) is no
  longer recorded and its previous row is kept, so it repeats a row it has computed; the
  group of ``width`` ends when every lane has.
A batch is padded to a whole number of groups by its caller (``engine.jit``).
"""
from __future__ import annotations

import math

from .finite import checked_columns
from .nodes import Func, Match, TableAt, TableRows, walk
from .to_llvm import IRT, LIBM, _Emitter, _intrinsic, _module, constant, ir

# a branch of at most this many nodes, with no call and no table read, is computed for
# every lane without a test (the mask test and branch cost about as much); in the
# convertible's kernel 7 of 186 IF sides are larger (the contact forces: skipped while no
# lane touches), and testing those ran it 7-14 % faster, timed against no test in one
# process (30-150 nodes gave 4-11 %)
SMALL_BRANCH = 50
WIDTH = 4
# running totals of the finiteness test (1 makes one long chain of dependent adds; 4 held
# more registers than they saved: 2 was fastest, timed against 1 and 4 in one process)
CHECK_CHAINS = 2


def kernel_ir(columns, order, params, tables, items, stop: str | None = None, derived=(), record=(),
              width: int = WIDTH) -> str:
    """IR of ``void summaries(double* PM, i64 n_variants, i64 n_params, i64* R, double** T,
    i64* Tn, double* S, i64 n_items, i64* status, double* O, i64 n_rows)``:
    ``to_python.kernel_source``'s summaries (PM, S and O row-major; O variants x n_rows x
    len(record)), n_variants a multiple of ``width``."""
    module, fn = _module("summaries", [IRT.PF64, IRT.I64, IRT.I64, IRT.PI64, IRT.PF64.as_pointer(), IRT.PI64, IRT.PF64,
                                       IRT.I64, IRT.PI64, IRT.PF64, IRT.I64])
    PM, n_var, n_par, R, T, Tn, S, n_items, status, O, O_rows = fn.args
    e = Lanes(module, fn, columns, order, tables, width)
    e.load_tables(T, Tn)
    b = e.b
    VI64 = ir.VectorType(IRT.I64, width)
    firsts = [k for k, (kind, _, _) in enumerate(items) if kind != "last"]
    s_slot = {k: e.slot(e.ty) for k in firsts}
    f_slot = {k: e.slot(e.mask_ty) for k in firsts}
    last_slot = {k: e.slot(e.ty) for k, (kind, _, _) in enumerate(items) if kind == "last"}
    active_slot, status_slot = e.slot(e.mask_ty), e.slot(VI64)
    every = constant(e.mask_ty, 1)
    n_groups = b.sdiv(n_var, ir.Constant(IRT.I64, width))
    with e.counted_loop(ir.Constant(IRT.I64, 0), lambda g: b.icmp_signed("<", g, n_groups)) as g:
        j = b.mul(g, ir.Constant(IRT.I64, width))
        lanes = [b.add(j, ir.Constant(IRT.I64, lane)) for lane in range(width)]
        e.params = {p: e.gather([b.load(b.gep(PM, [b.add(b.mul(x, n_par), ir.Constant(IRT.I64, i))])) for x in lanes])
                    for i, p in enumerate(params)}
        e.live = every
        for name, expr in derived:
            e.params[name] = e.expr(expr, {})
        rows_of = e.gather([b.load(b.gep(R, [x])) for x in lanes], VI64)
        for k in firsts:
            b.store(e.const(math.nan), s_slot[k])
            b.store(constant(e.mask_ty, 0), f_slot[k])

        def keep_last(mask):
            def keep(v):
                for k, slot in last_slot.items():
                    b.store(b.select(mask, v[items[k][2]], b.load(slot)), slot)
            return keep

        def keep_rows(v, i, mask):
            """The recorded columns of row i, for each lane computing it (a branch a lane)."""
            if not record:
                return
            values = [e.lanes(v[name]) for name in record]
            for lane, x in enumerate(lanes):
                store, go_on = fn.append_basic_block("keep_row"), fn.append_basic_block("kept_row")
                b.cbranch(b.extract_element(mask, ir.Constant(IRT.I32, lane)), store, go_on)
                b.position_at_end(store)
                base = b.mul(b.add(b.mul(x, O_rows), i), ir.Constant(IRT.I64, len(record)))
                for k, lane_values in enumerate(values):
                    b.store(lane_values[lane], b.gep(O, [b.add(base, ir.Constant(IRT.I64, k))]))
                b.branch(go_on)
                b.position_at_end(go_on)

        def rises(v, mask):
            for k in firsts:
                _, flag_, value = items[k]
                done = b.load(f_slot[k])
                rises = b.and_(b.and_(mask, b.not_(done)), b.fcmp_ordered("==", v[flag_], e.const(1.0)))
                b.store(b.select(rises, v[value], b.load(s_slot[k])), s_slot[k])
                b.store(b.or_(done, rises), f_slot[k])

        v = e.row(True, keep_last(every))
        keep_rows(v, ir.Constant(IRT.I64, 0), every)
        finite = e.total_finite(v)
        b.store(b.select(finite, constant(VI64, 0), constant(VI64, 1)), status_slot)
        rises(v, every)
        e.keep_lagged(v)
        b.store(b.and_(finite, b.icmp_signed("<", constant(VI64, 1), rows_of)), active_slot)
        finish = fn.append_basic_block("group_done")
        with e.counted_loop(ir.Constant(IRT.I64, 1), lambda i: e.any(b.load(active_slot)), exit_to=finish) as i:
            active = e.live = b.load(active_slot)
            v = e.row(False, keep_last(active))
            keep_rows(v, i, active)
            finite = e.total_finite(v)
            next_i = e.splat(b.add(i, ir.Constant(IRT.I64, 1)), VI64)
            # a row past the window (stop falls to 0) ends the run before it is looked at: its
            # values count neither as a breakdown nor as an event (engine.breakdown)
            inside = b.and_(active, b.not_(b.fcmp_ordered("==", v[stop], e.const(0.0)))) if stop else active
            broke = b.and_(inside, b.not_(finite))
            b.store(b.select(broke, next_i, b.load(status_slot)), status_slot)
            ok = b.and_(inside, finite)
            rises(v, ok)
            b.store(b.and_(ok, b.icmp_signed("<", next_i, rows_of)), active_slot)
            # a lane that has ended keeps its previous row: it repeats a row it computed
            for name, slot in e.lagged.items():
                b.store(b.select(active, v[name], e.prev[name]), slot)
        b.position_at_end(finish)
        done_status = b.load(status_slot)
        for lane, x in enumerate(lanes):
            b.store(b.extract_element(done_status, ir.Constant(IRT.I32, lane)), b.gep(status, [x]))
            row_s = b.mul(x, n_items)
            for k in range(len(items)):
                value = b.load(last_slot[k] if k in last_slot else s_slot[k])
                b.store(b.extract_element(value, ir.Constant(IRT.I32, lane)),
                        b.gep(S, [b.add(row_s, ir.Constant(IRT.I64, k))]))
    return e.done()


class Lanes(_Emitter):
    """The emitter with every value a vector of ``width`` doubles (comparisons: of bits)."""

    def __init__(self, module, fn, columns, order, tables, width):
        self.width = width
        self.mask_ty = ir.VectorType(IRT.I1, width)
        self.live = constant(self.mask_ty, 1)      # the lanes whose values matter here
        super().__init__(module, fn, columns, order, tables, ir.VectorType(IRT.F64, width))
        self.checked = {first: checked_columns(columns, first) for first in (True, False)}

    def gather(self, scalars, ty=None):
        vec = ir.Constant(ty or self.ty, None)
        for lane, x in enumerate(scalars):
            vec = self.b.insert_element(vec, x, ir.Constant(IRT.I32, lane))
        return vec

    def splat(self, x, ty=None):
        return self.gather([x] * self.width, ty)

    def lanes(self, vec):
        return [self.b.extract_element(vec, ir.Constant(IRT.I32, lane)) for lane in range(self.width)]

    def any(self, mask):
        return self.b.icmp_unsigned("!=", self.b.bitcast(mask, ir.IntType(self.width)),
                                    ir.Constant(ir.IntType(self.width), 0))

    def begin_row(self, first: bool):
        self.row_checked, self.totals, self.n_checked = self.checked[first], [self.const(0.0)] * CHECK_CHAINS, 0

    def computed(self, name, value):
        if name in self.row_checked:
            k = self.n_checked % CHECK_CHAINS
            # x * 0 is 0 for a finite x and NaN for inf or NaN: fused or not, the same
            self.totals[k] = _intrinsic(self.b, "llvm.fmuladd", value, self.const(0.0), self.totals[k])
            self.n_checked += 1

    def total_finite(self, v):
        """Lane by lane whether every column of the row just computed is finite (the
        scalar kernel's test): its running totals still 0."""
        total = self.totals[0]
        for x in self.totals[1:]:
            total = self.b.fadd(total, x)
        return self.b.fcmp_ordered("==", total, self.const(0.0))

    def expr(self, node, v):
        b = self.b
        if isinstance(node, TableRows):
            return self.splat(b.sitofp(self.table(node.table, node.field)[1], IRT.F64))
        if isinstance(node, Match):
            return self.match(node, v)
        if isinstance(node, TableAt):
            data, n = self.table(node.table, node.field)
            VI64 = ir.VectorType(IRT.I64, self.width)
            index = _intrinsic(b, "llvm.fptosi.sat", self.expr(node.index, v), result=VI64)
            index = b.sub(index, constant(VI64, 1))
            n_vec = self.splat(n, VI64)
            zero = constant(VI64, 0)
            # a negative index counts from the end, as in Python; then into the table, for
            # a lane computing a branch it does not take
            index = b.select(b.icmp_signed("<", index, zero), b.add(index, n_vec), index)
            last = b.sub(n_vec, constant(VI64, 1))
            index = b.select(b.icmp_signed(">", index, last), last, index)
            index = b.select(b.icmp_signed("<", index, zero), zero, index)
            return self.gather([b.load(b.gep(data, [x])) for x in self.lanes(index)])
        return super().expr(node, v)

    def match(self, node: Match, v: dict):
        """The scalar ``match_fn`` in every lane: x raised to key[0]; then i from 1, each
        lane counting while key[i] <= its x (its scan's step), until no lane counts or
        the key ends; clamped to n - 1."""
        b, VI64 = self.b, ir.VectorType(IRT.I64, self.width)
        key, n = self.table(node.table, node.key)
        x = self.expr(node.x, v)
        k0 = self.splat(b.load(key))
        x = b.select(b.fcmp_ordered("<", x, k0), k0, x)
        before = b.block
        head, body, done = (self.fn.append_basic_block(name) for name in ("match", "match_step", "matched"))
        b.branch(head)
        b.position_at_end(head)
        i, at, scanning = b.phi(IRT.I64), b.phi(VI64), b.phi(self.mask_ty)
        i.add_incoming(ir.Constant(IRT.I64, 1), before)
        at.add_incoming(constant(VI64, 1), before)
        scanning.add_incoming(constant(self.mask_ty, 1), before)
        b.cbranch(b.and_(b.icmp_signed("<", i, n), self.any(scanning)), body, done)
        b.position_at_end(body)
        still = b.and_(scanning, b.fcmp_ordered("<=", self.splat(b.load(b.gep(key, [i]))), x))
        i.add_incoming(b.add(i, ir.Constant(IRT.I64, 1)), body)
        at.add_incoming(b.add(at, b.zext(still, VI64)), body)
        scanning.add_incoming(still, body)
        b.branch(head)
        b.position_at_end(done)
        last = self.splat(b.sub(n, ir.Constant(IRT.I64, 1)), VI64)
        return b.sitofp(b.select(b.icmp_signed("<", last, at), last, at), self.ty)

    def func(self, node: Func, v: dict):
        if node.name != "IF":
            return super().func(node, v)
        b = self.b
        cond = self.expr(node.args[0], v)
        sides = []
        for arg, lanes in ((node.args[1], cond), (node.args[2], b.not_(cond))):
            if _small(arg):
                sides.append(self.expr(arg, v))
                continue
            need = b.and_(self.live, lanes)

            def side(arg=arg, need=need):
                outer, self.live = self.live, need
                value = self.expr(arg, v)
                self.live = outer
                return value
            sides.append(self.when(self.any(need), side, self.const(0.0), self.ty))
        return b.select(cond, sides[0], sides[1])

    def libm(self, name, *args):
        scalar = super().libm
        return self.gather([scalar(name, *xs) for xs in zip(*(self.lanes(a) for a in args))])

    def sincos(self, x):
        pairs = [super(Lanes, self).sincos(lane) for lane in self.lanes(x)]
        return self.gather([s for s, _ in pairs]), self.gather([c for _, c in pairs])


def _small(node) -> bool:
    nodes = list(walk(node))
    return len(nodes) <= SMALL_BRANCH and not any(
        isinstance(n, (Match, TableAt)) or (isinstance(n, Func) and n.name in LIBM) for n in nodes)
