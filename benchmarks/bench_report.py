"""Report and animation benchmarks (figures, not tests), measured in one run on this machine:

- writing the report (HTML, the rear-view GIF included) without and with test data, with
  uncertainty results as well, and without the animation; the PDF on top;
- rendering a 2 s run (t_end = 2 s, --to-end) at 25 frames/s: real time (51 frames) and the
  default 4x slow motion (201 frames), as GIF and as MP4, from behind and in all three views.
Each figure is the best of ``REPEAT`` runs (the machine is shared).
Run:  .venv/bin/python benchmarks/bench_report.py
"""
from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

import sheetsim
from sheetsim.report import read_uq
from sheetsim.report.animate import Animation
from sheetsim.report.html import build_report, write_pdf
from sheetsim.report.uq import OUTPUTS
from sheetsim.lab import load_test_data

REPEAT = 3


def best(fn, repeat=REPEAT):
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def inputs(folder: Path, run):
    t = np.arange(0.0, 0.9, 0.004)
    test = folder / "test.csv"
    pd.DataFrame({"t": t, "roll_deg": np.interp(t, run["t"], run["roll_deg"]) + 1.0,
                  "pitch_deg": np.interp(t, run["t"], run["pitch_deg"])}).to_csv(test, index=False)
    rng = np.random.default_rng(0)
    n = 1000
    table = pd.DataFrame({"sample": np.arange(n), "refused": 0, "refused_reason": "",
                          "I_pitch": rng.uniform(1800, 2500, n)})
    for name in OUTPUTS:
        table[name] = rng.normal(100, 10, n)
    results = folder / "uq.csv"
    table.to_csv(results, index=False)
    tb = np.arange(0, 1.1, 0.001)
    bands = {"t": tb}
    for ch in ("roll_deg", "pitch_deg", "roll_rate_deg"):
        mid = np.interp(tb, run["t"], run[ch])
        bands.update({f"{ch}_p{p}": mid + o for p, o in zip((5, 25, 50, 75, 95), (-9, -4, 0, 4, 9))})
    pd.DataFrame(bands).to_csv(folder / "uq.bands.csv", index=False)
    (folder / "uq.meta.json").write_text(json.dumps({"samples": n, "refused": 0, "method": "sobol", "seed": 1}))
    return load_test_data(test, run.columns), read_uq(results)


def main():
    ps = sheetsim.load_params("convertible")
    run = sheetsim.simulate(ps)
    build_report(ps, date="2026-01-01", animation=False)          # imports, fonts, caches: once
    with tempfile.TemporaryDirectory() as tmp:
        test, uq = inputs(Path(tmp), run)
        rows = []
        for label, kwargs in (("report, no test data", {}),
                              ("report, test data", {"test": test}),
                              ("report, test data + uq (1000 samples, bands)", {"test": test, "uq": uq}),
                              ("report, no test data, --no-animation", {"animation": False})):
            seconds, text = best(lambda: build_report(ps, date="2026-01-01", **kwargs))
            rows.append((label, seconds, len(text.encode())))
        html = build_report(ps, date="2026-01-01", test=test)
        seconds, _ = best(lambda: write_pdf(html, Path(tmp) / "r.pdf"), 1)
        rows.append(("PDF of the report with test data (WeasyPrint)", seconds, (Path(tmp) / "r.pdf").stat().st_size))
        two = ps.with_values(t_end=2.0)
        frame = sheetsim.simulate(two)
        for view, fps, slowmo, suffix in (("rear", 25, 1, ".gif"), ("rear", 25, 4, ".gif"), ("all", 25, 4, ".gif"),
                                          ("rear", 25, 4, ".mp4")):
            out = Path(tmp) / f"a{suffix}"

            def render():
                anim = Animation(frame, two, view, fps=fps, slowmo=slowmo, to_end=True)
                anim.write(out, force=True)
                return anim

            seconds, anim = best(render, 1 if view == "all" or slowmo > 1 else REPEAT)
            rows.append((f"animate 2 s at {fps} fps, {slowmo}x slow, {view}{suffix} ({anim.n_frames} frames)",
                         seconds, out.stat().st_size))
    width = max(len(r[0]) for r in rows)
    print(f"{'what':<{width}}  {'seconds':>8}  {'bytes':>10}")
    for label, seconds, size in rows:
        print(f"{label:<{width}}  {seconds:8.2f}  {size:10d}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
