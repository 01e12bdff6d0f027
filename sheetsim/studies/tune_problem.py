"""Old path: moved to ``sheetsim.studies.tune.problem``; this name stays for one release."""
from .tune.problem import *  # noqa: F401,F403
