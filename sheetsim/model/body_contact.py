"""First contact of the body (its hull, table body_points) with the ground: an output, in
every configuration (docs/model.md §5.8).

The hull's depth below the ground is computed whether or not the sliding phase is on
(slide_on gives it a force), so the first row in which any hull point is at or below the
ground means the same thing with the extension on as off: with it off it shows where the
paper's model lets the body pass through the ground unresisted (a sill on the ramp, say);
with it on it is the first row with a body-ground force.  It is taken only while the model
applies (model_valid = 1), so once model_valid is 0 it no longer changes (the batch kernel
ends a run there).
"""
from __future__ import annotations

from ..expr import Col, If, Max, flag
from .reductions import extreme, first_at


def columns(m, n_body_points: int):
    depths = [Col(f"bp_pen_{k}") for k in range(1, n_body_points + 1)]
    deepest = extreme(m, "body_max_pen", Max, depths, "m",
                      "Depth below the ground of the lowest hull point (+ below; table body_points)")
    # the first point that reaches the maximum depth (lowest number on ties)
    first_at(m, "body_lowest", depths, deepest, lambda d, most: d >= most,
             "Number of the lowest hull point (body_points row)")
    touching = flag(deepest >= 0)
    prev = Col("body_contact", 1)
    m.state("body_contact", touching, If(Col("model_valid") > 0, Max(prev, touching), prev), "-",
            "1 from the first row a hull point is at or below the ground (while the model applies)")
