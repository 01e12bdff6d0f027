"""Sums, extremes and the number of the extreme point over a table of points, kept shallow
however long the table (docs/model.md §5.8).

Written as one formula, a reduction over N points is as long as the table, and the number of
the lowest point (``IF(v_1 <= m, 1, IF(v_2 <= m, 2, ... N))``) as deep: Python's compiler
refuses that past about 200 levels, Excel past 64 levels of nesting or 8192 characters.  Over
at most ``PART`` points each reduction here is the one formula it always was.  Over more, the
points are taken ``PART`` at a time, each part a column of its own (``NAME_part_J``) whose
formula reads at most ``PART`` points and nests at most two deep, and every value is the one
formula's, to the bit:
- a sum adds left to right, as the one formula does: part J is part J-1 plus the next
  ``PART`` terms, so every addition rounds as it did;
- MIN and MAX keep the first of equal values (and a NaN only in first place) in every back
  end, so the extreme of the parts' extremes is the extreme of all the points;
- the number of the first point at the extreme, ``IF(v_1 op m, 1, ... IF(v_N-1 op m, N-1, N))``,
  is the smallest k < N with v_k op m, else N: the MIN over the parts of
  ``MIN(IF(v_k op m, k, N), ...)``, the same number whatever the values (NaN included).
"""
from __future__ import annotations

from ..expr import Col, ExprError, If, Min

PART = 50          # points per formula: 49 nested IFs at most (Excel allows 64)


def _chunks(n: int) -> list[range]:
    """0-based ranges of at most PART consecutive points covering 0..n-1."""
    return [range(a, min(a + PART, n)) for a in range(0, n, PART)]


def _points(chunk: range) -> str:
    return f"points {chunk.start + 1}-{chunk.stop}"


def total(m, name: str, terms, unit: str, description: str):
    """``t_1 + t_2 + ... + t_N`` added left to right: the expression itself over at most PART
    terms, else a column ``name`` (after running sums ``name_part_J`` of points 1..J*PART)."""
    terms = list(terms)
    if len(terms) <= PART:
        return left_sum(terms)
    *first, last = _chunks(len(terms))
    running = []                    # the running sum so far, as the first term of the next part
    for j, chunk in enumerate(first, 1):
        running = [m.col(f"{name}_part_{j}", left_sum(running + [terms[k] for k in chunk]), unit,
                         f"{description}: the running sum over points 1-{chunk.stop} (a part of {name})")]
    return m.col(name, left_sum(running + [terms[k] for k in last]), unit, description)


def extreme(m, name: str, fn, values, unit: str, description: str) -> Col:
    """The column ``name`` = ``fn(v_1, ..., v_N)`` (fn Min or Max), over parts of at most PART
    points when N is larger."""
    values = list(values)
    if len(values) <= PART:
        return m.col(name, fn(*values), unit, description)
    chunks = _checked_chunks(name, len(values))
    parts = [m.col(f"{name}_part_{j}", fn(*(values[k] for k in chunk)), unit,
                   f"{description}: {_points(chunk)} (a part of {name})")
             for j, chunk in enumerate(chunks, 1)]
    return m.col(name, fn(*parts), unit, description)


def first_at(m, name: str, values, at, reaches, description: str) -> Col:
    """The column ``name``: the number (1-based) of the first point whose value ``reaches(v,
    at)``, else the last point's number (``at`` the extreme of ``values``: the first point
    at it, lowest number on ties)."""
    values = list(values)
    n = len(values)
    if n <= PART:
        lowest = 1.0 * n
        for k in range(n - 1, 0, -1):
            lowest = If(reaches(values[k - 1], at), float(k), lowest)
        return m.col(name, lowest, "-", description)
    last = float(n)
    chunks = _checked_chunks(name, n - 1)          # the last point is the answer when none is
    parts = [m.col(f"{name}_part_{j}", Min(*(If(reaches(values[k], at), float(k + 1), last) for k in chunk)), "-",
                   f"{description}: the first of {_points(chunk)} there, else {n} (a part of {name})")
             for j, chunk in enumerate(chunks, 1)]
    return m.col(name, Min(*parts), "-", description)


def _checked_chunks(name: str, n: int) -> list[range]:
    chunks = _chunks(n)
    if len(chunks) > PART:          # the parts' own formula would be too long: params cap the tables
        raise ExprError(f"{name}: {n} points is more than {PART * PART} (the parts' formula would be too long)")
    return chunks


def left_sum(terms):
    """``((t_1 + t_2) + t_3) + ...``: the paper's sums, left to right."""
    terms = list(terms)
    out = terms[0]
    for t in terms[1:]:
        out = out + t
    return out


def mirror_sum(terms):
    """A sum over corners (fl, fr, rl, rr, then the arms fl, fr) that the mirrored ramp
    gives to the bit: left and right added first, ((fl + fr) + (rl + rr)) + ..., so swapping
    the sides swaps only the operands of each first addition, which is exact.  ``left_sum``'s
    ((fl + fr) + rl) + rr rounds differently once mirrored (docs/model.md §10.5); the paper's
    own sums keep it (its columns to the bit)."""
    terms = list(terms)
    pairs = [terms[k] + terms[k + 1] for k in range(0, len(terms) - 1, 2)] + terms[len(terms) - len(terms) % 2:]
    return left_sum(pairs)
