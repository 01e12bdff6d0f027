"""sheetsim: the corkscrew-rollover spreadsheet model as software.

One definition of the columns (``sheetsim.model``) drives both a live-formula workbook
(``write_workbook``) and a fast evaluator (``simulate``); tests prove the two agree
through LibreOffice.
"""
from . import console as _console
from . import signals as _signals

_signals.install_early()        # the console script: a Ctrl-C during the imports below is one line
_console.one_blas_thread()      # and its linear algebra on one thread (the workers are the parallelism)
from ._version import __version__  # noqa: E402
from .engine import BatchResult, derived_values, simulate, simulate_batch, summarize  # noqa: E402
from .errors import ParamError, SheetsimError, SimulationError  # noqa: E402
from .params import ParamSet, load_params  # noqa: E402

__all__ = ["BatchResult", "ParamError", "ParamSet", "SheetsimError", "SimulationError", "derived_values",
           "load_params", "load_test", "read_workbook", "simulate", "simulate_batch", "summarize", "write_workbook",
           "__version__"]


# the workbook and the test loaders are imported when first called: ``import sheetsim`` (and
# every command's start) stays free of openpyxl, xlsxwriter and the lab readers


def load_test(path, params=None, **kwargs):
    """A lab test (ISO-MME folder, .mme, .zip, CSV of channel codes) or a CSV of Simulation
    columns on the run's time base (see sheetsim.compare.load_test)."""
    from .compare import load_test as _load

    return _load(path, params, **kwargs)


def read_workbook(path):
    """What an analyst's workbook holds: ``.params`` (a ParamSet, validated), ``.notes``,
    ``.test_data`` (DataFrame or None).  Raises SheetsimError naming sheet and cell."""
    from .workbook.reader import read_workbook as _read  # only when called: start-up

    return _read(path)


def write_workbook(params, path, **kwargs):
    """Write the live-formula workbook for ``params`` to ``path`` (see sheetsim.workbook)."""
    from .workbook import write_workbook as _write  # only when called: start-up

    return _write(params, path, **kwargs)
