"""Every input parameter: canonical name, unit, meaning and the rule its value must obey.

The names are the same everywhere: templates, the workbook's defined names, ``--set``,
and the Python API.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class ParamSpec:
    name: str
    unit: str
    description: str
    rule: str = "positive"     # positive | nonnegative | finite | side | switch | factor | choice (of words)
    # words a file or --set may give instead of the number (parameters are numbers: the
    # workbook's formulas compare them), e.g. (("paper", 0.0), ("stiff", 1.0))
    words: tuple[tuple[str, float], ...] = ()


    @property
    def limit(self) -> float:
        """The largest magnitude the parameter may have: far beyond any vehicle, ramp or run,
        yet small enough that the model's arithmetic cannot overflow (speed_kmh = 1e308 gave
        49 overflow warnings and a meaningless summary)."""
        return LIMITS.get(self.name, LIMIT_BY_UNIT.get(self.unit, 1e12))


# magnitudes by unit, and a few parameters of their own
LIMIT_BY_UNIT = {"m": 1e3, "kg": 1e7, "kg m^2": 1e9, "N/m": 1e12, "N s/m": 1e10, "deg": 1e4, "deg/s": 1e5,
                 "km/h": 1e3, "m/s": 1e3, "m/s^2": 1e3, "kg/m^3": 1e4, "m^2": 1e3, "s": 1e4, "-": 1e6}
LIMITS = {"dt": 1.0}


@dataclass(frozen=True)
class TableSpec:
    name: str
    fields: tuple[str, ...]
    units: tuple[str, ...]
    description: str


def _p(name, unit, description, rule="positive", words=()):
    return ParamSpec(name, unit, description, rule, tuple(words))


PARAMS: list[ParamSpec] = [
    # run
    _p("speed_kmh", "km/h", "Entry speed (front ramp-side wheel at the ramp toe at t = 0)", "nonnegative"),
    _p("dt", "s", "Timestep (one Simulation row per step)"),
    _p("t_end", "s", "End time of the run"),
    _p("g", "m/s^2", "Gravitational acceleration"),
    # inertial (paper Table 1: whole vehicle)
    _p("mass", "kg", "Vehicle mass, whole vehicle in test condition"),
    _p("I_roll", "kg m^2", "Moment of inertia in roll about the c.g., whole vehicle"),
    _p("I_pitch", "kg m^2", "Moment of inertia in pitch about the c.g., whole vehicle"),
    _p("I_yaw", "kg m^2", "Moment of inertia in yaw about the c.g., whole vehicle (used with yaw_on)"),
    _p("h_cg", "m", "Height of the c.g. above the axles (wheel centres) at ride height"),
    _p("a_cg", "m", "Distance of the c.g. behind the front axle"),
    # geometry
    _p("wheelbase", "m", "Wheelbase"),
    _p("track_f", "m", "Front track"),
    _p("track_r", "m", "Rear track"),
    _p("tyre_radius", "m", "Tyre radius at ride height (static loaded radius, wheel centre to ground)"),
    # wheels and tyres
    _p("m_wheel_f", "kg", "Wheel (unsprung) mass, each front corner"),
    _p("m_wheel_r", "kg", "Wheel (unsprung) mass, each rear corner"),
    _p("k_tyre_f", "N/m", "Tyre vertical (contact) stiffness, front"),
    _p("k_tyre_r", "N/m", "Tyre vertical (contact) stiffness, rear"),
    _p("p_max_f", "m", "Maximum tyre compression, front (beyond it the wheel is made to move parallel to the surface)"),
    _p("p_max_r", "m", "Maximum tyre compression, rear"),
    # springs: paper Figure 6, deflection zeroed at ride height, + = bump
    _p("d_e_f", "m", "Front: extension from ride height to full extension (line 1 starts)"),
    _p("d_t_f", "m", "Front: bump travel from ride height to the stop (line 3 starts)"),
    _p("k_e_f", "N/m", "Front: stiffness beyond full extension (line 1)"),
    _p("k_s_f", "N/m", "Front: ride stiffness (line 2)"),
    _p("k_t_f", "N/m", "Front: stiffness of the suspension stop (line 3)"),
    _p("d_e_r", "m", "Rear: extension from ride height to full extension"),
    _p("d_t_r", "m", "Rear: bump travel from ride height to the stop"),
    _p("k_e_r", "N/m", "Rear: stiffness beyond full extension"),
    _p("k_s_r", "N/m", "Rear: ride stiffness of the spring alone (the anti-roll bar factor multiplies it)"),
    _p("k_t_r", "N/m", "Rear: stiffness of the suspension stop"),
    _p("arb_factor_r", "-", "Rear ride-rate factor for the anti-roll bar (paper: 2, stop unchanged)", "factor"),
    # dampers
    _p("c_n_f", "N s/m", "Front damping inside normal travel", "nonnegative"),
    _p("c_t_f", "N s/m", "Front damping beyond normal travel (past d_t_f)", "nonnegative"),
    _p("c_n_r", "N s/m", "Rear damping (linear)", "nonnegative"),
    # tyre limit, suspension tables (fidelity extensions; off in the paper configuration)
    _p("tyre_limit", "-", "Tyre beyond p_max: paper (0, Fig. 5: the one-step velocity constraint) or stiff "
       "(1, rim contact with stiffness k_rim)", "switch", (("paper", 0.0), ("stiff", 1.0))),
    _p("k_rim_f", "N/m", "Front tyre stiffness beyond p_max with tyre_limit = stiff (rim contact)"),
    _p("rim_damping_ratio", "-", "Rim contact's damping with tyre_limit = stiff, a fraction of critical on the wheel "
       "(1: inelastic)", "nonnegative"),
    _p("k_rim_r", "N/m", "Rear tyre stiffness beyond p_max with tyre_limit = stiff (rim contact)"),
    _p("step_events", "-", "Forces that switch within a step (tyre off the lip, front damper past d_t_f) and "
       "the events the summary reads: row (0, the paper's spreadsheet: at the first row past the threshold) or "
       "fraction (1, weighted by / interpolated at the crossing within the step) or auto (2: fraction with "
       "tyre_limit stiff, else row)", "choice", (("row", 0.0), ("fraction", 1.0), ("auto", 2.0))),
    _p("spring_tables_on", "-", "Springs from the force-deflection tables spring_table_f/_r instead of the "
       "trilinear curve (1 on, 0 off)", "switch"),
    _p("damper_tables_on", "-", "Dampers from the force-velocity tables damper_table_f/_r instead of the "
       "linear coefficients (1 on, 0 off)", "switch"),
    _p("damper_extrapolate", "-", "Damper tables beyond their first and last velocity: linear (0, the end "
       "segments extended) or hold (1, the end forces kept)", "switch", (("linear", 0.0), ("hold", 1.0))),
    # body outline (the hull and rear points lie within it; no equation reads these)
    _p("body_length", "m", "Overall body length, bumper to bumper"),
    _p("body_width", "m", "Overall body width, without mirrors"),
    _p("front_overhang", "m", "Front bumper ahead of the front axle"),
    # ramp
    _p("ramp_width", "m", "Width of the ramp strip"),
    _p("ramp_side", "-", "Side of the car that meets the ramp: 1 = left (right-hand corkscrew), -1 = right", "side"),
    _p("ramp_offset_y", "m", "Lateral offset of the ramp centre outward from the ramp-side front wheel track", "finite"),
    # extensions (ours; each off in the paper configuration)
    _p("aero_on", "-", "Extension: aerodynamic drag, lift and pitch moment from the aero table (1 on, 0 off)", "switch"),
    _p("air_density", "kg/m^3", "Air density (aero extension)"),
    _p("frontal_area", "m^2", "Frontal area the aero coefficients refer to (aero extension)"),
    _p("rr_coefficient", "-", "Extension: rolling resistance coefficient at each tyre (0 = off)", "nonnegative"),
    _p("arch_on", "-", "Extension: wheel/arch contact (1 on, 0 off)", "switch"),
    _p("arch_clearance_f", "m", "Bump travel from ride height at which a front tyre meets its arch (arch extension)"),
    _p("arch_clearance_r", "m", "Bump travel from ride height at which a rear tyre meets its arch (arch extension)"),
    _p("k_arch", "N/m", "Stiffness of the tyre/arch contact (arch extension)"),
    _p("c_arch", "N s/m", "Damping of the tyre/arch contact (arch extension)", "nonnegative"),
    _p("friction_on", "-", "Extension: tyre friction, regularised Coulomb on the contact point's lateral slip "
       "(1 on, 0 off)", "switch"),
    _p("mu_tyre", "-", "Tyre/surface friction coefficient, ramp and ground (friction extension)", "nonnegative"),
    _p("tyre_v_eps", "m/s", "Lateral slip speed below which tyre friction is proportional to it (friction extension)"),
    _p("yaw_on", "-", "Extension: yaw as a degree of freedom, Euler's rigid-body equations for roll, pitch and "
       "yaw (1 on, 0 off)", "switch"),
    _p("arm_on", "-", "Extension: front lower-arm/ramp contact (1 on, 0 off)", "switch"),
    _p("arm_dx", "m", "Lower-arm contact point ahead of the front axle (arm extension)", "finite"),
    _p("arm_inset", "m", "Lower-arm contact point inboard of the wheel centre (arm extension)", "finite"),
    _p("arm_dz", "m", "Lower-arm contact point height above the wheel centre, negative below (arm extension)", "finite"),
    _p("k_arm", "N/m", "Stiffness of the arm/ramp contact (arm extension)"),
    _p("slide_on", "-", "Extension: ground/sliding phase, body points against the ground (1 on, 0 off)", "switch"),
    _p("k_body", "N/m", "Ground contact stiffness of a body point (slide extension)"),
    _p("c_body", "N s/m", "Ground contact damping of a body point, in compression (slide extension)", "nonnegative"),
    _p("mu_slide", "-", "Coulomb friction between body and ground (slide extension)", "nonnegative"),
    _p("slide_v_eps", "m/s", "Sliding speed below which friction is proportional to speed (slide extension)"),
    _p("rest_speed", "m/s", "At rest below this speed (and this many rad/s of roll plus pitch rate)"),
    # initial state (ours; 0 in every paper run)
    _p("initial_roll", "deg", "Roll angle at t = 0 (e.g. 180: on its roof)", "finite"),
    _p("initial_height", "m", "Extra c.g. height above ride height at t = 0 (0 = on the ground)", "finite"),
    _p("initial_roll_rate", "deg/s", "Roll rate at t = 0", "finite"),
    _p("initial_pitch_rate", "deg/s", "Pitch rate at t = 0", "finite"),
    _p("initial_vy", "m/s", "Lateral c.g. velocity at t = 0 (+ left; e.g. a car sliding sideways)", "finite"),
]

TABLES: list[TableSpec] = [
    TableSpec("ramp_profile", ("distance", "height"), ("m", "m"),
              "Ramp height against distance from the toe (ascending distance; launch lip at the last row)"),
    TableSpec("rear_points", ("x", "y", "z"), ("m", "m", "m"),
              "Body points on the rear of the car, from the c.g. (x forward, y left, z up)"),
    TableSpec("body_points", ("x", "y", "z"), ("m", "m", "m"),
              "Body hull points that meet the ground (the sliding phase's contacts; first body contact), from the c.g."),
    TableSpec("spring_table_f", ("deflection", "force"), ("m", "N"),
              "Front spring force against deflection from ride height (+ bump), relative to its value at 0 "
              "(spring_tables_on)"),
    TableSpec("spring_table_r", ("deflection", "force"), ("m", "N"),
              "Rear spring force against deflection from ride height (+ bump), relative to its value at 0; "
              "arb_factor_r does not scale it (spring_tables_on)"),
    TableSpec("damper_table_f", ("velocity", "force"), ("m/s", "N"),
              "Front damper force against suspension speed (+ bump, - rebound), relative to its value at 0 "
              "(damper_tables_on)"),
    TableSpec("damper_table_r", ("velocity", "force"), ("m/s", "N"),
              "Rear damper force against suspension speed (+ bump, - rebound), relative to its value at 0 "
              "(damper_tables_on)"),
    TableSpec("aero", ("pitch_deg", "cd", "cl", "x_cp"), ("deg", "-", "-", "m"),
              "Aero coefficients against pitch angle (ascending), centre of pressure on the body x axis (aero extension)"),
]

PARAM_BY_NAME = {p.name: p for p in PARAMS}
# parameters that no longer exist, and what took their place (a file or --set naming one is refused with this)
RETIRED = {
    "grip_on": "the one-step lateral grip law was removed (it did not converge in dt): use friction_on "
               "(regularised Coulomb tyre friction, with mu_tyre and tyre_v_eps)",
    "mu_grip": "removed with grip_on: use mu_tyre (friction_on)",
}
TABLE_BY_NAME = {t.name: t for t in TABLES}
