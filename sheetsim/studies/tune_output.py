"""Old path: moved to ``sheetsim.studies.tune.output``; this name stays for one release."""
from .tune.output import *  # noqa: F401,F403
