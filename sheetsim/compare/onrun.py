"""A test put onto a run's time base: ``load_test(path, params, ...)`` takes any test file the
lab's table of readers recognises (sheetsim.lab.readers: an ISO-MME test, a CSV of lab channels
or of Simulation columns, ...), read once there, and returns a DataFrame: ``t`` (model time from the ramp toe, every
``dt``) then one column per measured model column.  ``frame.attrs`` holds ``provenance`` (one
dict per column), ``notes`` (channels left out and why), ``source``, ``t0``, ``cfc``,
``cfc_standard`` and ``cfc_model``.

The lab room (``sheetsim.lab``) reads, maps, converts, filters and finds time zero on the
test's own time base; this room gives it the model's columns and units and resamples.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..errors import SheetsimError
from ..lab.cfc import check_cfc
from ..lab.isomme import LabTest
from ..lab.load import process, standard_key
from ..lab.mapping import Mapping, load_mapping
from ..lab.readers import Known, read_test
from ..lab.simcsv import SimulationTest
from ..lab.timezero import parse_t0
from ..model import model_of
from ..params import load_params
from .csvclass import class_notes, refilter, stated_model_class, stated_text

if TYPE_CHECKING:
    import pandas as pd


def load_test(path, params=None, *, channels=None, cfc=None, standard: str = "J211", cfc_model="same",
              t0=None, t0_from=None) -> pd.DataFrame:
    """The measurements of ``path`` on the model's time base (see the module docstring).
    ``params`` (a ParamSet, default the convertible) gives the columns, dt and g.
    ``cfc_model``: the class the model's outputs are filtered by before they are compared;
    "same" (the default) is ``cfc``, the test's own (none when the test is not filtered), or
    the class a CSV states (``# cfc = N``); None or "none" compares them unfiltered."""
    params = params if params is not None else load_params("convertible")
    columns = model_of(params).column_names()
    standard = standard_key(standard)
    asked, cfc_model = cfc_model, model_class(cfc_model, cfc)
    if cfc_model is not None:
        cfc_model = check_cfc(cfc_model, params["dt"], standard, what=f"the model's outputs (dt {params['dt'] * 1000:g} ms)")
    path = Path(path)
    mapping = load_mapping(channels, columns)
    units_of = {c.name: c.unit for c in model_of(params).columns}
    test = read_test(path, Known(tuple(columns), units_of, mapping))      # the one door (sheetsim.lab.readers)
    if isinstance(test, SimulationTest):
        return _simulation_on_run(test, params, channels=channels, cfc=cfc, standard=standard, asked=asked,
                                  cfc_model=cfc_model, t0=t0, t0_from=t0_from)
    return prepare(test, params, mapping=mapping, cfc=cfc, standard=standard,
                   cfc_model=asked, t0=t0, t0_from=t0_from)


def _simulation_on_run(sim: SimulationTest, params, *, channels, cfc, standard, asked, cfc_model, t0,
                       t0_from) -> pd.DataFrame:
    """A CSV of Simulation columns, already the model's columns and units: its filter class
    (sheetsim.compare.csvclass) and --t0, nothing else."""
    path = sim.path
    for name, value in (("--channels", channels), ("--t0-from", t0_from)):
        if value is not None:
            raise SheetsimError(f"{path}: {name} applies to lab channels (ISO-MME tests and CSVs of channel "
                                "codes); this CSV's columns are already Simulation columns")
    test, stated, notes = sim.frame, sim.stated, sim.notes
    said = stated_text(stated)
    if cfc is not None:                     # the class asked for wins (sheetsim.compare.csvclass)
        said = refilter(test, path, stated, cfc, standard)
    elif _is_same(asked):
        cfc_model = stated_model_class(stated, params["dt"], standard, notes)
    notes += class_notes(stated, said, cfc, cfc_model, standard)
    if t0 is not None:
        test["t"] = test["t"] - parse_t0(t0)
    test.attrs.update(source=str(path), kind=sim.kind, t0=None if t0 is None else parse_t0(t0),
                      t0_how="--t0" if t0 is not None else "", cfc=cfc if cfc is not None else stated.cfc or None,
                      cfc_standard=standard, cfc_model=cfc_model, notes=notes, provenance=[])
    return test


def _is_same(cfc_model) -> bool:
    """--cfc-model left at (or given as) same: the test's class."""
    return isinstance(cfc_model, str) and cfc_model.strip().lower() == "same"


def model_class(cfc_model, cfc):
    """--cfc-model as given (a class, "same" or "none") -> the class, or None."""
    if isinstance(cfc_model, str):
        key = cfc_model.strip().lower()
        if key == "same":
            return cfc
        if key == "none":
            return None
        try:
            return float(key)
        except ValueError:
            raise SheetsimError(f"--cfc-model {cfc_model!r}: expected a CFC class (e.g. 60), same (the test's "
                                "--cfc, the default) or none (the model unfiltered)") from None
    return cfc_model


def prepare(lab: LabTest, params, *, mapping: Mapping | None = None, cfc=None, standard: str = "J211",
            cfc_model="same", t0=None, t0_from=None) -> pd.DataFrame:
    """A test already read (``sheetsim.lab.read_test``) on the run's time base."""
    model = model_of(params)
    stated_notes = []
    if cfc is None and _is_same(cfc_model) and lab.stated.cfc:      # a lab CSV's '# cfc = N'
        cfc_model = stated_model_class(lab.stated, params["dt"], standard_key(standard), stated_notes)
    cfc_model = model_class(cfc_model, cfc)
    if cfc_model is not None:
        cfc_model = check_cfc(cfc_model, params["dt"], standard_key(standard),
                              what=f"the model's outputs (dt {params['dt'] * 1000:g} ms)")
    units_of = {c.name: c.unit for c in model.columns}
    done = process(lab, units_of, params["g"], mapping=mapping, cfc=cfc, standard=standard, t0=t0, t0_from=t0_from)
    frame = _resample(done.channels, done.t0, params["dt"], lab)
    notes = list(done.notes) + stated_notes
    if frame["t"].iloc[0] > 0.5 * params["dt"]:      # t0 before the test's data: no silent late start
        first = min(p.t[0] for p in done.channels)
        notes.append(f"warning: the test's data start {frame['t'].iloc[0]:.6g} s into the run: t0 = {done.t0:.6g} s "
                     f"({done.t0_how}) is before its first sample at test time {first:.6g} s, so the first "
                     f"{frame['t'].iloc[0]:.6g} s of the run have nothing to compare")
    cfc_test = done.cfc if done.cfc is not None else lab.stated.cfc or None     # --cfc, else '# cfc = N'
    frame.attrs.update(source=str(lab.path), kind=lab.kind, t0=done.t0, t0_how=done.t0_how, cfc=cfc_test,
                       cfc_standard=done.standard, cfc_model=cfc_model, notes=notes,
                       provenance=[p.provenance for p in done.channels])
    return frame


def _resample(processed, t0, dt, lab) -> pd.DataFrame:
    import pandas as pd

    lo = max(0.0, max(p.t[0] - t0 for p in processed))
    hi = min(p.t[-1] - t0 for p in processed)
    k0, k1 = int(math.ceil(lo / dt - 1e-9)), int(math.floor(hi / dt + 1e-9))
    if k1 - k0 < 1:
        span = f"{min(p.t[0] for p in processed) - t0:.4g} to {hi:.4g} s"
        raise SheetsimError(f"{lab.path}: after t0 = {t0:g} s the test covers {span} of model time; it must reach "
                            "past t = 0 by at least two model steps (is t0 after the test's data?)")
    t = np.arange(k0, k1 + 1) * dt
    data = {"t": t}
    for p in processed:
        data[p.column] = np.interp(t, p.t - t0, p.y)
        p.provenance["resampled"] = f"{len(t)} points every {dt * 1000:g} ms, t = {t[0]:g} to {t[-1]:g} s"
    return pd.DataFrame(data)
