"""The checks on scalar values, written once for one set of values and for a batch's
columns (numpy arrays, one element per variant): each parameter's rule, and the checks
that combine parameters.  A single set raises the first failing check's message; a batch
learns which variants pass in one numpy pass (``rules_ok``, ``physics_ok``) and asks the
single set's check only of the others, for their messages.

Every condition is written as the single check tests it (``not (x >= 4)``, not ``x < 4``),
and numpy's float64 arithmetic is Python's, so a variant passes in a batch exactly when
it passes alone (a test compares the two on random variants)."""
from __future__ import annotations

import math
from collections import ChainMap

import numpy as np

from ..errors import ParamError

MAX_TIMESTEPS = 1_048_573          # a worksheet's rows less the header rows


def rule_ok(spec, value):
    """Whether ``value`` (a number, or an array of them) meets ``spec``'s rule."""
    value = np.asarray(value, dtype=float)
    ok = np.isfinite(value) & np.logical_not(np.abs(value) > spec.limit)
    rule = spec.rule
    if rule in ("positive", "factor"):
        ok &= value > 0
    elif rule == "nonnegative":
        ok &= value >= 0
    elif rule == "side":
        ok &= np.isin(value, (1.0, -1.0))
    elif rule == "switch":
        ok &= np.isin(value, (0.0, 1.0))
    elif rule == "choice":
        ok &= np.isin(value, list(dict(spec.words).values()))
    return ok


def steepest_segment(tables, name: str) -> tuple[int, float]:
    """(1-based segment, slope) of a spring or damper table's steepest segment: the largest
    stiffness or damping it applies (its end segments extend beyond the table)."""
    table = tables[name]
    key = "deflection" if "deflection" in table else "velocity"
    x, f = table[key], table["force"]
    slopes = [(f[i + 1] - f[i]) / (x[i + 1] - x[i]) for i in range(len(x) - 1)]
    i = max(range(len(slopes)), key=lambda k: slopes[k])
    return i + 1, slopes[i]


def axle_terms(v, tables, axle: str) -> dict:
    """An axle's wheel in the explicit scheme: its stiffest spring line (the trilinear
    curve's lines, or with spring_tables_on the table's steepest segment), its tyre (the
    rim's stiffness beyond p_max where that is stiffer), its largest damping (with
    damper_tables_on the table's steepest segment, plus at the front the stop's extra)."""
    table_k = steepest_segment(tables, f"spring_table_{axle}")[1]
    k_ride = v["k_s_f"] if axle == "f" else v["k_s_r"] * v["arb_factor_r"]
    k_lines = np.maximum(np.maximum(v[f"k_e_{axle}"], v[f"k_t_{axle}"]), k_ride)
    k_spring = np.where(v["spring_tables_on"] > 0, table_k, k_lines)
    k_tyre, k_rim = v[f"k_tyre_{axle}"], v[f"k_rim_{axle}"]
    rim = (v["tyre_limit"] > 0) & (k_rim > k_tyre)
    k_tyre = np.where(rim, k_rim, k_tyre)
    table_c = steepest_segment(tables, f"damper_table_{axle}")[1]
    if axle == "f":
        c_lines = np.maximum(v["c_n_f"], v["c_t_f"])
        table_c = table_c + np.maximum(0.0, v["c_t_f"] - v["c_n_f"])
    else:
        c_lines = v["c_n_r"]
    c = np.where(v["damper_tables_on"] > 0, table_c, c_lines)
    # the rim's damper (tyre_limit = stiff) acts on the wheel beside the suspension's
    c_rim = np.where(v["tyre_limit"] > 0, rim_damping(v, axle), 0.0)
    return {"k_spring": k_spring, "k_tyre": k_tyre, "rim": rim, "c": c + c_rim, "c_rim": c_rim,
            "mass": v[f"m_wheel_{axle}"], "dt": v["dt"]}


def rim_damping(v, axle: str):
    """The stiff tyre's rim damper, N s/m: rim_damping_ratio of critical on the wheel."""
    return 2 * v["rim_damping_ratio"] * np.sqrt(v[f"k_rim_{axle}"] * v[f"m_wheel_{axle}"])


def physics_conditions(v, tables) -> list[tuple[str, object]]:
    """(check, passes) in the order a single set is checked; ``v`` maps a name to a number
    or an array, ``passes`` is a bool or a bool array likewise."""
    wheels = 2 * v["m_wheel_f"] + 2 * v["m_wheel_r"]
    i_roll_wheels = 2 * v["m_wheel_f"] * (v["track_f"] / 2) ** 2 + 2 * v["m_wheel_r"] * (v["track_r"] / 2) ** 2
    b = v["wheelbase"] - v["a_cg"]
    i_pitch_wheels = 2 * v["m_wheel_f"] * v["a_cg"] ** 2 + 2 * v["m_wheel_r"] * b ** 2
    out = [("a_cg", v["a_cg"] < v["wheelbase"]), ("mass", v["mass"] > wheels),
           ("I_roll", v["I_roll"] > i_roll_wheels), ("I_pitch", v["I_pitch"] > i_pitch_wheels),
           ("t_end", np.logical_not(v["t_end"] < v["dt"])),
           ("rows", np.floor(np.divide(v["t_end"], v["dt"])) <= MAX_TIMESTEPS)]
    # explicit stability of a wheel on its stiffest spring line plus its tyre, with its
    # largest damping: the scheme is stable for k dt^2/m + 2 c dt/m < 4
    for axle in ("f", "r"):
        w = axle_terms(v, tables, axle)
        k_total, c, mass, dt = w["k_spring"] + w["k_tyre"], w["c"], w["mass"], w["dt"]
        out.append((f"stable_{axle}", np.logical_not(k_total * dt * dt / mass + 2 * c * dt / mass >= 4)))
        out.append((f"damping_{axle}", np.logical_not(c * dt / mass >= 1)))
    # tyre friction below tyre_v_eps is a damper of slope mu_tyre*N/tyre_v_eps on the slip
    # (docs/model.md §7): with N the car's whole weight on one tyre and a quarter of its
    # mass it must not reverse the slip in one step
    for axle in ("f",):
        slope, quarter = friction_slope(v, axle), v["mass"] / 4
        out.append((f"friction_{axle}", np.logical_not((v["friction_on"] > 0) & (slope * v["dt"] / quarter >= 1))))
    return out


def friction_slope(v, axle: str):
    """The friction law's slope d(force)/d(slip), N s/m, with the car's weight on one tyre."""
    return v["mu_tyre"] * v["mass"] * v["g"] / v["tyre_v_eps"]


def physics_ok(columns: dict, ps) -> np.ndarray:
    """Per variant, whether the checks combining parameters pass: ``columns`` the varied
    names' arrays (one element per variant) over ``ps``'s values."""
    n = len(next(iter(columns.values()))) if columns else 1
    ok = np.ones(n, dtype=bool)
    with np.errstate(all="ignore"):      # a variant its rules refused may divide by 0 here
        for _, passes in physics_conditions(ChainMap(columns, ps.values), ps.tables):
            ok &= np.broadcast_to(passes, ok.shape)
    return ok


def check_physics(ps):
    """Raise the first failing check's message (a ParamError naming what to change)."""
    with np.errstate(all="ignore"):      # an absurd dt overflows t_end/dt: refused below, not warned of
        conditions = physics_conditions(ps.values, ps.tables)
    for check, passes in conditions:
        if not passes:
            raise ParamError(_message(check, ps))


def _message(check: str, ps) -> str:
    v, where = ps.values, ps.where
    if check == "a_cg":
        return f"a_cg = {v['a_cg']:g} ({where('a_cg')}): expected less than wheelbase = {v['wheelbase']:g} m"
    if check == "mass":
        wheels = 2 * v["m_wheel_f"] + 2 * v["m_wheel_r"]
        return f"mass = {v['mass']:g} ({where('mass')}): expected more than the four wheels ({wheels:g} kg)"
    if check == "I_roll":
        share = 2 * v["m_wheel_f"] * (v["track_f"] / 2) ** 2 + 2 * v["m_wheel_r"] * (v["track_r"] / 2) ** 2
        return f"I_roll = {v['I_roll']:g} ({where('I_roll')}): expected more than the wheels' share {share:.4g} kg m^2"
    if check == "I_pitch":
        b = v["wheelbase"] - v["a_cg"]
        share = 2 * v["m_wheel_f"] * v["a_cg"] ** 2 + 2 * v["m_wheel_r"] * b ** 2
        return (f"I_pitch = {v['I_pitch']:g} ({where('I_pitch')}): expected more than the wheels' share "
                f"{share:.4g} kg m^2")
    if check == "t_end":
        return f"t_end = {v['t_end']:g} ({where('t_end')}): expected at least one timestep dt = {v['dt']:g} s"
    if check == "rows":
        with np.errstate(all="ignore"):
            rows = np.float64(v["t_end"]) / np.float64(v["dt"])
        # a whole count of rows where it is one (an overflowing one as a number: inf, 1e+308)
        text = f"{rows:.0f}" if rows < 1e15 else f"{rows:.6g}"
        return (f"t_end/dt = {text} rows ({where('t_end')}): a worksheet holds at most "
                f"{MAX_TIMESTEPS} timesteps")
    kind, axle = check.split("_")
    label = {"f": "front", "r": "rear"}[axle]
    if kind == "friction":
        slope, quarter = float(friction_slope(v, axle)), v["mass"] / 4
        return (f"dt = {v['dt']:g} s ({where('dt')}) is too coarse for the tyre friction's slope: "
                f"mu_tyre*mass*g/tyre_v_eps = {slope:.4g} N s/m (the weight on one tyre) on a quarter of the "
                f"mass ({quarter:g} kg) needs dt < {quarter / slope:.4g} s (lower dt, or raise tyre_v_eps = "
                f"{v['tyre_v_eps']:g} m/s ({where('tyre_v_eps')}))")
    w = axle_terms(v, ps.tables, axle)
    stiff_name, stiff_culprit = _stiffest_spring(ps, axle)
    damp_name, damp_culprit = _largest_damping(ps, axle)
    k_spring, k_tyre, c, mass, dt = (float(w[k]) for k in ("k_spring", "k_tyre", "c", "mass", "dt"))
    tyre_name = f"k_rim_{axle}" if bool(w["rim"]) else f"k_tyre_{axle}"
    if kind == "damping":
        at = "" if "(" in damp_name else f" ({where(damp_name)})"
        return (f"{damp_name} = {c:g} N s/m{at} on m_wheel_{axle} = {mass:g} kg reverses the travel speed every "
                f"step at dt = {dt:g} s: needs " + (f"{damp_culprit} < " if damp_culprit.startswith("c_") else
                f"the damping below (lower {damp_culprit}) ") + f"{mass / dt:.4g} N s/m or a smaller dt")
    k_total = k_spring + k_tyre
    limit = 4 * mass / (c + math.sqrt(c * c + 4 * mass * k_total))   # root of the condition in dt
    if k_total * dt * dt / mass >= 2 * c * dt / mass:
        culprit = stiff_culprit if k_spring >= k_tyre else tyre_name
    else:
        culprit = damp_culprit
    tyre = f"k_tyre_{axle}" if tyre_name.startswith("k_tyre") else f"{tyre_name} = {k_tyre:g} N/m (tyre_limit stiff)"
    return (f"dt = {dt:g} s ({where('dt')}) is beyond explicit stability for the {label} wheel: "
            f"{stiff_name} = {k_spring:g} N/m plus {tyre}, damping {damp_name} = {c:g} N s/m, "
            f"on m_wheel_{axle} = {mass:g} kg need dt < {limit:.4g} s (lower dt or {culprit})")


def _stiffest_spring(ps, axle: str) -> tuple[str, str]:
    """(what is named, what to lower) of an axle's stiffest spring line."""
    v = ps.values
    if v["spring_tables_on"] > 0:
        name = f"spring_table_{axle}"
        i, _ = steepest_segment(ps.tables, name)
        return f"{name} segment {i} (rows {i}-{i + 1}, {ps.where(name)})", f"{name} segment {i}"
    ride_name = "k_s_f" if axle == "f" else "k_s_r x arb_factor_r"
    springs = {f"k_e_{axle}": v[f"k_e_{axle}"], f"k_t_{axle}": v[f"k_t_{axle}"],
               ride_name: v["k_s_f"] if axle == "f" else v["k_s_r"] * v["arb_factor_r"]}
    stiff = max(springs, key=springs.get)
    return stiff, stiff


def _largest_damping(ps, axle: str) -> tuple[str, str]:
    """(what is named, what to lower) of an axle's largest damping coefficient."""
    v = ps.values
    label, culprit = _suspension_damping(ps, axle)
    if v["tyre_limit"] <= 0:
        return label, culprit
    w = axle_terms(v, ps.tables, axle)
    c_rim = float(w["c_rim"])
    rim = f"rim_damping_ratio = {v['rim_damping_ratio']:g} ({ps.where('rim_damping_ratio')})"
    label += f" plus the rim's {c_rim:.4g} N s/m ({rim})"
    return label, (culprit if float(w["c"]) - c_rim > c_rim else "rim_damping_ratio")


def _suspension_damping(ps, axle: str) -> tuple[str, str]:
    v = ps.values
    if v["damper_tables_on"] > 0:
        name = f"damper_table_{axle}"
        i, _ = steepest_segment(ps.tables, name)
        extra = max(0.0, v["c_t_f"] - v["c_n_f"]) if axle == "f" else 0.0
        label = (f"{name} segment {i} (rows {i}-{i + 1}, {ps.where(name)})"
                 + (" plus c_t_f - c_n_f on the stop" if extra > 0 else ""))
        return label, f"{name} segment {i}"
    dampers = {"c_n_f": v["c_n_f"], "c_t_f": v["c_t_f"]} if axle == "f" else {"c_n_r": v["c_n_r"]}
    damp = max(dampers, key=dampers.get)
    return damp, damp
