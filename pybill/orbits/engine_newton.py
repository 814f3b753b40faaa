"""Newton's method for periodic points of many tables at once, on the engine.

``engine_newton(engine)`` returns ``refine(tables, tix, k, p, n, max_iter)``
-> (k, p, converged), each (M,), for M starts (k, p) (M,), start j on ``tables[tix[j]]``
with period n[j]. Two walkers per point carry the tangent vectors
S(x_0) e_1, S(x_0) e_2 (normalised; S = :func:`pybill.dynamics.billiard_map.section_matrix`).
The engine returns T^n(x_0) and, for each walker, the log-stretch A and the
unit image v of its tangent vector under M = D_n ... D_1 (the paper's D,
README.md), so

    M S(x_0) e_j = |S(x_0) e_j| exp(A_j) v_j,
    J = d(k_n, p_n)/d(k_0, p_0) = (-1)^n S(x_n)^-1 M S(x_0)

(:func:`pybill.dynamics.billiard_map.birkhoff_jacobian` chained: the inner
S factors cancel). The Newton step, damping and stopping rule are those of
:func:`pybill.orbits.newton.newton`.

Launches. One eps = 0 Population per distinct period, made once per call
with every start of that period (all tables together) and reused by every
iteration: an iteration writes the current points and tangent vectors into
its buffers and runs one ``advance(n)`` per period (the points that have
stopped ride along unread), every period's uploads, launch and read-backs
enqueued before one wait. The section matrices of all points, every
period and table, come from one vectorised call
(:class:`pybill.dynamics.stack.TableStack`, the reference's numbers bit for
bit). A walker's numbers depend only on its own start and period, so they
are those of a launch per period and iteration with fresh populations. The
engine's map agrees with the reference to rounding, so the refined points
agree with the reference Newton's to ~1e-13 (tested), but not bit for bit.
"""
from __future__ import annotations

import numpy as np

from ..dynamics.billiard_map import section_matrix
from ..dynamics.stack import stacks
from .newton import newton_iterate
from .periodic import wrap

__all__ = ["engine_newton", "engine_jacobian", "section_matrices"]


def section_matrices(tables, tix, k, p, groups=None):
    """S (M, 2, 2) at points (k, p) (M,) on tables[tix]: the reference
    section matrices, one vectorised call per stack of tables. groups:
    ``pybill.dynamics.stack.stacks(tables)``, if already made."""
    tix = np.asarray(tix, np.int64)
    S = np.empty((k.size, 2, 2))
    if k.size == 0:
        return S
    groups, rest = stacks(tables) if groups is None else groups
    for ix, st in groups:
        sel = np.flatnonzero(np.isin(tix, ix))
        S[sel] = st.section_matrix(np.searchsorted(ix, tix[sel]), k[sel], p[sel])
    for i in rest:
        sel = tix == i
        S[sel] = section_matrix(tables[i], k[sel], p[sel])
    return S


_section = section_matrices


def _tangent_starts(tables, tix, k, p, groups=None):
    """(v (2M, 2), nrm (M, 2)): the normalised columns of S(x_0)."""
    S0 = section_matrices(tables, tix, k, p, groups)
    cols = np.concatenate([S0[:, :, 0][:, None, :], S0[:, :, 1][:, None, :]], axis=1)  # (M, 2 cols, 2)
    nrm = np.hypot(cols[..., 0], cols[..., 1])  # (M, 2)
    return (cols / nrm[..., None]).reshape(2 * k.size, 2), nrm


def _jacobian(tables, tix, n, nrm, A, Kn, Pn, V, groups=None):
    """J (M, 2, 2) from the engine's log-stretches A (M, 2), end points and
    unit tangent images V (M, 2 columns, 2)."""
    MS = np.transpose(V * (nrm * np.exp(A))[..., None], (0, 2, 1))  # (M, 2, 2): columns M S e_j
    Sn = section_matrices(tables, tix, Kn, Pn, groups)
    return np.linalg.solve(Sn, MS) * np.where(np.asarray(n) % 2 == 0, 1.0, -1.0)[:, None, None]


def engine_jacobian(engine, tables, tix, k, p, n: int):
    """(K_n, P_n, J): T^n of the starts (k, p) (M,) on tables[tix] and the
    Jacobians J (M, 2, 2) = d(k_n, p_n)/d(k, p), by one engine launch.
    Raises PrecisionError on a single-precision engine."""
    engine.require_double("periodic-orbit Newton (engine Jacobians of T^n)")
    tix = np.asarray(tix, np.int64)
    per = np.array([t.perimeter for t in tables])[tix]
    k = np.mod(k, per)
    pop = _PeriodPopulation(engine, tables, tix, k, p)
    v, nrm = _tangent_starts(tables, tix, k, p)
    A, Kn, Pn, V = pop.run(np.arange(k.size), k, p, v, int(n))
    return Kn, Pn, _jacobian(tables, tix, np.full(k.size, int(n)), nrm, A, Kn, Pn, V)


class _PeriodPopulation:
    """The 2 m walkers of m points (two tangent vectors each) on one eps = 0
    Population, rewritten and advanced as often as needed."""

    def __init__(self, engine, tables, tix, k, p):
        from ..engine import Population
        used = np.unique(tix)
        sub = [tables[t] for t in used]
        loc = np.searchsorted(used, tix).astype(np.int32)
        self.m = k.size
        self.pop = Population(engine, sub if len(sub) > 1 else sub[0], np.repeat(k, 2), np.repeat(p, 2),
                              table_index=np.repeat(loc, 2) if len(sub) > 1 else None, eps=0.0, tangent=True)
        self.queue = engine.queue
        npad = self.pop.padded_n
        self.host = {name: np.empty(npad) for name in ("k", "p", "v0", "v1")}
        st = self.pop.to_host()
        for name, a in (("k", st.k), ("p", st.p), ("v0", st.v[:, 0]), ("v1", st.v[:, 1])):
            self.host[name][: a.size] = a
        self._out = {name: np.empty(npad) for name in ("k", "p", "v0", "v1", "logA")}

    def submit(self, slots, k, p, v, n: int):
        """Points ``slots`` (s,) start at (k, p) (s,) with tangent vectors v
        (2 s, 2); every walker advances n collisions. Enqueued only (the
        uploads, the launch, the read-backs): :meth:`collect` after the
        queue has finished gives the results."""
        import pyopencl as cl
        h, q = self.host, self.queue
        w = np.stack([2 * slots, 2 * slots + 1], axis=1).ravel()
        h["k"][w], h["p"][w] = np.repeat(k, 2), np.repeat(p, 2)
        h["v0"][w], h["v1"][w] = v[:, 0], v[:, 1]
        buf = self.pop.buffers
        for name in ("k", "p", "v0", "v1"):
            cl.enqueue_copy(q, buf[name], h[name], is_blocking=False)
        self.pop.advance(int(n), read=False)
        o = self._out
        for name in ("k", "p", "v0", "v1", "logA"):
            cl.enqueue_copy(q, o[name], buf[name], is_blocking=False)
        self._slots, self._w = slots, w

    def collect(self):
        """(A (s, 2), K_n (s,), P_n (s,), V (s, 2 columns, 2)) of the points
        of the last :meth:`submit` (once the queue has finished)."""
        o, slots, w = self._out, self._slots, self._w
        A = o["logA"][: 2 * self.m].reshape(self.m, 2)[slots]
        V = np.stack([o["v0"][w], o["v1"][w]], axis=1).reshape(slots.size, 2, 2)  # (point, column j, component)
        return A, o["k"][2 * slots], o["p"][2 * slots], V

    def run(self, slots, k, p, v, n: int):
        """:meth:`submit`, wait, :meth:`collect`."""
        self.submit(slots, k, p, v, n)
        self.queue.finish()
        return self.collect()


def engine_newton(engine):
    """Batch refiner on ``engine`` (module doc). Raises PrecisionError on a
    single-precision engine: Newton's tolerance (1e-13) and the stability
    trace that certifies an island are beyond float32."""
    engine.require_double("periodic-orbit Newton and its island certificate (stability trace)")

    def refine(tables, tix, k, p, n, max_iter: int = 30, tol: float = 1e-13):
        tix = np.asarray(tix, np.int64)
        n = np.asarray(n, np.int64)
        per = np.array([t.perimeter for t in tables])[tix]
        groups = stacks(tables)  # (once per call: every iteration's section matrices)
        pops, rank = {}, np.zeros(n.size, np.int64)
        for q in np.unique(n):
            s = np.flatnonzero(n == q)
            rank[s] = np.arange(s.size)

        def residual(idx, kk, pp):
            F = np.empty((idx.size, 2))
            nq = n[idx]
            kk = np.mod(kk, per[idx])
            v, nrm = _tangent_starts(tables, tix[idx], kk, pp, groups)
            v = v.reshape(idx.size, 2, 2)
            A = np.empty((idx.size, 2)); Kn = np.empty(idx.size); Pn = np.empty(idx.size)
            V = np.empty((idx.size, 2, 2))
            periods = [(q, np.flatnonzero(nq == q)) for q in np.unique(nq)]
            for q, s in periods:  # every period's launch enqueued, then one wait
                if q not in pops:  # (first call: every start of period q is active)
                    allq = np.flatnonzero(n == q)
                    pops[q] = _PeriodPopulation(engine, tables, tix[allq], np.mod(k[allq], per[allq]), p[allq])
                pops[q].submit(rank[idx[s]], kk[s], pp[s], v[s].reshape(-1, 2), int(q))
            engine.queue.finish()
            for q, s in periods:
                A[s], Kn[s], Pn[s], V[s] = pops[q].collect()
            F[:, 0] = wrap(Kn - kk, per[idx])
            F[:, 1] = Pn - pp
            return F, _jacobian(tables, tix[idx], nq, nrm, A, Kn, Pn, V, groups) - np.eye(2)

        r = newton_iterate(residual, k, p, per, tol, max_iter)
        return r.k, r.p, r.converged

    return refine
