"""Old path: moved to ``sheetsim.report.plots_uq``; these names stay here for one release."""
from .report.plots_uq import *  # noqa: F401,F403
