"""When Sobol' indices cannot be trusted: one warning for a study whose indices are not
resolved at its sample count, naming the count to use; none for a well-resolved study.

An index is not resolved when (SALib's ``*_conf`` is the half-width of the bootstrap 95 %
interval):

- its interval is wider than ``WIDTH``: +- more than 0.1 of the output's variance;
- S1 > ST beyond their intervals (S1 - S1_conf > ST + ST_conf): a first-order index can
  never exceed the total one, so the estimator's noise shows;
- S1 < 0 beyond its interval (S1 + S1_conf < 0): a share of variance is never negative.

The intervals shrink as 1/sqrt(N), so the count named makes the widest interval 0.8 x
WIDTH (a margin: a bootstrap interval is itself noisy), at least 4 x N (the other two are
noise of the same order), as a power of 2.  Measured (docs/report.md): the README's study
(27 inputs, 3 outputs) warns at 64 samples, is resolved at 512 (widest +-0.058) and 8192;
SALib's Ishigami function at 1024 has its widest at +-0.078 to +-0.097 over 20 seeds.
"""
from __future__ import annotations

import math

WIDTH = 0.1            # largest 95 % half-width of an index (share of variance) taken as resolved
MARGIN = 0.8           # the count named aims this far inside WIDTH
SHOWN = 3              # problems named in the warning; the rest counted


def sobol_problems(indices: dict, width: float = WIDTH) -> list[str]:
    """Each unresolved index in words: S1 > ST and negative S1 first (the indices contradict
    themselves), then the widest intervals; ``indices`` as ``global_sensitivity.analyse``
    returns them: {output: {factor: {S1, S1_conf, ST, ST_conf}}}."""
    found = []
    for output, table in indices.items():
        for name, s in table.items():
            s1, c1, st, ct = (float(s[k]) for k in ("S1", "S1_conf", "ST", "ST_conf"))
            where = f"{output}: {name}"
            if s1 - c1 > st + ct:
                found.append((0, st - s1, f"{where} S1 {s1:.3f} > ST {st:.3f} beyond their intervals"))
            if s1 + c1 < 0:
                found.append((0, s1, f"{where} S1 {s1:.3f} < 0 beyond its interval"))
            for key, conf in (("S1", c1), ("ST", ct)):
                if not math.isfinite(conf) or conf > width:
                    found.append((1, -conf if math.isfinite(conf) else -math.inf,
                                  f"{where} {key} interval +-{conf:.3f}, wider than +-{width:g}"))
    return [text for *_, text in sorted(found)]


def samples_needed(indices: dict, samples: int, width: float = WIDTH) -> int:
    """The base sample count (a power of 2) whose widest interval is 0.8 x ``width``, at
    least 4 x ``samples``: the intervals shrink as 1/sqrt(N)."""
    confs = [float(s[k]) for table in indices.values() for s in table.values() for k in ("S1_conf", "ST_conf")]
    widest = max((c for c in confs if math.isfinite(c)), default=width)
    need = max(4 * samples, samples * (widest / (MARGIN * width)) ** 2)
    return 1 << max(int(math.ceil(math.log2(need) - 1e-9)), 1)


def sobol_caveat(indices: dict, samples: int, width: float = WIDTH, detail: bool = True) -> str | None:
    """One warning naming the problems (``detail``; else only how many, for a figure's
    note) and the sample count to use, or None when every index is resolved."""
    problems = sobol_problems(indices, width)
    if not problems:
        return None
    if detail:
        shown = "; ".join(problems[:SHOWN])
        more = len(problems) - SHOWN
        if more > 0:
            shown += f"; and {more} more"
    else:
        shown = f"{len(problems)} problem{'s' if len(problems) > 1 else ''}: the command's warning names them"
    return (f"Sobol indices not resolved at {samples} samples ({shown}): use --samples "
            f"{samples_needed(indices, samples, width)} or more")
