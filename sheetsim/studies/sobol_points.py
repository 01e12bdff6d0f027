"""Scrambled Sobol' points without importing scipy.stats: the same bits as
``scipy.stats.qmc.Sobol(d, scramble=True, seed=seed).random(n)`` (tests/test_sobol_points.py
holds them to it for many dimensions, sizes and seeds).

Why not call scipy: importing scipy.stats takes 0.8-1.0 s here (it builds its docstrings as
it loads), more than the rest of a small ``uq`` study, and it sits on the critical path
before a worker can start.  scipy remains the definition: its direction numbers (Joe and
Kuo's D(6) set, ``scipy/stats/_sobol_direction_numbers.npz``) are read from its install, and
the construction is scipy's: Bratley and Fox's recurrence, a random lower-triangular
linear matrix scramble and a digital shift drawn in scipy's order from
``numpy.random.default_rng(seed)``, points in Gray-code order, 30 bits.
"""
from __future__ import annotations

import importlib.util
from functools import lru_cache
from pathlib import Path

import numpy as np

from ..errors import SheetsimError

BITS = 30                               # scipy's default: 2**30 points at most, uint32


@lru_cache(maxsize=1)
def _direction_numbers() -> tuple[np.ndarray, np.ndarray]:
    spec = importlib.util.find_spec("scipy")             # finds, does not import, scipy
    path = Path(spec.origin).parent / "stats" / "_sobol_direction_numbers.npz" if spec and spec.origin else None
    if path is None or not path.is_file():
        raise SheetsimError("scipy's Sobol' direction numbers (scipy/stats/_sobol_direction_numbers.npz) are "
                            "missing: reinstall scipy")
    with np.load(path) as dns:
        return dns["poly"].astype(np.uint32), dns["vinit"].astype(np.uint32)


def _direction_vectors(d: int) -> np.ndarray:
    """(d, BITS) direction numbers, each scaled to its bit (Bratley and Fox, section 2)."""
    poly, vinit = _direction_numbers()
    if d > len(poly):
        raise SheetsimError(f"a Sobol' design of {d} dimensions: at most {len(poly)} are possible")
    v = np.zeros((d, BITS), dtype=np.uint64)
    if d:
        v[0, :] = 1
    for k in range(1, d):
        p = int(poly[k])
        m = p.bit_length() - 1
        row = [int(x) for x in vinit[k, :m]]
        for j in range(m, BITS):
            new = row[j - m]
            for i in range(m):
                if (p >> (m - 1 - i)) & 1:
                    new ^= row[j - i - 1] << (i + 1)
            row.append(new)
        v[k, :] = row
    v <<= np.arange(BITS - 1, -1, -1, dtype=np.uint64)
    return (v & 0xFFFFFFFF).astype(np.uint32)          # scipy's uint32 arithmetic wraps the same way


def _parity(x: np.ndarray) -> np.ndarray:
    for shift in (16, 8, 4, 2, 1):
        x = x ^ (x >> np.uint32(shift))
    return x & np.uint32(1)


def _scrambled(v: np.ndarray, rng) -> tuple[np.ndarray, np.ndarray]:
    """(digital shift, scrambled direction numbers): the shift's bits first, then the lower
    triangular matrices, as scipy draws them."""
    d = v.shape[0]
    shift = np.dot(rng.integers(2, size=(d, BITS), dtype=np.uint32), 2 ** np.arange(BITS, dtype=np.uint32))
    ltm = np.tril(rng.integers(2, size=(d, BITS, BITS), dtype=np.uint32))
    ltm[:, np.arange(BITS), np.arange(BITS)] = 1
    # each matrix row p as a number, its first column the top bit
    rows = (ltm << np.arange(BITS - 1, -1, -1, dtype=np.uint32)).sum(axis=2, dtype=np.uint32)     # (d, p)
    bit = _parity(rows[:, None, :] & v[:, :, None])                                               # (d, j, p)
    scrambled = (bit << np.arange(BITS - 1, -1, -1, dtype=np.uint32)).sum(axis=2, dtype=np.uint32)
    return shift.astype(np.uint32), scrambled


def scrambled_sobol(d: int, n: int, seed: int | None = 0) -> np.ndarray:
    """The first ``n`` points (n x d, in [0, 1)) of the scrambled Sobol' sequence that scipy
    gives for ``seed``; ``n`` at most 2**30."""
    if not 0 <= n <= 1 << BITS:
        raise SheetsimError(f"a Sobol' design of {n} points: at most 2**{BITS} are possible")
    shift, sv = _scrambled(_direction_vectors(d), np.random.default_rng(seed))
    k = np.arange(n, dtype=np.uint32)
    gray = k ^ (k >> np.uint32(1))          # point k is the shift XOR the vectors of gray(k)'s bits
    quasi = np.broadcast_to(shift, (n, d)).copy()
    for b in range(max(int(n - 1).bit_length(), 0)):
        quasi ^= ((gray >> np.uint32(b)) & np.uint32(1))[:, None] * sv[None, :, b]
    return quasi * (1.0 / 2 ** BITS)
