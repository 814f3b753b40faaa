"""The periodic-orbit record and the quantities computed along an orbit.

A period-n orbit is stored by its n Birkhoff points (k, p), k in [0, P), p =
cos(phi) of the outgoing velocity. Its stability is summarised by

* ``trace`` s: the trace of the product D_n ... D_1 of the paper's tangent
  matrices (eq. f:linstab, :func:`pybill.dynamics.tangent_matrix`) in the
  outgoing orthogonal section. This is the paper's stability parameter.
* ``birkhoff_trace``: the trace of the Jacobian of T^n in Birkhoff
  coordinates, d(k_n, p_n)/d(k_0, p_0). Because the reflection reverses the
  orientation of the (dr, dv) frame, each step is -D in a frame carried by the
  velocity, so  birkhoff_trace = (-1)^n s.  For even n they agree. For odd n
  they have opposite signs: the Birkhoff eigenvalue +1 (saddle-node, tangent
  bifurcation) happens at s = -2, and the Birkhoff eigenvalue -1 (period
  doubling) at s = +2. Events are always named in the Birkhoff sense.

Kind (both traces have the same modulus, so the kind does not depend on the
convention): ``elliptic`` if |s| < 2 - tol, ``hyperbolic`` if |s| > 2 + tol,
``parabolic`` otherwise, with ``PARABOLIC_TOL`` = 1e-9 (a refined orbit has
points good to ~1e-13, the trace of a low-period monodromy to ~1e-11; 1e-9
keeps round-off from flipping the class of a truly parabolic orbit, such as
the diameter of a circle, while any |s| - 2 larger than that is real).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..dynamics.billiard_map import billiard_map, birkhoff_jacobian, tangent_matrix
from ..geometry.table import Table
from ..util.checks import count
from ..util.deprecation import renamed_kwargs

PARABOLIC_TOL = 1e-9


def classify(trace, tol: float = PARABOLIC_TOL):
    """'elliptic' | 'parabolic' | 'hyperbolic' for a trace s (scalar or array)."""
    a = np.abs(np.asarray(trace, float))
    out = np.where(a < 2 - tol, "elliptic", np.where(a > 2 + tol, "hyperbolic", "parabolic"))
    return str(out) if out.ndim == 0 else out


def wrap(dk, perimeter):
    """Signed arc-length difference wrapped into [-P/2, P/2)."""
    return np.mod(np.asarray(dk, float) + 0.5 * perimeter, perimeter) - 0.5 * perimeter


@dataclass
class PeriodicOrbit:
    """A periodic orbit of the billiard map of ``table``.

    period      n (number of collisions per period)
    points      (n, 2) Birkhoff points [k, p], k in [0, P) (length units), p = cos phi
    code        str of n letters over the piece labels (b r t l), cyclically
                normalised to its lexicographically smallest rotation (points
                rotated with it)
    trace       s = tr(D_n ... D_1), paper's convention (orthogonal section)
    birkhoff_trace  (-1)^n s, the trace of d T^n / d(k, p)
    kind        'elliptic' | 'parabolic' | 'hyperbolic' (see module doc)
    joint_distance  min over the points of the arc-length distance to the
                nearest arc joint (length units)
    lyapunov    log of the spectral radius of the monodromy divided by n
                (per collision; 0 for elliptic/parabolic)
    residual    max |T^n(x) - x| over the points, (k wrapped, p), after refinement
    tau         (n,) flight lengths, tau[i] from point i to point i+1
    params      the table's params (b, c, ...) for reference
    """

    period: int
    points: np.ndarray
    code: str
    trace: float
    birkhoff_trace: float
    kind: str
    joint_distance: float
    lyapunov: float
    residual: float
    tau: np.ndarray
    monodromy: np.ndarray = field(repr=False, default=None)
    params: dict = field(default_factory=dict, repr=False)

    @property
    def mirror_code(self) -> str:
        """Code of the mirror image of this orbit (left/right reflection:
        r and l swapped), in its smallest rotation. A mirror pair of orbits
        shares one name, :attr:`pair_code`."""
        return mirror_code(self.code)

    @property
    def pair_code(self) -> str:
        """The canonical code of this orbit and its mirror image
        (:func:`canonical_pair_code`: 'brlr' for both 'brlr' and 'blrl')."""
        return canonical_pair_code(self.code)

    @property
    def period_length(self) -> float:
        """Total flight length of one period (length units)."""
        return float(np.sum(self.tau))

    def to_json(self) -> dict:
        """JSON-ready dict: period, code, trace, birkhoff_trace, kind, points, ..."""
        return dict(
            period=int(self.period), code=self.code, trace=float(self.trace),
            birkhoff_trace=float(self.birkhoff_trace), kind=self.kind,
            points=[[float(k), float(p)] for k, p in self.points],
            joint_distance=float(self.joint_distance), lyapunov=float(self.lyapunov),
            residual=float(self.residual),
        )


def canonical_rotation(code: str) -> int:
    """Shift r such that code[r:] + code[:r] is the smallest rotation."""
    n = len(code)
    rots = [code[r:] + code[:r] for r in range(n)]
    return min(range(n), key=lambda r: (rots[r], r))


def mirror_code(code: str) -> str:
    """The code of the left/right mirror image (r <-> l), smallest rotation."""
    m = code.translate(str.maketrans("rl", "lr"))
    r = canonical_rotation(m) if m else 0
    return m[r:] + m[:r]


#: the arcs in counter-clockwise order from k = 0 (the order of pair codes)
CCW_ORDER = "brtl"


def canonical_pair_code(code: str) -> str:
    """One name for an orbit and its left/right mirror image: of all rotations
    of both codes, the smallest when the arcs are ordered counter-clockwise
    (b < r < t < l). 'blrl' and 'brlr' are both named 'brlr', as the paper's
    figure f:orbits does; a code that is its own mirror keeps one name too."""
    if not code:
        return code
    rank = {ch: i for i, ch in enumerate(CCW_ORDER)}

    def key(s):
        return tuple(rank.get(ch, len(CCW_ORDER) + ord(ch)) for ch in s)
    cands = [c[r:] + c[:r] for c in (code, mirror_code(code)) for r in range(len(code))]
    return min(cands, key=key)


def same_code(a: str, b: str) -> bool:
    """True when two codes agree up to a cyclic shift."""
    return len(a) == len(b) and a in (b + b)


def minimal_period(code: str) -> int:
    """Smallest q dividing n with code periodic of period q."""
    n = len(code)
    for q in range(1, n + 1):
        if n % q == 0 and code == code[:q] * (n // q):
            return q
    return n


@renamed_kwargs(n="period")
def orbit_data(table: Table, k, p, period: int):
    """Iterate ``period`` collisions from arrays (k, p) (N,) with the chained exact Jacobian.

    Returns dict with K, Pp (n+1, N), idx (n+1, N), tau (n, N),
    J (N, 2, 2) = d(k_n, p_n)/d(k_0, p_0), M (N, 2, 2) = D_n ... D_1.
    """
    n = count(period, "period")
    k = np.atleast_1d(np.asarray(k, float)).copy()
    p = np.atleast_1d(np.asarray(p, float)).copy()
    N = k.size
    K = np.empty((n + 1, N)); Pp = np.empty((n + 1, N))
    I = np.empty((n + 1, N), dtype=np.int64); TAU = np.empty((n, N))
    K[0], Pp[0] = np.mod(k, table.perimeter), p
    I[0] = table.local(K[0])[0]
    J = np.tile(np.eye(2), (N, 1, 1))
    M = np.tile(np.eye(2), (N, 1, 1))
    for i in range(n):
        st = billiard_map(table, K[i], Pp[i])
        J = birkhoff_jacobian(table, K[i], Pp[i], st) @ J
        M = tangent_matrix(st.tau, table.kappa[st.idx], st.p) @ M
        K[i + 1], Pp[i + 1], I[i + 1], TAU[i] = st.k, st.p, st.idx, st.tau
    return dict(K=K, P=Pp, idx=I, tau=TAU, J=J, M=M)


def joint_distance(table: Table, k) -> np.ndarray:
    """Arc-length distance (same shape as k) from k to the nearest joint
    (the seam of a whole circle is none: the boundary is smooth there; inf
    when the table has no joint at all)."""
    k = np.asarray(k, float)
    J = table.joints[~table.seams]
    if J.size == 0:
        return np.full(k.shape, np.inf)
    d = np.abs(table.kdiff(k[..., None], J))
    return d.min(axis=-1)


def make_orbit(table: Table, k0: float, p0: float, period: int, near=None) -> PeriodicOrbit:
    """Build the PeriodicOrbit through the (already refined) point (k0, p0).

    The points are rotated to the canonical rotation of the code; when several
    rotations give the same code (e.g. 'brlrbrlr'), the one whose first point
    is nearest to ``near`` = (k, p) is used (default: the smallest shift)."""
    period = count(period, "period")
    d = orbit_data(table, [k0], [p0], period)
    K, Pp, I = d["K"][:, 0], d["P"][:, 0], d["idx"][:, 0]
    res = max(abs(float(table.kdiff(K[-1], K[0]))), abs(float(Pp[-1] - Pp[0])))
    lab = np.asarray(table.labels)
    code = "".join(lab[I[:period]])
    r = canonical_rotation(code)
    pts = np.stack([K[:period], Pp[:period]], axis=1)
    if near is not None:
        ties = [q for q in range(period) if code[q:] + code[:q] == code[r:] + code[:r]]
        r = min(ties, key=lambda q: np.hypot(table.kdiff(pts[q, 0], near[0]), pts[q, 1] - near[1]))
    tau = d["tau"][:, 0]
    pts = np.roll(pts, -r, axis=0)
    tau = np.roll(tau, -r)
    code = code[r:] + code[:r]
    M = d["M"][0]
    if r:  # monodromy based at the new first point (same trace)
        d2 = orbit_data(table, [pts[0, 0]], [pts[0, 1]], period)
        M = d2["M"][0]
    s = float(np.trace(M))
    bt = (-1) ** period * s
    ev = np.linalg.eigvals(M)
    lyap = float(np.log(max(np.max(np.abs(ev)), 1.0)) / period)
    return PeriodicOrbit(
        period=int(period), points=pts, code=code, trace=s, birkhoff_trace=bt,
        kind=classify(s), joint_distance=float(joint_distance(table, pts[:, 0]).min()),
        lyapunov=lyap, residual=res, tau=tau, monodromy=M, params=dict(table.params),
    )


def _stack_orbit_data(stack, tix, k, p, n):
    """orbit_data of points (k, p) (M,) on the tables ``tix`` of a TableStack,
    point j followed for its own period n[j]: (K, P, idx (max n + 1, M), tau
    (max n, M), M (M, 2, 2) = D_{n_j} ... D_1), the one-table numbers bit for bit."""
    nmax = int(n.max())
    K = np.empty((nmax + 1, k.size)); Pp = np.empty((nmax + 1, k.size))
    I = np.empty((nmax + 1, k.size), dtype=np.int64); TAU = np.empty((nmax, k.size))
    K[0], Pp[0] = np.mod(k, stack.perimeter[tix]), p
    I[0] = stack.local(tix, K[0])[0]
    M = np.tile(np.eye(2), (k.size, 1, 1))
    for i in range(nmax):
        st = stack.billiard_map(tix, K[i], Pp[i])
        Mi = tangent_matrix(st.tau, stack.kappa[tix, st.idx], st.p) @ M
        M = np.where((i < n)[:, None, None], Mi, M)
        K[i + 1], Pp[i + 1], I[i + 1], TAU[i] = st.k, st.p, st.idx, st.tau
    return K, Pp, I, TAU, M


def make_orbits(tables, tix, k, p, periods) -> list:
    """[make_orbit(tables[tix[j]], k[j], p[j], periods[j]) for every j], the
    same orbits bit for bit, with the orbits of all tables iterated together
    (:class:`pybill.dynamics.stack.TableStack`; two vectorised passes: the
    orbits, then the monodromies at the rotated first points)."""
    from ..dynamics.stack import stacks
    tix = np.asarray(tix, np.int64)
    k = np.asarray(k, float); p = np.asarray(p, float)
    n = np.asarray(periods, np.int64)
    out = [None] * k.size
    if k.size == 0:
        return out
    if np.any(n < 1):
        raise ValueError(f"periods must be >= 1, got {n.min()}")
    used = np.unique(tix)
    groups, rest = stacks([tables[t] for t in used])
    loc = np.searchsorted(used, tix)
    for i in rest:
        for j in np.flatnonzero(loc == i):
            out[j] = make_orbit(tables[tix[j]], float(k[j]), float(p[j]), int(n[j]))
    for ix, st in groups:
        sel = np.flatnonzero(np.isin(loc, ix))
        sx = np.searchsorted(ix, loc[sel])
        K, Pp, I, TAU, M = _stack_orbit_data(st, sx, k[sel], p[sel], n[sel])
        rots, pts_l, tau_l, code_l, res_l = [], [], [], [], []
        for c, j in enumerate(sel):
            q, table = int(n[j]), tables[tix[j]]
            res_l.append(max(abs(float(table.kdiff(K[q, c], K[0, c]))), abs(float(Pp[q, c] - Pp[0, c]))))
            code = "".join(st.labels[sx[c]][I[:q, c]])
            r = canonical_rotation(code)
            pts = np.roll(np.stack([K[:q, c], Pp[:q, c]], axis=1), -r, axis=0)
            rots.append(r); pts_l.append(pts); tau_l.append(np.roll(TAU[:q, c], -r)); code_l.append(code[r:] + code[:r])
        rot = np.flatnonzero(np.array(rots) != 0)
        if rot.size:  # monodromy based at the new first point (same trace)
            M2 = _stack_orbit_data(st, sx[rot], np.array([pts_l[c][0, 0] for c in rot]),
                                   np.array([pts_l[c][0, 1] for c in rot]), n[sel][rot])[4]
            M = M.copy()
            M[rot] = M2
        for c, j in enumerate(sel):
            q, table, Mj = int(n[j]), tables[tix[j]], M[c]
            s = float(np.trace(Mj))
            ev = np.linalg.eigvals(Mj)
            out[j] = PeriodicOrbit(
                period=q, points=pts_l[c], code=code_l[c], trace=s, birkhoff_trace=(-1) ** q * s,
                kind=classify(s), joint_distance=float(joint_distance(table, pts_l[c][:, 0]).min()),
                lyapunov=float(np.log(max(np.max(np.abs(ev)), 1.0)) / q), residual=res_l[c], tau=tau_l[c],
                monodromy=Mj, params=dict(table.params))
    return out


def orbit_distance(table: Table, a: PeriodicOrbit, b: PeriodicOrbit) -> float:
    """Distance between two orbits as point sets: max over a's points of the
    distance to the nearest point of b (k wrapped; inf for different periods)."""
    if a.period != b.period:
        return math.inf
    dk = table.kdiff(a.points[:, None, 0], b.points[None, :, 0])
    dp = a.points[:, None, 1] - b.points[None, :, 1]
    return float(np.max(np.min(np.hypot(dk, dp), axis=1)))
