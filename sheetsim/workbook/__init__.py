"""The live-formula workbook (xlsxwriter)."""
from .layout import SCHEMA_VERSION, Layout
from .writer import write_workbook

__all__ = ["SCHEMA_VERSION", "Layout", "write_workbook"]
