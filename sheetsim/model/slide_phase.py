"""The sliding phase (the paper's phase 3, extension slide_on): when it starts, the car at
rest, and the distance slid (docs/model.md §10)."""
from __future__ import annotations

from ..expr import Abs, And, Col, If, Max, Or, Param, Sqrt, flag
from .columns import m_prev

P = Param


def columns(m, x, y, ground_n, no_tyre_force):
    """``ground_n``: the body points' ground force this row; ``no_tyre_force``: no tyre touches."""
    # the end of the sliding phase: at rest after ground contact (extension slide_on)
    speed = Sqrt(m_prev("vx") * m_prev("vx") + m_prev("vy") * m_prev("vy") + m_prev("vz") * m_prev("vz"))
    rates = Abs(m_prev("roll_rate")) + Abs(m_prev("pitch_rate"))
    # the sliding phase is the paper's phase 3: it starts at first ground contact, or (a car
    # set down on its roof, which never leaves a ramp) when the body bears on the ground with
    # no tyre touching anything; a sill scraping the ground on the ramp does not start it
    body_on_ground = And(ground_n > 0, no_tyre_force)
    sliding = m.state("sliding", flag(body_on_ground),
                      Max(m_prev("sliding"), flag(Or(m_prev("ground_contact") > 0, body_on_ground))), "-",
                      "1 from first ground contact, or from the first row the body bears on the ground with no "
                      "tyre in contact (slide extension)")
    # with slide_on off nothing brings the car to rest after contact (model_valid is 0 there):
    # rest is an event of the sliding phase, so it rises only while the model applies
    m.state("at_rest", 0, If(Col("model_valid") > 0,
                             Max(m_prev("at_rest"), flag(And(m_prev("sliding") > 0, speed < P("rest_speed"),
                                                             rates < P("rest_speed")))),
                             m_prev("at_rest")), "-",
            "1 once the car is at rest on the ground (speed and |roll rate|+|pitch rate| below rest_speed), "
            "while the model applies (model_valid)")
    x_c = m.state("x_slide_start", x, If(m_prev("sliding") > 0, m_prev("x_slide_start"), x), "m",
                  "c.g. X where the sliding phase began (held after it)")
    y_c = m.state("y_slide_start", y, If(m_prev("sliding") > 0, m_prev("y_slide_start"), y), "m",
                  "c.g. Y where the sliding phase began (held after it)")
    m.col("slide_distance", If(sliding > 0, Sqrt((x - x_c) * (x - x_c) + (y - y_c) * (y - y_c)), 0), "m",
          "Distance the c.g. has travelled over the ground in the sliding phase")
