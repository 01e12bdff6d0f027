"""How far the extensions' forces move the answers by going through the parts they act on
(docs/model.md §10), against the rigid-wheel reading the model had before.

The model puts each extension force's component along a wheel's suspension path, e_z, on the
part it acts on: a force at a wheel (rolling resistance, lateral grip) or through its arm (the
arm/ramp contact) in that wheel's equation, as the tyre's; a force on the body (drag and
lift, the hull on the ground) on the body alone (`m_body`).  The rigid-wheel reading gave
every such component to body and wheels as one mass (`mass`), and no wheel's own equation saw
it.  It is the model with the columns of those components (`ext_fa_c`, `arm_fa_c`,
`body_ext_fa`) set to 0: the totals then keep the whole force, and `ax`, `ay`, `az` divide its
component along e_z by `mass`.  Both run on the plain-Python engine.  Run:
    .venv/bin/python benchmarks/bench_wheel_forces.py
"""
from __future__ import annotations

import dataclasses
import re

import numpy as np
import pandas as pd

import sheetsim
from sheetsim.engine import run_array
from sheetsim.expr import Const
from sheetsim.model import model_of
from sheetsim.model.columns import ModelBuilder
from sheetsim.params import load_params

CASES = {
    "paper (all off)": {},
    "friction_on=1": {"friction_on": 1.0},
    "rr_coefficient=0.012": {"rr_coefficient": 0.012},
    "arm_on=1": {"arm_on": 1.0},
    "aero_on=1": {"aero_on": 1.0},
    "slide_on=1": {"slide_on": 1.0},
    "grip, rolling, arm, aero, slide": {"friction_on": 1.0, "rr_coefficient": 0.012, "arm_on": 1.0, "aero_on": 1.0,
                                        "slide_on": 1.0},
}
KEYS = ("roll_at_exit_deg", "peak_roll_rate_on_ramp_deg_s", "roll_at_contact_deg", "pitch_at_contact_deg",
        "ground_contact_time_s")


PATH_PARTS = re.compile(r"^(ext_fa_|arm_fa_|body_ext_fa$)")


def rigid(model):
    """The model with every extension force's along-path part left to body and wheels as one."""
    b = ModelBuilder()
    b.columns = [dataclasses.replace(col, expr=Const(0.0)) if PATH_PARTS.match(col.name) else col
                 for col in model.columns]
    b.derived, b.summary, b.tables = model.derived, model.summary, dict(model.tables)
    b.summary_final_when_zero = model.summary_final_when_zero
    return b.build()


def run(ps, model):
    frame = pd.DataFrame(run_array(ps, model, "python"), columns=model.column_names())
    return frame, sheetsim.summarize(frame, model)


def main(vehicles=("convertible", "midsize", "suv")):
    print("extension forces: rigid wheels (before) -> through the parts they act on (the model)")
    print(f"{'vehicle':12} {'case':32} " + " ".join(f"{k:>32}" for k in KEYS))
    for vehicle in vehicles:
        base = load_params(vehicle)
        model = model_of(base)
        before = rigid(model)
        for label, switches in CASES.items():
            ps = base.with_values(**switches)
            old, s_old = run(ps, before)
            new, s_new = run(ps, model)
            cells = []
            for k in KEYS:
                a, b = s_old[k], s_new[k]
                cells.append(f"{a:10.3f} -> {b:10.3f} ({b - a:+8.3f})" if a is not None and b is not None else
                             f"{str(a):>14} -> {str(b):>14}")
            valid = (old.model_valid.to_numpy() > 0) & (new.model_valid.to_numpy() > 0)
            roll = np.abs(old.roll_deg.to_numpy() - new.roll_deg.to_numpy())[valid].max()
            print(f"{vehicle:12} {label:32} " + " ".join(f"{c:>32}" for c in cells) + f"  max |roll diff| {roll:.3f} deg")


if __name__ == "__main__":
    main()
