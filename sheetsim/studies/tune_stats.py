"""Old path: moved to ``sheetsim.studies.tune.stats``; this name stays for one release."""
from .tune.stats import *  # noqa: F401,F403
