"""The corkscrew model as data (columns, derived parameters, summary items)."""
from .cache import model_for, model_of
from .columns import STEPS, Column, Derived, Model, SummaryItem
from .corkscrew import CORNER_NAMES, CORNERS, build_model

__all__ = ["STEPS", "Column", "Derived", "Model", "SummaryItem", "CORNERS", "CORNER_NAMES", "build_model",
           "model_for", "model_of"]
