"""Who reads whom in a model: the references of every column, derived parameter and
summary item, taken from the expression trees themselves (``walk``), and the walks over
them (``chain`` down to the inputs, ``path`` between two names) that ``explain`` uses."""
from __future__ import annotations

from collections import deque

from ..errors import SheetsimError
from ..expr import Col, Match, Param, TableAt, TableRows, walk
from ..model import Model, model_of
from ..params import PARAM_BY_NAME, TABLE_BY_NAME, load_params
from ..params.paramset import unknown_message

# -- references ----------------------------------------------------------------------

def references(expr) -> list[dict]:
    """What an expression reads, in order of first appearance: columns with their row
    offset (0 this row, -1 the previous), parameters (inputs and derived), tables."""
    out, seen = [], set()
    for node in walk(expr):
        if isinstance(node, Col):
            key = ("column", node.name, -node.lag)
            ref = {"name": node.name, "kind": "column", "offset": -node.lag}
        elif isinstance(node, Param):
            key = ("param", node.name)
            ref = {"name": node.name, "kind": "parameter"}
        elif isinstance(node, (TableAt, Match, TableRows)):
            table = node.table
            key = ("table", table)
            ref = {"name": table, "kind": "table"}
        else:
            continue
        if key not in seen:
            seen.add(key)
            out.append(ref)
    return out


def _names(refs) -> list[str]:
    return list(dict.fromkeys(r["name"] for r in refs))


def _typed(refs, derived) -> list[dict]:
    """``references`` with each parameter marked "derived" when it is a derived one."""
    for r in refs:
        if r["kind"] == "parameter" and r["name"] in derived:
            r["kind"] = "derived"
    return refs


class Index:
    """Every name of a model and who reads whom (both formulas of a state column)."""

    def __init__(self, model: Model):
        self.model = model
        self.columns = {c.name: c for c in model.columns}
        self.derived = {d.name: d for d in model.derived}
        self.summary = {s.key: s for s in model.summary}
        self.inputs = dict(PARAM_BY_NAME)
        self.tables = {t: TABLE_BY_NAME[t] for t in model.tables}
        self.kind = {}
        for kind, names in (("parameter", self.inputs), ("table", self.tables), ("derived", self.derived),
                            ("column", self.columns), ("summary", self.summary)):
            for n in names:
                self.kind[n] = kind
        self.reads = {n: self._reads(n) for n in self.kind}
        self.read_by: dict[str, list[str]] = {n: [] for n in self.kind}
        for n, refs in self.reads.items():
            for r in _names(refs):
                if n not in self.read_by[r]:
                    self.read_by[r].append(n)

    def _reads(self, name: str) -> list[dict]:
        kind = self.kind[name]
        if kind == "column":
            c = self.columns[name]
            refs = references(c.expr)
            if c.init is not None:
                refs += [r for r in references(c.init) if r not in refs]
        elif kind == "derived":
            refs = references(self.derived[name].expr)
        elif kind == "summary":
            refs = [{"name": n, "kind": "column", "offset": 0} for n in summary_reads(self.summary[name], self.model)]
        else:
            return []
        return _typed(refs, self.derived)

    def lookup(self, name: str) -> str:
        if name not in self.kind:
            raise SheetsimError(unknown_message("name", name, list(self.kind)))
        return self.kind[name]


def summary_reads(item, model) -> list[str]:
    """The Simulation columns a summary item reads (its Summary-sheet formula's ranges): a
    ``last`` item at the last row where the model applies (model_valid)."""
    if item.kind == "last":
        return [item.value, model.summary_final_when_zero]
    return [item.flag, item.value]


_INDEXES: dict = {}


def _index(model) -> Index:
    if model not in _INDEXES:
        _INDEXES[model] = Index(model)
    return _INDEXES[model]


# -- walking the chain -------------------------------------------------------------------

def chain(name: str, params=None, depth: int | None = None) -> list[dict]:
    """Everything ``name`` rests on, depth first, each name once: ``{"name", "kind",
    "depth", "parent"}`` (the first entry is ``name`` itself, depth 0).  Both formulas of a
    state column (first row and later rows) are followed; ``depth`` limits the walk."""
    index = _index_for(params)
    index.lookup(name)
    out, seen = [], set()
    stack = [(name, 0, None)]
    while stack:
        n, d, parent = stack.pop()
        if n in seen:
            continue
        seen.add(n)
        out.append({"name": n, "kind": index.kind[n], "depth": d, "parent": parent})
        if depth is not None and d >= depth:
            continue
        for r in reversed(_names(index.reads[n])):
            if r not in seen:
                stack.append((r, d + 1, n))
    return out


def inputs_of(name: str, params=None) -> list[str]:
    """The input parameters and tables ``name`` rests on, in walk order."""
    return [e["name"] for e in chain(name, params) if e["kind"] in ("parameter", "table")]


def path(start: str, goal: str, params=None) -> list[str] | None:
    """The shortest chain of reads from ``start`` down to ``goal`` (both included), or
    None when ``start`` does not rest on ``goal``."""
    index = _index_for(params)
    index.lookup(start)
    index.lookup(goal)
    came = {start: None}
    queue = deque([start])
    while queue:
        n = queue.popleft()
        if n == goal:
            out = []
            while n is not None:
                out.append(n)
                n = came[n]
            return out[::-1]
        for r in _names(index.reads[n]):
            if r not in came:
                came[r] = n
                queue.append(r)
    return None


def _index_for(params) -> Index:
    return _index(model_of(load_params() if params is None else params))


def all_names(params=None) -> dict[str, str]:
    """name -> kind, for every name explain knows."""
    return dict(_index_for(params).kind)
