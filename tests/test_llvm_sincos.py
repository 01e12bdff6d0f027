"""The compiled loops call glibc's sincos for a column SIN(c) beside a column COS(c): it must
be math.sin and math.cos (the Python engine's) to the bit, over every range its code takes
(tiny, |x| < 0.855, < 2.43, the simple range reduction, the large one) and at the edges."""
from __future__ import annotations

import ctypes
import math
import re
import struct

import numpy as np

import sheetsim
from sheetsim.engine import loops_of
from sheetsim.engine.jit import _libm
from sheetsim.expr import to_llvm


def _bits(x: float) -> bytes:
    return struct.pack("<d", x)


def test_this_machine_pairs_sin_and_cos_and_sincos_is_their_bits():
    assert to_llvm.PAIRED_TRIG, "the test machine runs glibc: the pairing is on"
    sincos = _libm().sincos
    sincos.argtypes = [ctypes.c_double, ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_double)]
    sincos.restype = None
    rng = np.random.default_rng(31)
    xs = np.concatenate([rng.uniform(-h, h, 25_000) for h in (1e-7, 0.86, 2.43, 7.0, 60.0, 2e5, 1e12)]
                        + [np.array([0.0, -0.0, 2 ** -27, 0.855469, 2.426265, math.pi / 2, math.pi, 1e300, 5e-324])])
    s, c = ctypes.c_double(), ctypes.c_double()
    bad = []
    for x in xs.tolist():
        sincos(x, ctypes.byref(s), ctypes.byref(c))
        if _bits(s.value) != _bits(math.sin(x)) or _bits(c.value) != _bits(math.cos(x)):
            bad.append(x)
    assert bad == [], f"sincos differs from sin/cos at {bad[:5]}"


def test_the_batch_kernel_calls_sincos_for_each_pair_and_no_lone_sin_or_cos():
    loops = loops_of(sheetsim.load_params("convertible").with_values(yaw_on=1, friction_on=1))
    loops.kernel("python")
    calls = re.findall(r'call \w+ @"sheetsim_libm_(\w+)"', loops._kernel["ir"]())
    # roll, pitch and yaw: 3 pairs, 4 lanes, the first row and the loop's
    assert calls.count("sincos") == 3 * 4 * 2 and "sin" not in calls and "cos" not in calls
