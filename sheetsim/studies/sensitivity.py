"""One-at-a-time sensitivity (the tornado): each parameter -X % and +X %."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

from ..errors import SheetsimError
from ..engine import simulate_batch
from ..params import ParamSet
from .common import HEADLINE, check_name

if TYPE_CHECKING:
    import pandas as pd


def sensitivity(base: ParamSet, names, pct: float = 10.0, outputs=HEADLINE) -> pd.DataFrame:
    """Each parameter at -pct% and +pct%: the change in each output from the nominal run."""
    import pandas as pd

    for n in names:
        check_name(n)
    if not 0 < pct < 100:
        raise SheetsimError(f"--pct {pct:g}: expected a percentage between 0 and 100")
    variants = []
    for n in names:
        variants += [{n: base[n] * (1 - pct / 100)}, {n: base[n] * (1 + pct / 100)}]
    # the nominal run is the batch's first variant: every number from one path
    table = simulate_batch([{}] + variants, base, progress=False).summaries
    nominal, table = table.iloc[0], table.iloc[1:]
    if nominal["refused"]:
        raise SheetsimError(f"the nominal run is refused: {nominal['refused_reason']}")
    rows = []
    for i, n in enumerate(names):
        lo, hi = table.iloc[2 * i], table.iloc[2 * i + 1]
        row = {"parameter": n, "nominal_value": base[n], "low_value": base[n] * (1 - pct / 100),
               "high_value": base[n] * (1 + pct / 100)}
        for out in outputs:
            ref = nominal[out]
            row[f"{out}_nominal"] = ref
            row[f"{out}_low"] = lo[out]
            row[f"{out}_high"] = hi[out]
            row[f"{out}_swing"] = (abs(hi[out] - lo[out]) if None not in (hi[out], lo[out])
                                   and not (pd.isna(hi[out]) or pd.isna(lo[out])) else math.nan)
        rows.append(row)
    return pd.DataFrame(rows).sort_values(f"{outputs[0]}_swing", ascending=False, ignore_index=True)
