"""Springs and dampers as tables (extensions spring_tables_on, damper_tables_on; off in the
paper configuration).  docs/model.md §5.3, §5.4 and §10 state every equation written here.

A table is (x, force) rows, x increasing: deflection from ride height (+ bump) for a spring,
suspension speed (+ bump, - rebound) for a damper.  Between rows the force is interpolated
linearly; beyond the first and last rows the end segments extend (a damper may instead hold
its end forces, damper_extrapolate = hold).  The model uses the table's force *relative to
its value at x = 0*: a spring adds the static preload to it, so the car sits in equilibrium
at ride height whatever force the delivered curve gives there; a damper gives no force at
rest.  The number of rows is data, not structure: MATCH, INDEX and ROWS read any length.

The lookup is written in hinge form about the segment that holds x = 0 (the "ride segment"
r, with slope k_r and the table's value there f_0):

    F(x) = base + k_r*x + (k_j - k_r)*(x - b_j) + ((f(b_j) - k_r*b_j) - f_0)

for x in segment j, where b_j is the end of segment j nearer x = 0 (its right end below the
ride segment, else its left end).  In exact arithmetic this is base + f(b_j) + k_j*(x - b_j)
- f_0, the linear interpolation from that end.  In floating point it is, term for term, the
paper's trilinear hinge formula when the table holds the trilinear breakpoints: in the ride
segment both terms after base + k_r*x are exactly zero, outside it the second is exactly
the paper's hinge term.  So a table equal to the trilinear curve (or to a linear damper)
gives bit-identical columns, and switching a table on changes nothing until it is edited.
"""
from __future__ import annotations

from ..expr import Col, If, Match, Max, Min, Param, TableAt, TableRows, flag

P = Param
KEYS = {"spring": "deflection", "damper": "velocity"}
UNITS = {"spring": ("N/m", "stiffness"), "damper": ("N s/m", "damping")}


def table(kind: str, axle: str) -> str:
    return f"{kind}_table_{axle}"


def _slope(name: str, key: str, j):
    """Slope of segment j (rows j and j+1) of a table."""
    f0, f1 = TableAt(name, "force", j), TableAt(name, "force", j + 1)
    x0, x1 = TableAt(name, key, j), TableAt(name, key, j + 1)
    return (f1 - f0) / (x1 - x0)


def derive(m):
    """Per table: its ride segment, that segment's slope and the table's force at x = 0
    (formula cells on the Parameters sheet); a damper table's first and last velocity."""
    for kind, key in KEYS.items():
        unit, what = UNITS[kind]
        for axle in "fr":
            name, side = table(kind, axle), "front" if axle == "f" else "rear"
            r = m.derive(f"{kind}_ride_seg_{axle}", Match(name, key, 0.0), "-",
                         f"Segment of {name} that holds {key} 0 (the hinge form's reference)")
            k = m.derive(f"{kind}_ride_k_{axle}", _slope(name, key, r), unit,
                         f"{side.capitalize()} {kind} table: {what} of its segment at {key} 0")
            m.derive(f"{kind}_zero_{axle}", TableAt(name, "force", r) - k * TableAt(name, key, r), "N",
                     f"{side.capitalize()} {kind} table's own force at {key} 0 (the model uses forces relative to it)")
    for axle in "fr":
        name = table("damper", axle)
        m.derive(f"damper_v_min_{axle}", TableAt(name, "velocity", 1.0), "m/s",
                 f"First (most negative) velocity of {name}")
        m.derive(f"damper_v_max_{axle}", TableAt(name, "velocity", TableRows(name, "velocity")), "m/s",
                 f"Last velocity of {name}")


def _lookup(m, kind: str, c: str, x, base=None):
    """Columns for corner c's lookup of x in its axle's table (segment, slope, anchor row) and
    the force expression in hinge form, base + (table force at x) - (table force at 0)."""
    axle = c[0]
    name, key = table(kind, axle), KEYS[kind]
    unit, what = UNITS[kind]
    r, kr, zero = P(f"{kind}_ride_seg_{axle}"), P(f"{kind}_ride_k_{axle}"), P(f"{kind}_zero_{axle}")
    seg = m.col(f"{kind}_seg_{c}", Match(name, key, x), "-", f"Segment of {name} under corner {c}'s {key}")
    k = m.col(f"{kind}_rate_{c}", _slope(name, key, seg), unit, f"{what.capitalize()} of that segment of {name} ({c})")
    # the segment's end nearer 0: the right end below the ride segment, else the left end
    at = m.col(f"{kind}_at_{c}", seg + If(seg < r, 1.0, 0.0), "-",
               f"Row of {name} the lookup is anchored at: the segment's end nearer {key} 0 ({c})")
    b, fb = TableAt(name, key, at), TableAt(name, "force", at)
    lead = kr * x if base is None else base + kr * x
    what = "Spring force from spring_table (plus the preload)" if kind == "spring" else "Damper force from damper_table"
    return m.col(f"{kind}_curve_{c}", (lead + (k - kr) * (x - b)) + ((fb - kr * b) - zero), "N",
                 f"{what}, corner {c} (used with {kind}_tables_on)")


def spring(m, c: str, s, paper):
    """The spring force of corner c: the table with spring_tables_on, else the paper's."""
    table_force = _lookup(m, "spring", c, s, base=P(f"preload_{c[0]}"))
    return If(P("spring_tables_on") > 0, table_force, paper)


def damper(m, c: str, s, sv_prev, paper, stop_share=None):
    """The damper force of corner c (on the previous row's travel speed): the table with
    damper_tables_on, else the paper's.  With damper_extrapolate = hold the speed is first
    brought into the table's range, so the end forces are held beyond it.  At the front the
    stop keeps the paper's extra damping c_t_f - c_n_f beyond d_t_f, on top of the table
    (with step_events fraction for the part ``stop_share`` of the step beyond it)."""
    axle = c[0]
    v = m.state(f"damper_v_{c}", 0,
                If(P("damper_extrapolate") > 0,
                   Min(Max(sv_prev, P(f"damper_v_min_{axle}")), P(f"damper_v_max_{axle}")), sv_prev),
                "m/s", f"Suspension speed {c} looked up in its damper table (held within it with damper_extrapolate = hold)")
    table_force = _lookup(m, "damper", c, v)
    if axle == "f":
        # (T - c_n_f v) + c_t_f v rather than T + (c_t_f - c_n_f) v: the same force, and with
        # the template's linear table exactly the paper's c_t_f v on the stop
        row = If(s > P("d_t_f"), (table_force - P("c_n_f") * sv_prev) + P("c_t_f") * sv_prev, table_force)
        table_force = If(P("step_fraction") > 0,
                         table_force + stop_share * ((P("c_t_f") - P("c_n_f")) * sv_prev), row)
    return If(P("damper_tables_on") > 0, table_force, paper)


def damper_range(m, sv: dict, corners):
    """How far a suspension speed has gone outside its damper table's velocity range, up to
    and including the first ground-contact row (the paper's caution: its damper data stopped
    at 1 m/s while the wheels reached over 4 m/s); 0 with damper tables off or inside them."""
    beyond = [Max(sv[c] - P(f"damper_v_max_{c[0]}"), P(f"damper_v_min_{c[0]}") - sv[c]) for c in corners]
    prev = Col("damper_beyond", 1)
    worst = m.state("damper_beyond", 0,
                    If(P("damper_tables_on") > 0,
                       If(Col("ground_contact", 1) > 0, prev, Max(prev, 0, *beyond)), 0), "m/s",
                    "Largest amount a suspension speed has gone beyond its damper table's velocity range "
                    "(damper_tables_on; until ground contact)")
    m.col("damper_table_left", flag(worst > 0), "-",
          "1 once a suspension speed has left its damper table's velocity range (damper_tables_on)")
    return worst




def trilinear_table(values: dict, axle: str) -> dict[str, list[float]]:
    """The trilinear spring of a parameter set (its k_e, k_s (x arb_factor_r at the rear), k_t,
    d_e, d_t) as a table: rows at -2 d_e, -d_e, 0, d_t and 2 d_t, forces relative to ride
    height.  The bundled templates hold exactly these rows (tests/test_fidelity.py)."""
    k_s = values["k_s_f"] if axle == "f" else values["k_s_r"] * values["arb_factor_r"]
    d_e, d_t = values[f"d_e_{axle}"], values[f"d_t_{axle}"]
    f_e, f_t = -(k_s * d_e), k_s * d_t
    return {"deflection": [-2 * d_e, -d_e, 0.0, d_t, 2 * d_t],
            "force": [f_e - values[f"k_e_{axle}"] * d_e, f_e, 0.0, f_t, f_t + values[f"k_t_{axle}"] * d_t]}


def linear_damper_table(values: dict, axle: str, v_max: float = 1.0) -> dict[str, list[float]]:
    """The linear damper c_n of an axle as a table over +-v_max (the templates': 1 m/s)."""
    c = values["c_n_f"] if axle == "f" else values["c_n_r"]
    return {"velocity": [-v_max, 0.0, v_max], "force": [-(c * v_max), 0.0, c * v_max]}
