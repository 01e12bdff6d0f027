"""Parameters: the canonical schema, parameter sets, bundled templates."""
from .paramset import ParamSet
from .schema import PARAM_BY_NAME, PARAMS, TABLE_BY_NAME, TABLES
from .files import load_params
from .templates import DEFAULT_RAMP, DEFAULT_VEHICLE, available, parse_set

__all__ = ["ParamSet", "PARAMS", "PARAM_BY_NAME", "TABLES", "TABLE_BY_NAME", "DEFAULT_RAMP",
           "DEFAULT_VEHICLE", "available", "load_params", "parse_set"]
