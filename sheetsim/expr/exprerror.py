"""The expression language's own error, below both the nodes and the function table."""


class ExprError(ValueError):
    """A malformed expression (wrong kind, unknown function, bad arity)."""
