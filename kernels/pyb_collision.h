/* pyb_collision.h -- one collision of the PYB_W walkers of a work item:
 * pyb_collision(&w, tables, n, st, seed, eps), an inline function over a
 * pyb_walkers struct, called in the collision loop of every kernel that
 * moves walkers (walkers.cl: advance; lwd.cl: lwd_blocks), so that they run
 * the same arithmetic, bit for bit. Its whole contract is its arguments:
 *   w      the walkers: phase point K, Pp (Birkhoff k, p = cos phi);
 *          tangent vector V0, V1 and log-stretch mantissa m, exponent e
 *          (PYB_TANGENT; PYB_MANTISSA of pyb_bits.h); their ids and the
 *          Philox words r0..r3 of the current pair of collisions
 *          (PYB_NOISE, pyb_rng.h); the summed flight lengths tl
 *          (PYB_FLIGHTS)
 *   tables the walkers' pieces (pyb_map.h; billiards) or the test map's
 *          parameters (PYB_TESTMAP)
 *   n, st  the global collision number and the step of this launch (st ==
 *          0: the Philox pair is computed first)
 *   seed, eps   the noise (PYB_NOISE)
 * Billiards return the hit (piece, local s, flight length, p before the
 * kick: open billiards test it for holes). Steps: 1. map, 2. tangent map
 * (eq. f:linstab) and stretch, 3. noise kick and the tangent vector's
 * transport through it (docs/noise.md). */
#ifndef PYB_COLLISION_H
#define PYB_COLLISION_H
#include "pyb_walker.h"

typedef struct {
    realv K, Pp;   /* phase point */
    realv V0, V1;  /* tangent vector (PYB_TANGENT; else unused) */
    realv m;       /* log-stretch mantissa in [1/2, 1) and binary exponent (PYB_TANGENT) */
    bitsv e;
#if PYB_NOISE
    ulongv id;     /* walker ids: the noise keys */
    uintv r0, r1, r2, r3; /* Philox words of collision pair n >> 1 */
#endif
#if PYB_FLIGHTS
    realv tl;      /* summed flight lengths */
#endif
} pyb_walkers;

#if PYB_TANGENT
/* m *= x, the exponent of the product moved into e (PYB_MANTISSA) */
PYB_INLINE void pyb_stretch(pyb_walkers *w, realv x)
{
    realv m = w->m;
    bitsv e = w->e;
    PYB_MANTISSA(x);
    w->m = m;
    w->e = e;
}
#endif

#if PYB_TESTMAP == 0
PYB_INLINE pyb_hit pyb_collision(pyb_walkers *w, const pieces *pc, const ulong n, const uint st,
                                 const ulong seed, const real eps)
{
    pyb_hit h;
#else
PYB_INLINE void pyb_collision(pyb_walkers *w, __global const real *pk, const ulong n, const uint st,
                              const ulong seed, const real eps)
{
#endif
#if PYB_TESTMAP == 0
    intv i0;
    realv s0;
    pyb_local(pc, w->K, &i0, &s0);
    h = pyb_map_step(pc, i0, s0, w->Pp);
#if PYB_FLIGHTS
    w->tl += h.tau;
#endif
#if PYB_TANGENT
    realv n2 = pyb_tangent_step(&w->V0, &w->V1, h.tau, h.kap, h.p);
#endif
    w->K = pyb_k_of(pc, h.j, h.s);
    w->Pp = h.p;
#else
    realv n2 = pyb_testmap_step(&w->K, &w->Pp, &w->V0, &w->V1, pk, PYB_TANGENT);
#endif
#if PYB_TANGENT
    pyb_stretch(w, n2);
#endif
#if PYB_NOISE
    /* one Philox call per pair of collisions (2m, 2m + 1): words r0, r1
     * for the even one, r2, r3 for the odd one; a launch starting at an
     * odd collision computes its pair first (the same bits as one launch) */
    if (st == 0 || (n & 1) == 0)
        pyb_philox_pair(seed, n >> 1, w->id, &w->r0, &w->r1, &w->r2, &w->r3);
    realv g1, g2;
    pyb_box_muller((n & 1) ? w->r2 : w->r0, (n & 1) ? w->r3 : w->r1, &g1, &g2);
#if PYB_TESTMAP == 0
    /* k += eps g1 wrapped around the boundary component of the piece
     * hit, [c0, c1) (one component: [0, P), k mod P); p += eps g2
     * folded (triangle wave) into [-1, 1] */
    realv cK0, cK1, cKP, cKI;
    pyb_component(pc, h.j, &cK0, &cK1, &cKP, &cKI);
    realv K = w->K + eps * g1;
    K = (K < cK0) ? K + cKP : K;
    K = (K >= cK1) ? K - cKP : K;
    intv far = (K < cK0) | (K >= cK1);
    if (ANY(far)) { /* kicks beyond one component's length (only those lanes change) */
        realv D = K - cK0;
        realv Dr = D - cKP * floor(D * cKI);
        Dr = (Dr < RC(0.0)) ? Dr + cKP : Dr;
        Dr = (Dr >= cKP) ? Dr - cKP : Dr;
        K = far ? cK0 + Dr : K;
    }
    realv q = w->Pp + eps * g2;
    intv out = VABS(q) > RC(1.0);
    realv fs = RC(1.0); /* dp''/dp': -1 where the fold reflected p */
    if (ANY(out)) {
        realv r = q + RC(1.0);
        r = r - RC(4.0) * floor(RC(0.25) * r);
        intv up = r <= RC(2.0);
        realv f = up ? r - RC(1.0) : RC(3.0) - r;
        q = out ? f : q;
        fs = (out & !up) ? RC(-1.0) : fs;
    }
    const realv Pp = VCLAMP(q, -P_MAX, P_MAX);
    w->K = K;
    w->Pp = Pp;
#if PYB_TANGENT
    /* the tangent vector re-expressed at the kicked point (pyb_map.h:
     * pyb_kick_tangent), with the curvature of the piece the kicked k
     * lies on: piece h.j unless the kick crossed a joint (then as
     * pyb_local) */
    {
        realv off = K - PSEL(pc, start, h.j);
        off = (off < RC(0.0)) ? off + pc->P : off;
        intv moved = !(off < PSEL(pc, L, h.j));
        realv kap2 = h.kap;
        if (ANY(moved)) {
            intv i1;
            realv s1;
            pyb_local(pc, K, &i1, &s1);
            kap2 = moved ? PSEL(pc, kap, i1) : kap2;
        }
        realv nk = pyb_kick_tangent(&w->V0, &w->V1, h.kap, h.p, kap2, w->Pp, fs);
        pyb_stretch(w, nk);
    }
#endif
#else
    realv K = w->K + eps * g1, Pp = w->Pp + eps * g2;
    if (ANY((K < RC(0.0)) | (K >= RC(1.0)) | (Pp < RC(0.0)) | (Pp >= RC(1.0)))) {
        K = K - floor(K);
        Pp = Pp - floor(Pp);
    }
    w->K = (K >= RC(1.0)) ? K - RC(1.0) : K; /* rounding of K - floor(K) */
    w->Pp = (Pp >= RC(1.0)) ? Pp - RC(1.0) : Pp;
#endif
#endif
#if PYB_TESTMAP == 0
    return h;
#endif
}
#endif
