"""A sweep: headline results against one parameter."""
from __future__ import annotations

from typing import TYPE_CHECKING

from ..engine import simulate_batch
from ..params import ParamSet
from .common import check_name

if TYPE_CHECKING:
    import pandas as pd


def sweep(base: ParamSet, name: str, values, progress=None) -> pd.DataFrame:
    """Headline results against one parameter (e.g. speed_kmh from 60 to 100)."""
    check_name(name)
    result = simulate_batch([{name: float(v)} for v in values], base, progress=progress)
    return result.summaries
