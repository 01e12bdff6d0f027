"""The differential check behind tests/test_differential.py: random variants, each run alone
(``simulate`` + ``summarize``, both engines) and in batches (``simulate_batch`` on every path,
both engines), compared item by item.  Written from the public API and the model's
definition of its summary (docs/model.md §5.9), not from the kernel: what a run alone gives
is the truth every batch path must give."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from sheetsim import simulate, simulate_batch, summarize
from sheetsim.engine.kernel import kernel_summaries
from sheetsim.errors import ParamError, SimulationError
from sheetsim.params import load_params
from sheetsim.params.schema import PARAMS

VEHICLES = ("convertible", "midsize", "suv")
ENGINES = ("compiled", "python")
CHOICES = {p.name: ((-1.0, 1.0) if p.rule == "side" else (0.0, 1.0, 2.0) if p.name == "step_events" else (0.0, 1.0))
           for p in PARAMS if p.rule in ("switch", "choice", "side")}
SWITCHES = tuple(CHOICES)
# physical parameters a random variant scales (x0.7-1.3): the ones the cases were found on
SCALED = ("speed_kmh", "I_roll", "I_pitch", "mass", "k_t_r", "k_t_f", "c_t_f", "c_n_f", "c_n_r", "k_s_f", "k_s_r",
          "k_tyre_f", "k_tyre_r", "h_cg")
CASES = Path(__file__).parent / "data" / "batch_cases"
# the convertible whose arch contact breaks down after first ground contact (issue 32)
ARCH_CASE = {"arch_on": 1, "k_arch": 1e10, "arch_clearance_f": 0.12, "arch_clearance_r": 0.12, "speed_kmh": 95}


def variants(n: int, seed: int) -> list[tuple[str, dict]]:
    """(vehicle, overrides): the two known cases, then random ones; every third an extreme."""
    rng = np.random.default_rng(seed)
    rear = json.loads((CASES / "rear_exit_midsize.json").read_text())
    out = [("midsize", rear), ("convertible", dict(ARCH_CASE)),
           ("convertible", dict(ARCH_CASE, arch_clearance_f=0.01, arch_clearance_r=0.01))]
    extremes = [{"k_tyre_f": 1e9, "k_tyre_r": 1e9}, {"k_t_f": 1e10, "k_t_r": 1e10}, {"speed_kmh": 0.0},
                {"dt": 0.0005}, {"dt": 0.002}, {"t_end": 0.05}, {"t_end": 0.4}, {"speed_kmh": 400.0},
                {"arch_on": 1, "k_arch": 1e10, "arch_clearance_f": 0.02, "arch_clearance_r": 0.02}]
    while len(out) < n:
        k = len(out)
        vehicle = VEHICLES[int(rng.integers(3))]
        base = load_params(vehicle)
        row: dict = {}
        for name in rng.choice(SWITCHES, size=2, replace=False):       # pairwise switch combinations
            row[str(name)] = float(rng.choice(CHOICES[str(name)]))
        for name in rng.choice(SCALED, size=3, replace=False):
            row[str(name)] = float(base[str(name)] * rng.uniform(0.7, 1.3))
        if k % 3 == 0:
            row.update(extremes[(k // 3) % len(extremes)])
        row = _valid(vehicle, row)
        if row is not None:
            out.append((vehicle, row))
    return out


def _valid(vehicle: str, row: dict) -> dict | None:
    """The variant, its stiffest values lowered (x0.1 at a time) until the parameter checks
    pass (explicit stability): near-rigid, not refused; None if it never passes."""
    for _ in range(8):
        try:
            load_params(vehicle, sets=row)
            return row
        except ParamError:
            row = {k: (v * 0.1 if k.startswith(("k_", "c_")) and v > 1e5 else v) for k, v in row.items()}
    return None


def alone(vehicle: str, row: dict, engine: str) -> dict:
    """A variant run alone: its summary (None as NaN, the stops as text) or its refusal."""
    ps = load_params(vehicle, sets=row)
    try:
        summary = summarize(simulate(ps, engine=engine))
    except SimulationError as exc:
        return {"refused": 1, "refused_reason": str(exc)}
    out = {k: (math.nan if v is None else float(v)) for k, v in summary.items() if k != "stops_reached"}
    out["stops_reached"] = ",".join(f"{s['corner']}@{s['time_s']:g}" for s in summary["stops_reached"])
    return out | {"refused": 0, "refused_reason": ""}


def _reason(text: str) -> str:
    """A batch names the variant ("variant 3: ..."); the run alone does not."""
    head, sep, rest = text.partition(": ")
    return rest if sep and head.startswith("variant ") else text


def batch_rows(vehicle: str, rows: list[dict], engines=ENGINES) -> dict[str, list[dict]]:
    """Every batch path's answer for rows (overrides on one vehicle), by path name."""
    base = load_params(vehicle)
    paths = {}
    for engine in engines:
        paths[f"kernel/{engine}"] = simulate_batch(rows, base, engine=engine).summaries
        # generic: every switch stays a parameter of the kernel
        paths[f"kernel-generic/{engine}"] = kernel_summaries(base, rows, engine=engine, on_invalid="refuse",
                                                             varied=SWITCHES)
        sets = [load_params(vehicle, sets=r) for r in rows]
        paths[f"series/{engine}"] = simulate_batch(sets, series=True, engine=engine).summaries
    paths["numpy"] = simulate_batch([load_params(vehicle, sets=r) for r in rows], engine="numpy").summaries
    return {name: [_plain(r) for r in table.to_dict("records")] for name, table in paths.items()}


def specialised_rows(vehicle: str, row: dict, engine: str) -> dict:
    """The variant as a kernel specialised on all its switches (they are the base's)."""
    switches = {k: v for k, v in row.items() if k in CHOICES}
    rest = {k: v for k, v in row.items() if k not in CHOICES}
    base = load_params(vehicle, sets=switches)
    return _plain(simulate_batch([rest], base, engine=engine).summaries.to_dict("records")[0])


def _plain(record: dict) -> dict:
    out = {k: (float(v) if isinstance(v, (int, float, np.integer, np.floating)) else v) for k, v in record.items()}
    out["refused_reason"] = _reason(out.get("refused_reason", ""))
    if "stops_reached" not in out:           # the kernel's own table: the stops from their times
        times = [(out[f"stop_time_{c}_s"], c) for c in ("fl", "fr", "rl", "rr") if out[f"stop_time_{c}_s"] == out[f"stop_time_{c}_s"]]
        out["stops_reached"] = ",".join(f"{c}@{t:g}" for t, c in sorted(times))
    return out


def differences(want: dict, got: dict) -> list[str]:
    """Items that differ (NaN equals NaN; numbers exactly); a refusal compares its reason."""
    if want["refused"] or got.get("refused"):
        if want["refused"] != got.get("refused") or want["refused_reason"] != got.get("refused_reason"):
            return [f"refused {want['refused']} {want['refused_reason']!r} / {got.get('refused')} "
                    f"{got.get('refused_reason')!r}"]
        return []
    bad = []
    for key, v in want.items():
        g = got.get(key)
        if isinstance(v, float):
            if not (isinstance(g, float) and (g == v or (g != g and v != v))):
                bad.append(f"{key}: {v!r} / {g!r}")
        elif g != v:
            bad.append(f"{key}: {v!r} / {g!r}")
    return bad


def check(cases: list[tuple[str, dict]], specialised_every: int = 4, engines=ENGINES) -> list[str]:
    """Every disagreement between a run alone and any batch path, in words (empty: none)."""
    report = []
    truth = []
    for i, (vehicle, row) in enumerate(cases):
        answers = {e: alone(vehicle, row, e) for e in engines}
        first = answers[engines[0]]
        for e in engines[1:]:
            if differences(first, answers[e]):
                report.append(f"case {i} ({vehicle} {row}): engines differ alone: {differences(first, answers[e])}")
        truth.append(first)
        if i % specialised_every == 0:
            for engine in engines:
                diff = differences(first, specialised_rows(vehicle, row, engine))
                if diff:
                    report.append(f"case {i} ({vehicle} {row}): kernel-specialised/{engine}: {diff}")
    for vehicle in VEHICLES:
        members = [i for i, (v, _) in enumerate(cases) if v == vehicle]
        if not members:
            continue
        for path, got in batch_rows(vehicle, [cases[i][1] for i in members], engines).items():
            for j, i in enumerate(members):
                diff = differences(truth[i], got[j])
                if diff:
                    report.append(f"case {i} ({vehicle} {cases[i][1]}): {path}: {diff}")
    return report
