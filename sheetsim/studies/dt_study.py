"""Timestep study: how much of an answer is the timestep.

The same parameter set is run at dt, dt/2, dt/4 (``halvings`` times halved; t_end and every
other value unchanged).  For each headline value the last three runs give the observed order
of convergence and the Richardson-extrapolated value:

    p = log2((v1 - v2) / (v2 - v3)),    v_extrapolated = v3 + (v3 - v2) / (2^p - 1)

with v1, v2, v3 the values at h, h/2, h/4.  The degenerate cases are reported as such, each
with a ``status`` (and nulls rather than made-up numbers):

- ``ok``: the differences shrink monotonically; order and extrapolated value given.
- ``missing``: the event did not happen in some run (its values are None there); order and
  extrapolated value None.
- ``converged``: the two finest runs give the same value (v2 == v3); order None (not inf:
  JSON has no infinity, and an infinite order says nothing more), extrapolated = that value.
- ``quantised``: an event time whose last change is within the time quantum.  Event times
  are the first row at which the event is seen, so each is a multiple of its run's dt and
  late by up to one step; a change |v2 - v3| of at most one step of the dt/2 run cannot be
  told from that quantisation.  Order None, extrapolated = the finest run's value.
- ``non-monotone``: the two differences have different signs (or the first is zero and the
  second not): "not converging monotonically"; order and extrapolated value None.
- ``diverging``: the differences have the same sign but do not shrink (|v1 - v2| <=
  |v2 - v3|): the observed order (<= 0) is given, the extrapolated value is None.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

from ..engine import as_summary, derived_values, n_rows
from ..engine.kernel import summary_arrays
from ..errors import SheetsimError
from ..model import model_of
from ..params import ParamSet
from ..params.paramset import unknown_message

DT_KEYS = ("ramp_exit_time_s", "rear_exit_time_s", "roll_at_exit_deg", "roll_rate_at_exit_deg_s", "pitch_at_exit_deg",
           "peak_roll_rate_on_ramp_deg_s", "ground_contact_time_s", "roll_at_contact_deg", "pitch_at_contact_deg",
           "max_wheel_speed_m_s")
SLIDE_KEYS = ("rest_time_s", "final_roll_deg", "sliding_distance_m")     # added when slide_on = 1
SLOW_ORDER = 0.5         # below this observed order the extrapolation leans on a far-from-asymptotic sequence
DOMINATED_PCT = 1.0      # a value "dominated by the timestep": dt/2 -> dt/4 changes it by more than this

STATUS_TEXT = {
    "ok": "converging",
    "missing": "event not reached in every run",
    "converged": "converged (the two finest runs agree)",
    "quantised": "within the time quantum (event times are multiples of each run's dt)",
    "non-monotone": "not converging monotonically",
    "diverging": "diverging (the change does not shrink as dt halves)",
}


@dataclass(frozen=True)
class Richardson:
    order: float | None
    extrapolated: float | None
    status: str


def richardson(v1, v2, v3, quantum: float | None = None) -> Richardson:
    """Observed order and Richardson extrapolation from values at h, h/2, h/4.

    ``quantum``: for an event time, the step of the h/2 run (a change |v2 - v3| no larger is
    quantisation).  The statuses are those of the module docstring."""
    if any(v is None or not math.isfinite(v) for v in (v1, v2, v3)):
        return Richardson(None, None, "missing")
    d1, d2 = v1 - v2, v2 - v3
    if d2 == 0:
        return Richardson(None, v3, "converged")
    if quantum is not None and abs(d2) <= quantum * (1 + 1e-9):
        return Richardson(None, v3, "quantised")
    if d1 == 0 or (d1 > 0) != (d2 > 0):
        return Richardson(None, None, "non-monotone")
    ratio = d1 / d2
    order = math.log2(ratio)
    if ratio <= 1:
        return Richardson(order, None, "diverging")
    return Richardson(order, v3 + (v3 - v2) / (ratio - 1), "ok")     # 2^p - 1 = ratio - 1 exactly


@dataclass
class DtStudy:
    """One parameter set at dt, dt/2, ...: per headline value its values (one per dt, None
    where the event did not happen), observed order, extrapolated value and status."""
    dts: list[float]
    t_end: float
    t_last: list[float]                                   # the last row's time in each run
    units: dict[str, str]
    values: dict[str, list] = field(default_factory=dict)
    order: dict[str, float | None] = field(default_factory=dict)
    extrapolated: dict[str, float | None] = field(default_factory=dict)
    status: dict[str, str] = field(default_factory=dict)
    time_keys: tuple[str, ...] = ()                       # event times read as a row's t (multiples of each dt)
    vehicle: str = ""
    ramp: str = ""

    @property
    def keys(self) -> list[str]:
        return list(self.values)

    def change_pct(self, key: str) -> float | None:
        """|v(finest) - v(next finest)| as a percentage of |v(finest)| (None if missing)."""
        v2, v3 = self.values[key][-2], self.values[key][-1]
        if v2 is None or v3 is None:
            return None
        if v3 == 0:
            return 0.0 if v2 == 0 else math.inf
        return abs(v3 - v2) / abs(v3) * 100

    def dominated(self, pct: float = DOMINATED_PCT) -> list[str]:
        """Values the timestep dominates: the last halving changes them by more than ``pct``
        percent, or the event happens in some runs and not in others."""
        out = []
        for k, vals in self.values.items():
            reached = [v is not None for v in vals]
            if any(reached) and not all(reached):
                out.append(k)
            elif all(reached) and self.change_pct(k) > pct:
                out.append(k)
        return out

    def note(self, key: str) -> str:
        """The status in words; for a missing event, which runs lack it."""
        status = self.status[key]
        if status == "ok" and self.order[key] < SLOW_ORDER:
            return f"converging slowly (order below {SLOW_ORDER:g}: the extrapolated value is a rough guide)"
        if status == "missing":
            lacking = [dt_label(i) for i, v in enumerate(self.values[key]) if v is None]
            return ("event not reached in any run" if len(lacking) == len(self.dts)
                    else f"event not reached at {', '.join(lacking)}")
        return STATUS_TEXT[status]

    def to_dict(self) -> dict:
        """``{KEY: {"values": [v_dt, v_dt2, ...], "order": p, "extrapolated": v, "status": s}}``,
        None (JSON null) where there is no number."""
        return {k: {"values": list(self.values[k]), "order": self.order[k],
                    "extrapolated": self.extrapolated[k], "status": self.status[k]} for k in self.values}

    def to_json(self, **dumps) -> str:
        return json.dumps(self.to_dict(), **dumps)


def dt_study(base: ParamSet, keys=None, halvings: int = 2, engine: str = "auto") -> DtStudy:
    """Run ``base`` at dt, dt/2, ... dt/2^halvings (t_end and all else unchanged) and estimate,
    from the three finest runs, each headline value's order of convergence and its
    Richardson-extrapolated value."""
    if isinstance(halvings, bool) or not isinstance(halvings, int) or halvings < 2:
        raise SheetsimError(f"halvings = {halvings!r}: expected an integer of at least 2 (three runs give an order)")
    base = base.copy().validate()                          # dt itself: the usual one-line stability error
    model = model_of(base)
    items = {item.key: item for item in model.summary}
    if keys is None:
        keys = list(DT_KEYS) + (list(SLIDE_KEYS) if base["slide_on"] > 0 else [])
    else:
        keys = list(dict.fromkeys(keys))
        for k in keys:
            if k not in items or k == "contact_point":
                known = [n for n in items if n != "contact_point"]
                raise SheetsimError(unknown_message("summary value", k, known)
                                    if k not in items else f"{k}: a rear point number, not a quantity to converge")
    dt = base["dt"]
    runs = []
    for k in range(halvings + 1):
        ps = base.copy()
        if k:
            ps.set("dt", dt / 2 ** k, origin=f"dt study, dt/{2 ** k}")
            try:
                ps.validate()                               # stability only improves; the row limit may not
            except SheetsimError as exc:
                raise SheetsimError(f"timestep study, the {dt_label(k)} run: {exc}") from None
        assert ps["t_end"] == base["t_end"]
        runs.append(ps)
    # one call of the batch kernel: the three timesteps are three variants of the base
    # (each summary equals its single run's, bit for bit)
    variants = [{}] + [{"dt": ps["dt"]} for ps in runs[1:]]
    try:
        table = summary_arrays(base, variants, engine=engine, varied=["dt"])      # arrays: no pandas
    except SheetsimError as exc:
        raise SheetsimError("timestep study: " + str(exc)) from None
    summaries = [as_summary(dict(zip(table.keys, row)), model) for row in table.values]
    study = DtStudy(dts=[ps["dt"] for ps in runs], t_end=base["t_end"],
                    t_last=[(n_rows(ps) - 1) * ps["dt"] for ps in runs],
                    units={k: items[k].unit for k in keys},
                    time_keys=_row_times(base, keys, items),
                    vehicle=base.vehicle, ramp=base.ramp)
    for k in keys:
        vals = [None if s[k] is None else float(s[k]) for s in summaries]
        quantum = study.dts[-2] if k in study.time_keys else None
        r = richardson(*vals[-3:], quantum=quantum)
        if r.status != "missing" and any(v is None for v in vals):
            r = Richardson(None, None, "missing")           # an early (coarse) run lacks the event
        study.values[k], study.order[k] = vals, r.order
        study.extrapolated[k], study.status[k] = r.extrapolated, r.status
    return study


def dt_label(i: int) -> str:
    """The i-th run's timestep as the user sees it: dt, dt/2, dt/4, ..."""
    return "dt" if i == 0 else f"dt/{2 ** i}"


def _row_times(base: ParamSet, keys, items) -> tuple[str, ...]:
    """The event times read as a row's t (multiples of each run's dt); with step_fraction the
    ramp exit, ground contact and body contact are interpolated instants instead."""
    within = derived_values(base)["step_fraction"] > 0
    return tuple(k for k in keys if items[k].kind == "first_time" and (items[k].value == "t" or not within))
