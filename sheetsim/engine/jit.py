"""The compiled engine's runtime: LLVM IR (``expr.to_llvm``) compiled for this CPU, its
object code cached on disk, the functions called through ctypes on numpy arrays.

The cache key is a hash of the loop's Python source (``expr.to_python``: the same tree,
so the same source means the same IR, and it is at hand without building the IR), the
code of the LLVM back end and of this module, llvmlite's version and the CPU's name and
features: an entry is only ever loaded by the code and the machine it was compiled for,
and loading it takes milliseconds.  Entries (``<name>_<digest>.o`` in
``expr.to_python.cache_dir()``) are checked and written by ``engine.objcache``: an entry
LLVM would choke on is never loaded, and a cache that cannot be written costs only the
cache.
"""
from __future__ import annotations

import ctypes
import ctypes.util
import hashlib
import os
from functools import lru_cache
from pathlib import Path

import numpy as np

from ..expr import finite, to_llvm, to_llvm_lanes
from ..expr.to_llvm import LIBM, PAIRED_TRIG, SINCOS, libm_symbol
from ..expr.to_python import cache_dir
from . import objcache

# O3: the loops run as fast as at the fastest (O2 ran the row loop 30 % slower) for a compile of
# a few seconds (benchmarks/bench_engine.py)
OPT_LEVEL = 3
# the code generator's own optimisation (instruction selection, scheduling, register
# allocation) grows much faster than the function: at level 3 a row loop of 14,000 lines of IR
# (the bundled cars) takes 1 s, one of 49,000 (50 rear and 100 body points) 6-12 s, one of
# 530,000 (1000 of each) 270 s, where level 0 takes 5 s and runs it about 1.5 times slower.
# A function larger than this is generated at level 0 (the IR is still optimised at
# OPT_LEVEL): the same values to the bit, as no level changes a floating-point operation (no
# fast-math, no contraction of a multiply and an add)
BIG_IR_LINES = 50_000
_P, _I = ctypes.c_void_p, ctypes.c_int64
_ROWS = ctypes.CFUNCTYPE(None, _P, _P, _P, _P, _I, _I)
_SUMMARIES = ctypes.CFUNCTYPE(None, _P, _I, _I, _P, _P, _P, _P, _I, _P, _P, _I)


@lru_cache(maxsize=None)
def _machine():
    """llvmlite, with the C library's functions known to the JIT under the names the IR
    calls them by; a maker of the host's target machine (an execution engine owns and frees
    the one it is given, so each gets its own); the text naming machine and back end."""
    import llvmlite                     # LLVM itself loads only when a compiled loop is wanted
    import llvmlite.binding as llvm

    llvm.initialize_native_target()
    llvm.initialize_native_asmprinter()
    libm = _libm()
    for cname in [c for c, _ in LIBM.values()] + ([SINCOS] if PAIRED_TRIG else []):
        llvm.add_symbol(libm_symbol(cname), ctypes.cast(getattr(libm, cname), ctypes.c_void_p).value)
    features = llvm.get_host_cpu_features().flatten()
    target = llvm.Target.from_default_triple()

    def machine(opt=OPT_LEVEL):
        return target.create_target_machine(cpu=llvm.get_host_cpu_name(), features=features, opt=opt,
                                            codemodel="jitdefault", jit=True)

    sources = (to_llvm.__file__, to_llvm_lanes.__file__, finite.__file__, __file__)
    code = b"".join(Path(f).read_bytes() for f in sources)
    stamp = (f"llvmlite {llvmlite.__version__}, {llvm.get_host_cpu_name()} {features}, "
             f"back end {hashlib.sha256(code).hexdigest()}")
    return llvm, machine, stamp


def _libm():
    """The C library's maths, the one Python's math module calls (the UCRT on Windows)."""
    name = ctypes.util.find_library("m")
    if name:
        return ctypes.CDLL(name)
    return ctypes.CDLL("ucrtbase" if os.name == "nt" else None)


def _key(name: str, source: str) -> str:
    """What an entry is compiled from: the function, the machine and back end, the loop."""
    return f"{name}\n{_machine()[2]}\n{source}"


def _path(name: str, key: str) -> Path:
    return cache_dir() / f"{name}_{hashlib.sha256(key.encode()).hexdigest()[:20]}.o"


def jit_cached(name: str, source: str, lanes: int = 1) -> bool:
    """True when this machine's object code for the loop of ``source`` is on disk (not yet
    checked: a damaged entry is found, and rebuilt, when it is loaded)."""
    name = name if lanes == 1 else f"{name}_lanes{lanes}"
    try:
        return _path(name, _key(name, source)).is_file()
    except OSError:                     # a folder that cannot be looked into holds nothing
        return False


def jit_function(name: str, source: str, make_ir, lanes: int = 1):
    """(the compiled function ``name`` of the loop of ``source``, whether it was compiled
    now, from ``make_ir()``, rather than loaded from the cache).  ``lanes``: the kernel
    steps that many variants at once (``expr.to_llvm_lanes``), cached on its own."""
    key = name if lanes == 1 else f"{name}_lanes{lanes}"
    llvm, machine, _ = _machine()
    tm = machine()
    cache_key = _key(key, source)
    path = _path(key, cache_key)
    obj, damaged = objcache.read(path, cache_key)
    compiled = obj is None
    if compiled:
        ir_text = make_ir()
        obj = _compile(llvm, tm if ir_text.count("\n") <= BIG_IR_LINES else machine(opt=0), ir_text)
        objcache.notice(path, damaged, objcache.write(path, cache_key, obj))
    engine = llvm.create_mcjit_compiler(llvm.parse_assembly(""), tm)
    engine.add_object_file(llvm.ObjectFileRef.from_data(obj))
    engine.finalize_object()
    address = engine.get_function_address(name)
    if name == "rows":
        return Rows(engine, address), compiled
    return Summaries(engine, address, lanes), compiled


def _compile(llvm, tm, ir_text: str) -> bytes:
    module = llvm.parse_assembly(ir_text)
    module.triple, module.data_layout = tm.triple, str(tm.target_data)
    module.verify()
    pto = llvm.create_pipeline_tuning_options(speed_level=OPT_LEVEL)
    pb = llvm.create_pass_builder(tm, pto)
    pb.getModulePassManager().run(module, pb)
    return tm.emit_object(module)


def _tables(T):
    T = [np.ascontiguousarray(a, dtype=np.float64) for a in T]
    pointers = (ctypes.c_void_p * max(len(T), 1))(*[a.ctypes.data for a in T])
    lengths = (ctypes.c_int64 * max(len(T), 1))(*[a.shape[0] for a in T])
    return T, pointers, lengths


def _out(a, dtype, ndim, what):
    """An array the function writes into: it must be the caller's own, as given."""
    if not (isinstance(a, np.ndarray) and a.dtype == dtype and a.ndim == ndim and a.flags.c_contiguous
            and a.flags.writeable):
        raise TypeError(f"{what}: expected a writeable C-contiguous {ndim}-d {np.dtype(dtype).name} array")
    return a


class Rows:
    """``rows(P, T, out)``: as the generated Python's, on float64 arrays."""

    def __init__(self, engine, address):
        self._engine, self._fn = engine, _ROWS(address)

    def __call__(self, P, T, out):
        P = np.ascontiguousarray(P, dtype=np.float64)
        out = _out(out, np.float64, 2, "rows: out")
        keep, pointers, lengths = _tables(T)
        if out.shape[0]:
            self._fn(P.ctypes.data, pointers, lengths, out.ctypes.data, out.shape[0], out.shape[1])
        return out


class Summaries:
    """``summaries(PM, R, T, S, status, O=None)``: as the generated Python's.  A kernel of
    several lanes gets whole groups: the batch padded with copies of its last variant."""

    def __init__(self, engine, address, lanes: int = 1):
        self._engine, self._fn, self.lanes = engine, _SUMMARIES(address), lanes
        self.recorded = 0               # the columns it keeps row by row in O (set by its maker)

    def __call__(self, PM, R, T, S, status, O=None):
        PM = np.ascontiguousarray(PM, dtype=np.float64)
        R = np.ascontiguousarray(R, dtype=np.int64)
        S = _out(S, np.float64, 2, "summaries: S")
        status = _out(status, np.int64, 1, "summaries: status")
        if not (PM.ndim == 2 and R.shape == (PM.shape[0],) and S.shape[0] == PM.shape[0] == status.shape[0]):
            raise ValueError("summaries: PM, R, S and status must have one row per variant")
        if (O is None) != (self.recorded == 0):
            raise ValueError(f"summaries: this kernel keeps {self.recorded} columns row by row; O "
                             + ("is missing" if O is None else "was given"))
        if O is not None:
            O = _out(O, np.float64, 3, "summaries: O")
            if O.shape[0] != PM.shape[0] or (R.size and O.shape[1] < R.max()) or O.shape[2] != self.recorded:
                raise ValueError(f"summaries: O must have one row per variant, room for its longest run and "
                                 f"{self.recorded} columns")
        keep, pointers, lengths = _tables(T)
        n = PM.shape[0]
        pad = -n % self.lanes
        if n == 0:
            return S
        O_all = O
        if pad:
            PM = np.concatenate([PM, np.repeat(PM[-1:], pad, axis=0)])
            R = np.concatenate([R, np.repeat(R[-1:], pad)])
            S_all, status_all = np.empty((n + pad, S.shape[1])), np.empty(n + pad, dtype=np.int64)
            if O is not None:
                O_all = np.concatenate([O, np.empty((pad,) + O.shape[1:])])
        else:
            S_all, status_all = S, status
        self._fn(PM.ctypes.data, PM.shape[0], PM.shape[1], R.ctypes.data, pointers, lengths, S_all.ctypes.data,
                 S.shape[1], status_all.ctypes.data, None if O is None else O_all.ctypes.data,
                 0 if O is None else O.shape[1])
        if pad:
            S[...], status[...] = S_all[:n], status_all[:n]
            if O is not None:
                O[...] = O_all[:n]
        return S
