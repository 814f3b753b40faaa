/* rng_check.cl -- test kernel: pybill's lane-parallel Philox and kicks
 * against pyopencl's reference philox4x32 (one work item per walker id).
 * out_ref/out_vec: 4 words per id; g: the two kicks. */
#include "pyb_rng.h"

__kernel void rng_check(__global const ulong *ids, const ulong seed, const ulong n,
                        __global uint *out_ref, __global uint *out_vec, __global real *g)
{
    const uint i = get_global_id(0);
    ulong id = ids[i];
    philox4x32_key_t key = {{(uint)(seed & 0xffffffffUL), (uint)(seed >> 32)}};
    philox4x32_ctr_t ctr = {{(uint)(n & 0xffffffffUL), (uint)(n >> 32),
                             (uint)(id & 0xffffffffUL), (uint)(id >> 32)}};
    philox4x32_ctr_t r = philox4x32(ctr, key);
    for (int w = 0; w < 4; w++) out_ref[4 * i + w] = r.v[w];
#if PYB_W == 1
    uint c0 = ctr.v[0], c1 = ctr.v[1], c2 = ctr.v[2], c3 = ctr.v[3];
    philox4x32_10v(&c0, &c1, &c2, &c3, key.v[0], key.v[1]);
    out_vec[4 * i] = c0; out_vec[4 * i + 1] = c1; out_vec[4 * i + 2] = c2; out_vec[4 * i + 3] = c3;
    real g1, g2;
    pyb_gauss2(seed, n, id, &g1, &g2);
    g[2 * i] = g1;
    g[2 * i + 1] = g2;
#endif
}
