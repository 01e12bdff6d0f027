"""Tuning the model to a test, one module per job: the problem (which parameters, which
channels, the residuals; ``problem``), the global and local fit (``fit``), the statistics
of the fit (intervals, correlation, agreement; ``stats``), the whole study (``study``) and
what it writes (the tuned file and the report; ``output``)."""
from .study import TuneResult, sample_fitted, tune

__all__ = ["TuneResult", "sample_fitted", "tune"]
