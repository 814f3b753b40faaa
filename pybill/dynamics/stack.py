"""The reference billiard map on many tables at once (numpy).

A :class:`TableStack` holds the pieces of G tables of one boundary component
and the same number of pieces each (every squash table: four arcs) as
(G, m) arrays, so that points of different tables -- point j on table
``tix[j]`` -- go through one vectorised pass instead of one pass per table.
Per point the arithmetic is that of :func:`pybill.dynamics.billiard_map`
operation for operation (a table's scalars become arrays indexed by the
point's table), so the results are bit-identical to the one-table functions
(tested): the stack is the reference map, only cheaper to call for a batch.

:func:`stacks` cuts a list of tables into stackable groups (same piece count,
one component); anything else is left to the one-table functions.
"""
from __future__ import annotations

import numpy as np

from ..geometry.table import _sinc, _versc, rot90
from .billiard_map import Step, _as_arrays, coordinate_on, flight_to, next_piece, section_of, sin_phi

__all__ = ["TableStack", "stacks", "stackable"]


def stackable(table) -> bool:
    """True when ``table`` can go into a TableStack (one boundary component)."""
    return table.n_components == 1


def stacks(tables):
    """[(indices (g,), TableStack)] of the stackable tables of ``tables``
    grouped by piece count, and the list of the indices of the others."""
    groups, rest = {}, []
    for i, t in enumerate(tables):
        if stackable(t):
            groups.setdefault(t.n_pieces, []).append(i)
        else:
            rest.append(i)
    return [(np.array(ix, np.int64), TableStack([tables[i] for i in ix])) for ix in groups.values()], rest


class TableStack:
    """G tables of one component and m pieces each (module doc)."""

    def __init__(self, tables):
        tables = list(tables)
        if not tables:
            raise ValueError("a TableStack needs at least one table")
        m = tables[0].n_pieces
        if any(t.n_pieces != m or not stackable(t) for t in tables):
            raise ValueError("a TableStack holds tables of one component and the same number of pieces")
        self.tables, self.m = tables, m
        self.perimeter = np.array([t.perimeter for t in tables])
        self.length = np.stack([t.length for t in tables]).astype(float)
        self.joints = np.stack([t.joints for t in tables])
        self.kappa = np.stack([t.kappa for t in tables]).astype(float)
        self.u = np.stack([t.u for t in tables]).astype(float)
        self.mid = np.stack([t.mid for t in tables]).astype(float)
        self.k_mid = np.stack([t.k_mid for t in tables]).astype(float)
        self.labels = [np.asarray(t.labels) for t in tables]

    # ------------------------------------------------ Table's geometry, per point
    def local(self, tix, k):
        """Table.local for points on tables tix: (idx, s)."""
        per = self.perimeter[tix]
        k = np.mod(np.asarray(k, dtype=float), per)
        start = self.joints[tix]
        length = self.length[tix]
        off = np.mod(k[..., None] - start, per[..., None])
        inside = off < length
        idx = np.argmax(inside, axis=-1)
        none = ~np.any(inside, axis=-1)
        if np.any(none):
            idx = np.where(none, np.argmin(np.abs(off - length), axis=-1), idx)
        L = np.take_along_axis(length, idx[..., None], -1)[..., 0]
        s = np.take_along_axis(off, idx[..., None], -1)[..., 0] - 0.5 * L
        s = np.clip(s, -0.5 * L, 0.5 * L)
        return idx, s

    def piece_point(self, tix, idx, s):
        """Table.piece_point: point (N, 2) and unit tangent (N, 2)."""
        s = np.asarray(s, dtype=float)
        th = self.kappa[tix, idx] * s
        u = self.u[tix, idx]
        n = rot90(u)
        a = (s * _sinc(th))[..., None]
        b = (s * _versc(th))[..., None]
        pt = self.mid[tix, idx] + a * u + b * n
        tan = np.cos(th)[..., None] * u + np.sin(th)[..., None] * n
        return pt, tan

    def k_of(self, tix, idx, s):
        """Table.k_of (one component: modulo the perimeter)."""
        return np.mod(self.k_mid[tix, idx] + np.asarray(s, dtype=float), self.perimeter[tix])

    def curvature(self, tix, k):
        """Table.curvature at k."""
        return self.kappa[tix, self.local(tix, k)[0]]

    def kdiff(self, tix, a, b):
        """Table.kdiff (one component)."""
        P = self.perimeter[tix]
        return np.mod(np.asarray(a, float) - np.asarray(b, float) + 0.5 * P, P) - 0.5 * P

    # ------------------------------------------------------------- the map
    def billiard_map(self, tix, k, p) -> Step:
        """:func:`pybill.dynamics.billiard_map` of points (k, p) (N,) on
        tables tix (N,); Step.idx is the piece index within the point's table."""
        k, p = _as_arrays(k, p)
        tix = np.broadcast_to(np.asarray(tix, np.int64), k.shape)
        N, m = k.shape[0], self.m
        i0, s0 = self.local(tix, k)
        x, T = self.piece_point(tix, i0, s0)
        sp = sin_phi(p)
        d = p[:, None] * T + sp[:, None] * rot90(T)
        t_all = np.full((N, m), np.inf)
        s_all = np.zeros((N, m))
        for j in range(m):
            kap, u, mid = self.kappa[tix, j], self.u[tix, j], self.mid[tix, j]
            t = flight_to(kap, u, mid, x, d)
            y = x - mid + np.where(np.isfinite(t), t, 0.0)[:, None] * d
            s_all[:, j] = coordinate_on(kap, u, y)
            t_all[:, j] = np.where(i0 == j, np.inf, t)
        rows = np.arange(N)
        half = 0.5 * self.length[tix]
        j = next_piece(t_all, s_all, half, i0, self.kappa[tix, i0], sp, p, s0)
        hj = half[rows, j]
        s_new = np.clip(s_all[rows, j], -hj, hj)
        tau = t_all[rows, j]
        _, T_new = self.piece_point(tix, j, s_new)
        p_new = np.clip(np.sum(d * T_new, -1), -1.0, 1.0)
        same = j == i0
        p_new = np.where(same, p, p_new)
        return Step(self.k_of(tix, j, s_new), p_new, j, tau, s_new)

    # --------------------------------------------------- tangent quantities
    def section_matrix(self, tix, k, p, kappa=None):
        """:func:`pybill.dynamics.billiard_map.section_matrix` (N, 2, 2)."""
        k, p = _as_arrays(k, p)
        tix = np.broadcast_to(np.asarray(tix, np.int64), k.shape)
        return section_of(p, self.curvature(tix, k) if kappa is None else np.broadcast_to(kappa, k.shape))

    def birkhoff_jacobian(self, tix, k, p, step: Step):
        """:func:`pybill.dynamics.billiard_map.birkhoff_jacobian` (N, 2, 2)."""
        from .billiard_map import tangent_matrix
        k, p = _as_arrays(k, p)
        kn = self.kappa[tix, step.idx]
        D = tangent_matrix(step.tau, kn, step.p)
        S0 = self.section_matrix(tix, k, p)
        S1 = self.section_matrix(tix, step.k, step.p, kn)
        return np.linalg.solve(S1, -D @ S0)

    def orbits(self, tix, k, p, n_collisions: int):
        """(K, P), each (n_collisions + 1, N): noiseless orbits (row 0 the
        start as given), as :func:`pybill.dynamics.orbit.iterate` per table."""
        n = int(n_collisions)
        k, p = _as_arrays(k, p)
        tix = np.broadcast_to(np.asarray(tix, np.int64), k.shape)
        K = np.empty((n + 1, k.size)); Pp = np.empty((n + 1, k.size))
        K[0], Pp[0] = k, p
        for i in range(n):
            st = self.billiard_map(tix, K[i], Pp[i])
            K[i + 1], Pp[i + 1] = st.k, st.p
        return K, Pp

