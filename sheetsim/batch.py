"""Old path: moved to ``sheetsim.engine.batch``; these names stay here for one release."""
from .engine.batch import BatchResult, SUMMARY_SCALARS, grid, simulate_batch, variants_from  # noqa: F401
