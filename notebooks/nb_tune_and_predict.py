"""Notebook 03: built by build_notebooks.py (cells only)."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from build_notebooks import SETUP, code, md  # noqa: E402,F401

NAME = "03_tune_and_predict.ipynb"

# -- 03 ---------------------------------------------------------------------------------

CELLS = [
    md("""
# 03 - Tune on the convertible, predict the mid-size car (with how sure the fit is)

The paper's convertible and mid-size car had three suspension parameters that nobody could
measure: the **front damping coefficient beyond normal travel** (`c_t_f`) and the **stiffness of
the front and rear suspension stops** (`k_t_f`, `k_t_r`). They were tuned until the spreadsheet
matched the convertible test (roll/pitch gyros and suspension string pots), then carried over
unchanged to predict the mid-size car at 77.1 km/h.

We have no test data, so the model makes **synthetic** tests: "true" values well away from the
templates (a front stop and damping three times softer, a rear stop three times stiffer), white
noise on the four measured channels, and a test clock that starts 12 ms late (`t_offset`: a
test's time zero is never exactly the ramp toe). The fit starts from the template values, as a
new user would. `docs/calibration.md` describes the method.
"""),
    code(SETUP),
    code("""
import tempfile
from pathlib import Path

from sheetsim.params.files import load_toml_params
from sheetsim.studies import tune
from sheetsim.studies.tune import sample_fitted
from sheetsim.studies.tune.output import report, tuned_toml
from sheetsim.compare import errors

FREE = ["c_t_f", "k_t_f", "k_t_r"]
CHANNELS = ["roll_rate_deg", "pitch_rate_deg", "s_fl", "s_rr"]
NOISE = {"roll_rate_deg": 3.0, "pitch_rate_deg": 2.0, "s_fl": 0.003, "s_rr": 0.003}   # deg/s, deg/s, m, m
TRUE = {"c_t_f": 2500.0, "k_t_f": 6e5, "k_t_r": 8e5}
SHIFT = 0.012                                          # the test clock starts 12 ms after the ramp toe


def synthetic_test(ps, seed, shift=0.0):
    \"\"\"The model's run at the true values, sampled at 1 ms on the test's clock, plus noise.\"\"\"
    run = sheetsim.simulate(ps.with_values(**TRUE))
    values = run.to_numpy()
    t_test = np.arange(0.0, run["t"].iloc[-1] - shift + 1e-9, 0.001)
    rng = np.random.default_rng(seed)
    test = pd.DataFrame({"t": t_test})
    for ch in CHANNELS:
        clean = np.interp(t_test + shift, values[:, 0], values[:, run.columns.get_loc(ch)])
        test[ch] = clean + rng.normal(0.0, NOISE[ch], t_test.size)
    return test


start = load_params("convertible").with_values(t_end=1.2)
test = synthetic_test(start, seed=0, shift=SHIFT)
print(f"synthetic convertible test: {len(test)} samples of {CHANNELS}")
display(pd.DataFrame({"template (start)": {n: start[n] for n in FREE}, "true": TRUE}))
"""),
    md("""
## One local fit from a guess is not enough

A local least-squares fit descends the nearest valley of a kinked objective (stops engage,
contacts open and close). From nine plausible guesses (the template values, halved and
doubled) several fits stop in the wrong valley: wrong values, and a roll-rate residual above
the noise.
"""),
    code("""
rows = []
for g in (1.0, 2.0, 0.5):
    for h in (1.0, 2.0, 0.5):
        guess = {"c_t_f": 8000 * g, "k_t_f": 2e6 * h, "k_t_r": 2.5e5 * g * h}
        local = tune(start.with_values(**guess), test, FREE + ["t_offset"], starts=0)
        rows.append({**{f"{n} guess": v for n, v in guess.items()}, **local.fitted,
                     "roll-rate residual RMS": local.residual_rms["roll_rate_deg"]})
singles = pd.DataFrame(rows)
display(singles.round(4))
wrong = singles[(singles["roll-rate residual RMS"] > 1.15 * NOISE["roll_rate_deg"])
                | ((singles["k_t_r"] / TRUE["k_t_r"] - 1).abs() > 0.1)]
print(f"{len(wrong)} of {len(singles)} single local fits stopped in the wrong valley")
assert len(wrong) >= 2
"""),
    md("""
## Global stage, local fits, intervals

`tune` first runs a scrambled Sobol sample of 256 points over the bounds (in log space for the
stiffnesses and the damping, linearly for `t_offset`) as **one batch**, then starts local
least-squares fits from the best 4 distinct points and keeps the best. The report gives each
value's standard error and 95 % interval (from the Jacobian at the optimum, with each channel's
own noise level), the correlation matrix, the residual RMS against the noise estimate, and
whether the local fits ended at the same place.

A 95 % interval misses the truth one time in twenty: with four fitted values, at least one
interval misses in about one test in five, so the table gives each error in standard errors
too (tests/test_tune.py checks the coverage over 20 noisy trials).
"""),
    code("""
r = tune(start, test, FREE + ["t_offset"], starts=256, local=4, test_name="the convertible test")
print(report(r))
fit = pd.DataFrame({"true": {**TRUE, "t_offset": SHIFT}, "start": r.start, "fitted": r.fitted,
                    "ci95 low": {n: v[0] for n, v in r.ci95.items()}, "ci95 high": {n: v[1] for n, v in r.ci95.items()}})
fit["error %"] = 100 * (fit["fitted"] / fit["true"] - 1)
fit["error / std error"] = (fit["fitted"] - fit["true"]) / pd.Series(r.std_error)
fit["interval covers"] = (fit["ci95 low"] <= fit["true"]) & (fit["true"] <= fit["ci95 high"])
display(fit)

assert r.agree and r.success
for n in FREE:
    assert abs(fit.loc[n, "error %"]) < 10, fit                         # recovered from 3x away
assert (fit["error / std error"].abs() < 3).all(), fit                 # within three standard errors
assert abs(r.fitted["t_offset"] - SHIFT) < 0.001                           # within one timestep
for ch, sd in NOISE.items():
    assert r.residual_rms[ch] < 1.2 * sd, (ch, r.residual_rms[ch])     # down to the noise
"""),
    code("""
frame = sheetsim.simulate(r.params)
show(plots.plot_tune(r, frame, test, title="Convertible: tuned model against the synthetic test"))
"""),
    md("""
## The tuned file, carried onto the mid-size car

`sheetsim tune ... -o tuned.toml` writes a **partial** parameter file: the tuning base's vehicle and
ramp, then only the tuned values, each with its 95 % interval in its source note. With
`--vehicle midsize` (`sheetsim run --params tuned.toml --vehicle midsize`) the file's values go
onto the mid-size template, the paper's prediction. The same in Python:
"""),
    code("""
with tempfile.TemporaryDirectory() as tmp:
    path = Path(tmp) / "tuned.toml"
    path.write_text(tuned_toml(r, start))
    text = path.read_text()
    midsize = load_toml_params(path, vehicle="midsize")
print(text)
assert midsize.vehicle == "midsize" and midsize["speed_kmh"] == 77.1
assert all(midsize[n] == r.fitted[n] for n in FREE)
assert midsize.values == load_params("midsize").with_values(**r.values).values
"""),
    md("""
## Prediction with the fit's uncertainty

The mid-size car's synthetic test is made with the same true values on the mid-size template.
The prediction runs the tuned values unchanged; its band propagates the fitted intervals:
400 draws from the fitted normal (in log space, with the correlations) run as one batch, the
2.5-97.5 % range per timestep. The band is the **parameter** uncertainty only (not the model's
own error, nor the test's noise), so it is compared with the noise-free true run.
"""),
    code("""
mid_base = load_params("midsize").with_values(t_end=1.2)
mid_test = synthetic_test(mid_base, seed=1)
truth_run = sheetsim.simulate(mid_base.with_values(**TRUE))
predicted = sheetsim.simulate(mid_base.with_values(**r.values))
draws = sample_fitted(r, 400, seed=2)
batch = sheetsim.simulate_batch(draws, mid_base, series=CHANNELS + ["model_valid"])
# one array per run (to_numpy once: indexing a column would copy the frame's attrs each time)
runs = np.stack([f.to_numpy() for f in batch.series])
column = {name: k for k, name in enumerate(batch.series[0].columns)}
band = {ch: np.percentile(runs[:, :, column[ch]], [2.5, 97.5], axis=0) for ch in CHANNELS}
valid = runs[:, :, column["model_valid"]].min(axis=0) == 1
valid &= truth_run["model_valid"].to_numpy() == 1

fig, axes = plt.subplots(len(CHANNELS), 1, figsize=(9, 10), sharex=True, constrained_layout=True)
t = predicted["t"].to_numpy()
inside = {}
for ax, ch in zip(axes, CHANNELS):
    ax.fill_between(t[valid], band[ch][0][valid], band[ch][1][valid], alpha=0.35, label="95 % band (fitted intervals)")
    ax.plot(mid_test["t"], mid_test[ch], ls=":", lw=1, color="0.4", label="synthetic mid-size test")
    ax.plot(t[valid], predicted[ch].to_numpy()[valid], lw=1.2, label="prediction (tuned values)")
    truth = truth_run[ch].to_numpy()[valid]
    inside[ch] = float(np.mean((band[ch][0][valid] - 1e-9 <= truth) & (truth <= band[ch][1][valid] + 1e-9)))
    ax.set_ylabel(ch)
    ax.grid(alpha=0.3)
axes[0].legend(fontsize=8)
axes[-1].set_xlabel("Time (s)")
fig.suptitle("Mid-size car, 77.1 km/h: predicted with the suspension tuned on the convertible")
show(fig)

print("share of time the true run lies inside the band:", {ch: round(v, 3) for ch, v in inside.items()})
err = pd.DataFrame(errors(predicted, mid_test)).T
display(err.rename(columns={"rms": "RMS error vs the mid-size test", "peak": "peak error"}))
for ch, sd in NOISE.items():
    assert err.loc[ch, "rms"] < 1.5 * sd, (ch, err.loc[ch, "rms"])   # the prediction matches to the noise
assert min(inside.values()) > 0.8, inside
"""),
    code("""
summary = batch.summaries
roll = summary["roll_at_contact_deg"].astype(float)
table = pd.DataFrame({
    "convertible (tuned)": sheetsim.summarize(frame),
    "mid-size predicted": sheetsim.summarize(predicted),
    "mid-size true": sheetsim.summarize(truth_run),
}).drop(index=["stops_reached"])
display(table.loc[["ramp_exit_time_s", "ground_contact_time_s", "roll_at_contact_deg", "pitch_at_contact_deg"]])
lo, hi = np.percentile(roll, [2.5, 97.5])
true_roll = sheetsim.summarize(truth_run)["roll_at_contact_deg"]
print(f"mid-size roll at first ground contact: predicted {sheetsim.summarize(predicted)['roll_at_contact_deg']:.1f} deg, "
      f"95 % band {lo:.1f}..{hi:.1f} deg from the fitted intervals; true {true_roll:.1f} deg")
assert lo <= true_roll <= hi
"""),
    md("""
## SUV at 80 km/h, unchanged

The SUV's suspension came from the manufacturer, so nothing is tuned: the template as it is.
The paper warns that the manufacturer's damper data only went up to 1 m/s, while the
spreadsheet predicts wheel speeds of over 4 m/s.
"""),
    code("""
suv = load_params("suv")
suv_run = sheetsim.simulate(suv)
suv_s = sheetsim.summarize(suv_run)
assert suv["speed_kmh"] == 80
assert suv_s["max_wheel_speed_m_s"] > 4.0          # paper: "wheel velocities of over 4 m/s"
assert suv_s["roll_at_contact_deg"] > 90
show(plots.plot_run(suv_run, summary=suv_s, title="SUV, 80 km/h (not tuned; suspension values estimates)"))
"""),
]
