"""The model as data: columns, derived parameters and summary items.

A column is a name, an expression, a unit, a description and the paper's step.  Nothing
here knows about Excel or numpy: the workbook writer and the evaluator both read a
``Model`` and hand its expressions to their back end.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from ..expr import Col, ExprError, Expr, Param, lift, order_columns, same_row_refs, walk

STEPS = {
    1: "1 Previous state",
    2: "2 Advance one dt",
    3: "3 Contacts",
    4: "4 Suspension forces",
    5: "5 Equations of motion",
    6: "6 New velocities and displacements",
    7: "7 Outputs and events",
}


@dataclass(frozen=True)
class Column:
    name: str
    expr: Expr
    unit: str
    description: str
    step: int
    init: Expr | None = None     # first row (t = 0); rows after use `expr`


@dataclass(frozen=True)
class Derived:
    """A parameter computed from others (a formula cell on the Parameters sheet)."""

    name: str
    expr: Expr
    unit: str
    description: str


@dataclass(frozen=True)
class SummaryItem:
    """A headline result.  kind: 'first_time' (the time of the first row where `flag` is
    1: `value` in that row, column t unless the item names another, e.g. an event time
    interpolated within the step), 'at_first' (`value` in that row), or 'last' (`value` in
    the last row)."""

    key: str
    kind: str
    unit: str
    description: str
    flag: str | None = None
    value: str | None = None


@dataclass(eq=False)   # hashed by identity: compiled loops are cached per model
class Model:
    columns: list[Column]
    derived: list[Derived]
    summary: list[SummaryItem]
    tables: dict[str, tuple[str, ...]]          # table name -> field names
    order: list[int] = field(default_factory=list)
    # a column after whose fall to 0 no summary item changes, so a run kept for its summary
    # alone may stop there (the batch kernel does; tests check the summaries are equal)
    summary_final_when_zero: str | None = None

    def __deepcopy__(self, memo):
        # built once and never changed, and compiled loops are cached by its identity: a copy
        # is the same model (pandas deep-copies DataFrame.attrs, where simulate() keeps it, on
        # every frame[column]; copying the expression trees cost ~80 ms each time)
        return self

    def __copy__(self):
        return self

    def column_names(self) -> list[str]:
        return [c.name for c in self.columns]

    def column(self, name: str) -> Column:
        for c in self.columns:
            if c.name == name:
                return c
        raise KeyError(name)

    def params_used(self) -> set[str]:
        exprs = [c.expr for c in self.columns] + [c.init for c in self.columns if c.init is not None]
        exprs += [d.expr for d in self.derived]
        return {n.name for e in exprs for n in walk(e) if isinstance(n, Param)}


class ModelBuilder:
    """Collects columns in definition order; ``col`` returns a reference for later use."""

    def __init__(self):
        self.columns: list[Column] = []
        self._names: set[str] = set()
        self.derived: list[Derived] = []
        self.summary: list[SummaryItem] = []
        self.tables: dict[str, tuple[str, ...]] = {}
        self.step = 1
        self.summary_final_when_zero: str | None = None

    def col(self, name, expr, unit, description, init=None) -> Col:
        if name in self._names:
            raise ExprError(f"column {name} defined twice")
        self._names.add(name)
        expr = lift(expr)
        self.columns.append(Column(name, expr, unit, description, self.step,
                                   None if init is None else lift(init)))
        return Col(name)

    def state(self, name, init, update, unit, description) -> Col:
        """A column that carries state: `init` in the first row, `update` after."""
        return self.col(name, update, unit, description, init=init)

    def derive(self, name, expr, unit, description) -> Param:
        self.derived.append(Derived(name, lift(expr), unit, description))
        return Param(name)

    def table(self, name, fields):
        self.tables[name] = tuple(fields)

    def item(self, key, kind, unit, description, flag=None, value=None):
        if kind == "first_time" and value is None:
            value = "t"
        self.summary.append(SummaryItem(key, kind, unit, description, flag, value))

    def build(self) -> Model:
        names = [c.name for c in self.columns]
        for c in self.columns:
            lagged = [n.name for n in walk(c.expr) if isinstance(n, Col) and n.lag]
            if lagged and c.init is None:
                raise ExprError(f"column {c.name} reads the previous row ({', '.join(lagged)}) "
                                "but has no first-row value")
            if c.init is not None and any(isinstance(n, Col) and n.lag for n in walk(c.init)):
                raise ExprError(f"column {c.name}: the first-row value cannot read a previous row")
        deps = {}
        for c in self.columns:
            refs = same_row_refs(c.expr)
            if c.init is not None:
                refs |= same_row_refs(c.init)
            deps[c.name] = refs
        order = order_columns(names, deps)
        for s in self.summary:
            for ref in (s.flag, s.value):
                if ref is not None and ref not in names:
                    raise ExprError(f"summary {s.key} refers to unknown column {ref}")
        final = self.summary_final_when_zero
        if final is not None and final not in names:
            raise ExprError(f"summary_final_when_zero names unknown column {final}")
        return Model(self.columns, self.derived, self.summary, dict(self.tables), order, final)


def m_prev(name: str) -> Col:
    """The previous row's value of a column (the model's step 1)."""
    return Col(name, 1)
