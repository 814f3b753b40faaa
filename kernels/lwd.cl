/* lwd.cl -- Lyapunov-weighted dynamics on the device: the cloning weights
 * of a block (lwd_weights), and whole blocks -- advance, weights,
 * systematic resampling, copies -- for populations whose groups each fit one
 * work group (lwd_blocks), many blocks per launch.
 *
 * The arithmetic is that of the numpy path, bit for bit (pybill/lwd/
 * resample.py, Resampler): the same collision code (pyb_collision.h, as in
 * walkers.cl), the same weights (pyb_weights.h: wexp), sequential
 * cumulative sums in walker order, fixed-point square sums, the same floors.
 * Build options: those of walkers.cl (PYB_W, PYB_TANGENT = 1, PYB_NOISE,
 * PYB_HISTORY, PYB_TESTMAP, table layout); double precision weights.
 */
#include "pyb_walker.h"
#include "pyb_weights.h"

/* Sizes set by the host (pybill/engine/lwd_kernels.py), one definition:
 * PYB_CH walkers per work item of lwd_weights, lwd_extremes, lwd_parents,
 * lwd_ancestry (WCHUNK); PYB_CSB walkers per block of the cumulative weights
 * (resample.CUMSUM_BLOCK); PYB_LWD_MAXL the largest work group of lwd_blocks
 * (MAX_LOCAL: its local reduction arrays). */
#if !defined(PYB_CH) || !defined(PYB_CSB) || !defined(PYB_LWD_MAXL)
#error "build lwd.cl through pybill.engine.lwd_kernels (PYB_CH, PYB_CSB, PYB_LWD_MAXL)"
#endif

/* double lanes of a work item (the weights are double in either precision) */
#if PYB_W == 8
typedef double8 dblv;
typedef long8 lngv;
#define PYB_WEXPV pyb_wexp8
#define TO_DBLV(x) convert_double8(x)
#define TO_LNGV(x) convert_long8(x)
#define VSTORED(v, p) vstore8((v), 0, (p))
#define VLOADD(p) vload8(0, (p))
#define LANESUM(v) ((v).s0 + (v).s1 + (v).s2 + (v).s3 + (v).s4 + (v).s5 + (v).s6 + (v).s7)
#define PYB_MX(a, b) ((a) > (b) ? (a) : (b))
#define PYB_MN(a, b) ((a) < (b) ? (a) : (b))
#define LANEMAX(v) PYB_MX(PYB_MX(PYB_MX((v).s0, (v).s1), PYB_MX((v).s2, (v).s3)), \
                          PYB_MX(PYB_MX((v).s4, (v).s5), PYB_MX((v).s6, (v).s7)))
#define LANEMIN(v) PYB_MN(PYB_MN(PYB_MN((v).s0, (v).s1), PYB_MN((v).s2, (v).s3)), \
                          PYB_MN(PYB_MN((v).s4, (v).s5), PYB_MN((v).s6, (v).s7)))
#else
typedef double dblv;
typedef long lngv;
#define PYB_WEXPV pyb_wexp
#define TO_DBLV(x) ((double)(x))
#define TO_LNGV(x) ((long)(x))
#define VSTORED(v, p) (*(p) = (v))
#define VLOADD(p) (*(p))
#define LANESUM(v) (v)
#define LANEMAX(v) (v)
#define LANEMIN(v) (v)
#endif

/* One work item per chunk of PYB_CH consecutive walkers of one group (item
 * = g cpi + c: group g, chunk c, walkers c PYB_CH .. of the group; PYB_W
 * lanes at a time; no barriers): the log-weight x = alpha_g logA (as the
 * host computes it), the weight w = wexp(x - mx_g) (mx_g: the group's
 * maximum of x) and the chunk's fixed-point square sum of floor(w^2 2^K)
 * (scale = 2^K; integers: the same in any order). */
__kernel void lwd_weights(__global const real *logA, __global const double *alpha, __global const double *mx,
                          __global double *w, __global long *qpart, const uint n, const uint cpi,
                          const double scale)
{
#pragma OPENCL FP_CONTRACT OFF
    const uint it = get_global_id(0);
    const uint g = it / cpi, c = it % cpi; /* (global size: exactly G cpi) */
    const ulong base = (ulong)g * n;
    const double a = alpha[g], m = mx[g];
    long q = 0;
    for (uint j0 = c * PYB_CH; j0 < (c + 1) * PYB_CH && j0 < n; j0 += PYB_W) {
        if (j0 + PYB_W <= n) { /* all lanes in the group */
            const dblv wv = PYB_WEXPV(a * TO_DBLV(VLOADR(0, logA + base + j0)) - m);
            VSTORED(wv, w + base + j0);
            const lngv qv = TO_LNGV((wv * wv) * scale);
            q += LANESUM(qv);
        } else {
            for (uint j = j0; j < n; j++) {
                const double wi = pyb_wexp(a * (double)logA[base + j] - m);
                w[base + j] = wi;
                q += (long)((wi * wi) * scale);
            }
        }
    }
    qpart[it] = q;
}

/* ---------------------------------------------------------------------
 * The resampling of one large group on the device (the block-by-block path,
 * one group of n walkers): the numbers of Resampler._one_group, bit for bit.
 * lwd_extremes -> lwd_stats (max, min) -> lwd_weights (mx from stats) ->
 * lwd_cumsum -> lwd_offsets -> lwd_floors -> lwd_parents; the host reads
 * the small stats and counts, then the parents. stats: [mx, mn, s1, sc, Q]
 * (Q as the bits of a long).
 * --------------------------------------------------------------------- */

/* One work item per chunk of PYB_CH walkers (as lwd_weights, one group):
 * the largest and smallest x = alpha logA of the chunk. Compares, not
 * fmax/fmin (no NaN here; the same values). */
__kernel void lwd_extremes(__global const real *logA, const double alpha, __global double *hi,
                           __global double *lo, const uint n)
{
    const uint c = get_global_id(0);
    if (c * PYB_CH >= n) return;
    dblv hv = (dblv)(-INFINITY), lv = (dblv)(INFINITY);
    double h = -INFINITY, l = INFINITY;
    for (uint j0 = c * PYB_CH; j0 < (c + 1) * PYB_CH && j0 < n; j0 += PYB_W) {
        if (j0 + PYB_W <= n) { /* lane-wise */
            const dblv x = alpha * TO_DBLV(VLOADR(0, logA + j0));
            hv = x > hv ? x : hv;
            lv = x < lv ? x : lv;
        } else {
            for (uint j = j0; j < n; j++) {
                const double x = alpha * (double)logA[j];
                h = x > h ? x : h;
                l = x < l ? x : l;
            }
        }
    }
    const double xh = LANEMAX(hv), xl = LANEMIN(lv);
    hi[c] = xh > h ? xh : h;
    lo[c] = xl < l ? xl : l;
}

/* One work item: the extremes of the nparts chunks into stats[0], [1]. */
__kernel void lwd_stats(__global const double *hi, __global const double *lo, const uint nparts,
                        __global double *stats)
{
    double h = hi[0], l = lo[0];
    for (uint k = 1; k < nparts; k++) {
        h = hi[k] > h ? hi[k] : h;
        l = lo[k] < l ? lo[k] : l;
    }
    stats[0] = h;
    stats[1] = l;
}

/* One work item per block of PYB_CSB walkers (resample.CUMSUM_BLOCK): the
 * sequential cumulative sums c_i = c_(i-1) + w_i within the block, and the
 * block's total. */
__kernel void lwd_cumsum(__global const double *w, __global double *c, __global double *tot, const uint n)
{
#pragma OPENCL FP_CONTRACT OFF
    const uint b = get_global_id(0);
    const uint lo = b * PYB_CSB, hi = min(lo + PYB_CSB, n);
    double s = 0.0;
    for (uint i = lo; i < hi; i++) {
        s += w[i];
        c[i] = s;
    }
    tot[b] = s;
}

/* One work item: the offsets off_b = off_(b-1) + tot_(b-1) (sequential),
 * s1 = C_last, the fixed-point square sum Q of the nq parts, and the scale
 * sc = n / s1 (one ulp lower when s1 sc > n) into stats[2..4]. */
__kernel void lwd_offsets(__global const double *tot, __global double *off, const uint nb,
                          __global const long *qpart, const uint nq, __global double *stats, const uint n)
{
#pragma OPENCL FP_CONTRACT OFF
    double o = 0.0;
    off[0] = 0.0;
    for (uint b = 1; b < nb; b++) {
        o += tot[b - 1];
        off[b] = o;
    }
    const double s1 = nb > 1 ? tot[nb - 1] + o : tot[0];
    long q = 0;
    for (uint k = 0; k < nq; k++) q += qpart[k];
    double sc = (double)n / s1;
    if (s1 * sc > (double)n) sc = nextafter(sc, 0.0);
    stats[2] = s1;
    stats[3] = sc;
    stats[4] = as_double(q);
}

/* One work item per walker: E_i = floor(C_i sc + u), C_i = c_i + off of its
 * block (block 0: c_i), E_last = n. */
__kernel void lwd_floors(__global const double *c, __global const double *off, __global const double *stats,
                         const double u, __global uint *E, const uint n)
{
#pragma OPENCL FP_CONTRACT OFF
    const uint i = get_global_id(0);
    if (i >= n) return;
    const uint b = i / PYB_CSB;
    const double C = b ? c[i] + off[b] : c[i];
    E[i] = (i + 1 == n) ? n : (uint)((C * stats[3]) + u);
}

/* One work item per chunk of PYB_CH walkers: walker i is the parent of the
 * children E_(i-1) .. E_i - 1 (src[j] = i); per chunk the number of walkers
 * without exactly one child (0 everywhere: the identity). */
__kernel void lwd_parents(__global const uint *E, __global long *src, __global int *nonone, const uint n)
{
    const uint c = get_global_id(0);
    const uint lo = c * PYB_CH, hi = min(lo + PYB_CH, n);
    if (lo >= n) return;
    int bad = 0;
    uint e0 = lo ? E[lo - 1] : 0;
    for (uint i = lo; i < hi; i++) {
        const uint e1 = E[i];
        for (uint j = e0; j < e1; j++) src[j] = (long)i;
        bad += e1 - e0 != 1;
        e0 = e1;
    }
    nonone[c] = bad;
}

/* One work item per chunk of PYB_CH children: their ancestors
 * anc2[j] = anc[src[j]], and the chunk's number of j with anc2[j] !=
 * anc2[j - 1] (from anc and src, not from another item's output): with
 * sorted ancestors, the distinct ones are 1 + the sum over the chunks. */
__kernel void lwd_ancestry(__global const long *src, __global const int *anc, __global int *anc2,
                           __global int *steps, const uint n)
{
    const uint c = get_global_id(0);
    const uint lo = c * PYB_CH, hi = min(lo + PYB_CH, n);
    if (lo >= n) return;
    int d = 0;
    int prev = lo ? anc[src[lo - 1]] : 0;
    for (uint j = lo; j < hi; j++) {
        const int a = anc[src[j]];
        anc2[j] = a;
        d += j && a != prev;
        prev = a;
    }
    steps[c] = d;
}

/* The resampling of one group by one work item (lwd_blocks, local id 0),
 * as Resampler (resample.py): cumulative weights in place of the weights
 * in x[0..n), the fixed-point square sum, the floors E_i = floor(C_i sc + u)
 * and the parents src[j] = #{i: E_i <= j}. Returns 1 when every walker has
 * one child (the identity). */
inline int pyb_systematic(__global double *x, __global int *src, const uint n, const double u,
                          const double scale, double *s1, long *Q)
{
#pragma OPENCL FP_CONTRACT OFF
    double c = 0.0;
    long q = 0;
    for (uint i = 0; i < n; i++) {
        const double wi = x[i];
        q += (long)((wi * wi) * scale);
        c += wi;
        x[i] = c;
    }
    *s1 = c;
    *Q = q;
    double sc = (double)n / c;
    if (c * sc > (double)n) sc = nextafter(sc, 0.0);
    int ident = 1;
    uint e0 = 0;
    for (uint i = 0; i < n; i++) {
        const uint e1 = (i + 1 == n) ? n : (uint)((x[i] * sc) + u);
        for (uint j = e0; j < e1; j++) src[j] = (int)i;
        ident &= (e1 - e0 == 1);
        e0 = e1;
    }
    return ident;
}


/* Whole LWD blocks. One work group per group g of nw walkers (slots g nw ..
 * g nw + nw - 1); a work item advances lanes of PYB_W consecutive walkers of
 * its group (vector chunks lid, lid + L, ...). Per block b:
 *   1. every walker advances tau collisions (pyb_collision.h; history ring
 *      row n % hlen at hk[row * hstride + slot]); x = alpha_g logA;
 *   2. the maximum and minimum of x (all: a local reduction); all equal:
 *      the identity;
 *   3. all: x = wexp(x - max) (in place);
 *   4. local id 0: pyb_systematic with the block's uniform U[b, g];
 *   5. unless the identity: slot j becomes a copy of walker src[j] (set A
 *      into set B or back: the sets alternate), with the fresh id
 *      keyhi_g | (ctr_g + j) and its parent's ancestor; ctr_g += nw.
 * Records per block and group: rec (mx, s1), recq (Q), reci (flags: 1 all
 * equal, 2 identity; ancestors: distinct values of anc, which stay sorted).
 * At the end the walkers are back in set A. */
__kernel void lwd_blocks(__global real *ka, __global real *pa, __global real *v0a, __global real *v1a,
                         __global int *ta, __global ulong *ia, __global int *aa,
                         __global real *kb, __global real *pb, __global real *v0b, __global real *v1b,
                         __global int *tb, __global ulong *ib, __global int *ab,
                         __global const real *pk, __global const int *toff,
                         __global double *xg, __global int *srcg, __global const double *U,
                         __global const double *alpha, __global double *rec, __global long *recq,
                         __global int *reci, __global ulong *ctr, __global const ulong *keyhi,
                         __global real *hk, __global real *hp, const uint hlen, const uint hstride,
                         const uint nw, const uint G, const uint nblocks, const uint tau, const ulong step0,
                         const ulong seed, const real eps, const double scale)
{
    const uint g = get_group_id(0), lid = get_local_id(0), L = get_local_size(0);
    const uint base = g * nw;
    const uint nch = (nw + PYB_W - 1) / PYB_W;
    const uint rounds = (nch + L - 1) / L;
    __global double *x = xg + base;
    __global int *src = srcg + base;
    __local double lmx, lhi[PYB_LWD_MAXL], llo[PYB_LWD_MAXL];
    __local int lflag, lanc;
    const double a = alpha[g];
    if (lid == 0) { /* ancestors at the start */
        int d = 1;
        for (uint j = 1; j < nw; j++) d += aa[base + j] != aa[base + j - 1];
        lanc = d;
    }
    int par = 0; /* 0: the walkers are in set A, 1: in set B */
    for (uint b = 0; b < nblocks; b++) {
        __global real *K0 = par ? kb : ka, *P0 = par ? pb : pa, *A0 = par ? v0b : v0a, *B0 = par ? v1b : v1a;
        __global int *T0 = par ? tb : ta, *N0 = par ? ab : aa;
        __global ulong *I0 = par ? ib : ia;
        const ulong step = step0 + (ulong)b * tau;
        /* 1. advance (uniform control flow: every work item the same rounds) */
        for (uint rd = 0; rd < rounds; rd++) {
            const uint c = rd * L + lid;
            real kl[PYB_W], pl[PYB_W], al[PYB_W], bl[PYB_W];
            ulong il[PYB_W];
            int tix[PYB_W];
            for (int l = 0; l < PYB_W; l++) {
                const uint j = c * PYB_W + l;
                const int ok = j < nw; /* (other lanes: a dummy walker, nothing stored) */
                kl[l] = ok ? K0[base + j] : RC(0.0);
                pl[l] = ok ? P0[base + j] : RC(0.0);
                al[l] = ok ? A0[base + j] : RC(0.70710678118654752);
                bl[l] = ok ? B0[base + j] : RC(0.70710678118654752);
                il[l] = ok ? I0[base + j] : 0;
                tix[l] = T0[base + (ok ? j : 0)];
            }
            realv K = VLOADR(0, kl), Pp = VLOADR(0, pl), V0 = VLOADR(0, al), V1 = VLOADR(0, bl);
#if PYB_TESTMAP == 0
            pieces pc;
            load_pieces(&pc, pk, toff, tix);
#endif
            realv m = RC(1.0);
            bitsv e = (bitsv)0;
#if PYB_NOISE
            ulongv id = VLOADUL(0, il);
            uintv r0, r1, r2, r3;
#endif
            for (uint st = 0; st < tau; st++) {
                const ulong n = step + st;
#include "pyb_collision.h"
#if PYB_HISTORY
                VSTORER(K, 0, kl);
                VSTORER(Pp, 0, pl);
                const ulong row = n % hlen;
                for (int l = 0; l < PYB_W; l++) {
                    const uint j = c * PYB_W + l;
                    if (j < nw) {
                        hk[row * hstride + base + j] = kl[l];
                        hp[row * hstride + base + j] = pl[l];
                    }
                }
#endif
            }
            realv la = RC(0.5) * (TO_REALV(e) * RC(0.69314718055994530942) + log(m));
            VSTORER(K, 0, kl);
            VSTORER(Pp, 0, pl);
            VSTORER(V0, 0, al);
            VSTORER(V1, 0, bl);
            real ll[PYB_W];
            VSTORER(la, 0, ll);
            for (int l = 0; l < PYB_W; l++) {
                const uint j = c * PYB_W + l;
                if (j < nw) {
                    K0[base + j] = kl[l];
                    P0[base + j] = pl[l];
                    A0[base + j] = al[l];
                    B0[base + j] = bl[l];
                    x[j] = a * (double)ll[l];
                }
            }
        }
        barrier(CLK_GLOBAL_MEM_FENCE | CLK_LOCAL_MEM_FENCE);
        /* 2. maximum and minimum (exact in any order) */
        {
            double mx = x[0], mn = x[0];
            for (uint j = lid; j < nw; j += L) {
                mx = fmax(mx, x[j]);
                mn = fmin(mn, x[j]);
            }
            lhi[lid] = mx;
            llo[lid] = mn;
        }
        barrier(CLK_LOCAL_MEM_FENCE);
        if (lid == 0) {
            double mx = lhi[0], mn = llo[0];
            for (uint l = 1; l < L; l++) {
                mx = fmax(mx, lhi[l]);
                mn = fmin(mn, llo[l]);
            }
            lmx = mx;
            lflag = mn == mx;
            rec[2 * (b * G + g)] = mx;
        }
        barrier(CLK_GLOBAL_MEM_FENCE | CLK_LOCAL_MEM_FENCE);
        int flags = lflag;
        if (!flags) {
            /* 3. the weights */
            const double mx = lmx;
            for (uint c = lid; c < nch; c += L) { /* PYB_W lanes at a time */
                const uint j0 = c * PYB_W;
                if (j0 + PYB_W <= nw) {
                    VSTORED(PYB_WEXPV(VLOADD(x + j0) - mx), x + j0);
                } else {
                    for (uint j = j0; j < nw; j++) x[j] = pyb_wexp(x[j] - mx);
                }
            }
            barrier(CLK_GLOBAL_MEM_FENCE | CLK_LOCAL_MEM_FENCE);
            /* 4. the resampling */
            if (lid == 0) {
                double s1;
                long q;
                const int ident = pyb_systematic(x, src, nw, U[b * G + g], scale, &s1, &q);
                rec[2 * (b * G + g) + 1] = s1;
                recq[b * G + g] = q;
                lflag = ident ? 2 : 0;
            }
            barrier(CLK_GLOBAL_MEM_FENCE | CLK_LOCAL_MEM_FENCE);
            flags = lflag;
        } else if (lid == 0) {
            rec[2 * (b * G + g) + 1] = (double)nw;
            recq[b * G + g] = 0;
        }
        if (!flags) {
            /* 5. the copies, into the other set */
            __global real *K1 = par ? ka : kb, *P1 = par ? pa : pb, *A1 = par ? v0a : v0b, *B1 = par ? v1a : v1b;
            __global int *T1 = par ? ta : tb, *N1 = par ? aa : ab;
            __global ulong *I1 = par ? ia : ib;
            const ulong c0 = ctr[g], hi = keyhi[g];
            for (uint j = lid; j < nw; j += L) {
                const uint s = base + src[j];
                K1[base + j] = K0[s];
                P1[base + j] = P0[s];
                A1[base + j] = A0[s];
                B1[base + j] = B0[s];
                T1[base + j] = T0[s];
                N1[base + j] = N0[s];
                I1[base + j] = hi | (c0 + j);
            }
            barrier(CLK_GLOBAL_MEM_FENCE | CLK_LOCAL_MEM_FENCE);
            if (lid == 0) ctr[g] = c0 + nw;
            if (lid == 0) { /* the ancestors: distinct values, sorted (a work-group
                             * reduction here was miscompiled by PoCL 3.0) */
                int d = 1;
                for (uint j = 1; j < nw; j++) d += N1[base + j] != N1[base + j - 1];
                lanc = d;
            }
            par ^= 1;
        }
        if (lid == 0) {
            reci[2 * (b * G + g)] = flags == 0 ? 0 : (flags == 2 ? 2 : 3);
            reci[2 * (b * G + g) + 1] = lanc;
        }
        barrier(CLK_GLOBAL_MEM_FENCE | CLK_LOCAL_MEM_FENCE);
    }
    if (par) { /* back into set A */
        for (uint j = lid; j < nw; j += L) {
            ka[base + j] = kb[base + j];
            pa[base + j] = pb[base + j];
            v0a[base + j] = v0b[base + j];
            v1a[base + j] = v1b[base + j];
            ta[base + j] = tb[base + j];
            ia[base + j] = ib[base + j];
            aa[base + j] = ab[base + j];
        }
    }
}
