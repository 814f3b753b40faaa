"""Island detection for one table: is there an elliptic island, and what is
the evidence?

Pipeline (paper sec. 4.3; defaults = the paper's scan, 1000 walkers, 2000
collisions, alpha = -1):

1. LWD with alpha < 0 concentrates walkers where the tangent dynamics
   stretches least: in elliptic islands if there are any, else near the
   parabolic diametrical family (c > c0(b)) or in the stickiest chaos.
   (:func:`pybill.scans.lwd_source.run_lwd`; this module only analyses
   the final walkers.)
2. The final walkers are clustered (:mod:`pybill.scans.cluster`).
3. From each cluster centre the noiseless orbit is followed for
   ``max_period`` collisions; the near-returns d_n = |T^n x - x| (k wrapped,
   in units of (P, 2)) rank candidate periods n (smallest d_n first; the
   ``n_candidates`` best). Each candidate is refined by Newton with the exact
   Jacobian (:func:`pybill.orbits.newton.newton`) from the centre and
   ``n_starts - 1`` more walkers of the cluster, reduced to its minimal
   period, and classified by its trace s (paper's D, |s| < 2 - 1e-9 is
   elliptic, :mod:`pybill.orbits.periodic`). Orbits that converge farther than
   ``max_jump`` (unit-square distance) from their start are discarded: they
   do not explain the walkers.
4. An elliptic orbit -> island: its period, code, trace and location, and an
   area estimate: ``area_orbits`` noiseless orbits started at distances
   r_j = j/area_orbits * area_rmax (in p) from the orbit's first point are
   tested for regularity (weighted Birkhoff digits >= DIGITS_REGULAR over
   2 x area_N collisions); the regular ones up to the first chaotic one are
   box-counted on a grid of cell r_reg/8 (all n components of the island),
   area in units of dk dp, and as a fraction of the phase space 2P.
5. Otherwise "no island found", with whether c > c0(b) and the fraction of
   walkers on the diametrical family (|p| < 0.05 on the bottom arc, next
   collision on the bottom arc too).
6. Independent evidence in every case: weighted Birkhoff digits of the
   noiseless orbits of ``digit_walkers`` final walkers
   (:mod:`pybill.scans.regularity`).

Every verdict is a JSON-ready dict: b, c, island, period, code, trace,
location (list of [k, p]), and ``evidence`` (everything above).
"""
from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass

import numpy as np

from ..dynamics.billiard_map import billiard_map
from ..dynamics.orbit import iterate
from ..geometry.squash import c0 as c0_of
from .cluster import cluster_walkers
from .regularity import DIGITS_REGULAR, birkhoff_digits

__all__ = ["DetectSettings", "analyse_walkers", "island_area", "diametrical_fraction"]


@dataclass(frozen=True)
class DetectSettings:
    """Every parameter that can change a verdict (stored in the scan store)."""
    walkers: int = 1000
    collisions: int = 2000
    alpha: float = -1.0
    eps: float = 1e-3          # LWD noise: std eps*P on k, eps on p, per collision
    clone_every: int = 1       # collisions between resamplings
    cells: int = 64            # clustering grid per axis
    min_cluster: int = 5       # smallest cluster kept (walkers)
    max_clusters: int = 6
    max_period: int = 20
    n_candidates: int = 3      # periods tried per cluster
    n_starts: int = 3          # Newton starts per (cluster, period)
    max_jump: float = 0.05     # max unit-square distance start -> refined orbit
    digit_walkers: int = 16
    digit_N: int = 500
    area_orbits: int = 12
    area_rmax: float = 0.4
    area_N: int = 300

    def __post_init__(self):
        if not self.alpha < 0:
            raise ValueError(f"island detection needs alpha < 0, got alpha={self.alpha}")
        for name in ("walkers", "collisions", "clone_every", "max_period", "cells", "digit_N", "area_N"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        if self.walkers < 2:
            raise ValueError(f"walkers must be >= 2, got {self.walkers}")
        if self.eps < 0:
            raise ValueError(f"eps must be >= 0, got {self.eps}")

    def to_dict(self):
        return asdict(self)


def _unit_dist(table, k1, p1, k0, p0):
    P = table.perimeter
    dk = (np.asarray(k1) - k0 + 0.5 * P) % P - 0.5 * P
    return np.hypot(dk / P, (np.asarray(p1) - p0) / 2.0)


def _near_returns(table, k, p, nmax):
    """d_n (n = 1..nmax) of the noiseless orbits from (k, p) arrays (M,) -> (nmax, M)."""
    orb = iterate(table, k, p, nmax)
    return _unit_dist(table, orb.k[1:], orb.p[1:], orb.k[0], orb.p[0])


def _minimal_period(table, k, p, n, tol=1e-9):
    from ..orbits.periodic import wrap
    orb = iterate(table, [k], [p], n)
    for q in range(1, n + 1):
        if n % q == 0:
            dk = abs(float(wrap(orb.k[q, 0] - k, table.perimeter)))
            if dk < tol and abs(orb.p[q, 0] - p) < tol:
                return q
    return n


def diametrical_fraction(table, k, p, p_tol=0.05):
    """Fraction of phase points (k, p) on the diametrical family: on the bottom
    arc, |p| < p_tol, and whose next collision is on the bottom arc too."""
    k = np.asarray(k, float); p = np.asarray(p, float)
    if k.size == 0 or "b" not in table.labels:
        return 0.0
    ib = table.labels.index("b")
    idx, _ = table.local(k)
    st = billiard_map(table, k, p)
    on = (idx == ib) & (np.abs(p) < p_tol) & (st.idx == ib)
    return float(np.mean(on))


def island_area(table, orbit, settings: DetectSettings):
    """Area estimate of the island around an elliptic ``orbit`` (see module doc).

    Returns dict(area (dk dp units), fraction (of 2P), r_regular (in p),
    digits (list per radius), cell)."""
    n = settings.area_orbits
    k0, p0 = float(orbit.points[0, 0]), float(orbit.points[0, 1])
    r = settings.area_rmax * np.arange(1, n + 1) / n
    # go towards the side of p0 with more room
    sgn = -1.0 if p0 > 0 else 1.0
    pp = np.clip(p0 + sgn * r, -1 + 1e-12, 1 - 1e-12)
    kk = np.full(n, k0)
    N = settings.area_N
    orb = iterate(table, kk, pp, 2 * N)
    dig = birkhoff_digits(table, kk, pp, N, orbit=orb)
    reg = dig >= DIGITS_REGULAR
    m = int(np.argmin(reg)) if not np.all(reg) else n  # regular up to the first chaotic
    if m == 0:
        r_reg = 0.0
        area, cell = 0.0, None
    else:
        r_reg = float(abs(pp[m - 1] - p0))
        P = table.perimeter
        # cell in Birkhoff units: r_reg / 8 in both k and p (at least 1e-4)
        cell = max(r_reg / 8.0, 1e-4)
        K = np.mod(orb.k[:, :m], P).ravel(); Pp = orb.p[:, :m].ravel()
        ik = np.floor(K / cell).astype(np.int64); ip = np.floor((Pp + 1) / cell).astype(np.int64)
        nk = int(math.ceil(P / cell)) + 1
        boxes = np.unique(ik * (int(2 / cell) + 2) + ip).size
        area = boxes * cell * cell
        del nk
    return dict(area=float(area), fraction=float(area / (2 * table.perimeter)), r_regular=r_reg,
                digits=[round(float(d), 2) for d in dig], cell=cell, radii=[float(x) for x in r])


def analyse_walkers(table, k, p, settings: DetectSettings = DetectSettings(), lwd_info=None):
    """Verdict for one table from its final LWD walkers (k, p) (N,).

    lwd_info: optional dict of LWD diagnostics (Lambda, ess_min, ...) copied
    into the evidence. Returns the verdict dict (see module doc).
    """
    from ..orbits.newton import newton
    from ..orbits.periodic import make_orbit, orbit_distance

    t0 = time.perf_counter()
    b, c = table.params.get("b"), table.params.get("c")
    k = np.mod(np.asarray(k, float), table.perimeter)
    p = np.asarray(p, float)
    s = settings
    clusters = cluster_walkers(k, p, table.perimeter, s.cells, s.min_cluster, s.max_clusters)
    ev = dict(lwd=dict(lwd_info or {}), clusters=[], candidates=[], orbits=[])
    found = []
    for ci, cl in enumerate(clusters):
        ev["clusters"].append(dict(size=cl.size, centre=list(cl.centre), extent=list(cl.extent)))
        # starts: the centre and the walkers nearest to it
        mem = cl.members
        d_c = _unit_dist(table, k[mem], p[mem], *cl.centre)
        order = mem[np.argsort(d_c, kind="stable")]
        starts = order[: max(1, s.n_starts)]
        dn = _near_returns(table, k[starts[:1]], p[starts[:1]], s.max_period)[:, 0]
        periods = (np.argsort(dn, kind="stable")[: s.n_candidates] + 1).tolist()
        for n in periods:
            sk, sp = k[starts], p[starts]
            res = newton(table, sk, np.clip(sp, -1 + 1e-12, 1 - 1e-12), n)
            cand = dict(cluster=ci, period=int(n), near_return=float(dn[n - 1]), converged=0, orbit=None)
            for j in np.flatnonzero(res.converged):
                jump = float(_unit_dist(table, res.k[j], res.p[j], sk[j], sp[j]))
                if jump > s.max_jump:
                    continue
                q = _minimal_period(table, res.k[j], res.p[j], n)
                orb = make_orbit(table, float(res.k[j]), float(res.p[j]), q)
                cand["converged"] += 1
                if any(orbit_distance(table, orb, o) < 1e-7 for o, _ in found):
                    cand["orbit"] = next(i for i, (o, _) in enumerate(found)
                                         if orbit_distance(table, orb, o) < 1e-7)
                    continue
                found.append((orb, ci))
                cand["orbit"] = len(found) - 1
                ev["orbits"].append(dict(orb.to_json(), cluster=ci, jump=jump))
            ev["candidates"].append(cand)
    elliptic = [(o, ci) for o, ci in found if o.kind == "elliptic"]
    # independent evidence: regularity of the walkers' noiseless orbits
    m = min(s.digit_walkers, k.size)
    sel = np.linspace(0, k.size - 1, m).astype(np.int64) if m else np.zeros(0, np.int64)
    dig = birkhoff_digits(table, k[sel], np.clip(p[sel], -1 + 1e-12, 1 - 1e-12), s.digit_N) if m else np.zeros(0)
    ev["digits"] = dict(N=s.digit_N, median=float(np.median(dig)) if m else None,
                        regular_fraction=float(np.mean(dig >= DIGITS_REGULAR)) if m else None,
                        values=[round(float(x), 2) for x in dig])
    cc0 = c0_of(b) if b is not None and 0 <= b <= 1 else math.nan
    ev["c0"] = cc0
    ev["c_above_c0"] = bool(c is not None and c > cc0)
    ev["diametrical_fraction"] = diametrical_fraction(table, k, p)
    out = dict(b=b, c=c, island=False, period=None, code=None, trace=None, location=None)
    if elliptic:
        orb, ci = elliptic[0]  # from the largest cluster that has one
        ev["island"] = dict(orbit=orb.to_json(), cluster=ci, area=island_area(table, orb, s))
        ev["verdict"] = (f"island: elliptic period-{orb.period} orbit {orb.code}, trace {orb.trace:.6g}, "
                         f"found from cluster {ci} ({clusters[ci].size} walkers)")
        out.update(island=True, period=int(orb.period), code=orb.code, trace=float(orb.trace),
                   location=[[float(a), float(bb)] for a, bb in orb.points])
    else:
        fam = ev["diametrical_fraction"]
        ev["verdict"] = ("no island found; " + (
            f"c > c0(b) = {cc0:.4g}: {100 * fam:.0f}% of the walkers sit on the parabolic diametrical family"
            if ev["c_above_c0"] else f"c <= c0(b) = {cc0:.4g}: no diametrical family"))
    ev["analysis_seconds"] = time.perf_counter() - t0
    out["evidence"] = ev
    return out
