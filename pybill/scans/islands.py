"""Island detection for one table: is there an elliptic island, and what is
the evidence?

Pipeline (paper sec. 4.3; alpha = -1; defaults 4000 walkers x 500
collisions, the paper's 1000 x 2000 as ``PAPER_DETECT``):

1. LWD with alpha < 0 concentrates walkers where the tangent dynamics
   stretches least: in elliptic islands if there are any, else near the
   parabolic diametrical family (c > c0(b)) or in the stickiest chaos.
   (:func:`pybill.scans.lwd_source.lwd_walkers`; this module only analyses
   the final walkers.)
2. The final walkers are clustered (:mod:`pybill.scans.cluster`).
3. From each cluster centre the noiseless orbit is followed for
   ``max_period`` collisions; the near-returns d_n = |T^n x - x| (k wrapped,
   in units of (P, 2)) rank candidate periods n (smallest d_n first; the
   ``n_candidates`` best). Each candidate is refined by Newton with the exact
   Jacobian (at most ``newton_iter`` steps; a batch refiner, see below) from
   the centre and ``n_starts - 1`` more walkers of the cluster, reduced to its minimal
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

Batches (:func:`analyse_batch`): the noiseless orbits of steps 3, 4 and 6
(near-returns, area orbits, digit orbits) of many tables are computed by an
*orbit provider* ``orbits(tables, tix, k, p, n) -> (K, P)``, each (n + 1, M)
(start point first) -- the numpy reference map by default
(:func:`reference_orbits`, the tables of a batch iterated together by
:class:`pybill.dynamics.stack.TableStack`), or one eps = 0 engine launch per
batch (:func:`pybill.orbits.engine_orbits.engine_orbits`): two launches per
batch (near-returns + digits; area orbits of the island tables). The
analysis of the orbits is vectorised numpy. Newton runs on every candidate
of the batch at once through a *refiner* ``refine(tables, tix, k, p, n,
max_iter) -> (k, p, converged)``: :func:`reference_newton` (numpy, all
tables and periods of a batch in one vectorised pass, bit-identical to
:func:`pybill.orbits.newton.newton`) or
:func:`pybill.orbits.engine_newton.engine_newton` (eps = 0 launches with
tangent vectors, all tables together: one reused Population per period).
The minimal periods come from the orbit provider; the orbits through all
accepted Newton results of the batch are built in one vectorised call
(:func:`pybill.orbits.periodic.make_orbits`, the reference map: the
``make_orbit`` orbits, traces and codes bit for bit), and the diametrical
fractions of all tables in one map call. Only the bookkeeping (clusters,
deduplication of the orbits, the verdict sentence) loops over the tables.
"""
from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass

import numpy as np

from ..util.deprecation import renamed_kwargs
from ..dynamics.billiard_map import billiard_map
from ..dynamics.orbit import iterate
from ..geometry.squash import c0 as c0_of
from .cluster import cluster_walkers
from .detection import detection_limit, limit_sentence
from ..orbits.newton_multi import newton_multi
from ..dynamics.stack import stacks
from .regularity import DIGITS_REGULAR, birkhoff_digits
from ..errors import UserError

__all__ = ["DetectSettings", "PAPER_DETECT", "analyse_walkers", "analyse_batch", "reference_orbits", "reference_newton", "island_area",
           "diametrical_fraction", "certify_island", "certify_stored"]


@dataclass(frozen=True)
class DetectSettings:
    """Every parameter that can change a verdict (stored in the scan store).

    The defaults, 4000 walkers x 500 collisions, cost the same walker-collisions
    as the paper's 1000 x 2000 (``PAPER_DETECT``) and find the paper's smallest
    island, the period-18 one at (0.1, 6), with every seed (docs/scans.md, "Do
    verdicts depend on the seed?"; ``pybill.scans.detection`` gives the
    calibrated detection limit)."""
    walkers: int = 4000
    collisions: int = 500
    alpha: float = -1.0
    eps: float = 1e-3          # LWD noise: std eps on k and on p, per collision (docs/noise.md)
    clone_every: int = 10      # collisions between resamplings (tau; README.md)
    cells: int = 64            # clustering grid per axis
    min_cluster: int = 5       # smallest cluster kept (walkers)
    max_clusters: int = 6
    max_period: int = 20
    n_candidates: int = 3      # periods tried per cluster
    n_starts: int = 3          # Newton starts per (cluster, period)
    max_jump: float = 0.05     # max unit-square distance start -> refined orbit
    newton_iter: int = 12      # Newton steps (quadratic convergence: a start near an orbit needs < 8)
    digit_walkers: int = 16
    digit_N: int = 500
    area_orbits: int = 12
    area_rmax: float = 0.4
    area_N: int = 300

    def __post_init__(self):
        if not self.alpha < 0:
            raise UserError(f"island detection needs alpha < 0, got alpha={self.alpha}")
        for name in ("walkers", "collisions", "clone_every", "max_period", "cells", "digit_N", "area_N", "newton_iter"):
            if int(getattr(self, name)) < 1:
                raise UserError(f"{name} must be >= 1, got {getattr(self, name)}")
        if self.walkers < 2:
            raise UserError(f"walkers must be >= 2, got {self.walkers}")
        if self.eps < 0:
            raise UserError(f"eps must be >= 0, got {self.eps}")

    def to_dict(self):
        return asdict(self)


#: the paper's scan (sec. 4.3, fig:parameter_space): 1000 walkers x 2000 collisions
PAPER_DETECT = DetectSettings(walkers=1000, collisions=2000)


def _unit_dist(table, k1, p1, k0, p0):
    P = table.perimeter
    dk = (np.asarray(k1) - k0 + 0.5 * P) % P - 0.5 * P
    return np.hypot(dk / P, (np.asarray(p1) - p0) / 2.0)


class _Orbit:
    """Minimal stand-in for dynamics.Orbit (k, p: (n + 1, M))."""
    def __init__(self, k, p):
        self.k, self.p = k, p


def reference_orbits(tables, tix, k, p, n):
    """Orbit provider with the numpy reference map: noiseless orbits of n
    collisions from (k, p) (M,), walker j on tables[tix[j]]. Returns (K, P),
    each (n + 1, M), row 0 the start. The tables are iterated together
    (:class:`pybill.dynamics.stack.TableStack`: :func:`iterate`'s numbers bit
    for bit)."""
    tix = np.asarray(tix, np.int64)
    k = np.asarray(k, float); p = np.asarray(p, float)
    K = np.empty((n + 1, k.size)); Pp = np.empty((n + 1, k.size))
    for sel, tt, st in _by_stack(tables, tix):
        if st is None:
            orb = iterate(tables[tt], k[sel], p[sel], n)
            K[:, sel], Pp[:, sel] = orb.k, orb.p
        else:
            K[:, sel], Pp[:, sel] = st.orbits(tt, k[sel], p[sel], n)
    return K, Pp


def _by_stack(tables, tix):
    """Yield (sel, tt, stack): the points sel of the tables tix that share a
    TableStack (tt their tables in it), or (sel, t, None) for the points of a
    table that does not stack."""
    used = np.unique(tix)
    groups, rest = stacks([tables[t] for t in used])
    loc = np.searchsorted(used, tix)
    for ix, st in groups:
        sel = np.flatnonzero(np.isin(loc, ix))
        yield sel, np.searchsorted(ix, loc[sel]), st
    for i in rest:
        yield np.flatnonzero(loc == i), int(used[i]), None


def _minimal_periods(tables, tix, k, p, n, orbits, tol=1e-9):
    """Minimal periods (M,) of period-n points (k, p) (M,) (n (M,) ints),
    point j on tables[tix[j]], from one call of the orbit provider."""
    from ..orbits.periodic import wrap
    out = n.copy()
    if k.size == 0:
        return out
    K, Pp = orbits(tables, tix, k, p, int(n.max()))
    per = np.array([t.perimeter for t in tables])[tix]
    for q in range(int(n.max()), 0, -1):  # smallest divisor wins (written last)
        dk = np.abs(wrap(K[q] - K[0], per))
        ok = (n % q == 0) & (dk < tol) & (np.abs(Pp[q] - p) < tol)
        out[ok] = q
    return out


def reference_newton(tables, tix, k, p, n, max_iter: int = 30):
    """Batch refiner with the numpy reference: :func:`newton_multi`'s
    arithmetic, the tables of a TableStack refined together (bit for bit
    :func:`newton_multi` per table, hence :func:`pybill.orbits.newton.newton`).
    Returns (k, p, converged)."""
    tix = np.asarray(tix, np.int64)
    k = np.asarray(k, float).copy(); p = np.asarray(p, float).copy()
    n = np.asarray(n, np.int64)
    conv = np.zeros(k.size, bool)
    for sel, tt, st in _by_stack(tables, tix):
        if st is None:
            r = newton_multi(tables[tt], k[sel], p[sel], n[sel], max_iter=max_iter)
        else:
            r = _stack_newton(st, tt, k[sel], p[sel], n[sel], max_iter)
        k[sel], p[sel], conv[sel] = r.k, r.p, r.converged
    return k, p, conv


def _stack_newton(st, tt, k, p, n, max_iter, tol=1e-13):
    """newton_multi on the tables tt of TableStack st (one component each)."""
    from ..orbits.newton import newton_iterate
    per = st.perimeter[tt]

    def residual(idx, kk, pp):
        t, nn = tt[idx], n[idx]
        K0 = np.mod(kk, per[idx])
        Kc, Pc = K0.copy(), pp.copy()
        Kn, Pn = np.empty(idx.size), np.empty(idx.size)
        J = np.tile(np.eye(2), (idx.size, 1, 1))
        for i in range(int(nn.max())):
            live = i < nn
            s1 = st.billiard_map(t, Kc, Pc)
            J = np.where(live[:, None, None], st.birkhoff_jacobian(t, Kc, Pc, s1) @ J, J)
            Kc, Pc = s1.k, s1.p
            end = nn == i + 1
            Kn[end], Pn[end] = Kc[end], Pc[end]
        F = np.stack([st.kdiff(t, Kn, K0), Pn - pp], axis=1)
        return F, J - np.eye(2)

    return newton_iterate(residual, k, p, per, tol, max_iter)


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


def _diametrical_fractions(tables, walkers, p_tol=0.05):
    """diametrical_fraction of every table of a batch (walkers: G (k, p)
    pairs), the walkers of stackable tables mapped in one vectorised call."""
    out = np.zeros(len(tables))
    tix = np.concatenate([np.full(np.asarray(w[0]).size, g, np.int64) for g, w in enumerate(walkers)]) \
        if walkers else np.zeros(0, np.int64)
    k = np.concatenate([np.asarray(w[0], float) for w in walkers]) if walkers else np.zeros(0)
    p = np.concatenate([np.asarray(w[1], float) for w in walkers]) if walkers else np.zeros(0)
    for sel, tt, st in _by_stack(tables, tix):
        if st is None:
            out[tt] = diametrical_fraction(tables[tt], k[sel], p[sel])
            continue
        g = tix[sel]
        ib = np.array([t.labels.index("b") if "b" in t.labels else -1 for t in st.tables])[tt]
        idx, _ = st.local(tt, k[sel])
        step = st.billiard_map(tt, k[sel], p[sel])
        on = (idx == ib) & (np.abs(p[sel]) < p_tol) & (step.idx == ib) & (ib >= 0)
        for gg in np.unique(g):
            m = g == gg
            out[gg] = float(np.mean(on[m])) if "b" in tables[gg].labels else 0.0
    return out


def _area_starts(orbit, settings):
    n = settings.area_orbits
    k0, p0 = float(orbit.points[0, 0]), float(orbit.points[0, 1])
    r = settings.area_rmax * np.arange(1, n + 1) / n
    # go towards the side of p0 with more room
    sgn = -1.0 if p0 > 0 else 1.0
    pp = np.clip(p0 + sgn * r, -1 + 1e-12, 1 - 1e-12)
    return np.full(n, k0), pp, r


def _area_from_orbits(table, orbit, settings, K, Pp):
    """Area estimate from the area orbits K, Pp ((>= 2 area_N), area_orbits)."""
    kk, pp, r = _area_starts(orbit, settings)
    p0 = float(orbit.points[0, 1])
    N = settings.area_N
    dig = birkhoff_digits(table, kk, pp, N, orbit=_Orbit(K, Pp))
    n = settings.area_orbits
    reg = dig >= DIGITS_REGULAR
    m = int(np.argmin(reg)) if not np.all(reg) else n  # regular up to the first chaotic
    if m == 0:
        r_reg, area, cell = 0.0, 0.0, None
    else:
        r_reg = float(abs(pp[m - 1] - p0))
        P = table.perimeter
        # cell in Birkhoff units: r_reg / 8 in both k and p (at least 1e-4)
        cell = max(r_reg / 8.0, 1e-4)
        KK = np.mod(K[: 2 * N + 1, :m], P).ravel(); PP = Pp[: 2 * N + 1, :m].ravel()
        ik = np.floor(KK / cell).astype(np.int64); ip = np.floor((PP + 1) / cell).astype(np.int64)
        boxes = np.unique(ik * (int(2 / cell) + 2) + ip).size
        area = boxes * cell * cell
    return dict(area=float(area), fraction=float(area / (2 * table.perimeter)), r_regular=r_reg,
                digits=[round(float(d), 2) for d in dig], cell=cell, radii=[float(x) for x in r])


def island_area(table, orbit, settings: DetectSettings, orbits=None):
    """Area estimate of the island around an elliptic ``orbit`` (see module doc).

    orbits: orbit provider (default: the reference map). Returns dict(area
    (dk dp units), fraction (of 2P), r_regular (in p), digits (list per
    radius), cell, radii)."""
    kk, pp, _ = _area_starts(orbit, settings)
    K, Pp = (orbits or reference_orbits)([table], np.zeros(kk.size, np.int64), kk, pp, 2 * settings.area_N)
    return _area_from_orbits(table, orbit, settings, K, Pp)


def _prepare(table, k, p, s):
    """Clusters, Newton starts and digit walkers of one table."""
    k = np.mod(np.asarray(k, float), table.perimeter)
    p = np.asarray(p, float)
    clusters = cluster_walkers(k, p, table.perimeter, s.cells, s.min_cluster, s.max_clusters)
    starts = []
    for cl in clusters:
        mem = cl.members
        d_c = _unit_dist(table, k[mem], p[mem], *cl.centre)
        starts.append(mem[np.argsort(d_c, kind="stable")][: max(1, s.n_starts)])
    m = min(s.digit_walkers, k.size)
    sel = np.linspace(0, k.size - 1, m).astype(np.int64) if m else np.zeros(0, np.int64)
    return dict(k=k, p=p, clusters=clusters, starts=starts, digit_sel=sel)


def _plan(P, s, dn_list):
    """Newton candidates of one table: [(cluster, period, start indices)]."""
    plan = []
    for ci, st in enumerate(P["starts"]):
        dn = dn_list[ci]
        for n in (np.argsort(dn, kind="stable")[: s.n_candidates] + 1).tolist():
            plan.append((ci, int(n), st))
    return plan


def _newton_batch(tables, preps, plans, s, orbits, refine):
    """Refine every candidate of every table: one batch refiner call, one
    orbit-provider call for the minimal periods. Returns per table a dict
    (cluster, period) -> (k, p, ok, minimal period, jump)."""
    tix, sk, sp, nn = [], [], [], []
    for g, (P, plan) in enumerate(zip(preps, plans)):
        for _, n, st in plan:
            tix.append(np.full(st.size, g, np.int64)); nn.append(np.full(st.size, n, np.int64))
            sk.append(P["k"][st]); sp.append(P["p"][st])
    out = [dict() for _ in tables]
    if not tix:
        return out
    tix, nn = np.concatenate(tix), np.concatenate(nn)
    sk, sp = np.concatenate(sk), np.concatenate(sp)
    rk, rp, conv = refine(tables, tix, sk, np.clip(sp, -1 + 1e-12, 1 - 1e-12), nn, max_iter=s.newton_iter)
    per = np.array([t.perimeter for t in tables])[tix]
    dk = (rk - sk + 0.5 * per) % per - 0.5 * per
    jump = np.hypot(dk / per, (rp - sp) / 2.0)
    ok = conv & (jump <= s.max_jump)
    q = nn.copy()
    sel = np.flatnonzero(ok)
    q[sel] = _minimal_periods(tables, tix[sel], rk[sel], rp[sel], nn[sel], orbits)
    off = 0
    for g, plan in enumerate(plans):
        for ci, n, st in plan:
            sl = slice(off, off + st.size)
            out[g][(ci, n)] = (rk[sl], rp[sl], ok[sl], q[sl], jump[sl])
            off += st.size
    return out


def _build_orbits(tables, plans, newton_res):
    """The orbit through every accepted Newton result of every table of the
    batch, built in one :func:`pybill.orbits.periodic.make_orbits` call
    (make_orbit's orbits bit for bit): per table a dict (cluster, period,
    start) -> PeriodicOrbit."""
    from ..orbits.periodic import make_orbits
    keys, tix, ks, ps, qs = [], [], [], [], []
    for g, plan in enumerate(plans):
        for ci, n, _ in plan:
            rk, rp, ok, q, _ = newton_res[g][(ci, n)]
            for j in np.flatnonzero(ok):
                keys.append((g, ci, n, int(j))); tix.append(g)
                ks.append(rk[j]); ps.append(rp[j]); qs.append(q[j])
    orbs = make_orbits(tables, np.array(tix, np.int64), np.array(ks, float), np.array(ps, float),
                       np.array(qs, np.int64))
    out = [dict() for _ in tables]
    for (g, ci, n, j), o in zip(keys, orbs):
        out[g][(ci, n, j)] = o
    return out


def _assemble(table, plan, res, dn_list, built):
    """Candidates and orbits of one table from its Newton results and the
    orbits built from them (``built``: (cluster, period, start) -> orbit)."""
    from ..orbits.periodic import orbit_distance

    ev_c, ev_o, found = [], [], []
    for ci, n, st in plan:
        rk, rp, ok, q, jump = res[(ci, n)]
        cand = dict(cluster=ci, period=n, near_return=float(dn_list[ci][n - 1]), converged=0, orbit=None)
        for j in np.flatnonzero(ok):
            cand["converged"] += 1
            # a point within 1e-9 of a point of a known orbit of the same period
            # is that orbit (cheap test before building the orbit)
            hit = [i for i, (o, _) in enumerate(found) if o.period == q[j] and np.min(_unit_dist(
                table, o.points[:, 0], o.points[:, 1], rk[j], rp[j])) < 1e-9]
            if hit:
                cand["orbit"] = hit[0]
                continue
            orb = built[(ci, n, int(j))]
            same = [i for i, (o, _) in enumerate(found) if orbit_distance(table, orb, o) < 1e-7]
            if same:
                cand["orbit"] = same[0]
                continue
            found.append((orb, ci))
            cand["orbit"] = len(found) - 1
            ev_o.append(dict(orb.to_json(), cluster=ci, jump=float(jump[j])))
        ev_c.append(cand)
    return ev_c, ev_o, found


def analyse_batch(tables, walkers, settings: DetectSettings = DetectSettings(), lwd_infos=None, orbits=None,
                  refine=None, launches_done=None):
    """Verdicts for several tables from their final LWD walkers.

    tables: list of G Tables; walkers: list of G (k, p) pairs ((N_g,) each);
    lwd_infos: optional list of G dicts of LWD diagnostics; orbits: orbit
    provider (module doc; default the numpy reference map); refine: batch
    Newton ``refine(tables, tix, k, p, n, max_iter) -> (k, p, converged)``
    (default :func:`reference_newton`); launches_done: optional callable,
    called once the launch-heavy part is over (Newton and the minimal
    periods; what follows is host work and at most one more orbit-provider
    call), e.g. to let a pipelined scan start the next LWD on the device.
    Returns the list of G verdict dicts (module doc). A table's verdict does
    not depend on the other tables of the batch.
    """
    s = settings
    G = len(tables)
    orbits = orbits or reference_orbits
    refine = refine or reference_newton
    lwd_infos = lwd_infos or [None] * G
    t0 = time.perf_counter()
    preps = [_prepare(t, k, p, s) for t, (k, p) in zip(tables, walkers)]
    # launch 1: every cluster centre (near-returns) and every digit walker
    tix, ks, ps, slots = [], [], [], []
    off = 0
    for g, P in enumerate(preps):
        cen = np.array([st[0] for st in P["starts"]], np.int64)
        idx = np.concatenate([cen, P["digit_sel"]])
        slots.append((off, cen.size, P["digit_sel"].size))  # (offset, centres, digit walkers)
        off += idx.size
        ks.append(P["k"][idx]); ps.append(np.clip(P["p"][idx], -1 + 1e-12, 1 - 1e-12))
        tix.append(np.full(idx.size, g, np.int64))
    n1 = max(s.max_period, 2 * s.digit_N)
    K1, P1 = orbits(tables, np.concatenate(tix), np.concatenate(ks), np.concatenate(ps), n1)
    t_orb = time.perf_counter() - t0
    dns = []
    for g, (table, P) in enumerate(zip(tables, preps)):
        o, nc, nd = slots[g]
        c_sl = slice(o, o + nc)
        # the centres' near-returns: the centre's p is not clipped for d_n
        cen = [st[0] for st in P["starts"]]
        dn = _unit_dist(table, K1[1:s.max_period + 1, c_sl], P1[1:s.max_period + 1, c_sl], P["k"][cen], P["p"][cen])
        dns.append([dn[:, i] for i in range(nc)])
    plans = [_plan(P, s, dn) for P, dn in zip(preps, dns)]
    tn = time.perf_counter()
    newton_res = _newton_batch(tables, preps, plans, s, orbits, refine)
    t_orb += time.perf_counter() - tn
    if launches_done is not None:
        launches_done()
    tb = time.perf_counter()
    built = _build_orbits(tables, plans, newton_res)
    diam = _diametrical_fractions(tables, [(P["k"], P["p"]) for P in preps])
    t_orb += time.perf_counter() - tb
    out, area_jobs = [], []
    limit, limit_text = detection_limit(s), limit_sentence(s)  # (the batch's settings: one limit for all)
    for g, (table, P) in enumerate(zip(tables, preps)):
        tg = time.perf_counter()
        o, nc, nd = slots[g]
        d_sl = slice(o + nc, o + nc + nd)
        ev_c, ev_o, found = _assemble(table, plans[g], newton_res[g], dns[g], built[g])
        dig = birkhoff_digits(table, None, None, s.digit_N, orbit=_Orbit(K1[:, d_sl], P1[:, d_sl])) if nd \
            else np.zeros(0)
        ev = dict(lwd=dict(lwd_infos[g] or {}),
                  clusters=[dict(size=cl.size, centre=list(cl.centre), extent=list(cl.extent))
                            for cl in P["clusters"]],
                  candidates=ev_c, orbits=ev_o)
        ev["digits"] = dict(N=s.digit_N, median=float(np.median(dig)) if nd else None,
                            regular_fraction=float(np.mean(dig >= DIGITS_REGULAR)) if nd else None,
                            values=[round(float(x), 2) for x in dig])
        b, c = table.params.get("b"), table.params.get("c")
        cc0 = c0_of(b) if b is not None and 0 <= b <= 1 else math.nan
        ev["c0"] = cc0
        ev["c_above_c0"] = bool(c is not None and c > cc0)
        ev["diametrical_fraction"] = float(diam[g])
        res = dict(b=b, c=c, island=False, period=None, code=None, trace=None, location=None)
        elliptic = [(o_, ci) for o_, ci in found if o_.kind == "elliptic"]
        if elliptic:
            orb, ci = elliptic[0]  # from the largest cluster that has one
            ev["island"] = dict(orbit=orb.to_json(), cluster=ci, area=None)
            ev["verdict"] = (f"island: elliptic period-{orb.period} orbit {orb.code}, trace {orb.trace:.6g}, "
                             f"found from cluster {ci} ({P['clusters'][ci].size} walkers)")
            res.update(island=True, period=int(orb.period), code=orb.code, trace=float(orb.trace),
                       location=[[float(a), float(bb)] for a, bb in orb.points])
            area_jobs.append((g, orb))
        else:
            fam = ev["diametrical_fraction"]
            ev["verdict"] = ("no island found; " + (
                f"c > c0(b) = {cc0:.4g}: {100 * fam:.0f}% of the walkers sit on the parabolic diametrical family"
                if ev["c_above_c0"] else f"c <= c0(b) = {cc0:.4g}: no diametrical family")
                + "; " + limit_text)
            ev["detection_limit"] = dict(limit)
        res["evidence"] = ev
        ev["analysis_seconds"] = time.perf_counter() - tg + t_orb / G
        out.append(res)
    if area_jobs:  # launch 2: the area orbits of the island tables
        ta = time.perf_counter()
        st = [_area_starts(orb, s) for _, orb in area_jobs]
        tix = np.concatenate([np.full(a[0].size, g, np.int64) for (g, _), a in zip(area_jobs, st)])
        K2, P2 = orbits(tables, tix, np.concatenate([a[0] for a in st]), np.concatenate([a[1] for a in st]),
                        2 * s.area_N)
        o = 0
        for (g, orb), a in zip(area_jobs, st):
            m = a[0].size
            out[g]["evidence"]["island"]["area"] = _area_from_orbits(tables[g], orb, s, K2[:, o:o + m],
                                                                     P2[:, o:o + m])
            o += m
        dt = (time.perf_counter() - ta) / len(area_jobs)
        for g, _ in area_jobs:
            out[g]["evidence"]["analysis_seconds"] += dt
    return out


def analyse_walkers(table, k, p, settings: DetectSettings = DetectSettings(), lwd_info=None, orbits=None,
                    refine=None):
    """Verdict for one table from its final LWD walkers (k, p) (N,).

    lwd_info: optional dict of LWD diagnostics (Lambda, ess_min, ...) copied
    into the evidence; orbits: orbit provider (default the numpy reference
    map). Returns the verdict dict (see module doc).
    """
    return analyse_batch([table], [(k, p)], settings, [lwd_info], orbits, refine)[0]


def certify_island(verdict) -> dict:
    """The certificate (:func:`pybill.orbits.certify`, JSON dict) of an island
    verdict's elliptic orbit, rebuilt from its location (a verdict's, or a
    store row's ``evidence["island"]["orbit"]["points"]``) and period;
    b and c are read as the decimals they print as. A table the certifier
    does not handle (c = inf) gets certified False, failed "unsupported"."""
    from ..geometry.squash import squash
    from ..orbits.certify import certify
    from ..orbits.periodic import make_orbit

    b, c = float(verdict["b"]), float(verdict["c"])
    try:
        table = squash(b, c)
        loc = verdict.get("location") or verdict["evidence"]["island"]["orbit"]["points"]
        k, p = loc[0]
        return certify(table, make_orbit(table, float(k), float(p), int(verdict["period"]))).to_json()
    except ValueError as e:
        return dict(certified=False, period=verdict.get("period"), code=verdict.get("code"), failed="unsupported",
                    reason=f"unsupported: {e}")


@renamed_kwargs(progress_bar="progress")
def certify_stored(path, rows, progress=None) -> int:
    """Certify every island row of ``rows`` (store rows of ``path``) that has
    no certificate yet; store each under evidence["certificate"] (one
    transaction per 16 tables, so a killed run keeps the finished ones) and
    set it in ``rows`` too. Returns the number certified now."""
    from ..util.progress import progress as progress_bar
    from .store import add_evidence

    todo = [r for r in rows if r["island"] and "certificate" not in r["evidence"]]
    bar = progress_bar(total=len(todo), desc="certify", enabled=progress)
    for i in range(0, len(todo), 16):
        part = todo[i:i + 16]
        certs = [certify_island(r) for r in part]
        add_evidence(path, [(r["b"], r["c"], "certificate", ct) for r, ct in zip(part, certs)])
        for r, ct in zip(part, certs):
            r["evidence"]["certificate"] = ct
        bar.update(len(part))
    bar.close()
    return sum(bool(r["evidence"]["certificate"]["certified"]) for r in todo)
