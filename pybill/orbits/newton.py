"""Newton's method for T^n(x) = x in Birkhoff coordinates, batched.

F(x) = (k_n - k_0, p_n - p_0) with k_n - k_0 wrapped (Table.kdiff); its exact
Jacobian is J - I, J = d(k_n, p_n)/d(k_0, p_0) the chained
:func:`pybill.dynamics.birkhoff_jacobian` (no finite differences). Each step
x <- x - (J - I)^-1 F(x) is damped only to keep |p| < 1 (a step that would
leave the phase space is halved). Many starting points are refined at once.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..errors import UserError
from ..geometry.table import Table
from ..util.checks import count, phase_points
from ..util.deprecation import renamed_kwargs
from .periodic import orbit_data


class NewtonResult(NamedTuple):
    """Result for N starting points. k, p, residual, converged: (N,);
    history: (iters + 1, N) max-norm residual before each step."""
    k: np.ndarray
    p: np.ndarray
    residual: np.ndarray
    converged: np.ndarray
    history: np.ndarray


@renamed_kwargs(n="period")
def residual(table: Table, k, p, period: int):
    """(F (N, 2), J - I (N, 2, 2), data) at arrays (k, p) (N,) for ``period``."""
    n = period
    d = orbit_data(table, k, p, n)
    F = np.stack([table.kdiff(d["K"][-1], d["K"][0]), d["P"][-1] - d["P"][0]], axis=1)
    return F, d["J"] - np.eye(2), d


def newton_iterate(residual_fn, k, p, perimeter, tol: float = 1e-13, max_iter: int = 30,
                   kwrap=None) -> NewtonResult:
    """The Newton loop shared by every refiner (reference, multi-period, engine).

    residual_fn(idx, k, p) -> (F (m, 2), J - I (m, 2, 2)) at the active points
    ``idx`` (indices into the N starts), whose current values are k, p (m,).
    perimeter: scalar or (N,) array (k is kept modulo it). Each step
    x <- x - (J - I)^-1 F is halved until |p| < 1; a point stops once its
    max-norm residual is below ``tol`` or is not finite, or after max_iter
    steps. Returns NewtonResult (converged: residual < max(tol, 1e-11)).
    kwrap(k_new, k_old): the reduction of a stepped k (default: modulo the
    perimeter; Table.kwrap keeps it on its boundary component).
    """
    k = np.mod(np.atleast_1d(np.asarray(k, float)).copy(), perimeter)
    p = np.atleast_1d(np.asarray(p, float)).copy()
    if np.any(np.abs(p) >= 1):
        raise UserError(f"p = cos(phi) must lie in (-1, 1), got {p[np.abs(p) >= 1][:3].tolist()}")
    per = np.broadcast_to(np.asarray(perimeter, float), k.shape)
    N = k.size
    hist = np.full((max_iter + 1, N), np.nan)
    active = np.ones(N, bool)
    res = np.full(N, np.inf)
    for it in range(max_iter + 1):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        F, A = residual_fn(idx, k[idx], p[idx])
        r = np.max(np.abs(F), axis=1)
        hist[it, idx] = r
        res[idx] = r
        done = ~np.isfinite(r) | (r < tol)
        active[idx[done]] = False
        if it == max_iter:
            break
        go = idx[~done]
        if go.size == 0:
            break
        A, F = A[~done], F[~done]
        det = A[:, 0, 0] * A[:, 1, 1] - A[:, 0, 1] * A[:, 1, 0]
        ok = np.isfinite(det) & (np.abs(det) > 1e-300)
        dx = np.zeros_like(F)
        dx[ok] = _solve2(A[ok], -F[ok])
        ok[ok] = np.isfinite(dx[ok]).all(axis=1)
        active[go[~ok]] = False
        lam = np.ones(go.size)
        for _ in range(30):
            bad = np.abs(p[go] + lam * dx[:, 1]) >= 1
            if not np.any(bad):
                break
            lam[bad] *= 0.5
        step = k[go] + lam * dx[:, 0]
        k[go] = np.mod(step, per[go]) if kwrap is None else kwrap(step, k[go])
        p[go] = p[go] + lam * dx[:, 1]
    return NewtonResult(k, p, res, res < max(tol, 1e-11), hist)


def _solve2(A, b):
    """(M, 2) solutions x of A x = b for (M, 2, 2) A; the rows whose matrix
    LAPACK finds singular (a zero pivot although det != 0 in rounding) get
    nan, so the caller stops them instead of raising."""
    try:
        return np.linalg.solve(A, b[..., None])[..., 0]
    except np.linalg.LinAlgError:
        x = np.full_like(b, np.nan)
        for i in range(len(b)):
            try:
                x[i] = np.linalg.solve(A[i], b[i])
            except np.linalg.LinAlgError:
                pass
        return x


@renamed_kwargs(n="period")
def newton(table: Table, k, p, period: int, tol: float = 1e-13, max_iter: int = 30) -> NewtonResult:
    """Refine arrays of guesses (k, p) (N,) to points of period ``period``.

    Stops a point once its max-norm residual is below ``tol`` (converged) or
    after ``max_iter`` steps. p is kept in (-1, 1). Returns NewtonResult;
    ``history`` lets callers check the quadratic convergence.
    """
    n = count(period, "period")
    k, p = phase_points(k, p)
    return newton_iterate(lambda idx, kk, pp: residual(table, kk, pp, n)[:2], k, p, table.perimeter,
                          tol, max_iter, kwrap=None if table.n_components == 1 else table.kwrap)
