"""Old path: moved to ``sheetsim.studies.tune.fit``; this name stays for one release."""
from .tune.fit import *  # noqa: F401,F403
