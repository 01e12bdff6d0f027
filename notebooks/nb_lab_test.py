"""Notebook 05: built by build_notebooks.py (cells only)."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from build_notebooks import SETUP, code, md  # noqa: E402,F401

NAME = "05_lab_test.ipynb"

# -- 05 ---------------------------------------------------------------------------------

CELLS = [
    md("""
# 05 - A crash-lab test: ISO-MME channels, CFC filtering, time zero, tuning

A lab delivers a corkscrew test as an **ISO-MME** test (ISO/TS 13499): a `.mme` header, a
`Channel/` folder with a `.chn` list and one file per channel, 16-character channel codes,
10 kHz sampling with pre-trigger data at negative time, the lab's units and SAE J211 signs
(x forward, y right, **z down**), unfiltered. `sheetsim.lab` reads it, maps the channels onto
model columns (units and signs), filters them the way SAE J211-1 says (CFC 60), puts the test's
time zero at the ramp toe and interpolates onto the model's 1 ms time base.

The test here is the one shipped with sheetsim, `examples/corkscrew_test` (made by
`examples/make_example_test.py`): the run of `examples/corkscrew_truth.toml` (the convertible
with its three tuned unknowns 25-30 % off the template's values) as a lab would record it,
with sensor noise, structural ringing, a tape switch at the ramp toe and one failed channel.
Its truth is known, so we can tune the paper's three unknowns to it and see them come back.
"""),
    code(SETUP),
    code("""
from pathlib import Path
from sheetsim.compare import load_test
from sheetsim.lab import read_test, cfc_filter, describe

EXAMPLE = Path(sheetsim.__file__).resolve().parent.parent / "examples" / "corkscrew_test"
lab = read_test(EXAMPLE)
channels = pd.DataFrame([{"no": c.number, "code": c.code, "name": c.name, "unit": c.unit, "status": c.status,
                          "samples": c.n_samples, "interval_s": c.dt, "first_s": c.t_first,
                          "filter": c.iso.filter_text()} for c in lab.channels])
display(channels)
assert len(lab.channels) == 9 and (channels.status != "ok").sum() == 1      # the roll angle failed
assert channels.loc[0, "interval_s"] == 1e-4 and channels.loc[0, "first_s"] == -0.1
"""),
    md("""
## Raw and CFC 60

The roll-rate gyro and the front-left string pot at 10 kHz as recorded, and filtered to CFC 60:
a 2-pole Butterworth designed on 2.0775 x 60 Hz run forward and backward (zero phase, -3 dB at
100 Hz), the ends padded by point reflection over max(100 samples, 10 ms). Before the ramp toe
the car runs on flat ground, so what the pre-trigger samples show is the noise.
"""),
    code("""
roll, pot = lab.channel("10VEHCCG0000AVX0"), lab.channel("11WARC000000DSZ0")
fig, axes = plt.subplots(2, 1, figsize=(10, 6), sharex=True, constrained_layout=True)
for ax, ch in zip(axes, (roll, pot)):
    filtered = cfc_filter(ch.values, ch.dt, 60)
    ax.plot(ch.t(), ch.values, lw=0.4, color="0.6", label=f"{ch.code} raw (10 kHz)")
    ax.plot(ch.t(), filtered, lw=1.2, label="CFC 60")
    ax.set_ylabel(f"{ch.name} ({ch.unit})")
    ax.set_xlim(-0.1, 0.45)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    pre = ch.t() < 0.0
    print(f"{ch.code}: pre-trigger spread raw {np.std(ch.values[pre]):.3g}, CFC 60 {np.std(filtered[pre]):.3g} {ch.unit}")
    assert np.std(filtered[pre]) < 0.25 * np.std(ch.values[pre])
axes[-1].set_xlabel("Test time (s)")
show(fig)
"""),
    md("""
## On the model's time base, from the ramp toe

`load_test` does the whole chain: the built-in mapping (vehicle c.g. angular velocity X/Y ->
`roll_rate_deg`/`pitch_rate_deg`, c.g. acceleration Z -> `az_g`, the wheel-arch string pots ->
`s_fl`.. `s_rr`), the units (mm -> m), the signs (J211 z is down, sheetsim's Z is up, so the
string pots and the accelerometer flip; roll and pitch agree), CFC 60 on the unfiltered
channels, time zero at the first crossing of 2.5 V on the tape switch, and the interpolation
onto t = 0, 1 ms, 2 ms, ... Each column says where it came from.
"""),
    code("""
from sheetsim.params.files import load_toml_params

truth = load_toml_params(EXAMPLE.parent / "corkscrew_truth.toml")
test = load_test(EXAMPLE, truth, cfc=60, t0_from="10ZERO000000EV00:2.5")
print(f"t0 = {test.attrs['t0']:.6f} s ({test.attrs['t0_how']})")
for p in test.attrs["provenance"]:
    print(" ", describe(p))
for note in test.attrs["notes"]:
    print(" ", note)
assert abs(test.attrs["t0"] - 0.0523) < 1e-4
assert list(test.columns) == ["t", "roll_rate_deg", "pitch_rate_deg", "az_g", "s_fl", "s_fr", "s_rl", "s_rr"]
"""),
    md("""
## Tuning the three unknowns to the test

As in notebook 03, but on the lab's test: start `c_t_f`, `k_t_f` and `k_t_r` from wrong values
and let `sheetsim.studies.tune` fit them over the ramp phase and early flight (t <= 0.6 s).
The truth the test was made from is `examples/corkscrew_truth.toml`. The model is filtered
like the test (CFC 60) before they are compared: `load_test`'s default `cfc_model="same"`.
"""),
    code("""
from sheetsim.studies import tune
from sheetsim.compare import errors

FREE = ["c_t_f", "k_t_f", "k_t_r"]
ramp = test[test.t <= 0.6].reset_index(drop=True)
start = truth.with_values(t_end=0.6, c_t_f=12000, k_t_f=1.2e6, k_t_r=4e5)
r = tune(start, ramp, FREE)
fit = pd.DataFrame({"true": [truth[n] for n in FREE], "start": [r.start[n] for n in FREE],
                    "tuned": [r.fitted[n] for n in FREE]}, index=FREE)
fit["error_pct"] = 100 * (fit["tuned"] / fit["true"] - 1)
print(f"{r.message} success={r.success}, {r.evaluations} evaluations")
display(fit)
before = errors(sheetsim.simulate(start), ramp)
after = errors(sheetsim.simulate(r.params), ramp)
display(pd.DataFrame({"rms start": {c: e["rms"] for c, e in before.items()},
                      "rms tuned": {c: e["rms"] for c, e in after.items()}}))
assert r.success
assert (fit["error_pct"].abs() < 10).all(), fit
assert all(after[c]["rms"] < before[c]["rms"] for c in ("roll_rate_deg", "s_fl", "s_rr"))
"""),
    code("""
show(plots.plot_fit(sheetsim.simulate(r.params), ramp, title="Convertible: tuned to the ISO-MME test (CFC 60)"))
"""),
]
