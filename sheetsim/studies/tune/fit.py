"""The two stages of a fit: a scrambled Sobol sample over the bounds, run as one batch, and
local least-squares fits from its best distinct points.

The objective is kinked (stops engage, contacts open and close), so a single local fit
from a guess stops in the nearest valley; a space-filling sample finds the valleys, the
local fits descend them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...errors import SheetsimError
from .problem import Problem

BATCH = 2048            # candidates per simulate_batch call (bounds the series kept in memory)
MIN_SEPARATION = 0.1    # local fits start from points at least this far apart (unit cube, max norm)
STEP = 1e-3             # finite-difference step in the unit cube (0.46 % of a /10..x10 range in log)
INVALID = 1e3           # residual of a candidate that is not a valid run: far worse than any fit


@dataclass
class LocalFit:
    u0: np.ndarray          # start (unit cube)
    u: np.ndarray           # end
    cost: float             # least_squares' cost: sum of the loss / 2
    r: np.ndarray           # residuals at the end
    nfev: int
    success: bool
    message: str


def check_starts(starts: int, local: int):
    if isinstance(starts, bool) or not isinstance(starts, (int, np.integer)) or starts < 0 \
            or (starts and starts & (starts - 1)):
        raise SheetsimError(f"--starts {starts}: expected a power of 2 (e.g. 256; a Sobol sample keeps its "
                            "balance only at powers of 2), or 0 for a single local fit from the start")
    if starts > 2 ** 16:
        raise SheetsimError(f"--starts {starts}: at most {2 ** 16}")
    if isinstance(local, bool) or not isinstance(local, (int, np.integer)) or local < 1:
        raise SheetsimError(f"--local {local}: expected at least 1 local fit")
    if starts and local > starts + 1:
        raise SheetsimError(f"--local {local}: more local fits than candidates ({starts} starts + the start)")


def start_point(problem: Problem) -> np.ndarray:
    return np.array([f.to_unit(f.start) for f in problem.free])


def global_stage(problem: Problem, starts: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """The start and a scrambled Sobol sample of ``starts`` points over the bounds (in log
    space for positive parameters), all run as one batch; returns (points, costs)."""
    from scipy.stats import qmc

    d = len(problem.free)
    try:
        sobol = qmc.Sobol(d, scramble=True, rng=seed)
    except TypeError:                    # scipy < 1.15 calls it seed
        sobol = qmc.Sobol(d, scramble=True, seed=seed)
    sample = sobol.random_base2(round(math.log2(starts)))
    U = np.vstack([start_point(problem), sample])
    residuals = []
    for k in range(0, len(U), BATCH + 1):
        residuals += problem.evaluate(U[k:k + BATCH + 1])
    return U, np.array([problem.cost(r) for r in residuals])


def pick_starts(U: np.ndarray, costs: np.ndarray, k: int, separation: float = MIN_SEPARATION) -> list[np.ndarray]:
    """The best ``k`` points, each at least ``separation`` from those already taken (so the
    local fits do not all descend the same valley); the best remaining if too few are apart."""
    order = [i for i in np.argsort(costs, kind="stable") if math.isfinite(costs[i])]
    if not order:
        raise SheetsimError("no candidate of the global stage is a valid run: check the bounds")
    taken: list[int] = []
    for i in order:
        if all(np.max(np.abs(U[i] - U[j])) >= separation for j in taken):
            taken.append(i)
        if len(taken) == k:
            break
    for i in order:                     # too few distinct valleys: fill with the next best
        if len(taken) == k:
            break
        if i not in taken:
            taken.append(i)
    return [U[i].copy() for i in taken]


def local_fit(problem: Problem, u0, max_evals: int = 200, fixed: dict[int, float] | None = None) -> LocalFit:
    """scipy's least_squares (trust region, bounds = the unit cube) from ``u0``; each
    Jacobian is one batch of forward differences.  ``fixed`` pins coordinates (profiles)."""
    from scipy.optimize import least_squares

    u0 = np.asarray(u0, dtype=float).copy()
    fixed = dict(fixed or {})
    for j, v in fixed.items():
        u0[j] = v
    moving = [j for j in range(len(u0)) if j not in fixed]
    last: dict = {}

    def full(x):
        u = u0.copy()
        u[moving] = x
        return u

    def fun(x):
        r = problem.evaluate([full(x)])[0]
        r = np.full(problem.m, INVALID) if r is None else r
        last["x"], last["r"] = x.copy(), r
        return r

    def jac(x):
        r0 = last["r"] if "x" in last and np.array_equal(last["x"], x) else fun(x)
        steps = [STEP if x[j] + STEP <= 1.0 else -STEP for j in range(len(x))]
        points = []
        for j, h in enumerate(steps):
            xp = x.copy()
            xp[j] += h
            points.append(full(xp))
        R = problem.evaluate(points)
        J = np.zeros((problem.m, len(x)))
        for j, (h, r) in enumerate(zip(steps, R)):
            if r is not None:            # a step into an invalid run leaves that column flat
                J[:, j] = (r - r0) / h
        return J

    x0 = u0[moving]
    if not moving:                       # everything pinned: nothing to fit
        r = fun(x0)
        return LocalFit(u0, u0.copy(), problem.cost(r), r, 1, True, "all parameters fixed")
    fit = least_squares(fun, x0, jac=jac, bounds=(0.0, 1.0), method="trf", loss=problem.loss,
                        f_scale=problem.f_scale, x_scale=1.0, max_nfev=max_evals)
    u = full(fit.x)
    r = fit.fun if np.array_equal(last.get("x"), fit.x) else fun(fit.x)
    return LocalFit(u0, u, problem.cost(r), r, int(fit.nfev), bool(fit.success), str(fit.message))
