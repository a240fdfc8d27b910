"""The least squares the joint fit needs, in numpy alone (scipy is not a dependency of the package).

* ``nonnegative_least_squares``: min |A x - y| subject to x >= 0 (Lawson and Hanson's active set),
  for friction and inertia, which no physical joint has below zero.
* ``hac_stderr``: standard errors that allow for residuals correlated in time (Newey and West's
  Bartlett-weighted sum of the scores' autocovariances). An equation-error fit on a logged move has
  such residuals (a model error lasts over many rows), and the textbook errors from the residual
  variance alone are then too small by a large factor.
"""

from __future__ import annotations

import numpy as np


def nonnegative_least_squares(a: np.ndarray, y: np.ndarray, max_iterations: int | None = None) -> np.ndarray:
    """x >= 0 minimising |a x - y| (Lawson-Hanson: grow the set of free coefficients by the one whose
    gradient most wants to grow, step back to the bound any that turns negative)."""
    norms = np.linalg.norm(a, axis=0)
    scale = np.where(norms > 0, norms, 1.0)
    a = a / scale  # the problem is unchanged by positive column scales; the steps are better posed
    n = a.shape[1]
    free = np.zeros(n, dtype=bool)
    x = np.zeros(n)
    tolerance = 10 * np.finfo(float).eps * max(a.shape) * max(float(np.abs(a).sum(axis=0).max()), 1.0)
    for _ in range(max_iterations or 3 * n + 10):
        gradient = a.T @ (y - a @ x)
        if free.all() or np.max(np.where(free, -np.inf, gradient)) <= tolerance:
            break
        free[int(np.argmax(np.where(free, -np.inf, gradient)))] = True
        while True:
            trial = np.zeros(n)
            trial[free] = np.linalg.lstsq(a[:, free], y, rcond=None)[0]
            if np.all(trial[free] > tolerance):
                x = trial
                break
            blocked = free & (trial <= tolerance)
            step = np.min(x[blocked] / (x[blocked] - trial[blocked]))
            x = x + step * (trial - x)
            free &= x > tolerance
            x[~free] = 0.0
    return x / scale


def residual_correlation_lags(residuals: list[np.ndarray], cap: int) -> int:
    """The first lag at which a residual series' autocorrelation is no longer positive, the largest
    over ``residuals`` (each in time order), at most ``cap`` and at least 1: how long an error lasts."""
    lags = [1]
    for r in residuals:
        r = r - r.mean()
        energy = float(r @ r)
        if r.size < 3 or energy == 0.0:
            continue
        for lag in range(1, min(cap, r.size - 1) + 1):
            if float(r[lag:] @ r[:-lag]) <= 0.0:
                break
        lags.append(lag)
    return min(max(lags), cap)


def hac_stderr(a: np.ndarray, r: np.ndarray, time: np.ndarray, lags: int) -> np.ndarray:
    """Newey-West standard errors of the least-squares coefficients of ``a`` (m, p) with residuals
    ``r`` (m,): ``time`` (m,) is each equation's row in the log (equations of one row are summed into
    that row's score), ``lags`` the Bartlett window in rows. With ``lags`` = 0 and one equation per
    row it is White's heteroscedasticity-robust error."""
    m, p = a.shape
    rows = time - time.min()
    scores = np.zeros((int(rows.max()) + 1, p))
    np.add.at(scores, rows, a * r[:, None])
    meat = scores.T @ scores
    for lag in range(1, lags + 1):
        weight = 1.0 - lag / (lags + 1)
        gamma = scores[lag:].T @ scores[:-lag]
        meat += weight * (gamma + gamma.T)
    bread = np.linalg.inv(a.T @ a)
    cov = bread @ meat @ bread * m / max(m - p, 1)
    return np.sqrt(np.clip(np.diag(cov), 0.0, None))
