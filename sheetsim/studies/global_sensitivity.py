"""Global sensitivity of the headline outputs to the uncertain inputs, with SALib:
Sobol' first-order and total indices with bootstrap intervals, or Morris screening.

SALib samples the unit hypercube; each column is mapped through its parameter's
distribution (``Uncertain.ppf``), so any declared marginal works.  ``analyse`` takes the
model as a function of a list of samples, so the same code path runs an analytic test
function (Ishigami, in the tests) and the corkscrew model.
"""
from __future__ import annotations

import importlib
import os
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from typing import Callable

import numpy as np

from ..errors import SheetsimError
from ..params import ParamSet
from .executors import run_variants
from .sobol_points import scrambled_sobol
from .stopping import die_with_parent
from .uncertain import Uncertain, as_rows, columns_of, transform

METHODS = ("sobol", "morris")
DEFAULT_OUTPUTS = ("roll_at_contact_deg", "pitch_at_contact_deg", "ground_contact_time_s")


def analyse(entries: list[Uncertain], evaluate: Callable[[list[dict]], dict], samples: int, *,
            method: str = "sobol", seed: int = 0, num_resamples: int = 200, levels: int = 4,
            workers: int = 1) -> dict:
    """{output: {parameter: indices}}: Sobol' {"S1", "S1_conf", "ST", "ST_conf"} or Morris
    {"mu_star", "mu_star_conf", "sigma"} (in output units per unit of the parameter's
    probability, u in [0, 1]).  ``evaluate(rows)`` returns {output: array}, one value per row;
    every value must be finite (no sample is dropped).  ``workers`` > 1: the outputs are
    analysed ``workers`` at a time (SALib's Sobol' bootstrap of a 100,000-run study takes
    about 0.7 s an output): Sobol' in threads of this process (SALib's bootstrap is numpy
    indexing and reductions, which release the GIL; its own parallel mode starts a process
    pool an output, 0.5 s an output on 2 processes where the threads take about half of
    that); Morris one output a process.  Each output's bootstrap has its own seeded
    generator, so the indices are the same either way."""
    from SALib.sample import morris as morris_sample

    if method not in METHODS:
        raise SheetsimError(f"--method {method!r}: expected one of oat, {', '.join(METHODS)}")
    if len(entries) < 2:
        raise SheetsimError("global sensitivity needs at least 2 uncertain parameters")
    if method == "sobol" and (samples < 2 or samples & (samples - 1)):
        raise SheetsimError(f"--samples {samples}: Sobol' indices need a power of 2 (base samples; the model runs "
                            f"N x (parameters + 2) times)")
    names = columns_of(entries)
    problem = {"num_vars": len(names), "names": names, "bounds": [[0.0, 1.0]] * len(names)}
    factors = [e.name for e in entries]             # a joint entry is one factor: SALib's groups
    if len(factors) != len(names):
        problem["groups"] = [e.name for e in entries for _ in getattr(e, "names", (e.name,))]
    if method == "sobol":
        u = saltelli(problem.get("groups"), len(names), samples, seed)
    else:
        u = morris_sample.sample(problem, samples, num_levels=levels, seed=seed)
    # Morris's levels include 0 and 1, where unbounded marginals have infinite ppf: keep
    # the unit values a hair inside
    u = np.clip(u, 1e-9, 1 - 1e-9)
    values = transform(entries, u)
    rows = as_rows(values, names)
    outputs = evaluate(rows)
    for key, y in outputs.items():
        bad = int((~np.isfinite(np.asarray(y, dtype=float))).sum())
        if bad:
            raise SheetsimError(f"{key}: {bad} of {len(y)} runs have no value (the event did not happen by t_end, "
                                "or the sample was refused); raise t_end, narrow the spreads, or choose other outputs")
    jobs = [(problem, factors, method, u if method == "morris" else None, np.asarray(y, dtype=float),
             num_resamples, levels, seed, workers) for y in outputs.values()]
    if method == "morris" and workers > 1 and len(jobs) > 1:
        with ProcessPoolExecutor(max_workers=min(workers, len(jobs)), initializer=die_with_parent,
                                 initargs=(os.getpid(),)) as pool:
            found = list(pool.map(_indices, *zip(*jobs)))
    elif workers > 1 and len(jobs) > 1:
        with ThreadPoolExecutor(max_workers=min(workers, len(jobs))) as pool:
            found = list(pool.map(lambda job: _indices(*job[:-1]), jobs))
    else:
        found = [_indices(*job) for job in jobs]
    return dict(zip(outputs, found))


def saltelli(groups, d: int, n: int, seed) -> np.ndarray:
    """SALib's Saltelli design on the unit cube, ``SALib.sample.sobol.sample(problem, n,
    calc_second_order=False, scramble=True, seed=seed)``, to the bit (tested), built at once:
    SALib copies it a value at a time (0.25 s of a 98,304-run study).  Per base sample: A,
    then A with each factor's columns (a group's together, in order of first appearance)
    from B, then B."""
    base = scrambled_sobol(2 * d, n, seed)
    a, b = base[:, :d], base[:, d:]
    columns = np.array(groups) if groups else np.arange(d)
    factors = list(dict.fromkeys(groups)) if groups else list(range(d))
    blocks = [a] + [np.where(columns == f, b, a) for f in factors] + [b]
    return np.stack(blocks, axis=1).reshape(-1, d)


def _indices(problem, factors, method, u, y, num_resamples, levels, seed, workers=1) -> dict:
    """One output's indices by SALib, {factor: indices} (Sobol': in ``workers`` processes,
    SALib's parallel mode, when it is the study's only output)."""
    from SALib.analyze import morris as morris_analyze
    from SALib.analyze import sobol as sobol_analyze

    if method == "sobol":
        # a Generator, not the int: SALib's Sobol' bootstrap takes the global numpy RNG when
        # its seed is falsy, so seed 0 (the default) gave other intervals on every run
        s = sobol_analyze.analyze(problem, y, calc_second_order=False, num_resamples=num_resamples,
                                  conf_level=0.95, seed=np.random.default_rng(seed), parallel=workers > 1,
                                  n_processors=workers if workers > 1 else None)
        return {n: {"S1": float(s["S1"][k]), "S1_conf": float(s["S1_conf"][k]),
                    "ST": float(s["ST"][k]), "ST_conf": float(s["ST_conf"][k])} for k, n in enumerate(factors)}
    s = morris_analyze.analyze(problem, u, y, num_resamples=num_resamples, conf_level=0.95,
                               num_levels=levels, seed=seed)
    return {n: {"mu_star": float(s["mu_star"][k]), "mu_star_conf": float(s["mu_star_conf"][k]),
                "sigma": float(s["sigma"][k])} for k, n in enumerate(factors)}


def model_evaluator(base: ParamSet, outputs=DEFAULT_OUTPUTS, **run) -> Callable[[list[dict]], dict]:
    """The corkscrew model as ``evaluate`` for ``analyse``: the batch kernel over the rows
    (``run`` goes to ``executors.run_variants``); an event time that did not happen by
    t_end is taken as t_end (later than any seen), so it stays finite."""
    def evaluate(rows):
        table = run_variants(base, rows, **({"meanwhile": _load_analysis} | run))
        refused = table["refused"].to_numpy() > 0
        out = {}
        for key in outputs:
            y = table[key].to_numpy(dtype=float).copy()
            if key.endswith("_time_s"):
                y[np.isnan(y) & ~refused] = base["t_end"]
            out[key] = y
        return out

    return evaluate


def _load_analysis():
    """SALib's analysis modules, loaded while the workers run (with scipy.stats and pandas
    they take about a second, after the last run otherwise)."""
    importlib.import_module("SALib.analyze.sobol")
    importlib.import_module("SALib.analyze.morris")


def ishigami(rows: list[dict], a: float = 7.0, b: float = 0.1) -> dict:
    """The Ishigami function (x1, x2, x3 uniform on [-pi, pi]): S1 = 0.3139, 0.4424, 0;
    ST = 0.5576, 0.4424, 0.2437 (a = 7, b = 0.1)."""
    x = np.array([[r["x1"], r["x2"], r["x3"]] for r in rows])
    y = np.sin(x[:, 0]) + a * np.sin(x[:, 1]) ** 2 + b * x[:, 2] ** 4 * np.sin(x[:, 0])
    return {"y": y}


ISHIGAMI_INDICES = {"S1": (0.3139, 0.4424, 0.0), "ST": (0.5576, 0.4424, 0.2437)}
