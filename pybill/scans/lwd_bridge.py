"""BRIDGE (local, numpy): Lyapunov-weighted dynamics on the reference map.

This is a minimal, *real* implementation of the cloning LWD used by the scans
while the OpenCL batched LWD of :mod:`pybill.lwd` is not available (or when no
OpenCL device is wanted). It is slow (~2 ms per step for 1000 walkers on one
core) and exists so that the scan pipeline, its tests and its store are
complete without the engine. :func:`pybill.scans.lwd_source.run_lwd` picks
the engine version when it is importable.

Algorithm (Tailleur & Kurchan 2007, the paper's sec. 4.3), per table:

* N walkers start from the invariant measure (k uniform on [0, P), p uniform
  on [-1, 1]), each with a unit tangent vector (dr, dv) in the orthogonal
  section (random direction).
* Every collision: the exact reference map, the paper's tangent matrix D on
  the tangent vector, log-stretch a_i = log|D v_i| (v renormalised), then
  Gaussian noise of standard deviation eps * P on k and eps on p (p reflected
  into (-1, 1)).
* Every ``clone_every`` collisions: resampling within the table's walkers
  with weights exp(alpha * sum a_i) (:func:`pybill.lwd.resample.resample`,
  systematic), and Lambda += log(mean weight).

Randomness: numpy's Philox (Random123 Philox4x64) keyed by (seed, table_key),
with table_key a stable 64-bit hash of (b, c); the result of a table does not
depend on which other tables share its batch or on the machine.
"""
from __future__ import annotations

import hashlib

import numpy as np

from ..dynamics.billiard_map import billiard_map, tangent_matrix

__all__ = ["table_key", "lwd_numpy"]


def table_key(table) -> int:
    """Stable 63-bit key of a table from its name (which holds b and c)."""
    h = hashlib.sha256(repr(table.name).encode() + repr(sorted(
        (k, repr(v)) for k, v in table.params.items() if k in ("b", "c"))).encode()).digest()
    return int.from_bytes(h[:8], "little") >> 1


def _resample(logw, rng):
    try:
        from ..lwd.resample import group_offsets, resample
    except ImportError:  # pragma: no cover - pybill.lwd is part of the package
        w = np.exp(logw - logw.max())
        c = np.cumsum(w); c /= c[-1]
        u = (rng.random() + np.arange(logw.size)) / logw.size
        idx = np.minimum(np.searchsorted(c, u, side="right"), logw.size - 1)
        return idx, float(np.log(np.mean(w)) + logw.max()), float(w.sum() ** 2 / np.sum(w * w))
    r = resample(logw, group_offsets([logw.size]), rng)
    return r.indices, float(r.log_mean_w[0]), float(r.ess[0])


def lwd_numpy(table, n_walkers=1000, n_steps=2000, alpha=-1.0, eps=1e-3, seed=0,
              clone_every=1, history_last=100):
    """Run LWD on one table with the reference map (see module doc).

    Returns dict with k, p (N,) the final walkers; hist_k, hist_p
    (history_last, N) their last positions; Lambda (float, the large-deviation
    estimate per collision: sum of log mean weights / n_steps / alpha-free);
    ess_min (float); ancestors (int, distinct initial walkers surviving).
    """
    if n_walkers < 2 or n_steps < 1:
        raise ValueError(f"LWD needs >= 2 walkers and >= 1 step, got {n_walkers}, {n_steps}")
    rng = np.random.Generator(np.random.Philox(key=[int(seed) & (2**64 - 1), table_key(table)]))
    P = table.perimeter
    k = rng.uniform(0.0, P, n_walkers)
    p = rng.uniform(-1.0, 1.0, n_walkers)
    th = rng.uniform(0.0, 2 * np.pi, n_walkers)
    v = np.stack([np.cos(th), np.sin(th)], axis=1)
    anc = np.arange(n_walkers)
    acc = np.zeros(n_walkers)
    lam, ess_min = 0.0, float(n_walkers)
    H = max(0, min(history_last, n_steps))
    hk = np.empty((H, n_walkers)); hp = np.empty((H, n_walkers))
    import time
    t_adv = t_res = 0.0
    for step in range(n_steps):
        t0 = time.perf_counter()
        st = billiard_map(table, k, p)
        D = tangent_matrix(st.tau, table.kappa[st.idx], st.p)
        v = np.einsum("nij,nj->ni", D, v)
        nv = np.hypot(v[:, 0], v[:, 1])
        v /= nv[:, None]
        acc += np.log(nv)
        k, p = st.k, st.p
        if eps > 0:
            k = np.mod(k + eps * P * rng.standard_normal(n_walkers), P)
            p = p + eps * rng.standard_normal(n_walkers)
            p = np.where(p > 1, 2 - p, np.where(p < -1, -2 - p, p))
            p = np.clip(p, -1 + 1e-15, 1 - 1e-15)
        t1 = time.perf_counter()
        t_adv += t1 - t0
        if (step + 1) % clone_every == 0 or step == n_steps - 1:
            logw = alpha * acc
            if np.all(np.isfinite(logw)) and np.ptp(logw) > 0:
                idx, lmw, ess = _resample(logw, rng)
                k, p, v, anc = k[idx], p[idx], v[idx], anc[idx]
                lam += lmw
                ess_min = min(ess_min, ess)
            acc[:] = 0.0
        t_res += time.perf_counter() - t1
        j = step - (n_steps - H)
        if j >= 0:
            hk[j], hp[j] = k, p
    return dict(k=k, p=p, hist_k=hk, hist_p=hp, Lambda=lam / n_steps, ess_min=ess_min,
                ancestors=int(np.unique(anc).size), timing=dict(advance=t_adv, cloning=t_res))
