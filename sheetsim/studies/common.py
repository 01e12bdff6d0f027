"""What every study shares: parameter-name checks, headline outputs, and telling the
engine how many runs are ahead (so it compiles the loop when that pays)."""
from __future__ import annotations

from ..engine import n_rows, prepare
from ..errors import SheetsimError
from ..params import PARAM_BY_NAME, ParamSet
from ..params.paramset import unknown_message

CORRIDOR_CHANNELS = ("roll_deg", "pitch_deg", "roll_rate_deg", "pitch_rate_deg", "s_fl", "s_fr", "s_rl", "s_rr",
                     "vx", "vy", "vz", "x", "y", "z", "az_g")
HEADLINE = ("roll_at_contact_deg", "pitch_at_contact_deg", "ground_contact_time_s")


def check_name(name: str):
    if name not in PARAM_BY_NAME:
        raise SheetsimError(unknown_message("parameter", name, PARAM_BY_NAME))


def announce(base: ParamSet, runs: int):
    """Tell the engine how many runs a study will make (it compiles the loop if that pays)."""
    prepare(base, runs, n_rows(base))
