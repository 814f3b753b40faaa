"""Newton's method for T^n_j(x_j) = x_j with a *different period per point*,
in one vectorised pass per iteration (the scan refines all its candidates
of one table -- clusters x periods -- at once).

Per point the arithmetic is exactly that of :func:`pybill.orbits.newton.newton`
(same map, same chained exact Jacobian, same damping and stopping rule), so
the results are bit-identical to calling ``newton`` once per period (tested);
only the number of Python-level map calls drops: max(n) per iteration
instead of sum(n) over the distinct periods.
"""
from __future__ import annotations

import numpy as np

from ..dynamics.billiard_map import billiard_map, birkhoff_jacobian
from ..orbits.newton import NewtonResult
from ..orbits.periodic import wrap

__all__ = ["newton_multi"]


def _residual(table, k, p, n):
    """F (M, 2) and J - I (M, 2, 2) for periods n (M,)."""
    M = k.size
    P = table.perimeter
    K0 = np.mod(k, P)
    Kc, Pc = K0.copy(), p.copy()
    Kn, Pn = np.empty(M), np.empty(M)
    J = np.tile(np.eye(2), (M, 1, 1))
    for i in range(int(n.max())):
        live = i < n
        st = billiard_map(table, Kc, Pc)
        Jn = birkhoff_jacobian(table, Kc, Pc, st) @ J
        J = np.where(live[:, None, None], Jn, J)
        Kc, Pc = st.k, st.p
        end = n == i + 1
        Kn[end], Pn[end] = Kc[end], Pc[end]
    F = np.stack([wrap(Kn - K0, P), Pn - p], axis=1)
    return F, J - np.eye(2)


def newton_multi(table, k, p, n, tol: float = 1e-13, max_iter: int = 30) -> NewtonResult:
    """Refine guesses (k, p) (M,) to points of periods n (M,) ints >= 1.
    Returns a NewtonResult (k, p, residual, converged (M,), history)."""
    n = np.asarray(n, np.int64)
    k = np.mod(np.atleast_1d(np.asarray(k, float)).copy(), table.perimeter)
    p = np.atleast_1d(np.asarray(p, float)).copy()
    if n.shape != k.shape or np.any(n < 1):
        raise ValueError(f"periods must be integers >= 1, one per point, got {n.tolist()[:10]}")
    if np.any(np.abs(p) >= 1):
        raise ValueError(f"p = cos(phi) must lie in (-1, 1), got {p[np.abs(p) >= 1][:3].tolist()}")
    N = k.size
    hist = np.full((max_iter + 1, N), np.nan)
    active = np.ones(N, bool)
    res = np.full(N, np.inf)
    for it in range(max_iter + 1):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        F, A = _residual(table, k[idx], p[idx], n[idx])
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
        ok = np.abs(det) > 1e-300
        dx = np.zeros_like(F)
        dx[ok] = np.linalg.solve(A[ok], -F[ok][..., None])[..., 0]
        active[go[~ok]] = False
        lam = np.ones(go.size)
        for _ in range(30):
            pn = p[go] + lam * dx[:, 1]
            bad = np.abs(pn) >= 1
            if not np.any(bad):
                break
            lam[bad] *= 0.5
        k[go] = np.mod(k[go] + lam * dx[:, 0], table.perimeter)
        p[go] = p[go] + lam * dx[:, 1]
    converged = res < max(tol, 1e-11)
    return NewtonResult(k, p, res, converged, hist)
