/* pyb_trig.h -- sin and cos on [-pi/2, pi/2] without range reduction.
 *
 * Every angle the engine needs lies in that range: half the angle theta/2 of
 * a point on an arc (|theta| <= kap L/2 <= pi), and the Box-Muller angle
 * after its exact quadrant reduction (|x| <= pi/4, pyb_sincos_quarter). Taylor polynomials to x^21 / x^22 (truncation below 2e-18 at
 * pi/2), evaluated by Horner with separately rounded IEEE multiplies and
 * adds (FP_CONTRACT OFF): the same bits on every conforming OpenCL device,
 * and a fraction of the cost of a library sincos with its range reduction
 * (which PoCL calls out of line).
 */
#ifndef PYB_TRIG_H
#define PYB_TRIG_H

#include "pyb_real.h"

/* returns sin(x), stores cos(x) in *c; |x| <= pi/2 */
PYB_INLINE realv pyb_sincos_half(realv x, realv *c)
{
    realv z = x * x;
#ifdef PYB_SINGLE
    realv s = z * (realv)1.6059044e-10f + (realv)-2.5052108e-08f;
    s = z * s + (realv)2.7557319e-06f;
    s = z * s + (realv)-1.9841270e-04f;
    s = z * s + (realv)8.3333333e-03f;
    s = z * s + (realv)-1.6666667e-01f;
    s = z * x * s + x;
    realv k = z * (realv)-1.1470746e-11f + (realv)2.0876757e-09f;
    k = z * k + (realv)-2.7557319e-07f;
    k = z * k + (realv)2.4801587e-05f;
    k = z * k + (realv)-1.3888889e-03f;
    k = z * k + (realv)4.1666667e-02f;
    k = z * k + (realv)-0.5f;
    k = z * k + (realv)1.0f;
#else
    /* sin: x (1 - z/3! + z^2/5! - ... - z^10/21!) */
    realv s = z * (realv)-1.9572941063391263e-20 + (realv)8.2206352466243295e-18;
    s = z * s + (realv)-2.8114572543455206e-15;
    s = z * s + (realv)7.6471637318198164e-13;
    s = z * s + (realv)-1.6059043836821613e-10;
    s = z * s + (realv)2.5052108385441720e-08;
    s = z * s + (realv)-2.7557319223985893e-06;
    s = z * s + (realv)1.9841269841269841e-04;
    s = z * s + (realv)-8.3333333333333332e-03;
    s = z * s + (realv)1.6666666666666666e-01;
    s = z * x * -s + x;
    /* cos: 1 - z/2! + z^2/4! - ... + z^11/22! */
    realv k = z * (realv)-8.8967913924505741e-22 + (realv)4.1103176233121648e-19;
    k = z * k + (realv)-1.5619206968586225e-16;
    k = z * k + (realv)4.7794773323873853e-14;
    k = z * k + (realv)-1.1470745597729725e-11;
    k = z * k + (realv)2.0876756987868099e-09;
    k = z * k + (realv)-2.7557319223985888e-07;
    k = z * k + (realv)2.4801587301587302e-05;
    k = z * k + (realv)-1.3888888888888889e-03;
    k = z * k + (realv)4.1666666666666664e-02;
    k = z * k + (realv)-0.5;
    k = z * k + (realv)1.0;
#endif
    *c = k;
    return s;
}

/* returns sin(x), stores cos(x) in *c; |x| <= pi/4 (the Box-Muller angle
 * after its exact quadrant reduction, pyb_rng.h). Double: fdlibm's
 * __kernel_sin / __kernel_cos minimax polynomials (degree 13 / 14, error
 * below 2^-58 on [-pi/4, pi/4]), Horner with separately rounded operations:
 * |error| < 3e-16 absolute, 6 + 6 steps instead of the 10 + 11 above.
 * Float: the polynomial above. */
PYB_INLINE realv pyb_sincos_quarter(realv x, realv *c)
{
#ifdef PYB_SINGLE
    return pyb_sincos_half(x, c);
#else
    realv z = x * x;
    realv s = z * (realv)1.58969099521155010221e-10 + (realv)-2.50507602534068634195e-08;
    s = z * s + (realv)2.75573137070700676789e-06;
    s = z * s + (realv)-1.98412698298579493134e-04;
    s = z * s + (realv)8.33333333332248946124e-03;
    s = z * s + (realv)-1.66666666666666324348e-01;
    s = z * x * s + x;
    realv k = z * (realv)-1.13596475577881948265e-11 + (realv)2.08757232129817482790e-09;
    k = z * k + (realv)-2.75573143513906633035e-07;
    k = z * k + (realv)2.48015872894767294178e-05;
    k = z * k + (realv)-1.38888888888741095749e-03;
    k = z * k + (realv)4.16666666666666019037e-02;
    k = z * z * k + (RC(1.0) - RC(0.5) * z);
    *c = k;
    return s;
#endif
}

#endif
