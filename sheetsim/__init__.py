"""sheetsim: the corkscrew-rollover spreadsheet model as software.

One definition of the columns (``sheetsim.model``) drives both a live-formula workbook
(``write_workbook``) and a fast evaluator (``simulate``); tests prove the two agree
through LibreOffice.
"""
from .errors import ParamError, SheetsimError, SimulationError
from .evaluator import derived_values, simulate, summarize
from .params import ParamSet, load_params

__version__ = "0.1.0"

__all__ = ["ParamError", "ParamSet", "SheetsimError", "SimulationError", "derived_values", "load_params",
           "simulate", "summarize", "write_workbook", "__version__"]


def write_workbook(params, path, **kwargs):
    """Write the live-formula workbook for ``params`` to ``path`` (see sheetsim.workbook)."""
    from .workbook import write_workbook as _write

    return _write(params, path, **kwargs)
