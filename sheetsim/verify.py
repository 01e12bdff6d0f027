"""Old path: moved to ``sheetsim.workbook.verify``; these names stay here for one release."""
from .workbook.verify import RTOL, ColumnDiff, agrees, compare_frames, compare_summary  # noqa: F401
