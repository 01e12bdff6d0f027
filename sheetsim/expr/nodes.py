"""The expression tree: a small, closed set of immutable nodes.

Model code builds these with ordinary operators (``k_s * defl + preload``); the two
back ends (``to_excel``, ``to_python``) turn the same tree into Excel formula text and
into Python source and LLVM IR.  Nodes know nothing of either back end.

Every node has a *kind*: ``"num"`` (a number) or ``"bool"`` (a condition).  Conditions
exist only inside IF/AND/OR/NOT; mixing the kinds is an error at build time, so both
back ends can rely on it.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Union

from .exprerror import ExprError
from .functions import check_call

Number = Union[int, float]


class Expr:
    """Base class; operator overloading builds new nodes."""

    kind = "num"
    __slots__ = ()

    # arithmetic -----------------------------------------------------------
    def __add__(self, other):
        return BinOp("+", self, lift(other))

    def __radd__(self, other):
        return BinOp("+", lift(other), self)

    def __sub__(self, other):
        return BinOp("-", self, lift(other))

    def __rsub__(self, other):
        return BinOp("-", lift(other), self)

    def __mul__(self, other):
        return BinOp("*", self, lift(other))

    def __rmul__(self, other):
        return BinOp("*", lift(other), self)

    def __truediv__(self, other):
        return BinOp("/", self, lift(other))

    def __rtruediv__(self, other):
        return BinOp("/", lift(other), self)

    def __pow__(self, other):
        return BinOp("^", self, lift(other))

    def __rpow__(self, other):
        return BinOp("^", lift(other), self)

    def __neg__(self):
        return Neg(self)

    # comparisons build conditions (so ``==`` is not identity: nodes hash by id)
    def __lt__(self, other):
        return Compare("<", self, lift(other))

    def __le__(self, other):
        return Compare("<=", self, lift(other))

    def __gt__(self, other):
        return Compare(">", self, lift(other))

    def __ge__(self, other):
        return Compare(">=", self, lift(other))

    def eq(self, other):
        return Compare("=", self, lift(other))

    def ne(self, other):
        return Compare("<>", self, lift(other))

    __hash__ = object.__hash__

    def __bool__(self):
        # `a < b < c` or max(node, 0) would silently drop a term: refuse to be a Python bool
        raise ExprError(f"{self!r} has no truth value in Python; use If, And, Or, Min or Max")

    def children(self) -> tuple["Expr", ...]:
        return ()


def lift(value) -> Expr:
    """Numbers become constants; expressions pass through."""
    if isinstance(value, Expr):
        return value
    if isinstance(value, bool):
        raise ExprError("use a condition, not a Python bool, in an expression")
    if isinstance(value, (int, float)):
        return Const(float(value))
    raise ExprError(f"cannot use {value!r} ({type(value).__name__}) in an expression")


def _need(node: Expr, kind: str, where: str) -> Expr:
    if node.kind != kind:
        want = "a number" if kind == "num" else "a condition"
        raise ExprError(f"{where} needs {want}, got {node!r}")
    return node


@dataclass(frozen=True, eq=False, repr=False)
class Const(Expr):
    value: float

    def __post_init__(self):
        # a formula cannot spell -0.0, so neither back end may see one (ATAN2 tells them apart)
        if self.value == 0:
            object.__setattr__(self, "value", 0.0)

    def __repr__(self):
        return repr(self.value)


@dataclass(frozen=True, eq=False, repr=False)
class Param(Expr):
    """A scalar parameter (an input or a derived parameter), by canonical name."""

    name: str

    def __repr__(self):
        return self.name


@dataclass(frozen=True, eq=False, repr=False)
class Col(Expr):
    """A column of the Simulation sheet, in this row (lag 0) or the previous (lag 1)."""

    name: str
    lag: int = 0

    def __post_init__(self):
        if self.lag not in (0, 1):
            raise ExprError(f"column {self.name}: only lag 0 (this row) or 1 (previous row)")

    @property
    def prev(self) -> "Col":
        return Col(self.name, 1)

    def __repr__(self):
        return self.name + ("[-1]" if self.lag else "")


@dataclass(frozen=True, eq=False, repr=False)
class BinOp(Expr):
    op: str
    left: Expr
    right: Expr

    def __post_init__(self):
        if self.op not in ("+", "-", "*", "/", "^"):
            raise ExprError(f"unknown operator {self.op}")
        _need(self.left, "num", f"operator {self.op}")
        _need(self.right, "num", f"operator {self.op}")

    def children(self):
        return (self.left, self.right)

    def __repr__(self):
        return f"({self.left!r} {self.op} {self.right!r})"


@dataclass(frozen=True, eq=False, repr=False)
class Neg(Expr):
    operand: Expr

    def __post_init__(self):
        _need(self.operand, "num", "unary minus")

    def children(self):
        return (self.operand,)

    def __repr__(self):
        return f"-{self.operand!r}"


@dataclass(frozen=True, eq=False, repr=False)
class Compare(Expr):
    op: str
    left: Expr
    right: Expr
    kind = "bool"

    def __post_init__(self):
        if self.op not in ("<", "<=", ">", ">=", "=", "<>"):
            raise ExprError(f"unknown comparison {self.op}")
        _need(self.left, "num", f"comparison {self.op}")
        _need(self.right, "num", f"comparison {self.op}")

    def children(self):
        return (self.left, self.right)

    def __repr__(self):
        return f"({self.left!r} {self.op} {self.right!r})"


@dataclass(frozen=True, eq=False, repr=False)
class Func(Expr):
    """A call of a function in ``functions.FUNCTIONS`` (checked there)."""

    name: str
    args: tuple[Expr, ...]

    def __post_init__(self):
        # the function table is the one authority on signatures
        object.__setattr__(self, "kind", check_call(self.name, self.args))

    def children(self):
        return self.args

    def __repr__(self):
        return f"{self.name}({', '.join(map(repr, self.args))})"


@dataclass(frozen=True, eq=False, repr=False)
class Match(Expr):
    """1-based segment index i of x in table column ``key`` (ascending):
    key[i] <= x < key[i+1], clamped to 1..n-1 so that x outside the table
    extrapolates the end segments.  Excel: MIN(MAX(MATCH(x,key,1),1),n-1),
    with x first raised to key[1] so MATCH never sees a value below the table."""

    table: str
    key: str
    x: Expr

    def __post_init__(self):
        object.__setattr__(self, "x", lift(self.x))
        _need(self.x, "num", f"lookup in {self.table}")

    def children(self):
        return (self.x,)

    def __repr__(self):
        return f"MATCH({self.table}.{self.key}, {self.x!r})"


@dataclass(frozen=True, eq=False, repr=False)
class TableAt(Expr):
    """Entry ``index`` (1-based, an expression) of column ``field`` of a table."""

    table: str
    field: str
    index: Expr

    def __post_init__(self):
        object.__setattr__(self, "index", lift(self.index))
        _need(self.index, "num", f"index into {self.table}")

    def children(self):
        return (self.index,)

    def __repr__(self):
        return f"{self.table}.{self.field}[{self.index!r}]"


@dataclass(frozen=True, eq=False, repr=False)
class TableRows(Expr):
    """The number of rows of column ``field`` of a table, so that a formula reads a table
    of any length (``ROWS`` in Excel) and a table's length is data, not structure."""

    table: str
    field: str

    def children(self):
        return ()

    def __repr__(self):
        return f"ROWS({self.table}.{self.field})"


# -- constructors that read like the spreadsheet ---------------------------------


def If(cond: Expr, then, otherwise) -> Expr:
    return Func("IF", (cond, lift(then), lift(otherwise)))


def Min(*args) -> Expr:
    return Func("MIN", tuple(lift(a) for a in args))


def Max(*args) -> Expr:
    return Func("MAX", tuple(lift(a) for a in args))


def Abs(x) -> Expr:
    return Func("ABS", (lift(x),))


def Sqrt(x) -> Expr:
    return Func("SQRT", (lift(x),))


def Pi() -> Expr:
    return Func("PI", ())


def Sin(x) -> Expr:
    return Func("SIN", (lift(x),))


def Cos(x) -> Expr:
    return Func("COS", (lift(x),))


def Atan2(y, x) -> Expr:
    """Mathematical argument order (y, x); the Excel printer swaps them."""
    return Func("ATAN2", (lift(y), lift(x)))


def And(*conds) -> Expr:
    return Func("AND", tuple(conds))


def Or(*conds) -> Expr:
    return Func("OR", tuple(conds))


def Not(cond) -> Expr:
    return Func("NOT", (cond,))


def flag(cond: Expr) -> Expr:
    """A condition as the number 1 or 0 (cells hold numbers, not TRUE/FALSE)."""
    return If(cond, 1.0, 0.0)


def walk(node: Expr):
    """Every node of the tree, depth first (parents before children)."""
    stack = [node]
    while stack:
        n = stack.pop()
        yield n
        stack.extend(reversed(n.children()))
