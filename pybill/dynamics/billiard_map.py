"""The exact billiard map in numpy: the ground truth for every kernel.

Phase space: Birkhoff coordinates (k, p) with k in [0, perimeter) the arc
length along every boundary component in turn (pybill.geometry.table; for
the squash tables counter-clockwise from the midpoint of the bottom arc) and
p = cos(phi), phi in [0, pi] the angle of the *outgoing* velocity with the
positively oriented tangent (the billiard on its left). The invariant
measure is dk dp / (2 |Gamma|).

Any table of arcs and segments: convex or not, with dispersing arcs
(negative curvature) and obstacles. A flight ends at the nearest forward
intersection among all pieces of all components.

Arithmetic choices (the OpenCL kernel makes the same ones):

* State lives on the boundary. A phase point is (piece, s, p); positions are
  recomputed from (piece, s) in midpoint form, so an orbit can never leave
  the table: the collision point is always a boundary point.
* Same piece: leaving an arc of curvature kappa at angle phi, the ray meets
  that arc's circle again after an angular advance of exactly 2 phi
  (written -2 (pi - phi) when p < 0, so backward sliding is exact too;
  chord 2 sin(phi)/kappa) with the same phi. This is used instead of the
  quadratic, so sliding (grazing) orbits keep p exactly.
  A segment or a dispersing arc is never hit again from itself.
* Other pieces: with y0 = x - M_j, d the direction and n_j the normal at M_j
  into the billiard, the circle of piece j is f(y) = kappa|y|^2 - 2 y.n = 0,
  f < 0 on the billiard's side for either sign of kappa. Along the ray
  f(t) = kappa t^2 + 2 B t + C with B = kappa y0.d - d.n_j,
  C = kappa |y0|^2 - 2 y0.n_j, and a hit from the billiard is a root where f
  increases (the ray crosses from the billiard's side): the one root
  t = (-B + sqrt(B^2 - kappa C))/kappa -- the larger root of a focusing
  arc (the ray leaves its disc), the smaller of a dispersing one (the ray
  enters the obstacle), -C/(2B) of a segment. It is taken in the
  cancellation-free form t = -C/(B + sqrt(B^2 - kappa C)) for B > 0 and
  t = (-B + sqrt(...))/kappa for B <= 0 (inf for kappa <= 0: no forward
  crossing).
* The hit is valid if its local arc coordinate s_j (from atan2, exact as
  kappa -> 0) lies in [-L_j/2, L_j/2] (tolerance 1e-12 L_j) and, for a piece
  other than the current one, t > T_MIN = 1e-12 (spurious zero roots at a
  joint, where two circles touch). The smallest valid t wins.
* If no candidate is valid (the ray passes within rounding distance of a
  corner or joint), the candidate whose s_j lies closest to its piece is
  taken and s_j is clamped into the piece: the point lands on the joint.
* The outgoing p' = d.T(s') (reflection keeps the tangential component) is
  clipped to [-1, 1]; sin(phi) is computed as sqrt((1-p)(1+p)).

Corners and grazing hits (the documented rule, tests/test_nonconvex.py):
* a ray that meets the boundary within S_TOL L/2 of a joint -- at a convex
  or a reflex corner -- is reflected by the piece of the smallest valid t
  (ties: the lower piece index), in that piece's own tangent at the joint;
* a ray tangent to a dispersing arc (a grazing hit, B^2 = kappa C to
  rounding) is a collision with p' = +-1: it goes on in its direction, and
  its tangent map has sin(phi') floored at SP_MIN (an infinite stretch, as
  the exact map's).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..geometry.table import Table, rot90

T_MIN = 1e-12
S_TOL = 1e-12
#: floor of sin(phi) in the tangent maps (reached only at p = +-1 exactly;
#: the kernels' SP_MIN)
SP_MIN = 1e-100


class Step(NamedTuple):
    """One application of T to N points. All arrays have shape (N,)."""
    k: np.ndarray  # new arc-length coordinate
    p: np.ndarray  # new cos(phi)
    idx: np.ndarray  # index of the piece hit
    tau: np.ndarray  # flight length
    s: np.ndarray  # local coordinate on the hit piece


def _as_arrays(k, p):
    k = np.atleast_1d(np.asarray(k, dtype=float))
    p = np.atleast_1d(np.asarray(p, dtype=float))
    k, p = np.broadcast_arrays(k, p)
    return k.copy(), p.copy()


def sin_phi(p):
    """sin(phi) = sqrt((1-p)(1+p)) >= 0, accurate near grazing."""
    p = np.clip(p, -1.0, 1.0)
    return np.sqrt((1.0 - p) * (1.0 + p))


def phase_to_flow(table: Table, k, p):
    """Position (N, 2) and unit outgoing velocity (N, 2) of phase points."""
    k, p = _as_arrays(k, p)
    idx, s = table.local(k)
    x, T = table.piece_point(idx, s)
    v = p[:, None] * T + sin_phi(p)[:, None] * rot90(T)
    return x, v


def local_coordinate(table: Table, j, y):
    """Arc coordinate s on piece j of the point M_j + y (on piece j's circle)."""
    return coordinate_on(table.kappa[j], table.u[j], y)


def coordinate_on(kap, u, y):
    """:func:`local_coordinate` from the piece's curvature and unit chord
    direction (scalars and (2,), or per point (N,) and (N, 2):
    ``pybill.dynamics.stack``)."""
    n = rot90(u)
    yu = np.sum(y * u, axis=-1)
    yn = np.sum(y * n, axis=-1)
    th = np.arctan2(kap * yu, 1.0 - kap * yn)
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.where(kap != 0, th / np.where(kap != 0, kap, 1.0), yu)
    return s


def _flight(table: Table, j, x, d):
    """Time of the ray x + t d crossing piece j's circle from the billiard's
    side (module doc; inf if none)."""
    return flight_to(table.kappa[j], table.u[j], table.mid[j], x, d)


def flight_to(kap, u, mid, x, d):
    """:func:`_flight` from the piece's curvature, unit chord direction and
    chord midpoint (one piece, or one per point: ``pybill.dynamics.stack``)."""
    n = rot90(u)
    y0 = x - mid
    B = kap * np.sum(y0 * d, -1) - np.sum(d * n, -1)
    C = kap * np.sum(y0 * y0, -1) - 2.0 * np.sum(y0 * n, -1)
    disc = B * B - kap * C
    ok = disc >= 0
    sq = np.sqrt(np.where(ok, disc, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        t_pos = -C / (B + sq)
        t_neg = np.where(kap > 0, (-B + sq) / np.where(kap > 0, kap, 1.0), np.inf)
    t = np.where(B > 0, t_pos, t_neg)
    return np.where(ok & np.isfinite(t), t, np.inf)


def billiard_map(table: Table, k, p) -> Step:
    """Apply the billiard map T once to arrays of phase points (k, p)."""
    k, p = _as_arrays(k, p)
    N, m = k.shape[0], table.n_pieces
    i0, s0 = table.local(k)
    x, T = table.piece_point(i0, s0)
    sp = sin_phi(p)
    d = p[:, None] * T + sp[:, None] * rot90(T)

    t_all = np.full((N, m), np.inf)
    s_all = np.zeros((N, m))
    for j in range(m):
        t = _flight(table, j, x, d)
        y = x - table.mid[j] + np.where(np.isfinite(t), t, 0.0)[:, None] * d
        s_all[:, j] = local_coordinate(table, j, y)
        t_all[:, j] = np.where(i0 == j, np.inf, t)
    rows = np.arange(N)
    half = 0.5 * table.length[None, :]
    j = next_piece(t_all, s_all, half, i0, table.kappa[i0], sp, p, s0)
    s_new = np.clip(s_all[rows, j], -half[0, j], half[0, j])
    tau = t_all[rows, j]
    _, T_new = table.piece_point(j, s_new)
    p_new = np.clip(np.sum(d * T_new, -1), -1.0, 1.0)
    same = j == i0
    p_new = np.where(same, p, p_new)  # exact on the same arc
    return Step(table.k_of(j, s_new), p_new, j, tau, s_new)


def next_piece(t_all, s_all, half, i0, kap0, sp, p, s0):
    """The piece hit next, (N,), from the flight times ``t_all`` and arc
    coordinates ``s_all`` (N, m) to every other piece's circle, whose entries
    of the piece left (``i0``, its curvature ``kap0``) it fills in place with
    the exact advance along that arc; ``half`` (1 or N, m): the pieces' half
    lengths; sp, p, s0 (N,): sin phi, cos phi and the start's coordinate."""
    N, m = t_all.shape
    # same piece: exact advance 2 phi / kappa along the arc
    arc = kap0 > 0
    ik = 1.0 / np.where(arc, kap0, 1.0)
    # signed angular advance in (-pi, pi]: 2 phi forwards, -2 (pi - phi) backwards
    adv = np.where(p >= 0, 2.0 * np.arctan2(sp, p), -2.0 * np.arctan2(sp, -p))
    s_same = s0 + adv * ik
    s_same = np.where(s_same > np.pi * ik, s_same - 2 * np.pi * ik, s_same)
    s_same = np.where(s_same < -np.pi * ik, s_same + 2 * np.pi * ik, s_same)
    s_same = np.where(arc, s_same, np.inf)
    t_same = np.where(arc, 2.0 * sp * ik, np.inf)
    rows = np.arange(N)
    t_all[rows, i0] = t_same
    s_all[rows, i0] = np.where(arc, s_same, 0.0)

    viol = np.maximum(np.abs(s_all) - half, 0.0)
    other = np.arange(m)[None, :] != i0[:, None]
    valid = (viol <= S_TOL * half) & np.isfinite(t_all) & ((t_all > T_MIN) | ~other)
    t_valid = np.where(valid, t_all, np.inf)
    j = np.argmin(t_valid, axis=1)
    none = ~np.isfinite(t_valid[rows, j])
    if np.any(none):  # rounding at a corner: nearest piece, clamp onto it
        v2 = np.where(np.isfinite(t_all) & (t_all > 0), viol, np.inf)
        j = np.where(none, np.argmin(v2, axis=1), j)
    return j


def tangent_matrix(tau, kappa_new, p_new):
    """Tangent map D (N, 2, 2) in the outgoing orthogonal section (dr, dv),
    paper eq. (f:linstab) / Appendix B:

        D = [[1, tau], [2K'/sin phi', 1 + 2K' tau / sin phi']]

    Sign convention: K' = -kappa' where kappa' is the signed curvature of
    the piece hit (1/radius > 0 on a focusing arc, < 0 on a dispersing
    one). With this sign a diameter of a circle of radius R has
    D = [[1, 2R], [-2/R, -3]], whose square has trace exactly 2
    (parabolic), as it must; a dispersing arc has K' > 0 and expands.
    Segments have K' = 0.
    """
    tau = np.asarray(tau, float)
    g = -2.0 * np.asarray(kappa_new, float) / np.maximum(sin_phi(p_new), SP_MIN)
    D = np.empty(tau.shape + (2, 2))
    D[..., 0, 0] = 1.0
    D[..., 0, 1] = tau
    D[..., 1, 0] = g
    D[..., 1, 1] = 1.0 + g * tau
    return D


def advance_tangent(table: Table, step: Step, v):
    """Carry tangent vectors v (N, 2) in the orthogonal section over one
    collision ``step`` with the paper's D, and renormalise them.

    Returns (v_new (N, 2) of unit norm, log_growth (N,)): log |D v|.
    """
    D = tangent_matrix(step.tau, table.kappa[step.idx], step.p)
    w = np.einsum("nij,nj->ni", D, v)
    nw = np.hypot(w[:, 0], w[:, 1])
    return w / nw[:, None], np.log(nw)


def section_matrix(table: Table, k, p, kappa=None):
    """S (N, 2, 2) taking Birkhoff (dk, dp) to the orthogonal section (dr, dv)
    at the outgoing phase point: dr = -sin(phi) dk, dv = kappa dk + dphi,
    with dphi = -dp / sin(phi)."""
    k, p = _as_arrays(k, p)
    return section_of(p, table.curvature(k) if kappa is None else np.broadcast_to(kappa, k.shape))


def section_of(p, kap):
    """:func:`section_matrix` from p (N,) and the curvature (N,) at the points."""
    sp = sin_phi(p)
    S = np.zeros(p.shape + (2, 2))
    S[..., 0, 0] = -sp
    S[..., 1, 0] = kap
    S[..., 1, 1] = -1.0 / sp
    return S


def birkhoff_jacobian(table: Table, k, p, step: Step | None = None):
    """Exact Jacobian d(k', p')/d(k, p) (N, 2, 2) of T, as -S(x')^-1 D S(x).

    In a frame attached to the outgoing velocity (dr = rot90(v).dX,
    dv = d(angle of v)) the reflection reverses the orientation of dr, so the
    one-step map is -D with D the paper's matrix. Hence for a period-n orbit
    trace(J^n) = (-1)^n trace(D_n ... D_1): equal for even n, opposite for odd
    n. pybill's ``trace`` of an orbit is always the paper's s = trace of the
    product of the paper's D; ``birkhoff_trace`` = (-1)^n s.
    """
    k, p = _as_arrays(k, p)
    if step is None:
        step = billiard_map(table, k, p)
    D = tangent_matrix(step.tau, table.kappa[step.idx], step.p)
    S0 = section_matrix(table, k, p)
    S1 = section_matrix(table, step.k, step.p, table.kappa[step.idx])
    # The paper's D omits the flip of the (dr, dv) orientation at the
    # reflection: in a frame attached to the outgoing velocity the map is -D.
    return np.linalg.solve(S1, -D @ S0)
