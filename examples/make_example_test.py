"""Make the example crash-lab test shipped with sheetsim, examples/corkscrew_test/: a small
synthetic ISO-MME test of the convertible on the ADAC corkscrew ramp.

    python examples/make_example_test.py            # refuses to overwrite
    python examples/make_example_test.py --force    # the same bytes again (seeded)

What it is: the run of examples/corkscrew_truth.toml (the convertible template with the
three tuned unknowns c_t_f, k_t_f and k_t_r 25-30 % off the template's values: the truth a
tuning from the templates should find), sampled at 10 kHz by linear interpolation between the model's 1 ms rows, as a
lab would deliver it: test time from -0.1 s (pre-trigger) to 1.4 s, the ramp toe at test
time 0.0523 s (a tape switch, 10ZERO000000EV00, steps 0 -> 5 V there), in the lab's units
(deg/s, mm, g) and SAE J211 signs (z down), unfiltered (filter class 0), with sensor noise
and structural ringing, CR LF line ends, and one channel failed (the roll angle). The model
is not re-run at 0.1 ms: a 0.1 ms run differs from the 1 ms model by the model's own time-step
error (docs/lab.md), and the example is meant to show the pipeline recovering known values.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))            # run from a checkout without installing

import sheetsim  # noqa: E402
from sheetsim.lab.synthetic import ROLL_ANGLE, SENSORS, write_model_as_test  # noqa: E402
from sheetsim.params.files import load_toml_params  # noqa: E402

NAME = "corkscrew"
FOLDER = HERE / "corkscrew_test"
TRUTH = HERE / "corkscrew_truth.toml"
SEED = 13499
T0 = 0.0523                 # test time of the ramp toe (s)
T_FIRST, T_LAST, DT = -0.1, 1.4, 1e-4


def make(folder: Path = FOLDER, force: bool = False) -> Path:
    truth = load_toml_params(TRUTH).with_values(t_end=1.35)
    frame = sheetsim.simulate(truth)
    header = {"Test date": "2024-06-11", "Test type": "Corkscrew rollover, ADAC ramp (synthetic)",
              "Laboratory name": "sheetsim (synthetic example)", "Test object": "Vehicle: convertible (examples/corkscrew_truth.toml)",
              "Impact velocity": f"{truth['speed_kmh']:g}",
              "Comments": ["Synthetic: sheetsim convertible run (c_t_f, k_t_f, k_t_r off the template), 10 kHz, noise",
                           f"Ramp toe at test time {T0} s: tape switch",
                           "Channel 008 (roll angle) failed"]}
    return write_model_as_test(frame, folder, NAME, t0=T0, t_first=T_FIRST, t_last=T_LAST, dt=DT,
                               sensors=SENSORS + (ROLL_ANGLE,), failed=(ROLL_ANGLE.code,), seed=SEED,
                               test_header=header, newline="\r\n", force=force)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("-o", "--output", type=Path, default=FOLDER, help=f"folder (default {FOLDER})")
    ap.add_argument("--force", action="store_true", help="overwrite the test in that folder")
    args = ap.parse_args()
    try:
        out = make(args.output, args.force)
    except sheetsim.SheetsimError as exc:
        sys.exit(f"make_example_test: {exc}")
    size = sum(p.stat().st_size for p in out.rglob("*") if p.is_file())
    print(f"wrote {out} ({size / 1e6:.2f} MB)")
