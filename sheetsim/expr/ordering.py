"""Order the columns of one row so each is computed after those it reads in the same row.

Done once, when a model is built.  A same-row cycle is an error that names the cycle;
previous-row references (lag 1) never constrain the order.
"""
from __future__ import annotations

from .nodes import Col, ExprError, walk


def same_row_refs(expr) -> set[str]:
    return {n.name for n in walk(expr) if isinstance(n, Col) and n.lag == 0}


def order_columns(names: list[str], deps: dict[str, set[str]]) -> list[int]:
    """Indices of ``names`` in an evaluation order (stable: definition order where free)."""
    index = {n: i for i, n in enumerate(names)}
    for n, ds in deps.items():
        missing = sorted(d for d in ds if d not in index)
        if missing:
            raise ExprError(f"column {n} refers to unknown column(s) {', '.join(missing)}")
    state: dict[str, int] = {}   # 1 = on the current path, 2 = done
    order: list[int] = []

    def visit(n: str, path: list[str]):
        s = state.get(n)
        if s == 2:
            return
        if s == 1:
            cycle = path[path.index(n):] + [n]
            raise ExprError("same-row cycle: " + " -> ".join(cycle))
        state[n] = 1
        path.append(n)
        for d in sorted(deps.get(n, ()), key=index.get):
            visit(d, path)
        path.pop()
        state[n] = 2
        order.append(index[n])

    for n in names:
        visit(n, [])
    return order
