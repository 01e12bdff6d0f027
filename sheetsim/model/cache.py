"""One Model per shape of the point tables: building the columns takes a while, and every
run, batch and workbook of the same shape shares the result (and its compiled loops)."""
from __future__ import annotations

from functools import lru_cache

from .columns import Model
from .corkscrew import build_model


@lru_cache(maxsize=None)
def model_for(n_rear_points: int, n_body_points: int = 12) -> Model:
    return build_model(n_rear_points, n_body_points)


def model_of(params) -> Model:
    """The model for a parameter set: its point tables' lengths are structure (columns per
    point); the ramp profile's length is not."""
    return model_for(len(params.tables["rear_points"]["x"]), len(params.tables["body_points"]["x"]))
