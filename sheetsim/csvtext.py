"""A table's CSV text as pandas writes it with ``float_format=outputs.number_text`` (each
float the shortest text that reads back as the same double), to the byte, a column at a
time rather than a Python call a value.

With pyarrow installed its cast of doubles to text (double-conversion's shortest digits,
the digits repr gives) does the bulk; where its notation differs from repr's (the
exponents repr writes with two digits, 1e-05; numbers it writes in exponent form that
repr writes out, 1000000000000000.5), the value takes repr's own text.  Without pyarrow
repr does every value (about 1 us each for 17-digit numbers).
"""
from __future__ import annotations

import importlib.util
import sys

import numpy as np

HAS_ARROW = importlib.util.find_spec("pyarrow") is not None
ARROW_FROM = 20_000                        # values in a table, for pyarrow to pay
# values in an array, for pyarrow to pay when pandas is not loaded: pyarrow imports pandas
# (where it is installed) at its first array, 0.3-0.6 s; repr writes about a million a second
ARROW_WITH_PANDAS_FROM = 2_000_000
SPECIAL = (",", '"', "\n", "\r")           # a field holding one is quoted (csv.QUOTE_MINIMAL)


def table_text(table) -> str | None:
    """The CSV text of a DataFrame (no index), or None when a column is of a kind this
    does not know (dates, categories, nullable ints, ...): the caller asks pandas then."""
    import pandas as pd

    if isinstance(table.columns, pd.MultiIndex) or table.shape[1] == 0:
        return None
    # pyarrow only for a large table: importing it (0.1-0.2 s) costs more than repr of a small one
    arrow = HAS_ARROW and len(table) * table.shape[1] >= ARROW_FROM
    columns = []
    for k in range(table.shape[1]):
        texts = _texts(table.iloc[:, k], pd, arrow)
        if texts is None:
            return None
        columns.append(texts)
    return _joined([_quoted(str(c)) for c in table.columns], columns, len(table), arrow)


def array_text(values: np.ndarray, names) -> str:
    """The CSV text of a rows x columns float array under ``names``: ``table_text`` of the
    DataFrame it makes, to the byte, without pandas (a run's rows, ``run --csv``)."""
    values = np.asarray(values, dtype=float)
    arrow = HAS_ARROW and values.size >= (ARROW_FROM if "pandas" in sys.modules else ARROW_WITH_PANDAS_FROM)
    columns = [_number_texts(values[:, k], arrow) for k in range(values.shape[1])]
    return _joined([_quoted(str(n)) for n in names], columns, values.shape[0], arrow)


def header_text(names) -> str:
    """A table's header line (no newline) as ``table_text`` writes it."""
    return ",".join(_quoted(str(n)) for n in names)


def rows_text(columns: list) -> str:
    """The lines (no header, no last newline) of rows whose columns are float arrays, integer
    arrays or lists of text, as ``table_text`` writes a DataFrame of them: a part of a table
    made before the rest (a study's chunk), the whole the same bytes as the table's."""
    n_rows = len(columns[0])
    arrow = HAS_ARROW and n_rows * len(columns) >= ARROW_FROM
    fields = []
    for c in columns:
        if isinstance(c, np.ndarray) and c.dtype.kind == "f":
            fields.append(_number_texts(c, arrow))
        elif isinstance(c, np.ndarray) and c.dtype.kind in "iub":
            fields.append(list(map(str, c.tolist())))
        else:
            fields.append(["" if x is None else _quoted(str(x)) for x in c])
    return "\n".join(_lines(fields, n_rows, arrow))


def _joined(header: list[str], columns: list, n_rows: int, arrow: bool) -> str:
    """The header line, then a line a row of the columns' fields."""
    if len(columns) == 1:                  # an empty field alone on its line is written ""
        header = ['""' if h == "" else h for h in header]
        columns = [['""' if t == "" else t for t in _listed(columns[0])]]
    return "\n".join([",".join(header)] + _lines(columns, n_rows, arrow)) + "\n"


def _lines(columns: list, n_rows: int, arrow: bool) -> list[str]:
    if not n_rows:
        return []
    if arrow:                              # the lines joined in Arrow, not a Python call a line
        import pyarrow as pa
        import pyarrow.compute as pc

        return pc.binary_join_element_wise(*[c if isinstance(c, pa.Array) else pa.array(c, pa.string())
                                             for c in columns], ",").to_pylist()
    return list(map(",".join, zip(*columns)))


def _listed(texts) -> list[str]:
    return texts if isinstance(texts, list) else texts.to_pylist()


def number_texts(values) -> list[str]:
    """``number_text`` of every value of a float array, and "" for NaN (pandas' missing
    field): repr's text; a whole number below 1e16 (where repr ends in .0) as its integer,
    -0.0 among them as 0."""
    return _listed(_number_texts(values, arrow=False))


def _number_texts(values, arrow=None):
    """``number_texts``, as a pyarrow string array when ``arrow`` (default: when installed)."""
    arrow = HAS_ARROW if arrow is None else arrow
    v = np.asarray(values, dtype=float).ravel()
    with np.errstate(invalid="ignore"):
        whole = (np.abs(v) < 1e16) & (v == np.trunc(v))
    nan = np.isnan(v)
    if not arrow:
        out = np.array(list(map(float.__repr__, v.tolist())), dtype=object)
        where = np.flatnonzero(whole)
        out[where] = list(map(str, v[where].astype(np.int64).tolist()))
        out[nan] = ""
        return out.tolist()
    import pyarrow as pa
    import pyarrow.compute as pc

    texts = pc.cast(pa.array(v), pa.string())
    has_e = np.asarray(pc.match_substring(texts, "e").to_numpy(zero_copy_only=False), dtype=bool)
    a = np.abs(v)
    with np.errstate(invalid="ignore"):
        repr_e = ((a >= 1e16) | (a < 1e-4)) & (a != 0) & np.isfinite(v)
        # repr's exponents -5 to -9 have two digits (1e-05), pyarrow's one
        own = ((has_e != repr_e) | ((a >= 1e-9) & (a < 1e-4))) & ~whole & ~nan
    replace = whole | own | nan
    if not replace.any():
        return texts
    fix = np.empty(v.size, dtype=object)
    fix[whole] = list(map(str, v[whole].astype(np.int64).tolist()))
    fix[own] = list(map(float.__repr__, v[own].tolist()))
    fix[nan] = ""
    return pc.replace_with_mask(texts, pa.array(replace), pa.array(fix[replace].tolist(), pa.string()))


def _texts(column, pd, arrow: bool) -> list[str] | None:
    """A column's fields: floats by ``number_texts``, ints and bools by str, anything else
    in an object column by str (quoted where it must be), a missing value empty."""
    dtype = column.dtype
    plain = isinstance(dtype, np.dtype)
    if plain and dtype.kind == "f":
        return _number_texts(column.to_numpy(), arrow)
    if plain and dtype.kind in "iub":
        return list(map(str, column.to_numpy().tolist()))
    if (plain and dtype.kind == "O") or isinstance(dtype, pd.StringDtype):
        values = column.to_numpy(dtype=object)
        missing = pd.isna(values).tolist()
        return ["" if m else _quoted(str(x)) for x, m in zip(values.tolist(), missing)]
    return None


def _quoted(text: str) -> str:
    if any(c in text for c in SPECIAL):
        return '"' + text.replace('"', '""') + '"'
    return text
