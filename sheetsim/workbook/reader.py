"""Read the parameters back out of a sheetsim workbook, by defined name (wherever the
analyst has moved the rows), with errors that name the sheet and cell."""
from __future__ import annotations

import re
import zipfile
from pathlib import Path

from ..errors import SheetsimError
from ..params import PARAMS, TABLE_BY_NAME, ParamSet
from ..params.paramset import parse_value
from . import layout as L

_REF = re.compile(r"^'?(?P<sheet>[^'!]+)'?!\$?(?P<c0>[A-Z]+)\$?(?P<r0>\d+)(?::\$?(?P<c1>[A-Z]+)\$?(?P<r1>\d+))?$")


def read_params(path) -> ParamSet:
    """The ParamSet a workbook holds (inputs and tables; derived cells are recomputed)."""
    from openpyxl import load_workbook
    from openpyxl.utils import column_index_from_string

    path = Path(path)
    if not path.exists():
        raise SheetsimError(f"{path}: no such file")
    if not zipfile.is_zipfile(path):
        raise SheetsimError(f"{path}: not an .xlsx workbook (not a zip package)")
    try:
        wb = load_workbook(path, read_only=True, data_only=False)
    except Exception as exc:  # openpyxl raises many types for broken packages
        raise SheetsimError(f"{path}: cannot read the workbook ({type(exc).__name__}: {exc})") from None
    try:
        if L.PARAM_SHEET not in wb.sheetnames:
            raise SheetsimError(f"{path}: no {L.PARAM_SHEET} sheet (sheets: {', '.join(wb.sheetnames)})")
        sheet = wb[L.PARAM_SHEET]
        grid = {}
        for row in sheet.iter_rows():
            for cell in row:
                if cell.value is not None and hasattr(cell, "column"):
                    grid[(cell.row, cell.column)] = cell.value

        def target(name):
            dn = wb.defined_names.get(name)
            if dn is None:
                raise SheetsimError(f"{path}: the defined name {name} is missing (it should point at its value "
                                    f"cell on the {L.PARAM_SHEET} sheet)")
            m = _REF.match(dn.attr_text.replace("$", "$"))
            if not m or m.group("sheet") != L.PARAM_SHEET:
                raise SheetsimError(f"{path}: defined name {name} = {dn.attr_text} does not point at the "
                                    f"{L.PARAM_SHEET} sheet")
            c0, r0 = column_index_from_string(m.group("c0")), int(m.group("r0"))
            c1 = column_index_from_string(m.group("c1")) if m.group("c1") else c0
            r1 = int(m.group("r1")) if m.group("r1") else r0
            return c0, r0, c1, r1

        ps = ParamSet(values={}, tables={}, vehicle=path.stem, ramp="")
        for spec in PARAMS:
            c0, r0, _, _ = target(spec.name)
            where = f"{L.PARAM_SHEET}!{m_cell(c0, r0)}"
            ps.values[spec.name] = _number(spec.name, grid.get((r0, c0)), where, path)
            ps.origin[spec.name] = where
        for table, spec in TABLE_BY_NAME.items():
            ps.tables[table] = {}
            for f in spec.fields:
                c0, r0, c1, r1 = target(L.table_name(table, f))
                values = []
                for r in range(r0, r1 + 1):
                    values.append(_number(f"{table}.{f}", grid.get((r, c0)), f"{L.PARAM_SHEET}!{m_cell(c0, r)}", path))
                ps.tables[table][f] = values
            ps.origin[table] = f"{L.PARAM_SHEET} table {table}"
    finally:
        wb.close()
    return ps.validate()


def m_cell(col: int, row: int) -> str:
    from openpyxl.utils import get_column_letter

    return f"{get_column_letter(col)}{row}"


def _number(name, value, where, path):
    if value is None:
        raise SheetsimError(f"{path}: {name} at {where} is empty; expected a number")
    if isinstance(value, str) and value.startswith("="):
        raise SheetsimError(f"{path}: {name} at {where} holds a formula ({value}); expected a number")
    try:
        if name in {p.name for p in PARAMS}:
            return parse_value(name, value, where)
        return float(value)
    except (SheetsimError, TypeError, ValueError):
        raise SheetsimError(f"{path}: {name} at {where} = {value!r}; expected a number") from None
