/* walkers.cl -- the walker engine: advance a population, copy walkers.
 *
 * Build options (pybill/engine/programs.py):
 *   PYB_SINGLE, PYB_W (pyb_real.h); PYB_MAXP (pyb_geometry.h);
 *   PYB_TESTMAP 0 = billiards (default), 1 = cat, 2 = baker (pyb_testmaps.h);
 *   PYB_TANGENT 0/1 (tangent vectors and log-stretch), PYB_NOISE 0/1,
 *   PYB_HISTORY 0/1 (ring buffer of recorded phase points),
 *   PYB_GATHER 0/1 (advance starts with the copy of a resampling),
 *   PYB_FLIGHTS 0/1 (the flight lengths of each walker summed, in tlen),
 *   PYB_HOLES n (an open billiard: n hole segments, escape; 0 = closed).
 *
 * Walker state lives in structure-of-arrays buffers of npad = nvec * PYB_W
 * slots (the population is padded to a multiple of PYB_W):
 *   k, p   phase point (Birkhoff k, cos phi; for test maps x, y)
 *   v0, v1 unit tangent vector (dr, dv) in the orthogonal section
 *   tidx   table index (int), ids (ulong) stable walker id
 *   logA   log-stretch accumulated by this launch (added to the buffer)
 *   hk, hp history ring, row r at hk[r * hstride ...], hlen rows; hcol (int,
 *          npad) the ring column of each slot, -1: not recorded (all
 *          walkers: the identity, hstride = npad; a sample of S slots:
 *          columns 0 .. S - 1, hstride = S padded to PYB_W)
 */
#include "pyb_config.h" /* every build switch set (pybill.engine.config) */
#include "pyb_walker.h"
#include "pyb_collision.h" /* pyb_collision: one collision of a work item's walkers */
#if PYB_HOLES && defined(PYB_SPREAD)
/* [PYB_HOLES, PYB_SPREAD = s] the copies of a walker that a gather makes
 * (cloning: slot i whose parent is also slot i - 1's) have p moved by
 * s (2u - 1), u in [0, 1) a hash (splitmix64) of the fresh id id_base + i,
 * clamped into [-1, 1]: copies of a walker of a deterministic map would
 * stay one walker forever (pybill.open.clone_escape). The same bits in the
 * fused gather of advance and in copy_walkers. */
PYB_INLINE real pyb_spread(real p, ulong id)
{
    ulong z = id + 0x9E3779B97F4A7C15UL;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9UL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBUL;
    z = z ^ (z >> 31);
    const real u = (real)(z >> 11) * (real)(0x1.0p-53);
    const real q = p + (real)(PYB_SPREAD) * (RC(2.0) * u - RC(1.0));
    return q > RC(1.0) ? RC(1.0) : (q < RC(-1.0) ? RC(-1.0) : q);
}
#endif

/* One work item advances PYB_W consecutive walkers by nsteps collisions
 * (global collision numbers step0 .. step0 + nsteps - 1). Per collision:
 *   1. the billiard map (pyb_map.h) or the test map (pyb_testmaps.h);
 *   2. [PYB_TANGENT] the tangent map D of eq. (f:linstab), renormalised;
 *      |D v|^2 is multiplied into a mantissa m in [1/2, 1) whose binary
 *      exponent is moved into an integer each step (no log per step): at the
 *      end logA += (e log 2 + log m) / 2;
 *   3. [PYB_NOISE] k += eps g1 wrapped mod the perimeter, p += eps g2
 *      reflected into (-1, 1) (test maps: both wrapped mod 1), with
 *      (g1, g2) ~ N(0, 1) from Philox keyed by (seed, id, collision number
 *      >> 1), one Philox call per pair of collisions (pyb_rng.h); with
 *      PYB_TANGENT (billiards) the tangent vector is then re-expressed in
 *      the section of the kicked point (pyb_kick_tangent, pyb_map.h: the
 *      kick's Jacobian in (k, p) is 1) and its stretch enters logA too
 *      (docs/noise.md);
 *   4. [PYB_HISTORY] every hevery-th collision (global count) the phase point
 *      of slot i goes to history row ((count / hevery) - 1) mod hlen, column
 *      hcol[i] (nothing when hcol[i] < 0): one vector store when the work
 *      item's columns are PYB_W consecutive aligned ones (the identity map),
 *      else one store per recorded lane.
 * acc = 0: logA = this launch's log-stretch; acc = 1: added to logA (the
 * later launches of a split advance).
 * [PYB_GATHER] the resampling's copy fused into the first launch after it
 * (one launch per block instead of two): walker slot i starts as the old
 * walker src[i] -- phase point, tangent vector (ko, po, v0o, v1o) and table
 * index (tidx) -- with id id_base + i, or ids2[i] when keyed = 1 (uploaded
 * by the host); k, p, v0g, v1g are the new buffers, tidx2 and ids2 receive
 * the table index and id (keyed: ids2 holds it already). The same numbers as
 * copy_walkers below followed by a plain advance.
 * [PYB_FLIGHTS] tlen receives the summed flight lengths of the launch
 * (acc = 1: added), as logA its log-stretch.
 * [PYB_HOLES] an open billiard (pybill.geometry.holes): hseg holds n =
 * PYB_HOLES rows (piece j, s_lo, s_hi, hole) and a collision on piece j at
 * local s_lo <= s <= s_hi (before any noise kick) is an escape. A walker is
 * alive while esch < 0; at its escape esch = the hole, escn = the global
 * collision count n + 1 (the escape collision), and it stops: its k, p stay
 * at the escape point, esct (the flight time at unit speed from its start,
 * the flight into the hole included) stops growing. A work item whose
 * walkers have all escaped leaves the collision loop: escaped walkers cost
 * nothing. No host round trip: the host reads esch, escn, esct when it
 * wants them. Tangent vector and logA of an escaped walker are meaningless. */
__kernel void advance(__global real *k, __global real *p, __global real *v0g, __global real *v1g,
                      __global const int *tidx, __global const ulong *ids, __global real *logA,
                      __global const real *pk, __global const int *toff,
                      const uint nsteps, const ulong step0, const ulong seed, const real eps,
                      __global real *hk, __global real *hp, __global const int *hcol, const uint hstride,
                      const uint hlen, const uint hevery, const uint nvec, const uint acc
#if PYB_GATHER
                      , __global const long *src, __global const real *ko, __global const real *po,
                      __global const real *v0o, __global const real *v1o, __global int *tidx2,
                      __global ulong *ids2, const ulong id_base, const uint keyed
#endif
#if PYB_FLIGHTS
                      , __global real *tlen
#endif
#if PYB_HOLES
                      , __constant real *hseg, __global int *esch, __global ulong *escn, __global real *esct
#endif
                      )
{
    /* Padding work items (gid >= nvec: the global size rounded up to the
     * work group) run the steps on a fixed dummy walker -- phase point
     * (k, p) = (0, 0), tangent (1, 1)/sqrt 2, the table and id of slot 0
     * (read-only here) -- and store nothing: they touch no walker's memory
     * (no data race with slot 0's or the last walker's own work item), and
     * every work item of a sub-group still reaches the sub_group_any of
     * PYB_SGANY builds. */
    const uint gid = get_global_id(0);
    const int act = gid < nvec;
    const uint g = act ? gid : 0; /* index for the read-only tidx, ids */
    realv K = RC(0.0), Pp = RC(0.0);
#if PYB_GATHER
    /* lane l of this work item: slot i = g W + l, a copy of old walker src[i] */
    real kb[PYB_W], pb[PYB_W], ab[PYB_W], bb[PYB_W];
    ulong ib[PYB_W];
    int tix[PYB_W];
    for (int l = 0; l < PYB_W; l++) {
        const uint i = g * PYB_W + l;
        const long j = src[i];
        kb[l] = ko[j];
        pb[l] = po[j];
        ab[l] = v0o[j];
        bb[l] = v1o[j];
        tix[l] = tidx[j];
        ib[l] = keyed ? ids2[i] : id_base + i;
#if PYB_HOLES && defined(PYB_SPREAD)
        if (i > 0 && src[i - 1] == j)
            pb[l] = pyb_spread(pb[l], id_base + i);
#endif
        if (act) {
            tidx2[i] = tix[l];
            if (!keyed) /* (keyed: ids2 holds the id already; no store, so no
                         * race with the padding items reading slot 0's) */
                ids2[i] = ib[l];
        }
    }
    if (act) {
        K = VLOADR(0, kb);
        Pp = VLOADR(0, pb);
    }
#else
    if (act) {
        K = VLOADR(g, k);
        Pp = VLOADR(g, p);
    }
    int tix[PYB_W];
    for (int l = 0; l < PYB_W; l++) tix[l] = tidx[g * PYB_W + l];
#endif
#if PYB_TESTMAP == 0
    pieces pc;
    load_pieces(&pc, pk, toff, tix);
#endif
#if PYB_TANGENT
    realv V0 = RC(0.70710678118654752), V1 = RC(0.70710678118654752);
    if (act) {
#if PYB_GATHER
        V0 = VLOADR(0, ab);
        V1 = VLOADR(0, bb);
#else
        V0 = VLOADR(g, v0g);
        V1 = VLOADR(g, v1g);
#endif
    }
    realv m = RC(1.0);
    bitsv e = (bitsv)0;
#else
    realv V0 = RC(0.0), V1 = RC(0.0);
#endif
#if PYB_NOISE
#if PYB_GATHER
    ulongv id = VLOADUL(0, ib);
#else
    ulongv id = VLOADUL(g, ids);
#endif
#endif
#if PYB_FLIGHTS
    realv tl = RC(0.0); /* summed flight lengths (pyb_collision adds h.tau) */
#endif
#if PYB_HISTORY
    /* the history counters, kept incrementally (no 64-bit division per
     * collision): collision n is recorded when (n + 1) % hevery == 0, in row
     * ((n + 1) / hevery - 1) % hlen; hr = (n + 1) % hevery, hrow that row */
    uint hr = (uint)((step0 + 1) % hevery);
    uint hrow = (uint)((((step0 + 1) / hevery) + hlen - 1) % hlen);
    /* the ring columns of this work item's lanes (-1: not recorded; a
     * padding work item records nothing) */
    int hc[PYB_W];
    int hany = 0, hvec = act;
    for (int l = 0; l < PYB_W; l++) {
        hc[l] = act ? hcol[g * PYB_W + l] : -1;
        hany = hany | (hc[l] >= 0);
        hvec = hvec && hc[l] == hc[0] + l;
    }
    hvec = hvec && hc[0] >= 0 && hc[0] % PYB_W == 0;
    const uint hsv = hstride / PYB_W, hc0 = hvec ? (uint)hc[0] / PYB_W : 0;
#endif
#if PYB_HOLES
    /* each lane: alive, its flight time so far, the point it escaped at */
    real ab_[PYB_W];
    for (int l = 0; l < PYB_W; l++) ab_[l] = esch[g * PYB_W + l] < 0 ? RC(1.0) : RC(0.0);
    intv alive = VLOADR(0, ab_) > RC(0.5);
    realv T = RC(0.0);
    if (act) T = VLOADR(g, esct);
    realv ek = K, ep = Pp;
#endif
    pyb_walkers w; /* what a collision moves (pyb_collision.h) */
    w.K = K;
    w.Pp = Pp;
    w.V0 = V0;
    w.V1 = V1;
#if PYB_TANGENT
    w.m = m;
    w.e = e;
#endif
#if PYB_NOISE
    w.id = id;
#endif
#if PYB_FLIGHTS
    w.tl = tl;
#endif
    for (uint st = 0; st < nsteps; st++) {
        const ulong n = step0 + st;
#if PYB_HOLES
        if (!ANY(alive)) break;
#endif
        /* steps 1-3 below */
#if PYB_TESTMAP == 0
        const pyb_hit h = pyb_collision(&w, &pc, n, st, seed, eps);
#else
        pyb_collision(&w, pk, n, st, seed, eps);
#endif
        K = w.K;
        Pp = w.Pp;
#if PYB_HOLES
        {
            intv inh = (intv)(0);
            realv hid = RC(0.0);
            for (int q = 0; q < PYB_HOLES; q++) {
                intv mq = (h.j == (int)hseg[4 * q]) & (h.s >= hseg[4 * q + 1]) & (h.s <= hseg[4 * q + 2]);
                inh = inh | mq;
                hid = mq ? (realv)(hseg[4 * q + 3]) : hid;
            }
            T = alive ? T + h.tau : T;
            intv newly = alive & inh;
            if (ANY(newly)) { /* (rare: once per walker) */
                realv kx = pyb_k_of(&pc, h.j, h.s);
                ek = newly ? kx : ek;
                ep = newly ? h.p : ep;
                real nb[PYB_W], hb[PYB_W];
                VSTORER(newly ? (realv)(RC(1.0)) : (realv)(RC(0.0)), 0, nb);
                VSTORER(hid, 0, hb);
                if (act)
                    for (int l = 0; l < PYB_W; l++)
                        if (nb[l] != RC(0.0)) {
                            esch[g * PYB_W + l] = (int)hb[l];
                            escn[g * PYB_W + l] = n + 1;
                        }
                alive = alive & !inh;
            }
        }
#endif
#if PYB_HISTORY
        if (hany && hr == 0) {
            const ulong row = hrow;
            if (hvec) {
                VSTORER(K, row * hsv + hc0, hk);
                VSTORER(Pp, row * hsv + hc0, hp);
            } else {
                real kx[PYB_W], px[PYB_W];
                VSTORER(K, 0, kx);
                VSTORER(Pp, 0, px);
                for (int l = 0; l < PYB_W; l++)
                    if (hc[l] >= 0) {
                        hk[row * hstride + (uint)hc[l]] = kx[l];
                        hp[row * hstride + (uint)hc[l]] = px[l];
                    }
            }
        }
        if (++hr == hevery) { /* the next collision's counters */
            hr = 0;
            hrow = (hrow + 1 == hlen) ? 0 : hrow + 1;
        }
#endif
    }
    if (!act) return;
    V0 = w.V0;
    V1 = w.V1;
#if PYB_TANGENT
    m = w.m;
    e = w.e;
#endif
#if PYB_FLIGHTS
    tl = w.tl;
#endif
#if PYB_HOLES
    K = alive ? K : ek;
    Pp = alive ? Pp : ep;
    VSTORER(T, g, esct);
#endif
    VSTORER(K, g, k);
    VSTORER(Pp, g, p);
#if PYB_TANGENT
    VSTORER(V0, g, v0g);
    VSTORER(V1, g, v1g);
    realv la = RC(0.5) * (TO_REALV(e) * RC(0.69314718055994530942) + log(m));
    VSTORER(acc ? VLOADR(g, logA) + la : la, g, logA);
#endif
#if PYB_FLIGHTS
    VSTORER(acc ? VLOADR(g, tlen) + tl : tl, g, tlen);
#endif
}

/* One work item per slot i < n of the new buffers: the walker src[i] of the
 * old ones is copied into slot i -- phase point, tangent vector, table index
 * -- and its id is, by idmode:
 *   0  the fresh id id_base + i (a gather: Population._flush_gather; the
 *      history is not copied, the Population composes the gather indices
 *      when it is read, pybill/engine/history.py);
 *   1  its own, ids[src[i]] (the shadow population of the sampled walkers,
 *      pybill/engine/shadow.py, which then runs the same advance and follows
 *      the big population's walkers bit for bit);
 *   2  not written (the host uploads the ids). */
__kernel void copy_walkers(__global const long *src, const uint n,
                           __global const real *k, __global const real *p, __global const real *v0,
                           __global const real *v1, __global const int *tidx, __global const ulong *ids,
                           __global real *k2, __global real *p2, __global real *v02, __global real *v12,
                           __global int *tidx2, __global ulong *ids2, const ulong id_base, const uint idmode)
{
    const uint i = get_global_id(0);
    if (i >= n) return;
    const long j = src[i];
    k2[i] = k[j];
    p2[i] = p[j];
    v02[i] = v0[j];
    v12[i] = v1[j];
    tidx2[i] = tidx[j];
#if PYB_HOLES && defined(PYB_SPREAD)
    if (idmode == 0 && i > 0 && src[i - 1] == j)
        p2[i] = pyb_spread(p[j], id_base + i);
#endif
    if (idmode == 0) ids2[i] = id_base + i;
    else if (idmode == 1) ids2[i] = ids[j];
}
