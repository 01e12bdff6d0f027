"""Thresholds crossed within a step (extension step_events: row, the paper's spreadsheet;
fraction; auto, the templates', fraction with tyre_limit stiff and so row in the paper
configuration).  docs/model.md §5.11 states every equation here.

The explicit scheme applies a row's forces for the whole step that follows it.  Where a force
switches at a threshold (a tyre running off the launch lip, the front damper passing d_t_f)
the row-by-row switch falls anywhere inside the step, so the answer carries an error of order
dt that jumps with the step's phase against the event: halving dt need not halve it (under the stiff
tyre the convertible's roll at contact scatters over 0.8 deg for steps from 0.25 to 1 ms,
docs/model.md §5.11).  With fraction:

- a force that switches is weighted by the part of the coming step on its side of the
  threshold, the crossing placed by the step's own motion (linear within the step);
- an event (first ground contact, ramp exit, first body contact) is read at its crossing,
  interpolated between the rows either side of it, not at the first row past it.

With row every column here is exactly the paper's (a share of 1, the row's own value).
"""
from __future__ import annotations

from ..expr import Abs, And, Col, If, Max, Min, Or, Param, flag

P = Param


def derive(m):
    """step_events as on/off (a formula cell on the Parameters sheet): fraction, or auto with
    tyre_limit stiff (the law chosen for convergence in dt; auto keeps the paper's rows with
    the paper's limit)."""
    mode = P("step_events")
    m.derive("step_fraction", flag(Or(mode.eq(1), And(mode.eq(2), P("tyre_limit") > 0))), "-",
             "1 when forces that switch within a step are weighted and events interpolated "
             "(step_events fraction, or auto with tyre_limit stiff)")


def on():
    return P("step_fraction") > 0


def lip_share(m, c: str, on_ramp, wx, vwx, wy, vwy):
    """Column: the part of the coming step wheel c's centre is still over the ramp strip,
    before the lip or its side edge, whichever it crosses first (1 with step_events row, on
    the ground, or when the step stays on the strip)."""
    travel = vwx * P("dt")
    leaves = And(on(), on_ramp > 0, wx + travel > P("ramp_length"))
    # leaving the lip forward means travel > 0 here: wx <= ramp_length < wx + travel
    ahead = If(leaves, Max(0.0, (P("ramp_length") - wx) / travel), 1.0)
    # off the side: the edge on the side the step ends, |wy - ramp_y| <= half width < |wy' - ramp_y|
    side = vwy * P("dt")
    edge = If(wy + side > P("ramp_y"), P("ramp_y") + P("ramp_half_width"), P("ramp_y") - P("ramp_half_width"))
    off = And(on(), on_ramp > 0, Abs(wy + side - P("ramp_y")) > P("ramp_half_width"))
    aside = If(off, Max(0.0, (edge - wy) / side), 1.0)
    return m.col(f"lip_share_{c}", Min(ahead, aside), "-",
                 f"Part of the coming step wheel {c} is still over the ramp strip, before the lip or its side "
                 "(step_events fraction; 1 otherwise)")


def beyond_share(m, c: str, s, rate, limit):
    """Column: the part of the coming step's travel (s to s + rate*dt) beyond ``limit``; with
    step_events row the paper's switch, 1 if s > limit else 0."""
    travel = rate * P("dt")
    step, hi = Abs(travel), Max(s, s + travel)
    share = If(step > 0, Min(1.0, Max(0.0, (hi - limit) / step)), flag(s > limit))
    # the first row has no previous speed: the suspension is at rest there
    return m.state(f"stop_share_{c}", flag(s > limit), If(on(), share, flag(s > limit)), "-",
                 f"Part of the coming step corner {c}'s travel lies beyond d_t (the front damper's "
                 "stop; step_events fraction, else 0 or 1)")


# the columns an event reads at its crossing, and their units
_READS = {"t": "s", "roll_deg": "deg", "pitch_deg": "deg", "roll_rate_deg": "deg/s", "yaw_deg": "deg", "y": "m"}


def _read_at(m, event: str, share_expr, what: str, values):
    """The event's share of the last step at which it happened, and each value there."""
    share = m.state(f"{event}_share", 1.0, If(on(), share_expr, 1.0), "-",
                    f"Part of the last step at which {what} (step_events fraction, in the row it "
                    "happens; 1 otherwise)")
    for name in values:
        now, prev = Col(name), Col(name, 1)
        m.state(f"{event}_{name}", now, If(on(), prev + share * (now - prev), now), _READS[name],
                f"{name} at the instant {what} (interpolated within the step with step_events "
                f"fraction; the row's own value otherwise)")


def event_columns(m):
    """The three events the summary reads within the step: ramp exit, first ground
    contact, first body contact."""
    x, xp, lip = Col("ramp_front_x"), Col("ramp_front_x", 1), P("ramp_length")
    _read_at(m, "exit", If(And(xp <= lip, x > lip), (lip - xp) / (x - xp), 1.0),
             "the front ramp-side wheel passed the lip", ("t", "roll_deg", "roll_rate_deg", "pitch_deg", "yaw_deg"))
    z, zp = Col("rear_min_z"), Col("rear_min_z", 1)
    _read_at(m, "contact", If(And(zp > 0, z <= 0), zp / (zp - z), 1.0),
             "the lowest rear point reached the ground", ("t", "roll_deg", "pitch_deg", "yaw_deg", "y"))
    d, dp = Col("body_max_pen"), Col("body_max_pen", 1)
    _read_at(m, "touch", If(And(dp < 0, d >= 0), dp / (dp - d), 1.0),
             "the lowest hull point reached the ground", ("t", "roll_deg", "pitch_deg"))
