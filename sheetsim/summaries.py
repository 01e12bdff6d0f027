"""Old path: moved to ``sheetsim.engine.kernel`` (and ``as_summary`` to engine.summary);
these names stay here for one release."""
from .engine.kernel import kernel_summaries  # noqa: F401
from .engine.summary import as_summary  # noqa: F401
