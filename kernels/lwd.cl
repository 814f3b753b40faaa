/* lwd.cl -- Lyapunov-weighted dynamics on the device: the cloning weights
 * of a block (lwd_weights), and whole blocks -- advance, weights,
 * systematic resampling, copies -- for populations whose groups each fit one
 * work group (lwd_blocks), many blocks per launch.
 *
 * The arithmetic is that of the numpy path, bit for bit (pybill/lwd/
 * resample.py, Resampler): the same collision code (pyb_collision.h, as in
 * walkers.cl), the same weights (pyb_weights.h: wexp), fixed-point weights
 * and their integer prefix sums (pyb_resample.h: exact in any order, so a
 * parallel scan), fixed-point square sums, the same floors.
 * Build options: those of walkers.cl (PYB_W, PYB_TANGENT = 1, PYB_NOISE,
 * PYB_HISTORY, PYB_TESTMAP, table layout); double precision weights.
 */
#include "pyb_config.h"
#include "pyb_walker.h"
#include "pyb_collision.h"
#include "pyb_weights.h"
#include "pyb_resample.h"

/* Sizes set by the host (pybill/lwd/device.py), one definition:
 * PYB_CH walkers per work item of lwd_weights, lwd_extremes, lwd_resample,
 * lwd_ancestry (WCHUNK); PYB_LWD_MAXL the largest work group of lwd_blocks
 * (MAX_LOCAL: its local scan arrays). */
#if !defined(PYB_CH) || !defined(PYB_LWD_MAXL)
#error "build lwd.cl through pybill.lwd.device (PYB_CH, PYB_LWD_MAXL)"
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
 * maximum of x), the chunk's sum of the fixed-point weights floor(w 2^K)
 * (wpart) and its fixed-point square sum of floor(w^2 2^K) (qpart; scale =
 * 2^K; integers: the same in any order). */
__kernel void lwd_weights(__global const real *logA, __global const double *alpha, __global const double *mx,
                          __global double *w, __global long *wpart, __global long *qpart, const uint n,
                          const uint cpi, const double scale)
{
#pragma OPENCL FP_CONTRACT OFF
    const uint it = get_global_id(0);
    const uint g = it / cpi, c = it % cpi; /* (global size: exactly G cpi) */
    const ulong base = (ulong)g * n;
    const double a = alpha[g], m = mx[g];
    long q = 0, s = 0;
    for (uint j0 = c * PYB_CH; j0 < (c + 1) * PYB_CH && j0 < n; j0 += PYB_W) {
        if (j0 + PYB_W <= n) { /* all lanes in the group */
            const dblv wv = PYB_WEXPV(a * TO_DBLV(VLOADR(0, logA + base + j0)) - m);
            VSTORED(wv, w + base + j0);
            const lngv qv = TO_LNGV((wv * wv) * scale);
            const lngv sv = TO_LNGV(wv * scale);
            q += LANESUM(qv);
            s += LANESUM(sv);
        } else {
            for (uint j = j0; j < n; j++) {
                const double wi = pyb_wexp(a * (double)logA[base + j] - m);
                w[base + j] = wi;
                q += (long)((wi * wi) * scale);
                s += pyb_quantise(wi, scale);
            }
        }
    }
    qpart[it] = q;
    wpart[it] = s;
}

/* ---------------------------------------------------------------------
 * The resampling of one large group on the device (the block-by-block path,
 * one group of n walkers): the numbers of Resampler._one_group, bit for bit.
 * lwd_extremes -> lwd_stats (max, min) -> lwd_weights (mx from stats; the
 * chunks' fixed-point weight and square sums) -> lwd_scan (a work-group
 * scan of the chunk sums: woff, and the totals S, Q) -> lwd_resample
 * (floors, parents); the host reads
 * the small stats and counts, then the parents. stats: [mx, mn].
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

/* One work group of L <= PYB_LWD_MAXL work items: the exclusive prefix
 * sums woff[c] = wpart[0] + ... + wpart[c - 1] of the nparts chunk sums of
 * the fixed-point weights, and the totals tot = [S, Q] (Q: of qpart). Each
 * work item sums its own range of chunks, a work-group scan gives the
 * ranges' offsets, then each writes its range (integers: exact). */
__kernel void lwd_scan(__global const long *wpart, __global const long *qpart, __global long *woff,
                       __global long *tot, const uint nparts)
{
    __local long la[PYB_LWD_MAXL], lb[PYB_LWD_MAXL];
    const uint lid = get_local_id(0), L = get_local_size(0);
    const uint per = (nparts + L - 1) / L;
    const uint lo = min(lid * per, nparts), hi = min(lo + per, nparts);
    long sw = 0, sq = 0;
    for (uint c = lo; c < hi; c++) {
        sw += wpart[c];
        sq += qpart[c];
    }
    la[lid] = sw;
    lb[lid] = sq;
    pyb_wg_scan2(la, lb, lid, L);
    long o = la[lid] - sw;
    for (uint c = lo; c < hi; c++) {
        woff[c] = o;
        o += wpart[c];
    }
    if (lid == 0) {
        tot[0] = la[L - 1];
        tot[1] = lb[L - 1];
    }
}

/* One work item per chunk of PYB_CH walkers: from the chunk's first
 * cumulative weight (woff[c], the scan of the chunks' fixed-point sums) the
 * floors E_i (E_last = n), and walker i the parent of children E_(i-1) ..
 * E_i - 1 (src[j] = i); per chunk the number of walkers without exactly
 * one child (0 everywhere: the identity). tot[0] = S, the group's sum. */
__kernel void lwd_resample(__global const double *w, __global const long *woff, __global const long *tot,
                           const double u, __global long *src, __global int *nonone, const uint n,
                           const double scale)
{
    const uint c = get_global_id(0);
    const uint lo = c * PYB_CH, hi = min(lo + PYB_CH, n);
    if (lo >= n) return;
    const double sc = pyb_sys_scale(tot[0], n);
    long C = woff[c];
    uint e0 = lo ? pyb_sys_floor(C, sc, u, n) : 0;
    int bad = 0;
    for (uint i = lo; i < hi; i++) {
        C += pyb_quantise(w[i], scale);
        const uint e1 = (i + 1 == n) ? n : pyb_sys_floor(C, sc, u, n);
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

/* Whole LWD blocks. One work group per group g of nw walkers (slots g nw ..
 * g nw + nw - 1); a work item advances lanes of PYB_W consecutive walkers of
 * its group (vector chunks lid, lid + L, ...). Per block b:
 *   1. every walker advances tau collisions (pyb_collision.h; history ring
 *      row n % hlen at hk[row * hstride + hcol[slot]], none where hcol[slot]
 *      < 0: walkers.cl's map); x = alpha_g logA;
 *   2. the maximum and minimum of x (all: a local reduction); all equal:
 *      the identity;
 *   3. all: x = wexp(x - max) (in place);
 *   4. the systematic resampling with the block's uniform U[b, g]
 *      (pyb_resample.h): each work item sums the fixed-point weights (and
 *      squares) of its own range of walkers, a work-group scan of these
 *      sums gives every range its first cumulative weight, and each work
 *      item writes the floors and parents of its range; the distinct
 *      ancestors of the children are counted in the same loop (a parent
 *      with children whose ancestor differs from that of the previous
 *      parent with children; the first of each range after the loop);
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
                         __global real *hk, __global real *hp, __global const int *hcol, const uint hlen,
                         const uint hstride,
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
    __local long lsa[PYB_LWD_MAXL], lsb[PYB_LWD_MAXL];
    __local int lflag, lanc, lanc1;
    const double a = alpha[g];
    const uint per = (nw + L - 1) / L; /* walkers of each work item's range in step 4 */
    const uint rlo = min(lid * per, nw), rhi = min(rlo + per, nw);
    { /* ancestors at the start: 1 + the steps of the sorted values */
        long d = 0;
        for (uint j = lid + 1; j < nw; j += L) d += aa[base + j] != aa[base + j - 1];
        lsa[lid] = d;
        lsb[lid] = 0;
        pyb_wg_scan2(lsa, lsb, lid, L);
        if (lid == 0) lanc = 1 + (int)lsa[L - 1];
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
            pyb_walkers w; /* what a collision moves (pyb_collision.h) */
            w.K = K;
            w.Pp = Pp;
            w.V0 = V0;
            w.V1 = V1;
            w.m = m;
            w.e = e;
#if PYB_NOISE
            w.id = VLOADUL(0, il);
#endif
            for (uint st = 0; st < tau; st++) {
                const ulong n = step + st;
#if PYB_TESTMAP == 0
                pyb_collision(&w, &pc, n, st, seed, eps);
#else
                pyb_collision(&w, pk, n, st, seed, eps);
#endif
                K = w.K;
                Pp = w.Pp;
#if PYB_HISTORY
                VSTORER(K, 0, kl);
                VSTORER(Pp, 0, pl);
                const ulong row = n % hlen;
                for (int l = 0; l < PYB_W; l++) {
                    const uint j = c * PYB_W + l;
                    const int col = j < nw ? hcol[base + j] : -1;
                    if (col >= 0) {
                        hk[row * hstride + (uint)col] = kl[l];
                        hp[row * hstride + (uint)col] = pl[l];
                    }
                }
#endif
            }
            V0 = w.V0;
            V1 = w.V1;
            m = w.m;
            e = w.e;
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
            long sw = 0, sq = 0;
            for (uint i = rlo; i < rhi; i++) {
                const double wi = x[i];
                sw += pyb_quantise(wi, scale);
                sq += (long)((wi * wi) * scale);
            }
            lsa[lid] = sw;
            lsb[lid] = sq;
            pyb_wg_scan2(lsa, lsb, lid, L);
            const long S = lsa[L - 1], Q = lsb[L - 1];
            long C = lsa[lid] - sw; /* the cumulative weight before the range */
            const double u = U[b * G + g], sc = pyb_sys_scale(S, nw);
            uint e0 = rlo ? pyb_sys_floor(C, sc, u, nw) : 0;
            long bad = 0, d = 0;
            int first = -1, fa = 0, pa = 0; /* first child of the range's first parent, its ancestor; the last's */
            for (uint i = rlo; i < rhi; i++) {
                C += pyb_quantise(x[i], scale);
                const uint e1 = (i + 1 == nw) ? nw : pyb_sys_floor(C, sc, u, nw);
                for (uint j = e0; j < e1; j++) src[j] = (int)i;
                bad += e1 - e0 != 1;
                if (e1 > e0) {
                    const int an = N0[base + i];
                    if (first < 0) {
                        first = (int)e0;
                        fa = an;
                    } else {
                        d += an != pa;
                    }
                    pa = an;
                }
                e0 = e1;
            }
            barrier(CLK_GLOBAL_MEM_FENCE | CLK_LOCAL_MEM_FENCE); /* (every parent written) */
            if (first == 0) d += 1;
            else if (first > 0) d += N0[base + src[first - 1]] != fa;
            lsa[lid] = bad;
            lsb[lid] = d;
            pyb_wg_scan2(lsa, lsb, lid, L);
            if (lid == 0) {
                rec[2 * (b * G + g) + 1] = (double)S / scale;
                recq[b * G + g] = Q;
                lflag = lsa[L - 1] == 0 ? 2 : 0;
                lanc1 = (int)lsb[L - 1];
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
            if (lid == 0) {
                ctr[g] = c0 + nw;
                lanc = lanc1; /* (counted in step 4) */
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
