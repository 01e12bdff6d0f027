"""Helpers shared by the tests: parameter sets, the project's console script."""
import os
import sys
from pathlib import Path


def console_script(name: str = "sheetsim") -> str:
    """The project's console script next to the interpreter running the tests, never
    whatever PATH happens to hold."""
    folder = Path(sys.executable).parent
    path = folder / (name + (".exe" if os.name == "nt" else ""))
    if not path.exists():
        raise AssertionError(f"{path} is missing: sheetsim is not installed into the test interpreter's "
                             f"environment ({sys.executable}); run scripts/test.sh")
    return str(path)



# Regression values, not the paper's: the convertible template (adac ramp, dt 1 ms, the paper's
# row events) as `sheetsim run` gives them, first pinned at commit d8f59bd and unchanged at
# 69f49b2.  First ground contact (so also model_valid_until_s and the animation's end) and ramp
# exit, both multiples of dt.  A model change that moves them must say so.
REGRESSION_CONTACT_S = 1.056
REGRESSION_RAMP_EXIT_S = 0.281


def flat_ground(ps, **values):
    """The vehicle parked or rolling on flat ground: the ramp moved far to the side."""
    return ps.with_values(ramp_offset_y=50.0, **values)


def symmetric(ps, **values):
    """Front and rear identical and the c.g. mid-wheelbase, so pitch and roll decouple."""
    same = {f"{k}_r": ps[f"{k}_f"] for k in ("m_wheel", "k_tyre", "p_max", "d_e", "d_t", "k_e", "k_s", "k_t")}
    same.update(track_r=ps["track_f"], a_cg=ps["wheelbase"] / 2, arb_factor_r=1.0, c_t_f=ps["c_n_f"],
                c_n_r=ps["c_n_f"])
    same.update(values)
    return ps.with_values(**same)
