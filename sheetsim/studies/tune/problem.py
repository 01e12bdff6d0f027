"""What a fit compares, and the residuals of any number of candidate values at once.

The free parameters are mapped onto the unit cube: a positive parameter by its logarithm
between its bounds (stiffnesses and dampings span decades), ``t_offset`` (the shift of the
measured time base, which may be negative) linearly.  The optimisers and the Sobol sample
work in that cube, so every direction has the same scale.

The residuals are taken at the measured samples inside the window: for each channel,
weight * (model - measured) / scale, with the model (1 ms rows) interpolated at the sample's
time on the model's time base, measured t + t_offset, and scale the channel's own spread in
the window, so degrees and metres weigh alike.  The set of samples is fixed for the whole
fit (those inside the window at every t_offset in its bounds), so the residual vector keeps
its length whatever the candidate.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ...compare.window import ALL, parse_window
from ...errors import ParamError, SheetsimError
from ...engine import simulate, simulate_batch
from ...model import model_of
from ...params import PARAM_BY_NAME, ParamSet
from ..common import check_name
from ...lab.cfc import cfc_filter

if TYPE_CHECKING:
    import pandas as pd

T_OFFSET = "t_offset"          # not a model parameter: a shift of the measured time base (s)
DEFAULT_FACTOR = 10.0          # default bounds: start / 10 .. start x 10
DEFAULT_T_OFFSET = 0.05        # default bounds of t_offset: +-50 ms
LOSSES = ("linear", "soft_l1", "huber", "cauchy")


@dataclass
class Free:
    """One fitted quantity: its bounds, its start and whether it is fitted in log space."""

    name: str
    low: float
    high: float
    start: float
    log: bool
    note: str = ""             # how the bounds were chosen

    def theta(self, value):
        """The fit's own coordinate: log(value) or value."""
        return np.log(value) if self.log else value

    def value(self, theta):
        return np.exp(theta) if self.log else theta

    @property
    def span(self) -> float:           # width of the bounds in theta
        return float(self.theta(self.high) - self.theta(self.low))

    def to_unit(self, value) -> float:
        return float((self.theta(value) - self.theta(self.low)) / self.span)

    def from_unit(self, u) -> float:
        return float(self.value(self.theta(self.low) + u * self.span))


def free_parameters(base: ParamSet, names, bounds: dict | None = None, t_offset: float = 0.0) -> list[Free]:
    """The free quantities with their bounds: given ones as they are, default ones /10..x10
    around the start (t_offset +-50 ms), narrowed where the explicit scheme would be unstable."""
    bounds = dict(bounds or {})
    names = list(names)
    if not names:
        raise SheetsimError("--free: name at least one parameter to fit, e.g. --free c_t_f,k_t_f,k_t_r")
    for n in names:
        if names.count(n) > 1:
            raise SheetsimError(f"--free: {n} is listed twice")
        if n != T_OFFSET:
            try:
                check_name(n)
            except SheetsimError as exc:
                raise SheetsimError(f"--free: {exc} (or t_offset, the shift of the measured time base)") from None
    for n in bounds:
        if n not in names:
            raise SheetsimError(f"--bounds {n}: not a free parameter (--free {','.join(names)})")
    out = []
    for n in names:
        if n != T_OFFSET and (PARAM_BY_NAME[n].rule in ("switch", "side", "choice") or n in ("dt", "t_end")):
            raise SheetsimError(f"--free {n}: {'a run setting' if n in ('dt', 't_end') else 'a switch'}, "
                                "not a value to fit")
        if n == T_OFFSET:
            lo, hi = bounds.get(n, (t_offset - DEFAULT_T_OFFSET, t_offset + DEFAULT_T_OFFSET))
            note = "given" if n in bounds else f"default start +-{DEFAULT_T_OFFSET * 1000:g} ms"
            _check_bounds(n, lo, hi, t_offset, positive=False)
            out.append(Free(n, float(lo), float(hi), float(t_offset), log=False, note=note))
            continue
        start = base[n]
        positive = PARAM_BY_NAME[n].rule in ("positive", "factor") or start > 0
        if n in bounds:
            lo, hi = bounds[n]
            note = "given"
        elif start > 0:
            lo, hi = start / DEFAULT_FACTOR, start * DEFAULT_FACTOR
            note = f"default start /{DEFAULT_FACTOR:g} .. x{DEFAULT_FACTOR:g}"
            lo, hi, narrowed = _stable_range(base, n, lo, hi)
            note += narrowed
        else:
            raise SheetsimError(f"--free {n}: its start is {start:g}, so there is no default range around it; "
                                f"give --bounds {n}=LOW,HIGH")
        log = positive and lo > 0
        _check_bounds(n, lo, hi, start, positive=log)
        out.append(Free(n, float(lo), float(hi), float(start), log=log, note=note))
    return out


def _check_bounds(name, lo, hi, start, positive):
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise SheetsimError(f"--bounds {name}={lo:g},{hi:g}: expected LOW < HIGH, both finite")
    if positive and lo <= 0:
        raise SheetsimError(f"--bounds {name}={lo:g},{hi:g}: expected 0 < LOW < HIGH")
    if not lo <= start <= hi:
        raise SheetsimError(f"--bounds {name}={lo:g},{hi:g}: the start {start:g} lies outside them; "
                            "widen the bounds or --set a start inside them")


def _light_copy(base: ParamSet) -> ParamSet:
    """A new values dict on shared tables and notes: nothing downstream mutates them, and a
    deep copy per candidate would cost more than its run."""
    return ParamSet(dict(base.values), base.tables, base.notes, base.origin, base.vehicle, base.ramp)


def _valid(base: ParamSet, name: str, value: float) -> bool:
    ps = _light_copy(base)
    ps.values[name] = value
    try:
        ps.validate()
    except ParamError:
        return False
    return True


def _stable_range(base, name, lo, hi):
    """Shrink a default bound to where validate() accepts the value (the other parameters at
    their starts): a damping x10 can exceed what the explicit scheme takes at this dt."""
    note = []
    start = base[name]
    for side, bound in (("upper", hi), ("lower", lo)):
        if _valid(base, name, bound):
            continue
        good, bad = math.log(start), math.log(bound)
        for _ in range(40):                  # bisection in log space to ~1e-10 of the span
            mid = 0.5 * (good + bad)
            good, bad = (mid, bad) if _valid(base, name, math.exp(mid)) else (good, mid)
        edge = math.exp(good) * (0.999 if side == "upper" else 1.001)   # just inside
        lo, hi = (lo, edge) if side == "upper" else (edge, hi)
        note.append(f"{side} narrowed to {edge:.4g}, where the run is still valid")
    return lo, hi, ("; " + "; ".join(note)) if note else ""


class Problem:
    """The fit's residuals over the window; ``evaluate(U)`` runs many candidates as one batch."""

    def __init__(self, base: ParamSet, test: pd.DataFrame, free: list[Free], *, window=None, weights=None,
                 loss: str = "linear", f_scale: float = 0.1, t_offset: float = 0.0):
        if loss not in LOSSES:
            raise SheetsimError(f"--loss {loss}: expected one of {', '.join(LOSSES)}")
        if not (math.isfinite(f_scale) and f_scale > 0):
            raise SheetsimError(f"--f-scale {f_scale:g}: expected a positive number")
        self.free, self.loss, self.f_scale = free, loss, float(f_scale)
        self.names = [f.name for f in free]
        self.offset_index = self.names.index(T_OFFSET) if T_OFFSET in self.names else None
        # the start of t_offset when free, else the known shift used throughout
        self.t_offset0 = free[self.offset_index].start if self.offset_index is not None else float(t_offset)
        # plain arrays: a test cut from a simulated frame carries attrs["model"], which pandas
        # deep-copies on every column access
        table = test.to_numpy(dtype=float)
        self.test_t = table[:, 0]
        channels = [str(c) for c in test.columns[1:]]
        weights = dict(weights or {})
        for ch, w in weights.items():
            if ch not in channels:
                raise SheetsimError(f"--weight {ch}: not a measured channel (the test data has {', '.join(channels)})")
            if not (math.isfinite(w) and w >= 0):
                raise SheetsimError(f"--weight {ch}={w:g}: expected a number >= 0")
        self.channels = [c for c in channels if weights.get(c, 1.0) > 0]
        if not self.channels:
            raise SheetsimError("--weight: every channel has weight 0; nothing is left to compare")
        self.weights = {c: float(weights.get(c, 1.0)) for c in self.channels}
        self.raw = {c: table[:, 1 + channels.index(c)] for c in self.channels}
        # --cfc-model: the model's channels are filtered the way the test's were, on its own grid
        self.cfc_model = test.attrs.get("cfc_model")
        self.cfc_standard = test.attrs.get("cfc_standard", "J211")
        self.window, self.window_note = self._window(base, window)
        self.base = base.with_values(t_end=self.window[1]) if base["t_end"] != self.window[1] else base
        dt = self.base["dt"]
        self.t_model = np.arange(math.floor(self.window[1] / dt + 1e-9) + 1) * dt
        self._select(self.window)
        self.scale = {c: max(float(np.std(self.meas[c])), 1e-9) for c in self.channels}
        model = model_of(self.base)
        self.units = {c: next(col.unit for col in model.columns if col.name == c) for c in self.channels}
        self.runs = 0            # model runs made
        self.batches = 0         # simulate_batch calls made

    # -- the window ------------------------------------------------------------------
    def _offsets(self) -> tuple[float, float]:
        if self.offset_index is None:
            return self.t_offset0, self.t_offset0
        f = self.free[self.offset_index]
        return f.low, f.high

    def _window(self, base, window):
        """Model times compared (model t = measured t + t_offset); by default the measured
        range on the model's time base at any t_offset in its bounds, from t = 0, cut at the
        start's first ground contact."""
        lo_off, hi_off = self._offsets()
        reach = (max(self.test_t[0] + lo_off, 0.0), self.test_t[-1] + hi_off)
        window = parse_window(window)
        if window == ALL:                  # past first ground contact too, as asked
            return reach, "the whole test (--window all)"
        if window is not None:
            t0, t1 = window
            if not t0 < t1:
                raise SheetsimError(f"--window {t0:g}:{t1:g}: expected T0 < T1")
            if t0 < reach[0] - 1e-9 or t1 > reach[1] + 1e-9:
                shift = f" with t_offset in [{lo_off:g}, {hi_off:g}] s" if self.offset_index is not None else ""
                raise SheetsimError(f"--window {t0:g}:{t1:g}: expected inside the measured range on the model's "
                                    f"time base, {reach[0]:g}..{reach[1]:g} s{shift}")
            return (float(t0), float(t1)), "given"
        t0, t1 = reach
        end = contact_end(base.with_values(t_end=max(t1, base["dt"])))
        if end is not None and end < t1:
            return (t0, end), "the measured range, cut at the start's first ground contact"
        return (t0, t1), "the measured range"

    def _select(self, window):
        """The measured samples compared: those inside the window at every t_offset in its
        bounds, so the residual vector keeps its length whatever the candidate."""
        lo_off, hi_off = self._offsets()
        keep = (self.test_t + lo_off >= window[0] - 1e-12) & (self.test_t + hi_off <= window[1] + 1e-12)
        if keep.sum() <= len(self.free):
            raise SheetsimError(f"--window {window[0]:g}:{window[1]:g}: {int(keep.sum())} measured samples inside it, "
                                f"too few for {len(self.free)} free parameters")
        self.sample_t = self.test_t[keep]
        self.meas = {c: self.raw[c][keep] for c in self.channels}
        n = int(keep.sum())
        self.slices = {c: slice(k * n, (k + 1) * n) for k, c in enumerate(self.channels)}
        self.m = n * len(self.channels)

    def cut_window(self, end: float) -> Problem:
        """The same problem with the window ending earlier (the fitted run touched down sooner);
        the channels keep their scales, so costs stay comparable."""
        new = object.__new__(Problem)
        new.__dict__.update(self.__dict__)
        new.window = (self.window[0], float(end))
        new.window_note = "the measured range, cut at the fitted run's first ground contact"
        new.base = self.base.with_values(t_end=end)
        new.t_model = self.t_model[self.t_model <= end + 1e-12]
        new._select(new.window)
        return new

    # -- candidates ------------------------------------------------------------------
    def values(self, u) -> dict[str, float]:
        return {f.name: f.from_unit(x) for f, x in zip(self.free, u)}

    def params_for(self, u) -> ParamSet | None:
        """The candidate's parameter set, or None where it is not a valid run."""
        ps = _light_copy(self.base)
        for f, x in zip(self.free, u):
            if f.name != T_OFFSET:
                ps.values[f.name] = f.from_unit(x)
        try:
            return ps.validate()
        except ParamError:
            return None

    def offset(self, u) -> float:
        return self.free[self.offset_index].from_unit(u[self.offset_index]) if self.offset_index is not None \
            else self.t_offset0

    def residuals(self, series: pd.DataFrame, offset: float) -> np.ndarray:
        """The model, linearly interpolated at the measured samples' times on its time base,
        less the measurements: the noise stays where it was measured whatever t_offset."""
        # one to_numpy, no column indexing: pandas deep-copies attrs (the whole model) per column
        values = series.to_numpy()
        where = {c: k for k, c in enumerate(series.columns)}
        t = self.sample_t + offset
        rows = self.t_model.size
        if len(values) < rows:       # broke down after the model's window: its last row held
            values = np.concatenate([values, np.repeat(values[-1:], rows - len(values), axis=0)])
        return np.concatenate([self.weights[c] * (np.interp(t, self.t_model, self._model(values[:rows, where[c]]))
                                                  - self.meas[c]) / self.scale[c] for c in self.channels])

    def _model(self, column: np.ndarray) -> np.ndarray:
        if not self.cfc_model:
            return column
        return cfc_filter(column, self.base["dt"], self.cfc_model, self.cfc_standard)

    def evaluate(self, U) -> list[np.ndarray | None]:
        """Residual vectors of many candidates (rows of U, in the unit cube), run as one batch;
        None for a candidate that is not a valid run."""
        U = np.atleast_2d(np.asarray(U, dtype=float))
        sets, index = [], []
        for i, u in enumerate(U):
            ps = self.params_for(u)
            if ps is not None:
                sets.append(ps)
                index.append(i)
        out: list = [None] * len(U)
        for i, frame in zip(index, self._run(sets) if sets else []):
            if frame is not None:
                out[i] = self.residuals(frame, self.offset(U[i]))
        return out

    def _run(self, sets):
        """One simulate_batch call; should a variant break down (the batch stops at it), the
        batch is split in halves so the others still count."""
        self.batches += 1
        self.runs += len(sets)
        try:
            return simulate_batch(sets, self.base, series=self.channels, progress=False).series
        except SheetsimError:
            if len(sets) == 1:
                return [None]
            half = len(sets) // 2
            return self._run(sets[:half]) + self._run(sets[half:])

    # -- the objective ---------------------------------------------------------------
    def rho(self, r: np.ndarray) -> np.ndarray:
        """The loss of each residual, as scipy's least_squares applies it (cost = sum / 2)."""
        z = (r / self.f_scale) ** 2
        if self.loss == "linear":
            rz = z
        elif self.loss == "soft_l1":
            rz = 2 * (np.sqrt(1 + z) - 1)
        elif self.loss == "huber":
            rz = np.where(z <= 1, z, 2 * np.sqrt(z) - 1)
        else:
            rz = np.log1p(z)
        return self.f_scale ** 2 * rz

    def weight(self, r: np.ndarray) -> np.ndarray:
        """rho'(z): the weight an iteratively reweighted fit gives each residual at the optimum."""
        z = (r / self.f_scale) ** 2
        if self.loss == "linear":
            return np.ones_like(r)
        if self.loss == "soft_l1":
            return 1 / np.sqrt(1 + z)
        if self.loss == "huber":
            return np.where(z <= 1, 1.0, 1 / np.sqrt(np.maximum(z, 1)))
        return 1 / (1 + z)

    def cost(self, r) -> float:
        return math.inf if r is None else 0.5 * float(np.sum(self.rho(r)))

    def channel_rms(self, r: np.ndarray) -> dict[str, float]:
        """RMS of model - measured per channel, in the channel's own unit."""
        return {c: float(np.sqrt(np.mean((r[self.slices[c]] * self.scale[c] / self.weights[c]) ** 2)))
                for c in self.channels}


def contact_end(ps: ParamSet) -> float | None:
    """The last time the paper's model applies (model_valid = 1), if it stops before t_end."""
    frame = simulate(ps)
    values = frame.to_numpy()          # (not frame[...]: pandas would deep-copy attrs["model"])
    valid = values[:, frame.columns.get_loc("model_valid")]
    if valid[-1] == 1:
        return None
    return float(values[np.flatnonzero(valid == 1)[-1], frame.columns.get_loc("t")])
