"""How sure a fit is: standard errors, 95 % intervals and correlations from the Jacobian at
the optimum; whether the multi-start optima agree; profiles.

The covariance is a sandwich around the Jacobian's pseudo-inverse (SVD, tiny singular
values dropped), A B A with A = (J^T W J)^+, and the residual variance estimated per
channel, since each channel has its own noise relative to its scale.  Its meat B takes the
residuals' correlation from sample to sample into account (filtered noise, oversampled
channels, model error): per channel, the residuals' sample autocorrelation rho(k) up to the
lag where it first falls inside the band 2/sqrt(n) of independent noise, and

    B_c = sigma_c^2 [G_c^T G_c + sum_k rho_c(k) (G_c[:-k]^T G_c[k:] + transposed)],  G = W J,

a HAC (heteroscedasticity and autocorrelation consistent) estimate; the quantile is
Student's t for the effective degrees of freedom (each channel's samples divided by its
variance inflation 1 + 2 sum rho).  That is the headline interval.  The independent-error
one (rho = 0, curve_fit's ``cov = V S^-2 V^T * 2 cost / (m - n)`` with one channel) is kept
beside it.  Both hold only locally, inside the spring segments active at the optimum
(docs/calibration.md).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import math

import numpy as np

from .fit import STEP, LocalFit, local_fit
from .problem import T_OFFSET, Problem

CORRELATED = 0.95       # |r| above this: the channels cannot tell the two apart
CORRELATED_NOISE = 0.5  # lag-1 correlation of a channel's residuals above this: a warning
SAME_PLACE = 0.01       # local fits within 1 % (or 2 standard errors) of the best ended at the same place
BETTER = 0.5           # a profile point this much lower in chi-square than the fit: a better fit exists
NUMERICAL = 1e-6        # a residual below this (of its channel's spread) is rounding, not misfit
BAND = 2.0              # rho(k) below BAND / sqrt(n): no longer told from independent noise


@dataclass
class Uncertainty:
    theta: np.ndarray                       # the optimum in fit coordinates (log value, or t_offset)
    cov: np.ndarray                         # covariance in fit coordinates (NaN where undetermined)
    std_error: dict[str, float | None]      # in the parameter's own unit
    ci95: dict[str, list[float] | None]
    correlation: dict[str, dict[str, float | None]]
    std_error_independent: dict[str, float | None]   # the same if the errors were independent
    ci95_independent: dict[str, list[float] | None]
    widening: dict[str, float | None]       # std error / independent std error, per parameter
    noise: dict[str, float]                 # residual standard deviation per channel, in its unit
    autocorrelation: dict[str, float]       # lag-1 correlation of each channel's residuals
    sigma2: np.ndarray                      # per residual: its channel's variance (weighted, scaled)
    naive: np.ndarray                       # (J^T W J)^+ in fit coordinates
    cov_independent: np.ndarray             # A B A with independent errors
    lags: dict[str, int]                    # lags of residual correlation kept, per channel
    inflation: dict[str, float]             # 1 + 2 sum rho(k), per channel
    s2: float                               # mean weighted residual square, 2 cost / (m - n)
    dof: int
    dropped: int                            # singular values dropped
    quantile: float                         # Student t 97.5 % point for dof
    warnings: list[str] = field(default_factory=list)


def jacobian(problem: Problem, u) -> tuple[np.ndarray, np.ndarray]:
    """Residuals at u and their Jacobian in fit coordinates, by central differences (one
    batch of 2n + 1 runs; one-sided at a bound or next to an invalid run)."""
    u = np.asarray(u, dtype=float)
    n = len(u)
    points = [u]
    for j in range(n):
        for h in (STEP, -STEP):
            p = u.copy()
            p[j] = min(max(p[j] + h, 0.0), 1.0)
            points.append(p)
    R = problem.evaluate(points)
    r0 = R[0]
    J = np.zeros((problem.m, n))
    for j in range(n):
        (up, ru), (dn, rd) = (points[1 + 2 * j], R[1 + 2 * j]), (points[2 + 2 * j], R[2 + 2 * j])
        if ru is None:
            up, ru = u, r0
        if rd is None:
            dn, rd = u, r0
        du = up[j] - dn[j]
        if du > 0:
            J[:, j] = (ru - rd) / (du * problem.free[j].span)
    return r0, J


def residual_correlation(r: np.ndarray) -> np.ndarray:
    """rho(0), rho(1), ... of a channel's residuals: the sample autocorrelation, up to the lag
    before it first falls inside the band BAND/sqrt(n) of independent noise (at most a
    quarter of the samples)."""
    n = r.size
    d = r - r.mean()
    var = float(d @ d)
    rho = [1.0]
    if n < 8 or var <= 0:
        return np.array(rho)
    band = BAND / math.sqrt(n)
    for k in range(1, n // 4 + 1):
        value = float(d[:-k] @ d[k:]) / var
        if value < band:
            break
        rho.append(value)
    return np.array(rho)


def _meat(G: np.ndarray, rho: np.ndarray) -> np.ndarray:
    """G^T R G with R the Toeplitz matrix of rho (Bartlett-tapered if the flat sum is not
    positive semi-definite)."""
    def total(weights):
        B = G.T @ G
        for k in range(1, len(rho)):
            M = G[:-k].T @ G[k:]
            B = B + weights[k] * rho[k] * (M + M.T)
        return B

    B = total(np.ones(len(rho)))
    eig = np.linalg.eigvalsh((B + B.T) / 2) if B.size else np.zeros(1)
    if eig.size and eig.min() < -1e-10 * max(abs(eig.max()), 1e-300):
        B = total(1.0 - np.arange(len(rho)) / len(rho))
    return B


def uncertainty(problem: Problem, u, level: float = 0.95, noise_correlation: dict | None = None) -> Uncertainty:
    """The fit's covariance, intervals and correlations at ``u`` (module docstring).
    ``noise_correlation``: channel -> rho(0..K) to use instead of the residuals' own (a test
    with known noise computes the intervals the true correlation gives)."""
    from scipy.stats import t as student_t

    free = problem.free
    names = problem.names
    n, m = len(free), problem.m
    r, J = jacobian(problem, u)
    dof = max(m - n, 1)
    w = problem.weight(r)                    # 1 for the linear loss; IRLS weights otherwise
    sigma2 = np.empty(m)
    noise, lag1, rhos = {}, {}, {}
    for c, sl in problem.slices.items():
        rc = r[sl]
        if problem.loss == "linear":
            s2 = float(np.sum(rc * rc)) / (rc.size * dof / m)
        else:                                # spikes must not set the noise level
            s2 = float((1.4826 * np.median(np.abs(rc - np.median(rc)))) ** 2)
        sigma2[sl] = s2
        noise[c] = float(np.sqrt(s2)) * problem.scale[c] / problem.weights[c]
        d = rc - rc.mean()
        lag1[c] = float(np.sum(d[1:] * d[:-1]) / np.sum(d * d)) if np.sum(d * d) > 0 else 0.0
        given = (noise_correlation or {}).get(c)
        rhos[c] = np.asarray(given, dtype=float) if given is not None else residual_correlation(rc)
    Jw = J * np.sqrt(w)[:, None]
    _, s, vt = np.linalg.svd(Jw, full_matrices=False)
    keep = s > np.finfo(float).eps * max(Jw.shape) * (s[0] if s.size else 0.0)
    a = (vt[keep].T / s[keep] ** 2) @ vt[keep]          # (J^T W J)^+
    G = J * w[:, None]
    b = G.T @ (G * sigma2[:, None])
    B = sum(sigma2[sl][0] * _meat(G[sl], rhos[c]) for c, sl in problem.slices.items())
    cov_ind, cov = a @ b @ a, a @ B @ a
    inflation = {c: float(1 + 2 * rho[1:].sum()) for c, rho in rhos.items()}
    m_eff = sum((sl.stop - sl.start) / max(inflation[c], 1.0) for c, sl in problem.slices.items())
    dof_eff = max(m_eff - n, 1.0)
    # a direction the Jacobian does not see has no finite variance: mark what lies in it
    undetermined = np.zeros(n, dtype=bool)
    if not keep.all():
        undetermined = np.sum(vt[~keep] ** 2, axis=0) > 1e-6
    for matrix in (cov, cov_ind):
        matrix[undetermined, :] = np.nan
        matrix[:, undetermined] = np.nan
    q = float(student_t.ppf(0.5 + level / 2, dof_eff))
    q_ind = float(student_t.ppf(0.5 + level / 2, dof))
    warnings = []
    for c, rho in lag1.items():
        # errors correlated from sample to sample carry less information than their count
        if rho > CORRELATED_NOISE and noise[c] > NUMERICAL * problem.scale[c]:
            warnings.append(f"the residuals of {c} are correlated from sample to sample (lag-1 r = {rho:.2f}, "
                            f"{len(rhos[c]) - 1} lags: filtered noise or model error): its samples count as "
                            f"{(problem.slices[c].stop - problem.slices[c].start) / inflation[c]:.0f} independent "
                            f"ones, and the intervals are widened for it (the independent-error ones would be too "
                            f"narrow, by about x{math.sqrt(inflation[c]):.1f})")
    theta = np.array([f.theta(f.from_unit(x)) for f, x in zip(free, u)])
    se_t = np.sqrt(np.clip(np.diag(cov), 0, None))
    se_i = np.sqrt(np.clip(np.diag(cov_ind), 0, None))
    std_error, ci, corr, std_ind, ci_ind, widening = {}, {}, {}, {}, {}, {}
    for j, f in enumerate(free):
        value = f.from_unit(u[j])
        if undetermined[j]:
            for d in (std_error, ci, std_ind, ci_ind, widening):
                d[f.name] = None
            warnings.append(f"{f.name}: not determined by these channels in this window (no effect on them, "
                            "or only together with another free parameter); fix it or compare a channel it moves")
            continue
        scale = value if f.log else 1.0                                     # delta method for log
        std_error[f.name], std_ind[f.name] = float(se_t[j] * scale), float(se_i[j] * scale)
        ci[f.name] = [float(f.value(theta[j] - q * se_t[j])), float(f.value(theta[j] + q * se_t[j]))]
        ci_ind[f.name] = [float(f.value(theta[j] - q_ind * se_i[j])), float(f.value(theta[j] + q_ind * se_i[j]))]
        widening[f.name] = float(q * se_t[j] / (q_ind * se_i[j])) if se_i[j] > 0 else None
        if 2 * q * se_t[j] > f.span:
            warnings.append(f"{f.name}: its 95 % interval [{ci[f.name][0]:.4g}, {ci[f.name][1]:.4g}] is wider than "
                            f"its bounds; these channels hardly determine it")
    for i, a_name in enumerate(names):
        corr[a_name] = {}
        for j, b_name in enumerate(names):
            if i == j:
                corr[a_name][b_name] = 1.0
            elif undetermined[i] or undetermined[j] or se_t[i] == 0 or se_t[j] == 0:
                corr[a_name][b_name] = None
            else:
                corr[a_name][b_name] = float(np.clip(cov[i, j] / (se_t[i] * se_t[j]), -1, 1))
    # parameters sharing a direction the Jacobian does not see move together exactly
    for v in vt[~keep]:
        for i in range(n):
            for j in range(n):
                if i != j and abs(v[i]) > 0.1 and abs(v[j]) > 0.1:
                    corr[names[i]][names[j]] = float(np.sign(v[i] * v[j]))
    for i in range(n):
        for j in range(i + 1, n):
            rij = corr[names[i]][names[j]]
            if rij is not None and abs(rij) > CORRELATED:
                warnings.append(f"{names[i]} and {names[j]}: correlation {rij:+.3f}; these channels cannot tell them "
                                "apart (fix one, or compare a channel that separates them)")
    s2 = 2 * problem.cost(r) / dof
    return Uncertainty(theta, cov, std_error, ci, corr, std_ind, ci_ind, widening, noise, lag1, sigma2, a, cov_ind,
                       {c: len(rho) - 1 for c, rho in rhos.items()}, inflation, s2, dof, int((~keep).sum()), q, warnings)




def delta(cost: float, best_cost: float, unc: Uncertainty) -> float:
    """How much worse a fit is than the best, on a chi-square scale: 2 (cost - best) / s^2,
    s^2 the mean weighted residual square at the best (noise-free data have none: floored at
    rounding level)."""
    return 2.0 * (cost - best_cost) / max(unc.s2, NUMERICAL ** 2)


def agreement(problem: Problem, fits: list[LocalFit], best: LocalFit, unc: Uncertainty) -> dict:
    """Whether the local fits ended at the same place.  A fit fits 'equally well' when it is
    worse than the best by less than the chi-square 95 % point for n parameters; 'the same
    place' is within 1 % (t_offset: one timestep) or two standard errors of the best in every
    parameter.  They agree when every equally good fit is at the same place."""
    from scipy.stats import chi2 as chi2_dist

    n = len(problem.free)
    limit = float(chi2_dist.ppf(0.95, n))
    rows, good = [], []
    se = np.sqrt(np.clip(np.nan_to_num(np.diag(unc.cov), nan=0.0), 0, None))
    for fit in fits:
        theta = np.array([f.theta(f.from_unit(x)) for f, x in zip(problem.free, fit.u)])
        near = []
        for j, f in enumerate(problem.free):
            tol = problem.base["dt"] if f.name == T_OFFSET else SAME_PLACE
            near.append(abs(theta[j] - unc.theta[j]) <= max(tol, 2 * se[j]))
        worse = delta(fit.cost, best.cost, unc)
        equally = bool(worse <= limit)
        rows.append({"start": problem.values(fit.u0), "end": problem.values(fit.u), "cost": fit.cost,
                     "delta_chi2": float(worse), "equally_good": equally, "same_place": bool(all(near)),
                     "evaluations": fit.nfev})
        if equally:
            good.append(problem.values(fit.u))
    spread = {}
    for f in problem.free:
        ends = [g[f.name] for g in good]
        best_value = f.from_unit(best.u[problem.names.index(f.name)])
        width = max(ends) - min(ends)
        spread[f.name] = float(width if f.name == T_OFFSET or best_value == 0 else width / abs(best_value))
    agree = all(row["same_place"] for row in rows if row["equally_good"])
    warnings = []
    if not agree:
        apart = ", ".join(f"{f.name} {min(g[f.name] for g in good):.4g}..{max(g[f.name] for g in good):.4g}"
                          for f in problem.free)
        warnings.append(f"local fits that fit equally well ended at different places ({apart}): several minima; "
                        "the 95 % intervals understate the uncertainty")
    return {"agree": agree if len(fits) > 1 else None, "spread": spread, "fits": rows, "warnings": warnings,
            "worse": sum(not row["equally_good"] for row in rows)}


def profile(problem: Problem, best: LocalFit, unc: Uncertainty, name: str, points: int = 11,
            max_evals: int = 100) -> dict:
    """Refit with ``name`` held at each of ``points`` values over +-3 standard errors (the
    bounds if undetermined).  The rise of the cost is put on the chi-square scale of the
    Jacobian's interval (times naive/sandwich variance, so a quadratic cost gives exactly that
    interval: what is left shows where the cost is not quadratic); the profile interval is
    where it stays below the 95 % point of one degree of freedom."""
    from scipy.stats import chi2 as chi2_dist

    j = problem.names.index(name)
    f = problem.free[j]
    determined = np.isfinite(unc.cov[j, j]) and unc.cov[j, j] > 0
    se = unc.cov[j, j] ** 0.5 if determined else np.inf
    lo_t, hi_t = f.theta(f.low), f.theta(f.high)
    a, b = max(unc.theta[j] - 3 * se, lo_t), min(unc.theta[j] + 3 * se, hi_t)
    grid = np.linspace(a, b, points)
    adjust = unc.naive[j, j] * unc.s2 / unc.cov[j, j] if determined else 1.0
    values, rises, fits = [], [], []
    for th in grid:
        fit = local_fit(problem, best.u, max_evals, fixed={j: (th - lo_t) / f.span})
        values.append(float(f.value(th)))
        rises.append(float(delta(fit.cost, best.cost, unc) * adjust))
        fits.append(fit)
    limit = float(chi2_dist.ppf(0.95, 1))
    lowest = int(np.argmin(rises))
    return {"values": values, "delta_chi2": rises, "limit": limit,
            "interval": _crossings(grid, rises, limit, f),
            "open": rises[0] <= limit or rises[-1] <= limit,
            "better": fits[lowest] if rises[lowest] < -BETTER else None}


def _crossings(grid, rises, limit, f):
    """The outermost values where the profile crosses the limit (linear between grid points)."""
    inside = [k for k, c in enumerate(rises) if c <= limit]
    if not inside:
        return None
    lo, hi = inside[0], inside[-1]

    def cross(k_in, k_out):
        c_in, c_out = rises[k_in], rises[k_out]
        return grid[k_in] + (grid[k_out] - grid[k_in]) * (limit - c_in) / (c_out - c_in)

    a = cross(lo, lo - 1) if lo > 0 else grid[0]
    b = cross(hi, hi + 1) if hi < len(grid) - 1 else grid[-1]
    return [float(f.value(a)), float(f.value(b))]
