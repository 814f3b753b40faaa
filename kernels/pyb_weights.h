/* pyb_weights.h -- the cloning weights w = exp(d), d = x - max x <= 0, the
 * same bits as pybill.lwd.weights.wexp (numpy), on any device.
 *
 * A library exp differs between devices and from numpy in the last bit;
 * the resampling indices of a block must not (the device and the host
 * resample the same population to the same walkers). So the weight is one
 * fixed sequence of correctly rounded IEEE operations (+, -, *, floor,
 * ldexp), no fused multiply-add (FP_CONTRACT OFF inside the function):
 *   t = d 64/ln2, nf = floor(t + 1/2), r = (d - nf L_HI) - nf L_LO
 *   (|r| <= ln2/128; Cody-Waite, L_HI with 32 significant bits),
 *   q = r + r^2 (1/2 + r/6 + ... + r^4/720)  (exp(r) - 1, error < 3e-20),
 *   w = ldexp(T[j] + T[j] q, m), nf = 64 m + j, T[j] = 2^(j/64) rounded;
 *   w = 0 for d < -700 (no subnormal results).
 * Relative error below 3e-16 (tests/test_lwd_weights.py). The table between
 * the BEGIN/END lines is read by pybill/lwd/weights.py: one definition. */
#ifndef PYB_WEIGHTS_H
#define PYB_WEIGHTS_H
#pragma OPENCL EXTENSION cl_khr_fp64 : enable

/* BEGIN PYB_EXP_TABLE: 2^(j/64), j = 0..63 */
__constant double PYB_EXP_T[64] = {
    0x1.0000000000000p+0, 0x1.02c9a3e778061p+0,
    0x1.059b0d3158574p+0, 0x1.0874518759bc8p+0,
    0x1.0b5586cf9890fp+0, 0x1.0e3ec32d3d1a2p+0,
    0x1.11301d0125b51p+0, 0x1.1429aaea92de0p+0,
    0x1.172b83c7d517bp+0, 0x1.1a35beb6fcb75p+0,
    0x1.1d4873168b9aap+0, 0x1.2063b88628cd6p+0,
    0x1.2387a6e756238p+0, 0x1.26b4565e27cddp+0,
    0x1.29e9df51fdee1p+0, 0x1.2d285a6e4030bp+0,
    0x1.306fe0a31b715p+0, 0x1.33c08b26416ffp+0,
    0x1.371a7373aa9cbp+0, 0x1.3a7db34e59ff7p+0,
    0x1.3dea64c123422p+0, 0x1.4160a21f72e2ap+0,
    0x1.44e086061892dp+0, 0x1.486a2b5c13cd0p+0,
    0x1.4bfdad5362a27p+0, 0x1.4f9b2769d2ca7p+0,
    0x1.5342b569d4f82p+0, 0x1.56f4736b527dap+0,
    0x1.5ab07dd485429p+0, 0x1.5e76f15ad2148p+0,
    0x1.6247eb03a5585p+0, 0x1.6623882552225p+0,
    0x1.6a09e667f3bcdp+0, 0x1.6dfb23c651a2fp+0,
    0x1.71f75e8ec5f74p+0, 0x1.75feb564267c9p+0,
    0x1.7a11473eb0187p+0, 0x1.7e2f336cf4e62p+0,
    0x1.82589994cce13p+0, 0x1.868d99b4492edp+0,
    0x1.8ace5422aa0dbp+0, 0x1.8f1ae99157736p+0,
    0x1.93737b0cdc5e5p+0, 0x1.97d829fde4e50p+0,
    0x1.9c49182a3f090p+0, 0x1.a0c667b5de565p+0,
    0x1.a5503b23e255dp+0, 0x1.a9e6b5579fdbfp+0,
    0x1.ae89f995ad3adp+0, 0x1.b33a2b84f15fbp+0,
    0x1.b7f76f2fb5e47p+0, 0x1.bcc1e904bc1d2p+0,
    0x1.c199bdd85529cp+0, 0x1.c67f12e57d14bp+0,
    0x1.cb720dcef9069p+0, 0x1.d072d4a07897cp+0,
    0x1.d5818dcfba487p+0, 0x1.da9e603db3285p+0,
    0x1.dfc97337b9b5fp+0, 0x1.e502ee78b3ff6p+0,
    0x1.ea4afa2a490dap+0, 0x1.efa1bee615a27p+0,
    0x1.f50765b6e4540p+0, 0x1.fa7c1819e90d8p+0,
};
/* END PYB_EXP_TABLE */

#define PYB_EXP_INV 0x1.71547652b82fep+6
#define PYB_EXP_LHI 0x1.62e42ff000000p-7
#define PYB_EXP_LLO (-0x1.718432a1b0e26p-41)
#define PYB_EXP_C3 0x1.5555555555555p-3
#define PYB_EXP_C4 0x1.5555555555555p-5
#define PYB_EXP_C5 0x1.1111111111111p-7
#define PYB_EXP_C6 0x1.6c16c16c16c17p-10
#define PYB_EXP_CUT (-700.0)

/* The weight body for one type: D a double type (double or double8), L the
 * long type of the same width, CONV the conversion to L, GATHER(j) the table
 * entries T[j]. For d < -700 the result is 0 (d clamped first: no out of
 * range conversion). */
#define PYB_WEXP_BODY(D, L, CONV, GATHER)                        \
    {                                                            \
        const D dc = d < (D)PYB_EXP_CUT ? (D)PYB_EXP_CUT : d;    \
        const D t = dc * PYB_EXP_INV;                            \
        const D nf = floor(t + 0.5);                             \
        const D r = (dc - nf * PYB_EXP_LHI) - nf * PYB_EXP_LLO;  \
        D h = (D)PYB_EXP_C6;                                     \
        h = h * r + PYB_EXP_C5;                                  \
        h = h * r + PYB_EXP_C4;                                  \
        h = h * r + PYB_EXP_C3;                                  \
        h = h * r + 0.5;                                         \
        const D q = (h * r) * r + r;                             \
        const L ni = CONV(nf);                                   \
        const L j = ni & 63; /* nf = 64 m + j, 0 <= j < 64 */    \
        const D tj = GATHER(j);                                  \
        /* times 2^m, m >= -1011 (exact: the ldexp of numpy) */  \
        const D w = (tj + tj * q) * AS_D((((ni - j) / 64) + 1023) << 52); \
        return (d < (D)PYB_EXP_CUT) ? (D)0.0 : w;                \
    }

/* w = exp(d) for d <= 0 (the weight of a walker whose log-weight is d below
 * the group's maximum), bit for bit as pybill.lwd.weights.wexp */
#define AS_D as_double
#define PYB_T1(j) PYB_EXP_T[j]
inline double pyb_wexp(const double d)
{
#pragma OPENCL FP_CONTRACT OFF
    PYB_WEXP_BODY(double, long, (long), PYB_T1)
}
#undef AS_D

/* the same for 8 lanes (the same bits per lane) */
#define AS_D as_double8
#define PYB_T8(j) ((double8)(PYB_EXP_T[j.s0], PYB_EXP_T[j.s1], PYB_EXP_T[j.s2], PYB_EXP_T[j.s3], \
                             PYB_EXP_T[j.s4], PYB_EXP_T[j.s5], PYB_EXP_T[j.s6], PYB_EXP_T[j.s7]))
inline double8 pyb_wexp8(const double8 d)
{
#pragma OPENCL FP_CONTRACT OFF
    PYB_WEXP_BODY(double8, long8, convert_long8, PYB_T8)
}
#undef AS_D
#endif
