"""Old path: a test against a run moved to ``sheetsim.compare`` (and the TestData sheet's
reader to ``sheetsim.workbook.testdata_sheet``); these names stay here for one release."""
from .compare import errors, interpolate, load_test_data, model_values  # noqa: F401
from .workbook.testdata_sheet import read_test_data_sheet  # noqa: F401
