/* pyb_walker.h -- what a kernel that moves walkers includes: the precision
 * (pyb_real.h), the billiard map (pyb_map.h) or a test map (pyb_testmaps.h,
 * PYB_TESTMAP != 0), the noise (pyb_rng.h, PYB_NOISE) and the log-stretch
 * bits (pyb_bits.h); the collision itself is pyb_collision.h's inline
 * pyb_collision over a pyb_walkers struct. */
#ifndef PYB_WALKER_H
#define PYB_WALKER_H
#include "pyb_real.h"
#ifndef PYB_TESTMAP
#define PYB_TESTMAP 0
#endif
#if PYB_TESTMAP == 0
#include "pyb_map.h"
#else
#include "pyb_testmaps.h"
#endif
#if PYB_NOISE
#include "pyb_rng.h"
#endif
#include "pyb_bits.h"
#endif
