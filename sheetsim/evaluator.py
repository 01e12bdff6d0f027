"""Old path: the single run moved to ``sheetsim.engine`` (run, summary, derived) and the
model cache to ``sheetsim.model``; these names stay here for one release."""
from .engine import (derived_values, finish_summary, loop_inputs, n_rows, run_array, simulate,  # noqa: F401
                     summarize, summarize_array, summary_columns)
from .model import model_for, model_of  # noqa: F401
