"""Notebook 06: every estimate's spread in the answer (built by build_notebooks.py)."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from build_notebooks import SETUP, code, md  # noqa: E402

NAME = "06_uncertainty.ipynb"

CELLS = [
    md("""
# 06 - Every estimate's spread in the answer

The paper publishes none of its vehicle data, so most of a template's values are estimates
(`sheetsim params` marks them). The paper varied one estimate at a time (pitch inertia
+-15 %) to draw corridors. Here every estimate of the convertible varies at once:

1. a starting file of uncertain inputs, as `sheetsim uq --init` writes it;
2. 256 scrambled-Sobol samples through the batch kernel: the spread of roll and pitch at
   first ground contact, and bands of roll, pitch and roll rate against time;
3. Sobol' indices (SALib): which estimates the answer depends on;
4. the entry speed needed for 180 deg of roll at contact, with its spread.
"""),
    code(SETUP),
    code("""
from sheetsim.studies.uncertain import parse_entry
from sheetsim.studies.uncertain_init import init_text
from sheetsim.studies.uq import run_uq, speed_for_roll_spread
from sheetsim.studies.global_sensitivity import analyse, model_evaluator
from sheetsim.report.plots_uq import plot_uq, plot_indices
import tomllib

base = load_params("convertible")
text = init_text(base)
print("\\n".join(text.splitlines()[:14]))
uncertain = tomllib.loads(text)["uncertain"]
entries = [parse_entry(name, spec, base, "init") for name, spec in uncertain.items()]
print(f"{len(entries)} uncertain inputs")
"""),
    md("""
## Propagation

Each sample is one run; a sample outside the explicit stability limit would be refused and
counted. The bands count each run only while the paper's model applies (to first ground
contact).
"""),
    code("""
result = run_uq(base, entries, 256, seed=1, band_samples=128, workers=1, progress=False)
nominal = sheetsim.summarize(sheetsim.simulate(base))
stats = pd.DataFrame(result.stats).T[["n", "mean", "sd", "p5", "p50", "p95"]]
display(stats)
print("refused:", result.refused)
roll = result.stats["roll_at_contact_deg"]
assert roll["p5"] < nominal["roll_at_contact_deg"] < roll["p95"]
show(plot_uq(result))
"""),
    md("""
## Which estimates matter

Sobol' indices over the same inputs: first-order S1 (the share of the output's variance an
input explains alone) and total ST (with its interactions), with 95 % bootstrap intervals.
"""),
    code("""
indices = analyse(entries, model_evaluator(base.with_values(t_end=2.0), ("roll_at_contact_deg", "pitch_at_contact_deg"),
                                           workers=1), 64, seed=1)
table = pd.DataFrame(indices["roll_at_contact_deg"]).T.sort_values("ST", ascending=False)
display(table.head(8))
show(plot_indices({k: dict(sorted(v.items(), key=lambda kv: -kv[1]["ST"])[:8]) for k, v in indices.items()}))
"""),
    md("""
## The speed for 180 degrees, with its spread
"""),
    code("""
spread = speed_for_roll_spread(base.with_values(t_end=2.5), entries[:8], 32, 180.0, seed=1)
s = spread["speed_kmh"]
print(f"speed for 180 deg at contact: p5 {s['p5']:.1f}, p50 {s['p50']:.1f}, p95 {s['p95']:.1f} km/h; "
      f"out of reach in {spread['out_of_reach']} of {spread['samples']} samples")
assert s["p5"] < s["p95"]
"""),
]
