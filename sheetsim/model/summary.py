"""The model's summary items: the headline results on the Summary sheet and from
``sheetsim.summarize`` (docs/model.md §5.9).  Each reads the column it names in the first
row its flag is 1 (``first_time``, ``at_first``) or in the last row (``last``).  The ramp
exit, first ground contact and first body contact read columns that, with step_events
fraction, interpolate to the crossing within the step (model/step_events.py)."""
from __future__ import annotations

from .columns import ModelBuilder

CORNERS = ("fl", "fr", "rl", "rr")
CORNER_NAMES = {"fl": "front left", "fr": "front right", "rl": "rear left", "rr": "rear right"}


def summary_items(m: ModelBuilder):
    """The headline results (the Summary sheet), in the order the sheet lists them."""
    m.item("ramp_exit_time_s", "first_time", "s", "Front ramp-side wheel leaves the ramp", flag="exited",
           value="exit_t")
    m.item("rear_exit_time_s", "first_time", "s", "Rear ramp-side wheel leaves the ramp", flag="rear_exited")
    m.item("off_ramp_sideways_time_s", "first_time", "s", "Front ramp-side wheel slides off the ramp strip sideways",
           flag="off_ramp_sideways")
    m.item("roll_at_exit_deg", "at_first", "deg", "Roll angle at ramp exit", flag="exited", value="exit_roll_deg")
    m.item("roll_rate_at_exit_deg_s", "at_first", "deg/s", "Roll rate at ramp exit", flag="exited",
           value="exit_roll_rate_deg")
    m.item("pitch_at_exit_deg", "at_first", "deg", "Pitch angle at ramp exit (ours: the error budget's headline)",
           flag="exited", value="exit_pitch_deg")
    # yaw and drift (ours, issue 31): 0 with yaw_on and friction_on off, where the car cannot turn
    m.item("yaw_at_exit_deg", "at_first", "deg", "Yaw angle at ramp exit (+ nose left; yaw_on)", flag="exited",
           value="exit_yaw_deg")
    m.item("peak_roll_rate_on_ramp_deg_s", "last", "deg/s", "Peak roll rate on the ramp",
           value="peak_roll_rate_ramp")
    m.item("ground_contact_time_s", "first_time", "s", "First rear point touches the ground",
           flag="ground_contact", value="contact_t")
    m.item("contact_point", "at_first", "-", "Rear point that touches first", flag="ground_contact",
           value="rear_lowest")
    m.item("roll_at_contact_deg", "at_first", "deg", "Roll angle at first ground contact",
           flag="ground_contact", value="contact_roll_deg")
    m.item("pitch_at_contact_deg", "at_first", "deg", "Pitch angle at first ground contact",
           flag="ground_contact", value="contact_pitch_deg")
    m.item("yaw_at_contact_deg", "at_first", "deg", "Yaw angle at first ground contact (+ nose left; yaw_on)",
           flag="ground_contact", value="contact_yaw_deg")
    m.item("y_at_contact_m", "at_first", "m", "c.g. Y (ground, + left) at first ground contact: the lateral drift",
           flag="ground_contact", value="contact_y")
    # the hull's first touch, in every configuration (ours): before first ground contact it is
    # a part of the body the paper's model lets pass through the ground (a sill on the ramp)
    m.item("first_body_contact_time_s", "first_time", "s", "First hull point (body_points) at or below the ground, "
           "while the model applies", flag="body_contact", value="touch_t")
    m.item("first_body_contact_point", "at_first", "-", "Hull point (body_points row) that touches first",
           flag="body_contact", value="body_lowest")
    m.item("roll_at_first_body_contact_deg", "at_first", "deg", "Roll angle at the first body contact",
           flag="body_contact", value="touch_roll_deg")
    m.item("pitch_at_first_body_contact_deg", "at_first", "deg", "Pitch angle at the first body contact",
           flag="body_contact", value="touch_pitch_deg")
    m.item("model_valid_until_s", "last", "s", "The paper's model applies up to this time (first ground contact "
           "with slide_on off, else t_end)", value="model_valid_until")
    m.item("max_wheel_speed_m_s", "last", "m/s", "Largest suspension travel speed (wheel relative to body)",
           value="max_wheel_speed")
    # the paper's caution made visible: its damper data stopped at 1 m/s, the wheels reached 4
    m.item("damper_table_left_time_s", "first_time", "s", "First time a suspension speed leaves its damper "
           "table's velocity range (damper_tables_on, until ground contact)", flag="damper_table_left")
    m.item("damper_speed_beyond_table_m_s", "last", "m/s", "Largest amount a suspension speed went beyond its "
           "damper table's velocity range (damper_tables_on, until ground contact)", value="damper_beyond")
    m.item("rest_time_s", "first_time", "s", "Car at rest after the sliding phase", flag="at_rest")
    m.item("rest_x_m", "at_first", "m", "c.g. X at rest", flag="at_rest", value="x")
    m.item("rest_y_m", "at_first", "m", "c.g. Y at rest", flag="at_rest", value="y")
    m.item("final_roll_deg", "at_first", "deg", "Roll angle at rest", flag="at_rest", value="roll_deg")
    m.item("sliding_distance_m", "at_first", "m", "Distance slid from the start of the sliding phase to rest", flag="at_rest",
           value="slide_distance")
    for c in CORNERS:
        m.item(f"stop_time_{c}_s", "first_time", "s", f"{CORNER_NAMES[c].capitalize()} suspension reaches its stop",
               flag=f"stop_{c}")
