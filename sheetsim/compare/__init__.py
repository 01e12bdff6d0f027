"""A test against a run: a lab test (or a CSV of Simulation columns) put onto the run's time
base with the provenance of every column (``onrun``), and the interpolation and RMS/peak errors the workbook's TestData sheet computes too
(``metrics``), over the window compared (``window``: by default while the model applies).
Above the engine and the lab room, below the workbook.

    from sheetsim.compare import load_test, errors
    test = load_test("examples/corkscrew_test", ps, cfc=60, t0_from="10ZERO000000EV00:2.5")
"""
from .metrics import errors, interpolate, model_values
from .onrun import load_test, prepare
from .window import ALL, Window, compared, parse_window

__all__ = ["ALL", "Window", "compared", "errors", "interpolate", "load_test", "model_values", "parse_window",
           "prepare"]
