"""The paper's studies as one call each, one module per study: sweeps, the speed for a
target roll angle, corridors over estimated parameters, sensitivity, tuning to a test, and
the timestep study (how much of an answer is dt), uncertainty propagation (uq) and global
sensitivity (global_sensitivity); executors run large studies on local processes or Dask.

Each returns plain data (DataFrames, dataclasses); ``sheetsim.report.plots`` draws them and the
CLI prints and writes them.  All run through the batch engine (``simulate_batch``).
"""
from .common import CORRIDOR_CHANNELS, HEADLINE
from .corridor import corridor, corridor_variants, parse_vary
from .dt_study import DtStudy, Richardson, dt_study, richardson
from .sensitivity import sensitivity
from .speed_for_roll import SpeedForRoll, speed_for_roll
from .sweep import sweep
from .tune import TuneResult, sample_fitted, tune
from .uq import UQResult, run_uq

__all__ = ["CORRIDOR_CHANNELS", "HEADLINE", "DtStudy", "Richardson", "SpeedForRoll", "TuneResult", "UQResult",
           "corridor", "corridor_variants", "dt_study", "parse_vary", "richardson", "run_uq", "sample_fitted",
           "sensitivity", "speed_for_roll", "sweep", "tune"]
