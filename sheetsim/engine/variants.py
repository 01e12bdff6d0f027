"""Variants as columns: a batch's overrides, one float array per parameter, read as a
list of dicts where a list is wanted (``rows[i]`` a dict, ``rows[a:b]`` more columns).

A study's samples come from numpy at once; as a list of dicts the same overrides cost a
Python dict a sample to build, to check (the batch's values read back one by one), to
fingerprint and to send to a worker (0.3 s of a 32768-sample study each).  The kernel
reads the columns as they are, so the numbers are the same to the bit either way.
"""
from __future__ import annotations

import hashlib
from collections.abc import Sequence

import numpy as np


class ColumnRows(Sequence):
    """{name: values} as a sequence of ``{name: float}`` dicts, every variant setting every name."""

    def __init__(self, columns: dict):
        self.columns = {name: np.ascontiguousarray(values, dtype=float) for name, values in columns.items()}
        lengths = {len(v) for v in self.columns.values()}
        if len(lengths) > 1:
            raise ValueError(f"columns of different lengths: {sorted(lengths)}")
        self._n = lengths.pop() if lengths else 0

    def __len__(self) -> int:
        return self._n

    def __getitem__(self, i):
        if isinstance(i, slice):
            return ColumnRows({name: v[i] for name, v in self.columns.items()})
        if not -self._n <= i < self._n:
            raise IndexError(i)
        return {name: float(v[i]) for name, v in self.columns.items()}

    def __iter__(self):
        names = list(self.columns)
        return (dict(zip(names, row)) for row in zip(*(v.tolist() for v in self.columns.values())))

    def __eq__(self, other):
        if isinstance(other, ColumnRows):
            return list(self.columns) == list(other.columns) and all(
                np.array_equal(a, b) for a, b in zip(self.columns.values(), other.columns.values()))
        return isinstance(other, Sequence) and list(self) == list(other)

    def __repr__(self) -> str:
        return f"ColumnRows({len(self)} variants of {', '.join(self.columns)})"

    def names(self) -> list[str]:
        return list(self.columns)

    def digest(self) -> str:
        """The names and every value's bits, hashed: which samples these are."""
        h = hashlib.sha256(repr(list(self.columns)).encode())
        for v in self.columns.values():
            h.update(v.tobytes())
        return h.hexdigest()
