"""Write the example notebooks (nbformat v4), executed, with their outputs.

    python notebooks/build_notebooks.py            # build and execute (a few minutes)
    python notebooks/build_notebooks.py --no-run   # sources only, outputs empty

The notebooks are generated from this file so their JSON is always valid; edit the cells
here and re-run it.  They are committed with their outputs, so a repository page shows the
figures and tables; each is executed top to bottom in a fresh kernel of this interpreter, in
an empty folder.  ``tests/test_notebooks.py`` checks that the committed sources are this
file's, that every cell which gives output in a fresh run has its output committed, and
executes every notebook again.
"""
from __future__ import annotations

from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

HERE = Path(__file__).resolve().parent

SETUP = """\
import numpy as np
import pandas as pd
import matplotlib.pyplot as plt
from IPython.display import display

import sheetsim
from sheetsim.params import load_params
from sheetsim.report import plots

pd.set_option("display.width", 160)
pd.set_option("display.max_columns", 30)


def show(fig):
    \"\"\"Display a figure once, whatever the matplotlib backend, and free it.\"\"\"
    display(fig)
    plt.close(fig)
"""


def md(text):
    return new_markdown_cell(text.strip("\n"))


def code(text):
    return new_code_cell(text.strip("\n"))


# -- 01 ---------------------------------------------------------------------------------

NB01 = [
    md("""
# 01 - The convertible run (78.9 km/h on the ADAC corkscrew ramp)

Harle & Glyn-Davies tested a convertible first: it struck the corkscrew ramp with its left
wheels at **78.9 km/h**. Their spreadsheet stepped the 9-degree-of-freedom model forward one
row per 1 ms and plotted roll/pitch rates and angles, suspension displacements and c.g.
velocity/displacement (their Figures 7-11) up to the first ground contact. The paper notes the
car "leaves the ramp at about 0.28 seconds".

Here we run the same columns with `sheetsim.simulate`, print the headline summary, draw the
paper's figure set, check the ramp-phase sequence (front-left stop, then rear-right; two
roll-rate peaks on the ramp) and write the live-formula workbook.
"""),
    code(SETUP),
    code("""
ps = load_params("convertible")
df = sheetsim.simulate(ps)
s = sheetsim.summarize(df)
print(f"{len(df)} rows of {df.shape[1]} columns, dt = {ps['dt'] * 1000:g} ms, t_end = {ps['t_end']:g} s")
display(pd.Series({k: v for k, v in s.items() if k != "stops_reached"}, name="convertible", dtype=object).to_frame())
print("stops reached:", ", ".join(f"{x['corner']} at {x['time_s']:.3f} s" for x in s["stops_reached"]))

assert ps["speed_kmh"] == 78.9
assert abs(s["ramp_exit_time_s"] - 0.28) <= 0.02, s["ramp_exit_time_s"]     # paper: "about 0.28 seconds"
assert s["rear_exit_time_s"] > s["ramp_exit_time_s"]
assert s["ground_contact_time_s"] > s["ramp_exit_time_s"]
assert s["roll_at_contact_deg"] > 90                                        # it rolls over before touching down
"""),
    md("""
## The paper's figure set

`plots.plot_run` draws the same charts as the workbook (roll/pitch angle and rate, suspension
displacements, c.g. velocity, displacement and vertical acceleration, rear point heights) plus
a filmstrip of the rear cross-section up to first ground contact. The dashed lines mark ramp
exit and first ground contact; rows after first ground contact are not physical (no
body/ground force is modelled).
"""),
    code("""
fig = plots.plot_run(df, summary=s, title="Convertible, 78.9 km/h")
titles = [ax.get_title() for ax in fig.axes if ax.get_visible()]
print(titles)
assert "Roll and pitch rate" in titles and "Suspension displacement" in titles
show(fig)
"""),
    md("""
## The ramp phase: front-left stop, then rear-right, and two roll-rate peaks

On the ramp the front-left wheel climbs first and bottoms its suspension on the stop; the
rear-right (on the ground, loaded by the roll) then compresses onto its stop. The roll rate on
the ramp rows (`exited == 0`) shows two peaks: the first while the front-left wheel is on the
first, shallow stage, the second once it reaches the second, steeper stage (the paper's
"two very distinctive spikes"). Peaks are found with `scipy.signal.find_peaks`
(prominence 15 deg/s, at least 30 rows apart).
"""),
    code("""
from scipy.signal import find_peaks

ramp = df[df.exited == 0]
peaks, _ = find_peaks(ramp.roll_rate_deg.to_numpy(), prominence=15, distance=30)
peak_t = ramp.t.to_numpy()[peaks]
peak_x = ramp.wx_fl.to_numpy()[peaks]
stage_2 = ps.tables["ramp_profile"]["distance"][-2]       # start of the steeper second stage (m)

events = pd.DataFrame([
    ("front-left stop reached", s["stop_time_fl_s"]),
    ("roll-rate peak 1", peak_t[0]),
    ("rear-right stop reached", s["stop_time_rr_s"]),
    ("roll-rate peak 2", peak_t[1]),
    ("front-left wheel leaves the ramp", s["ramp_exit_time_s"]),
    ("rear-left wheel leaves the ramp", s["rear_exit_time_s"]),
    ("first ground contact", s["ground_contact_time_s"]),
], columns=["event", "t_s"])
display(events)
print("roll rate at the peaks (deg/s):", np.round(ramp.roll_rate_deg.to_numpy()[peaks], 1))
print(f"front-left wheel X at the peaks (m): {np.round(peak_x, 2)}; second stage starts at {stage_2:g} m")

assert len(peaks) == 2, peak_t
assert [x["corner"] for x in s["stops_reached"]][:2] == ["fl", "rr"]
assert events.t_s.is_monotonic_increasing, events                 # the sequence above, in this order
assert peak_x[0] < stage_2 < peak_x[1]
"""),
    md("""
## The live-formula workbook

`sheetsim.write_workbook` writes the same run as an `.xlsx` in which every Simulation cell is a
formula over the Parameters sheet's defined names (open it in Excel or LibreOffice and edit a
yellow cell). It is written to a temporary directory here and read back.
"""),
    code("""
import tempfile
from pathlib import Path

import openpyxl

with tempfile.TemporaryDirectory() as tmp:
    path = sheetsim.write_workbook(ps, Path(tmp) / "convertible.xlsx")
    size_mb = path.stat().st_size / 1e6
    back = sheetsim.read_workbook(path)
    sheets = openpyxl.load_workbook(path, read_only=True).sheetnames
print(f"{path.name}: {size_mb:.1f} MB, sheets {sheets}")

assert {"Parameters", "Simulation", "Summary"} <= set(sheets)
assert back.params["speed_kmh"] == ps["speed_kmh"] and back.params["I_pitch"] == ps["I_pitch"]
"""),
]

# -- 02 ---------------------------------------------------------------------------------

NB02 = [
    md("""
# 02 - The pitch-inertia corridor (I_pitch +-15 %)

For the sports utility vehicle the paper had manufacturer suspension data and NHTSA roll
inertia and c.g. height, but the **pitch moment of inertia was the authors' estimate**. They
varied it by **plus and minus 15 %**: "Increasing the pitch moment of inertia lowered the
estimate of the roll angle, while decreasing the parameter increased the roll angle
prediction" (their Figure 18), and attributed it to the rear-right suspension taking longer
to compress, lowering the roll velocity at ramp exit.

`sheetsim.studies.corridor` runs a grid of I_pitch values (5 here: -15, -7.5, 0, +7.5,
+15 %) and returns the min/max envelope of each channel plus one summary row per sample. We do
it for the SUV (the paper's case) and the convertible.
"""),
    code(SETUP),
    code("""
from sheetsim.studies import corridor, parse_vary

vary = [parse_vary("I_pitch=-15%,+15%")]
results = {}
for vehicle in ("suv", "convertible"):
    base = load_params(vehicle)
    env, runs = corridor(base, vary, samples=5)
    runs.insert(1, "I_pitch_change_pct", 100 * (runs["I_pitch"] / base["I_pitch"] - 1))
    results[vehicle] = (base, env, runs)
    print(f"{vehicle}: nominal I_pitch {base['I_pitch']:g} kg m^2, {len(runs)} runs, {len(env)} rows in the envelope")
"""),
    md("""
## Envelope figures

The band is the min-max over the five runs; the line is the nominal run. The figures stop at
the latest first ground contact of the set: after contact the rows are not physical.
"""),
    code("""
for vehicle, (base, env, runs) in results.items():
    t_stop = runs["ground_contact_time_s"].max()
    shown = env[env.t <= t_stop]
    lo_ok = (env["roll_deg_min"] <= env["roll_deg"] + 1e-9).all()
    hi_ok = (env["roll_deg"] <= env["roll_deg_max"] + 1e-9).all()
    assert lo_ok and hi_ok, vehicle
    fig = plots.plot_corridor(shown, label="I_pitch +-15%")
    fig.suptitle(f"{vehicle}: I_pitch {base['I_pitch']:g} kg m² ± 15 %, up to t = {t_stop:.3f} s")
    show(fig)
"""),
    md("""
## Roll at first ground contact per sample

The paper's headline: the roll angle at first ground contact. It falls as I_pitch rises, for
both vehicles.
"""),
    code("""
cols = ["I_pitch", "I_pitch_change_pct", "roll_at_contact_deg", "pitch_at_contact_deg", "ground_contact_time_s",
        "roll_rate_at_exit_deg_s", "stops_reached"]
for vehicle, (base, env, runs) in results.items():
    print(vehicle)
    display(runs[cols].round(3))
    roll = runs["roll_at_contact_deg"].to_numpy(dtype=float)
    assert np.all(np.diff(runs["I_pitch"]) > 0)
    assert np.all(np.diff(roll) < 0), roll          # higher pitch inertia, less roll at contact
    print(f"  roll at contact {roll[0]:.1f} deg (-15 %) -> {roll[2]:.1f} (nominal) -> {roll[-1]:.1f} (+15 %): "
          f"spread {roll[0] - roll[-1]:.1f} deg")

suv_runs = results["suv"][2]
assert suv_runs["roll_at_contact_deg"].iloc[0] - suv_runs["roll_at_contact_deg"].iloc[-1] > 10
"""),
    md("""
## What the table shows

* The paper's direction is reproduced for both vehicles: +15 % I_pitch gives about 18 deg less
  roll at contact for the SUV (roughly 199 -> 181 deg) and about 6 deg less for the
  convertible (roughly 198 -> 192 deg).
* In both, the rear-right stop is reached later as I_pitch rises (see `stops_reached`), as the
  paper describes.
* The paper's explanation (a lower roll rate at ramp exit) holds for the **convertible**, whose
  exit roll rate falls slightly with I_pitch. For the **SUV** the model's exit roll rate
  *rises* by about 3-4 %. The lower roll at contact comes instead from a larger nose-up pitch
  that brings the rear down earlier (ground contact about 0.08 s sooner at +15 %), so there is
  less time to roll. The next cell checks these two observations, so if the model changes the
  notebook says so.
"""),
    code("""
conv, suv = results["convertible"][2], results["suv"][2]
print("convertible exit roll rate (deg/s):", conv["roll_rate_at_exit_deg_s"].round(1).tolist())
print("suv exit roll rate (deg/s):        ", suv["roll_rate_at_exit_deg_s"].round(1).tolist())
print("suv contact time (s):              ", suv["ground_contact_time_s"].tolist())
assert conv["roll_rate_at_exit_deg_s"].iloc[-1] < conv["roll_rate_at_exit_deg_s"].iloc[0]
assert suv["ground_contact_time_s"].iloc[-1] < suv["ground_contact_time_s"].iloc[0]
assert np.all(np.diff(suv["pitch_at_contact_deg"].astype(float)) > 0)
"""),
]


NOTEBOOKS = {
    "01_convertible_run.ipynb": NB01,
    "02_pitch_inertia_corridor.ipynb": NB02,
}


def more_notebooks() -> dict:
    """Notebooks defined in their own modules beside this file (nb_*.py: NAME and CELLS)."""
    import importlib.util

    found = {}
    for path in sorted(HERE.glob("nb_*.py")):
        spec = importlib.util.spec_from_file_location(path.stem, path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        found[module.NAME] = module.CELLS
    return found


def notebook(cells) -> nbformat.NotebookNode:
    """A notebook of ``cells`` with stable cell ids (so a rebuild changes only what changed)."""
    cells = [nbformat.from_dict(dict(c)) for c in cells]
    for k, cell in enumerate(cells):
        cell["id"] = f"cell-{k:02d}"
    nb = new_notebook(cells=cells, metadata={
        "kernelspec": {"name": "python3", "display_name": "Python 3", "language": "python"},
        "language_info": {"name": "python"},
    })
    nbformat.validate(nb)
    return nb


def notebooks() -> dict:
    """name -> the notebook's source (outputs empty)."""
    return {name: notebook(cells) for name, cells in (NOTEBOOKS | more_notebooks()).items()}


def kernel_manager(kernel_dir: Path):
    """A kernel manager whose only ``python3`` kernel is this interpreter (an installed kernel
    spec may name another Python); no user or system kernel spec is read or changed."""
    import sys

    from ipykernel import kernelspec as ipykernel_spec
    from jupyter_client.kernelspec import KernelSpecManager
    from jupyter_client.manager import AsyncKernelManager

    ipykernel_spec.write_kernel_spec(path=str(kernel_dir / "python3"))
    ksm = KernelSpecManager(kernel_dirs=[str(kernel_dir)], ensure_native_kernel=False)
    if ksm.get_kernel_spec("python3").argv[0] != sys.executable:
        raise RuntimeError("the kernel spec does not run this interpreter")
    return AsyncKernelManager(kernel_name="python3", kernel_spec_manager=ksm)


def execute(nb, workdir: Path, kernel_dir: Path, timeout: int = 600):
    """Run ``nb`` top to bottom in a fresh kernel with ``workdir`` as its folder (in place)."""
    import nbclient

    client = nbclient.NotebookClient(nb, km=kernel_manager(kernel_dir), timeout=timeout, kernel_name="python3",
                                     record_timing=False, resources={"metadata": {"path": str(workdir)}})
    client.execute()        # raises CellExecutionError on any cell error
    return nb


def build(folder: Path = HERE, run: bool = True) -> list[Path]:
    import tempfile

    written = []
    for name, nb in notebooks().items():
        if run:
            with tempfile.TemporaryDirectory() as work, tempfile.TemporaryDirectory() as kernels:
                execute(nb, Path(work), Path(kernels))
            for cell in nb.cells:
                if cell.cell_type == "code":
                    cell.metadata = {}
        path = folder / name
        nbformat.write(nb, path)
        written.append(path)
    return written


if __name__ == "__main__":
    import sys

    for p in build(run="--no-run" not in sys.argv[1:]):
        print(p)
