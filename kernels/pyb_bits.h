/* pyb_bits.h -- the log-stretch without a log per collision: a mantissa m
 * in [1/2, 1) and an integer binary exponent e (bitsv, one per lane).
 * PYB_MANTISSA(x): m *= x, the exponent of the product moved into e. At
 * the end of a launch log |v|^2 = e log 2 + log m. */
#ifndef PYB_BITS_H
#define PYB_BITS_H
#include "pyb_real.h"
#ifdef PYB_SINGLE
#if PYB_W == 1
typedef int bitsv;
#define AS_BITS(x) as_int(x)
#define FROM_BITS(x) as_float(x)
#else
typedef int8 bitsv;
#define AS_BITS(x) as_int8(x)
#define FROM_BITS(x) as_float8(x)
#endif
#define MANT_BITS 23
#define EXP_MASK 0xff
#define MANT_MASK 0x007fffff
#define HALF_BITS 0x3f000000
#define EXP_BIAS_HALF 126
#else
#if PYB_W == 1
typedef long bitsv;
#define AS_BITS(x) as_long(x)
#define FROM_BITS(x) as_double(x)
#else
typedef long8 bitsv;
#define AS_BITS(x) as_long8(x)
#define FROM_BITS(x) as_double8(x)
#endif
#define MANT_BITS 52
#define EXP_MASK 0x7ffL
#define MANT_MASK 0x000fffffffffffffL
#define HALF_BITS 0x3fe0000000000000L
#define EXP_BIAS_HALF 1022
#endif

/* m *= x with the binary exponent of m moved into e (m stays in [1/2, 1)) */
#define PYB_MANTISSA(x)                                        \
    {                                                          \
        m *= (x);                                              \
        bitsv bits = AS_BITS(m);                               \
        e += ((bits >> MANT_BITS) & EXP_MASK) - EXP_BIAS_HALF; \
        m = FROM_BITS((bits & MANT_MASK) | HALF_BITS);         \
    }
#endif
