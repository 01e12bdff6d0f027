"""Old path: moved to ``sheetsim.report.plots``; these names stay here for one release."""
from .report.plots import *  # noqa: F401,F403
