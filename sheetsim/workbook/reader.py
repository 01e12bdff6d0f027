"""Read a sheetsim workbook back: the parameters an analyst edited (by defined name,
wherever the row now sits), their notes, any TestData, and any Simulation cell that no
longer holds the model's formula.

Reading is defensive: the package is checked before openpyxl sees it (zip structure,
uncompressed size, compression ratio), openpyxl parses with defusedxml (no entity
expansion), and every problem is a one-line error naming the sheet and cell.
"""
from __future__ import annotations

import ast
import operator
import re
import warnings
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import SheetsimError
from ..params import PARAMS, TABLE_BY_NAME, ParamSet
from ..params.paramset import parse_value
from . import layout as L
from ..engine import n_rows
from ..expr import to_excel
from ..model import model_of
from .budget_sheet import SHEET as BUDGET_SHEET
from .budget_sheet import budget_state
from .damage import bad_cell, duplicate_names
from .testdata_sheet import read_test_data_sheet
from .formula_text import col_letters, same_formula
from .simscan import scan
from .writer import _templates, summary_formula

MAX_UNCOMPRESSED = 2 * 1024 ** 3       # bytes, whole package
MAX_RATIO = 200                        # uncompressed/compressed, any member over 1 MB
_REF = re.compile(r"^'?(?P<sheet>[^'!]+)'?!\$?(?P<c0>[A-Z]+)\$?(?P<r0>\d+)(?::\$?(?P<c1>[A-Z]+)\$?(?P<r1>\d+))?$")


@dataclass
class Edit:
    sheet: str
    cell: str
    column: str
    kind: str          # "value" (formula overwritten by a value) or "formula" (a different formula)
    found: object


@dataclass
class WorkbookContents:
    path: Path
    params: ParamSet
    schema: int
    notes: dict[str, str] = field(default_factory=dict)     # parameter -> note column text
    test_data: object = None                               # pandas DataFrame or None
    budget: str | None = None                              # the Budget sheet: None, "current" or "stale"


def check_package(path) -> Path:
    """Refuse anything that is not a sound, reasonably sized xlsx package."""
    path = Path(path)
    if not path.exists():
        raise SheetsimError(f"{path}: no such file")
    if not zipfile.is_zipfile(path):
        raise SheetsimError(f"{path}: not an .xlsx workbook (not a zip package; truncated or another format)")
    try:
        with zipfile.ZipFile(path) as z:
            infos = z.infolist()
            names = {i.filename for i in infos}
            if "xl/workbook.xml" not in names or "[Content_Types].xml" not in names:
                raise SheetsimError(f"{path}: not an .xlsx workbook (no xl/workbook.xml)")
            total = sum(i.file_size for i in infos)
            if total > MAX_UNCOMPRESSED:
                raise SheetsimError(f"{path}: refused: it unpacks to {total / 1e9:.1f} GB (limit "
                                    f"{MAX_UNCOMPRESSED / 1e9:.0f} GB)")
            for i in infos:
                if i.file_size > 1_000_000 and i.file_size > MAX_RATIO * max(i.compress_size, 1):
                    raise SheetsimError(f"{path}: refused: {i.filename} expands {i.file_size // max(i.compress_size, 1)}"
                                        f"-fold (a zip bomb?)")
            bad = z.testzip()
            if bad is not None:
                raise SheetsimError(f"{path}: damaged package: {bad} fails its checksum")
            for member in ("xl/workbook.xml", "docProps/custom.xml"):
                if member in names and b"<!ENTITY" in z.read(member)[:4096]:
                    raise SheetsimError(f"{path}: refused: {member} declares XML entities")
    except zipfile.BadZipFile as exc:
        raise SheetsimError(f"{path}: damaged package ({exc})") from None
    return path


def schema_version(path: Path) -> int:
    with zipfile.ZipFile(path) as z:
        try:
            xml = z.read("docProps/custom.xml").decode("utf-8", "replace")
        except KeyError:
            xml = ""
    # the value element's prefix and namespace declaration vary with the writer (openpyxl
    # with lxml declares the namespace on the element itself), so match any form of it
    m = re.search(r'name="sheetsim_schema"[^>]*>\s*<(?:\w+:)?lpwstr\b[^>]*>([^<]*)</(?:\w+:)?lpwstr>', xml)
    if not m:
        raise SheetsimError(f"{path}: not a sheetsim workbook (no sheetsim schema version); write one with "
                            f"'sheetsim workbook'")
    try:
        version = int(m.group(1))
    except ValueError:
        raise SheetsimError(f"{path}: unknown sheetsim schema version {m.group(1)!r}") from None
    if version != L.SCHEMA_VERSION:
        older = "an older" if version < L.SCHEMA_VERSION else "a newer"
        raise SheetsimError(f"{path}: written with {older} sheetsim (schema {version}; this one reads "
                            f"{L.SCHEMA_VERSION}); regenerate it from its parameters with that version's "
                            f"'sheetsim params --toml', then 'sheetsim workbook --params'")
    return version


def _open(path):
    from openpyxl import load_workbook

    try:
        with warnings.catch_warnings():     # "no default style" (Gnumeric's files) is nothing we use
            warnings.simplefilter("ignore", UserWarning)
            return load_workbook(path, read_only=True, data_only=False)
    except SheetsimError:
        raise
    except Exception as exc:      # openpyxl raises many kinds for broken packages
        first = str(exc).splitlines()[0] if str(exc) else ""
        raise SheetsimError(f"{path}: cannot read the workbook ({type(exc).__name__}: {first})") from None


def read_workbook(path, *, with_test_data: bool = True) -> WorkbookContents:
    """Everything an analyst can change in a workbook, checked; parameters validated."""
    path = check_package(path)
    version = schema_version(path)
    duplicate_names(path)
    wb = _open(path)
    try:
        if L.PARAM_SHEET not in wb.sheetnames:
            raise SheetsimError(f"{path}: no {L.PARAM_SHEET} sheet (sheets: {', '.join(wb.sheetnames)})")
        grid = _param_grid(wb, path)
        ps = ParamSet(values={}, tables={})
        notes = {}
        for spec in PARAMS:
            c0, r0, _, _ = _target(wb, path, spec.name)
            where = f"{L.PARAM_SHEET}!{_cell(c0, r0)}"
            ps.values[spec.name] = _number(path, spec.name, grid.get((r0, c0)), where)
            ps.origin[spec.name] = where
            note = grid.get((r0, c0 + 3))
            if isinstance(note, str):
                notes[spec.name] = note
                ps.notes[spec.name] = note
        for table, spec in TABLE_BY_NAME.items():
            ps.tables[table] = {}
            for f in spec.fields:
                c0, r0, _, r1 = _target(wb, path, L.table_name(table, f))
                ps.tables[table][f] = [_number(path, f"{table}.{f}", grid.get((r, c0)),
                                               f"{L.PARAM_SHEET}!{_cell(c0, r)}") for r in range(r0, r1 + 1)]
            ps.origin[table] = f"{L.PARAM_SHEET} table {table}"
        meta = _meta(wb)
        ps.vehicle, ps.ramp = meta.get("sheetsim_vehicle", path.stem), meta.get("sheetsim_ramp", "")
        test_data = None
        if with_test_data and "TestData" in wb.sheetnames:
            ps.validate()
            test_data = read_test_data_sheet(wb["TestData"], path, model_of(ps).column_names())
        budget = (budget_state(_rows_of(wb, path, BUDGET_SHEET), ps)
                  if BUDGET_SHEET in wb.sheetnames else None)
    finally:
        wb.close()
    return WorkbookContents(path, ps.validate(), version, notes, test_data, budget)


def budget_rows(path) -> list | None:
    """The Budget sheet's rows (values), or None when the workbook has none."""
    wb = _open(check_package(path))
    try:
        return _rows_of(wb, path, BUDGET_SHEET) if BUDGET_SHEET in wb.sheetnames else None
    finally:
        wb.close()


def read_params(path) -> ParamSet:
    return read_workbook(path, with_test_data=False).params


def find_edits(path, params: ParamSet, limit: int | None = None) -> list[Edit]:
    """Cells that no longer hold the model's formula (overwritten by a value or by another
    formula), compared by meaning; and, as kind "rows", a Simulation sheet whose row count
    no longer fits dt and t_end.  The Summary's ranges are checked against the rows the
    sheet holds: an edit of dt or t_end changes no formula, only what the rows cover."""
    model = model_of(params)
    want_rows = n_rows(params)
    names = L.FormulaNames(L.Layout.plan(model, params, want_rows))   # the row formulas ignore the count
    first, later = _templates(model, names)
    cols = model.column_names()
    wb = _open(path)
    cells: list[Edit] = []
    try:
        if L.SIM_SHEET not in wb.sheetnames:
            raise SheetsimError(f"{path}: no {L.SIM_SHEET} sheet")
        ws = wb[L.SIM_SHEET]
        try:
            header = next(ws.iter_rows(min_row=1, max_row=1, values_only=True), ())
        except Exception as exc:           # openpyxl's parser on a damaged sheet
            raise bad_cell(path, L.SIM_SHEET, {}, exc) from None
        if list(header[:len(cols)]) != cols:
            raise SheetsimError(f"{path}: the {L.SIM_SHEET} sheet's columns are not this model's "
                                f"(row 1 was changed, or the parameters need other tables)")
        first_row = L.SIM_FIRST_ROW + 1
        rows = None
        for r, k, kind, found in scan(path, first, later, first_row, None, limit):
            if r == "rows":
                rows = k
                break
            cells.append(Edit(L.SIM_SHEET, f"{col_letters(k + 1)}{r}", cols[k], kind, found))
        sheet_rows = rows if rows else want_rows
        edits = _derived_and_summary_edits(wb, path, model, L.Layout.plan(model, params, sheet_rows)) + cells
    finally:
        wb.close()
    if rows is not None and rows != want_rows:
        edits.append(Edit(L.SIM_SHEET, f"rows {first_row}-{first_row + rows - 1}", "(all)", "rows",
                          f"{rows} timestep rows where dt and t_end now ask for {want_rows}"))
    if limit and len(edits) >= limit:
        return edits[:limit]
    return edits


def rows_note(edits, params: ParamSet) -> str | None:
    """What a "rows" edit means, in words: the time the sheet's rows cover against t_end."""
    e = next((e for e in edits if e.kind == "rows"), None)
    if e is None:
        return None
    had = int(e.found.split()[0])
    covered = (had - 1) * params["dt"]
    how = "fall short of" if had < n_rows(params) else "run past"
    return (f"the Simulation sheet's {had} rows cover {covered:g} s at dt {params['dt']:g} s: they {how} t_end "
            f"{params['t_end']:g} s ({n_rows(params)} rows)")


def _derived_and_summary_edits(wb, path, model, lay) -> list[Edit]:
    """Derived cells on Parameters and the Summary formulas, against the model's."""
    names = L.FormulaNames(lay)
    out = []
    grid = _param_grid(wb, path)
    for d in model.derived:
        try:
            c0, r0, _, _ = _target(wb, path, d.name)
        except SheetsimError:
            out.append(Edit(L.PARAM_SHEET, "?", d.name, "formula", "its defined name is missing"))
            continue
        found = grid.get((r0, c0))
        want = "=" + to_excel(d.expr, names)
        if not (isinstance(found, str) and found.startswith("=") and same_formula(found, want)):
            out.append(Edit(L.PARAM_SHEET, _cell(c0, r0), d.name, "value" if not isinstance(found, str) else "formula",
                            found))
    if L.SUMMARY_SHEET in wb.sheetnames:
        rows = {r[0]: (i, r[1]) for i, r in enumerate(_rows_of(wb, path, L.SUMMARY_SHEET), 1)
                if r and isinstance(r[0], str)}
        for item in model.summary:
            if item.key not in rows:
                out.append(Edit(L.SUMMARY_SHEET, "A?", item.key, "formula", "row missing"))
                continue
            r, found = rows[item.key]
            if not (isinstance(found, str) and found.startswith("=") and same_formula(found, summary_formula(item, lay, model))):
                out.append(Edit(L.SUMMARY_SHEET, f"B{r}", item.key, "value" if not isinstance(found, str) else "formula",
                                found))
    return out


def hazard_limits(params: ParamSet) -> dict[str, tuple[int, int]]:
    """How far (rows, columns) the cells verify recalculates may reach: the model's own, with
    room for an analyst's notes beside them."""
    model = model_of(params)
    lay = L.Layout.plan(model, params, n_rows(params))
    return {L.SIM_SHEET: (L.SIM_FIRST_ROW + lay.n_rows + 100, len(model.columns) + 100),
            L.SUMMARY_SHEET: (10_000, 100)}


def _rows_of(wb, path, sheet) -> list:
    """A sheet's rows as values; a damaged sheet is one line (where it is cut short)."""
    try:
        return list(wb[sheet].iter_rows(values_only=True))
    except Exception as exc:        # openpyxl's parser: ValueError, ParseError and others
        raise bad_cell(path, sheet, {}, exc) from None


def _param_grid(wb, path) -> dict:
    """The Parameters sheet's cells; a sheet openpyxl cannot parse (a NaN in a number cell,
    the XML cut short) is one line naming the cell and its parameter."""
    try:
        return _grid(wb[L.PARAM_SHEET])
    except Exception as exc:        # openpyxl's parser: ValueError, ParseError and others
        names = {}
        for name in [p.name for p in PARAMS]:
            try:
                c0, r0, _, _ = _target(wb, path, name)
            except SheetsimError:
                continue
            names[(r0, c0)] = name
        raise bad_cell(path, L.PARAM_SHEET, names, exc) from None


def _grid(sheet) -> dict:
    grid = {}
    for row in sheet.iter_rows():
        for cell in row:
            if cell.value is not None and hasattr(cell, "column"):
                grid[(cell.row, cell.column)] = cell.value
    return grid


def _meta(wb) -> dict:
    try:
        return {p.name: p.value for p in wb.custom_doc_props.props}
    except Exception:
        return {}


def _target(wb, path, name):
    from openpyxl.utils import column_index_from_string

    dn = wb.defined_names.get(name)
    if dn is None:
        raise SheetsimError(f"{path}: the defined name {name} is missing (it should point at its value cell on "
                            f"the {L.PARAM_SHEET} sheet)")
    m = _REF.match(dn.attr_text)
    if not m or m.group("sheet") != L.PARAM_SHEET:
        raise SheetsimError(f"{path}: defined name {name} = {dn.attr_text} does not point at the "
                            f"{L.PARAM_SHEET} sheet")
    c0, r0 = column_index_from_string(m.group("c0")), int(m.group("r0"))
    c1 = column_index_from_string(m.group("c1")) if m.group("c1") else c0
    r1 = int(m.group("r1")) if m.group("r1") else r0
    return c0, r0, c1, r1


def _cell(col: int, row: int) -> str:
    from openpyxl.utils import get_column_letter

    return f"{get_column_letter(col)}{row}"


_OPS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv,
        ast.Pow: operator.pow, ast.USub: operator.neg, ast.UAdd: operator.pos}


def constant_formula(text: str) -> float | None:
    """The value of a formula made only of numbers, + - * / ^ and parentheses (e.g.
    '=1300*1.1'); None for anything else (a reference, a name, a function)."""
    body = text.lstrip("=").strip()
    if not body or not re.fullmatch(r"[0-9.eE+\-*/^() ]+", body):
        return None
    try:
        tree = ast.parse(body.replace("^", "**"), mode="eval")
    except SyntaxError:
        return None

    def ev(node):
        if isinstance(node, ast.Expression):
            return ev(node.body)
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)):
            return float(node.value)
        if isinstance(node, ast.BinOp) and type(node.op) in _OPS:
            if isinstance(node.op, ast.Pow) and abs(ev(node.right)) > 64:
                raise ValueError("exponent too large")
            return _OPS[type(node.op)](ev(node.left), ev(node.right))
        if isinstance(node, ast.UnaryOp) and type(node.op) in _OPS:
            return _OPS[type(node.op)](ev(node.operand))
        raise ValueError("not a number expression")

    try:
        return float(ev(tree))
    except (ValueError, ZeroDivisionError, OverflowError, TypeError):
        return None


def _number(path, name, value, where):
    if value is None:
        raise SheetsimError(f"{path}: {name} at {where} is empty; expected a number")
    if isinstance(value, str) and value.startswith("="):
        number = constant_formula(value)
        if number is None:
            raise SheetsimError(f"{path}: {name} at {where} holds the formula {value}; expected a number "
                                f"(only plain arithmetic such as =1300*1.1 is accepted)")
        value = number
    if isinstance(value, str):     # a word would break the sheet's own formulas (even left/right)
        raise SheetsimError(f"{path}: {name} at {where} = {value!r}; expected a number")
    try:
        if name in {p.name for p in PARAMS}:
            return parse_value(name, value, where)
        if isinstance(value, bool) or isinstance(value, str):
            raise ValueError
        return float(value)
    except (SheetsimError, TypeError, ValueError):
        raise SheetsimError(f"{path}: {name} at {where} = {value!r}; expected a number") from None
