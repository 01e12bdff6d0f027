"""Where everything sits in the workbook: the one place that maps model names to cells.

The writer uses it to place cells, the Excel back end (through ``FormulaNames``) to print
references, and ``verify`` to read values back.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from xlsxwriter.utility import xl_col_to_name, xl_rowcol_to_cell

from ..model import Model
from ..params import PARAMS, ParamSet

SCHEMA_VERSION = 1
PARAM_SHEET, SIM_SHEET, SUMMARY_SHEET, COLUMNS_SHEET = "Parameters", "Simulation", "Summary", "Columns"
SIM_HEADER_ROW, SIM_UNITS_ROW, SIM_FIRST_ROW = 0, 1, 2        # 0-based rows
PARAM_FIRST_ROW = 3                                            # first input row (0-based)


@dataclass
class Layout:
    model: Model
    n_rows: int
    param_rows: dict[str, int] = field(default_factory=dict)         # scalar (input or derived) -> row
    derived_rows: dict[str, int] = field(default_factory=dict)
    table_cells: dict[tuple[str, str], tuple[int, int, int]] = field(default_factory=dict)  # -> (col, r0, r1)
    table_blocks: dict[str, tuple[int, int, int, int]] = field(default_factory=dict)        # name -> r0,c0,r1,c1
    summary_rows: dict[str, int] = field(default_factory=dict)

    @classmethod
    def plan(cls, model: Model, params: ParamSet, n_rows: int) -> "Layout":
        lay = cls(model, n_rows)
        row = PARAM_FIRST_ROW
        for spec in PARAMS:
            lay.param_rows[spec.name] = row
            row += 1
        row += 2                                   # blank row, section title
        for d in model.derived:
            lay.param_rows[d.name] = row
            lay.derived_rows[d.name] = row
            row += 1
        for table, fields in model.tables.items():
            row += 2                               # blank row, section title
            header = row
            n = len(params.tables[table][fields[0]])
            for k, f in enumerate(fields):
                lay.table_cells[(table, f)] = (1 + k, header + 1, header + n)
            lay.table_blocks[table] = (header + 1, 1, header + n, len(fields))
            row = header + n + 1
        for k, item in enumerate(model.summary):
            lay.summary_rows[item.key] = 3 + k
        return lay

    # -- addresses ------------------------------------------------------------------
    def col_letter(self, name: str) -> str:
        return xl_col_to_name(self.model.column_names().index(name))

    def sim_col(self, name: str) -> int:
        return self.model.column_names().index(name)

    @property
    def last_row(self) -> int:                     # 0-based row of the last timestep
        return SIM_FIRST_ROW + self.n_rows - 1

    def sim_range(self, name: str) -> str:
        letter = self.col_letter(name)
        return f"{SIM_SHEET}!${letter}${SIM_FIRST_ROW + 1}:${letter}${self.last_row + 1}"

    def param_cell(self, name: str) -> str:
        return f"={PARAM_SHEET}!{xl_rowcol_to_cell(self.param_rows[name], 1, True, True)}"

    def table_range(self, table: str, field: str) -> str:
        col, r0, r1 = self.table_cells[(table, field)]
        return (f"={PARAM_SHEET}!{xl_rowcol_to_cell(r0, col, True, True)}:"
                f"{xl_rowcol_to_cell(r1, col, True, True)}")


def table_name(table: str, field: str) -> str:
    """Defined name of one column of a table, e.g. ramp_profile_distance."""
    return f"{table}_{field}"


class FormulaNames:
    """Reference printer for the Excel back end.  Column references come out as
    templates with {r} (this row) and {p} (previous row) so one template serves a column."""

    def __init__(self, layout: Layout):
        self.layout = layout
        self._letters = {n: xl_col_to_name(i) for i, n in enumerate(layout.model.column_names())}

    def param(self, name: str) -> str:
        if name not in self.layout.param_rows:
            raise KeyError(f"no parameter cell for {name}")
        return name

    def column(self, name: str, lag: int) -> str:
        return self._letters[name] + ("{p}" if lag else "{r}")

    def table(self, table: str, field: str) -> str:
        return table_name(table, field)
