/* pyb_rng.h -- counter-based noise: Random123 Philox4x32-10, lane-parallel.
 *
 * The generator is pyopencl's Random123 Philox4x32-10
 * (<pyopencl-random123/philox.cl>, included here for its constants). Its
 * reference function works on one counter at a time; philox4x32_10v below
 * is the same algorithm on uintv lanes (one walker per lane), written out so
 * that the vector build stays vectorised. tests/test_engine_rng.py checks it
 * bit for bit against pyopencl's philox4x32 (kernels/rng_check.cl).
 *
 * Keying (documented in docs/engine.md):
 *   key     = (seed & 0xffffffff, seed >> 32)
 *   counter = (n & 0xffffffff, n >> 32, id & 0xffffffff, id >> 32)
 * with n the walker's collision number (0 for its first map step) and id its
 * stable uint64 id. Output words r0..r3 give two uniforms
 *   u1 = ((r0:r1 >> 11) + 1) 2^-53 in (0, 1],   u2 = (r2:r3 >> 11) 2^-53 in [0, 1)
 * (float32 build: u1 = ((r0 >> 8) + 1) 2^-24, u2 = (r2 >> 8) 2^-24), and
 * Box-Muller gives two independent N(0, 1) kicks
 *   g1 = sqrt(-2 log u1) cos(2 pi u2),   g2 = sqrt(-2 log u1) sin(2 pi u2)
 * (cos and sin by the polynomial of pyb_trig.h; the 32x32->64 products of a
 * Philox round as one 64-bit multiply, which vectorises).
 */
#ifndef PYB_RNG_H
#define PYB_RNG_H

#include "pyb_real.h"
#include "pyb_trig.h"
#include <pyopencl-random123/philox.cl>

/* one Philox round on lanes: Random123's _philox4x32round */
#define PYB_PHILOX_ROUND(c0, c1, c2, c3, k0, k1)                                  \
    {                                                                             \
        ulongv p0_ = TO_ULONGV(c0) * (ulong)PHILOX_M4x32_0;                       \
        ulongv p1_ = TO_ULONGV(c2) * (ulong)PHILOX_M4x32_1;                       \
        uintv hi0_ = TO_UINTV(p0_ >> 32), lo0_ = TO_UINTV(p0_);                   \
        uintv hi1_ = TO_UINTV(p1_ >> 32), lo1_ = TO_UINTV(p1_);                   \
        c0 = hi1_ ^ c1 ^ (uintv)(k0);                                             \
        c1 = lo1_;                                                                \
        c2 = hi0_ ^ c3 ^ (uintv)(k1);                                             \
        c3 = lo0_;                                                                \
    }

/* Philox4x32-10 of counters (c0..c3) under the scalar key (k0, k1), in place */
PYB_INLINE void philox4x32_10v(uintv *c0, uintv *c1, uintv *c2, uintv *c3, uint k0, uint k1)
{
    uintv a = *c0, b = *c1, c = *c2, d = *c3;
#pragma unroll
    for (int r = 0; r < 10; r++) {
        PYB_PHILOX_ROUND(a, b, c, d, k0, k1);
        k0 += PHILOX_W32_0; /* key bump between rounds (the last bump is unused) */
        k1 += PHILOX_W32_1;
    }
    *c0 = a; *c1 = b; *c2 = c; *c3 = d;
}

/* The two N(0,1) kicks (g1, g2) of collision n of the walkers with ids `id`. */
PYB_INLINE void pyb_gauss2(ulong seed, ulong n, ulongv id, realv *g1, realv *g2)
{
    uintv c0 = (uintv)((uint)(n & 0xffffffffUL));
    uintv c1 = (uintv)((uint)(n >> 32));
    uintv c2 = TO_UINTV(id & 0xffffffffUL);
    uintv c3 = TO_UINTV(id >> 32);
    philox4x32_10v(&c0, &c1, &c2, &c3, (uint)(seed & 0xffffffffUL), (uint)(seed >> 32));
#ifdef PYB_SINGLE
    realv u1 = (TO_REALV(c0 >> 8) + 1.0f) * 0x1.0p-24f;
    realv u2 = TO_REALV(c2 >> 8) * 0x1.0p-24f;
#else
    ulongv w1 = (TO_ULONGV(c0) << 32) | TO_ULONGV(c1);
    ulongv w2 = (TO_ULONGV(c2) << 32) | TO_ULONGV(c3);
    realv u1 = (TO_REALV(w1 >> 11) + 1.0) * 0x1.0p-53;
    realv u2 = TO_REALV(w2 >> 11) * 0x1.0p-53;
#endif
    realv r = sqrt(RC(-2.0) * log(u1));
    /* cos, sin of 2 pi u2 from the half angle h = pi (u2 - 1/2) in [-pi/2, pi/2):
     * cos(2 pi u2) = -cos 2h = 2 sh^2 - 1, sin(2 pi u2) = -sin 2h = -2 sh ch */
    realv ch;
    realv sh = pyb_sincos_half(PYB_PI * (u2 - RC(0.5)), &ch);
    *g1 = r * (RC(2.0) * sh * sh - RC(1.0));
    *g2 = r * (RC(-2.0) * sh * ch);
}

#endif
