"""A starting ``[uncertain]`` file from a parameter set: every value the template marks as
an estimate gets a default spread, and the reason for it.

The defaults are ours (the paper publishes none): a uniform spread of the percentage
below around the base value, chosen per kind of quantity from how well such a quantity is
usually known when it is estimated rather than measured.  Edit them: they are a start.
"""
from __future__ import annotations

import json

import numpy as np

from ..params import PARAMS, ParamSet
from ..params.fit import FitBlock, cholesky
from ..params.spreads import live_groups
from .joint import Joint, from_fit, joint_toml

# (parameter-name prefix, percent, why): first match wins
DEFAULT_SPREADS = (
    ("mass", 3, "a kerb mass plus instrumentation is known to a few percent"),
    ("I_roll", 15, "inertias estimated from regressions scatter by 10-20 % (the paper varied I_pitch by +-15 %)"),
    ("I_pitch", 15, "inertias estimated from regressions scatter by 10-20 % (the paper varied it by +-15 %)"),
    ("I_yaw", 20, "a fleet-median yaw radius of gyration (NHTSA LVIPD, 0.51 wheelbases) scatters by about 10 %, "
     "so the inertia by about 20 %"),
    ("h_cg", 10, "a c.g. height estimated from class data is good to about 10 %"),
    ("a_cg", 3, "a weight split estimated from class data is good to a few percent"),
    ("wheelbase", 1, "published dimensions of a similar car"),
    ("track_", 2, "published dimensions of a similar car"),
    ("tyre_radius", 3, "tyre size arithmetic less an estimated static deflection"),
    ("k_tyre_", 20, "a rule-of-thumb vertical tyre stiffness"),
    ("p_max_", 20, "a judged maximum tyre compression"),
    ("d_e_", 20, "rebound travel of the class, not measured"),
    ("d_t_", 15, "travel to the stop, calibrated to the paper's timings"),
    ("k_e_", 30, "a judged extension stiffness, set low for stability as the paper did"),
    ("k_s_", 15, "ride rates from ride frequencies of the class"),
    ("k_t_", 30, "stop stiffnesses: tuned unknowns, the least known values"),
    ("c_n_", 20, "damping from a typical damping ratio"),
    ("c_t_", 30, "damping beyond normal travel: a tuned unknown"),
    ("arb_factor_r", 10, "the anti-roll bar as a ride-rate factor"),
)
# absolute spreads for estimates whose base value may be 0
ABSOLUTE = {"ramp_offset_y": (0.05, "the strip's lateral placement is not published: +-50 mm")}
# extension parameters matter only with their switch on
_SWITCH_OF = {"air_density": "aero_on", "frontal_area": "aero_on", "arch_clearance_f": "arch_on",
              "arch_clearance_r": "arch_on", "k_arch": "arch_on", "c_arch": "arch_on", "mu_tyre": "friction_on", "I_yaw": "yaw_on",
              "arm_dx": "arm_on", "arm_inset": "arm_on", "arm_dz": "arm_on", "k_arm": "arm_on",
              "k_body": "slide_on", "c_body": "slide_on", "mu_slide": "slide_on",
              "k_rim_f": "tyre_limit", "k_rim_r": "tyre_limit",
              "rim_damping_ratio": "tyre_limit"}
# the body's outline: it checks the hull (tests, docs) and enters no column
NOT_MODEL_INPUTS = ("body_length", "body_width", "front_overhang")


def init_text(ps: ParamSet, fit: FitBlock | None = None, fit_file: str = "") -> str:
    """The TOML text of a starting ``[uncertain]`` file for ``ps``; with ``fit`` (a tuned
    file's ``[fit]`` block) the fitted values are one joint entry with the fit's correlation
    and (widened) standard errors, in place of their default spreads."""
    def q(text):
        return json.dumps(text, ensure_ascii=False)

    lines = [f"# Uncertain inputs for {ps.vehicle} on {ps.ramp}, written by 'sheetsim uq --init'.",
             "# Every value the template marks as an estimate has a default spread (ours, see each",
             "# source; docs/uq.md). Edit, remove or add entries, e.g.",
             "#   mass = { dist = \"normal\", mean = 1380, sd = 20 }",
             "#   h_cg = { dist = \"triangular\", low = 0.22, mode = 0.25, high = 0.30 }",
             "# Tables (ramp profile, body points) are not sampled.", "", "[uncertain]"]
    skipped = []
    fitted = set(fit.names) if fit is not None else set()
    groups = live_groups(ps, leave_out=fitted)
    grouped = {n for g in groups.values() for n in g["names"]}
    for spec in PARAMS:
        if spec.name in fitted or spec.name in grouped:
            continue
        note = ps.notes.get(spec.name, "")
        if not note.startswith("Estimate: ") or spec.rule in ("switch", "side", "choice") or spec.name in NOT_MODEL_INPUTS:
            continue
        note = note[len("Estimate: "):]
        switch = _SWITCH_OF.get(spec.name)
        if switch and ps[switch] == 0:
            skipped.append(f"{spec.name} ({switch} off)")
            continue
        if spec.name in ABSOLUTE or ps[spec.name] == 0:
            half, why = ABSOLUTE.get(spec.name, (None, ""))
            if half is None:
                skipped.append(f"{spec.name} (base value 0)")
                continue
            v = ps[spec.name]
            lines.append(f"{spec.name} = {{ dist = \"uniform\", low = {v - half!r}, high = {v + half!r}, "
                         f"source = {q(why + '; the template: ' + note)} }}")
            continue
        if spec.name in ps.spreads:            # the file's own spread, beside its value
            lines.append(f"{spec.name} = {{ dist = \"lognormal\", median = {ps[spec.name]!r}, "
                         f"sigma = {ps.spreads[spec.name]!r}, source = {q('the parameter file: ' + note)} }}")
            continue
        pct, why = next(((p, w) for prefix, p, w in DEFAULT_SPREADS if spec.name.startswith(prefix)),
                        (10, "a default for an estimated value"))
        lines.append(f"{spec.name} = {{ pct = {pct}, source = {q(f'+-{pct} %: {why}; the template: {note}')} }}"
                     f"   # base {ps[spec.name]:g} {spec.unit}")
    if skipped:
        lines += ["", "# estimates not sampled: " + ", ".join(skipped)]
    for group, c in groups.items():
        names = tuple(c["names"])
        r = [list(row) for row in c["correlation"]]
        joint = Joint(group, names, tuple(ps[n] for n in names), tuple(ps.spreads[n] for n in names),
                      tuple(map(tuple, r)), f"the parameter file's spreads and correlation: {c['source']}",
                      factor=cholesky(np.asarray(r)))
        lines += ["", f"# {', '.join(names)} vary together: their estimates came from one regression, whose",
                  "# prediction errors are correlated (the parameter file's [correlation] block; docs/uq.md)"]
        lines += joint_toml(joint)
    if fit is not None:
        joint = from_fit(fit, source=f"the fit's joint distribution from {fit_file or 'the tuned file'} "
                                     f"(normal in ln(value), widened for correlated residuals): {fit.source}")
        lines += ["", f"# the tuned values ({', '.join(fit.names)}) vary together, as the fit found them; the",
                  "# study samples them with this correlation from its own design (docs/uq.md)"]
        lines += joint_toml(joint)
    return "\n".join(lines) + "\n"
