"""Coverage trials of tune's intervals, cheap enough for hundreds of trials.

Every trial's test is the same model run plus its own noise, so the model series of a
candidate serve every trial.  The fits run side by side: each Gauss-Newton iteration (the
chord method, the Jacobian taken once at the truth) is one simulate_batch call for all trials.
The intervals are tune's own, ``stats.uncertainty`` at each trial's optimum; their Jacobians'
runs are made in one batch too, through a cache in front of ``Problem._run``.  What is tested
is the interval; the optimum is the least-squares optimum tune's local fit finds (a test
checks that on a few trials against ``tune`` itself).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats

import sheetsim
from sheetsim.studies.tune.fit import STEP
from sheetsim.studies.tune.problem import Problem, free_parameters
from sheetsim.studies.tune.stats import Uncertainty, uncertainty

LEVEL = 0.95


def band(trials: int, level: float = LEVEL, confidence: float = 0.99) -> tuple[int, int]:
    """The central ``confidence`` band of the number covered out of ``trials`` when the true
    coverage is ``level`` (99 %, 200 trials, 95 %: 181..197)."""
    tail = (1 - confidence) / 2
    return int(stats.binom.ppf(tail, trials, level)), int(stats.binom.isf(tail, trials, level))


def covered(intervals, truth: float, scale: float = 1.0) -> int:
    """How many intervals contain ``truth``; ``scale`` stretches each about its centre in log
    space (every fitted value here is positive, its interval symmetric in log)."""
    n = 0
    for lo, hi in intervals:
        centre, half = 0.5 * (math.log(lo) + math.log(hi)), 0.5 * scale * (math.log(hi) - math.log(lo))
        n += centre - half <= math.log(truth) <= centre + half
    return n


class SharedRuns:
    """Model series by the free values: one simulate_batch call for every missing candidate."""

    def __init__(self, names, channels):
        self.names, self.channels, self.frames, self.runs = list(names), list(channels), {}, 0

    def key(self, ps):
        return tuple(ps[n] for n in self.names)

    def fill(self, sets):
        missing = {self.key(ps): ps for ps in sets if self.key(ps) not in self.frames}
        if missing:
            result = sheetsim.simulate_batch(list(missing.values()), series=self.channels, progress=False)
            self.frames.update(zip(missing, result.series))
            self.runs += len(missing)
        return [self.frames[self.key(ps)] for ps in sets]


class TrialProblem(Problem):
    shared: SharedRuns

    def _run(self, sets):
        self.batches += 1
        self.runs += len(sets)
        return self.shared.fill(sets)


@dataclass
class Trial:
    problem: TrialProblem
    u: np.ndarray                  # the optimum, unit cube
    fitted: dict
    unc: Uncertainty               # tune's intervals at the optimum
    known: Uncertainty | None      # the same with the true noise correlation, if given


def clean_test(truth_ps, channels) -> pd.DataFrame:
    frame = sheetsim.simulate(truth_ps)
    return pd.DataFrame({"t": frame["t"].to_numpy()} | {ch: frame[ch].to_numpy() for ch in channels})


TOLERANCE = 1e-6     # the last Gauss-Newton move, unit cube: ~2e-4 of a standard error here
CHORD, CHORD_STEPS = 1e-5, 4


def jacobian_at(problem, u) -> np.ndarray:
    """Forward differences of the residuals at u (its runs already in the shared cache)."""
    r0, *rs = problem.evaluate([u, *(u + STEP * np.eye(len(u)))])
    return np.column_stack([(r - r0) / STEP for r in rs])


def run_trials(truth_ps, start_ps, names, tests, noise_correlation=None, iterations=8) -> list[Trial]:
    """Fit every test (same time base, same channels) and compute its intervals."""
    window = (0.0, float(truth_ps["t_end"]))
    free = free_parameters(start_ps, names)
    shared = SharedRuns(names, list(tests[0].columns[1:]))
    problems = []
    for test in tests:
        p = TrialProblem(start_ps, test, free, window=window)
        p.shared = shared
        problems.append(p)
    first = problems[0]
    u0 = np.array([f.to_unit(truth_ps[f.name]) for f in free])
    shared.fill([first.params_for(u) for u in [u0, *(u0 + STEP * np.eye(len(u0)))]])
    jac = [jacobian_at(p, u0) for p in problems]
    U = np.repeat(u0[None], len(tests), axis=0)

    def iterate(active, tolerance, iterations):
        for _ in range(iterations):
            shared.fill([first.params_for(U[i]) for i in active])
            still = []
            for i in active:
                move = np.linalg.lstsq(jac[i], -problems[i].evaluate([U[i]])[0], rcond=None)[0]
                U[i] = U[i] + move
                if np.abs(move).max() >= tolerance:
                    still.append(i)
            active = still
            if not active:
                break
        return active

    # the chord method, the Jacobian at the truth (x0.07 a step here), to near the optimum; its
    # fixed point is where J(truth)^T r = 0, so then each fit's own Jacobian, and Gauss-Newton
    iterate(list(range(len(tests))), CHORD, CHORD_STEPS)
    shared.fill([first.params_for(q) for u in U for q in [u, *(u + STEP * np.eye(len(u0)))]])
    jac = [jacobian_at(p, u) for p, u in zip(problems, U)]
    active = iterate(list(range(len(tests))), TOLERANCE, iterations)
    assert not active, f"{len(active)} fits still moving after {iterations} iterations"
    points = []
    for u in U:                                      # the points of stats.jacobian, made in one batch
        points.append(u)
        for j in range(len(u)):
            for h in (STEP, -STEP):
                q = u.copy()
                q[j] = min(max(q[j] + h, 0.0), 1.0)
                points.append(q)
    shared.fill([first.params_for(u) for u in points])
    out = []
    for p, u in zip(problems, U):
        known = uncertainty(p, u, noise_correlation=noise_correlation) if noise_correlation else None
        out.append(Trial(p, u, p.values(u), uncertainty(p, u), known))
    shared.frames.clear()                            # ~20 kB a run: not kept beyond the fits
    return out
