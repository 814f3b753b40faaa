"""A tiny numpy stand-in for ``pybill.engine.Population`` (the engine's API
contract), used by the LWD tests: billiards through the reference map and
tangent map, the Arnold cat map and the asymmetric baker map. Noise is a
counter-based hash of (seed, walker id, step), so a population re-created
from its state (k, p, v, ids, step) continues exactly; clones get ids that
depend only on (step, slot). The tests at the bottom check the stand-in
itself against exact values."""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from pybill.dynamics import billiard_map, tangent_matrix
from pybill.geometry import Table

M64 = np.uint64(0xFFFFFFFFFFFFFFFF)


class TestMap:
    """The engine's TestMap stand-in: "cat" or "baker" (strip p), on [0,1)^2."""
    __test__ = False

    def __init__(self, name, p=0.3):
        if name not in ("cat", "baker"):
            raise ValueError(f"unknown test map {name!r}")
        self.name, self.p, self.perimeter, self.p_range = name, float(p), 1.0, (0.0, 1.0)


class PopulationState(NamedTuple):
    k: np.ndarray
    p: np.ndarray
    v: np.ndarray
    table_index: np.ndarray
    ids: np.ndarray
    step: int


def _mix(z):
    with np.errstate(over="ignore"):
        z = (z + np.uint64(0x9E3779B97F4A7C15)) & M64
        z = ((z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)) & M64
        z = ((z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)) & M64
        return z ^ (z >> np.uint64(31))


def normals(seed, ids, step):
    """Two standard normals per walker, a pure function of (seed, id, step)."""
    ids = np.asarray(ids, dtype=np.uint64)
    with np.errstate(over="ignore"):
        base = _mix(_mix(np.uint64(seed)) ^ (ids * np.uint64(0xD1B54A32D192ED03)))
        base = _mix(base ^ np.uint64(step))
    u1 = ((_mix(base ^ np.uint64(1)) >> np.uint64(11)).astype(np.float64) + 0.5) * 2.0 ** -53
    u2 = ((_mix(base ^ np.uint64(2)) >> np.uint64(11)).astype(np.float64)) * 2.0 ** -53
    r = np.sqrt(-2.0 * np.log(u1))
    return r * np.cos(2 * np.pi * u2), r * np.sin(2 * np.pi * u2)


class Population:
    """numpy stand-in for pybill.engine.Population (same signature, plus ``step``)."""

    def __init__(self, engine, system, k, p, *, v=None, table_index=None, ids=None, seed=0, eps=0.0,
                 history_len=0, history_every=1, step=0):
        self.systems = list(system) if isinstance(system, (list, tuple)) else [system]
        self.k = np.array(k, dtype=float)
        self.p = np.array(p, dtype=float)
        N = self.k.size
        self.v = np.tile([1.0, 1.0], (N, 1)) / np.sqrt(2) if v is None else np.array(v, dtype=float)
        self.ti = np.zeros(N, np.int32) if table_index is None else np.asarray(table_index, np.int32).copy()
        self.ids = np.arange(N, dtype=np.int64) if ids is None else np.asarray(ids, np.int64).copy()
        self.seed, self.eps, self.step = int(seed), float(eps), int(step)
        self.hlen = int(history_len)
        self.hk, self.hp = [], []
        self.launches = 0

    def _map(self, sysm, k, p, v):
        if isinstance(sysm, Table):
            st = billiard_map(sysm, k, p)
            D = tangent_matrix(st.tau, sysm.kappa[st.idx], st.p)
            return st.k, st.p, np.einsum("nij,nj->ni", D, v)
        if sysm.name == "cat":
            k2, p2 = (2 * k + p) % 1.0, (k + p) % 1.0
            return k2, p2, np.stack([2 * v[:, 0] + v[:, 1], v[:, 0] + v[:, 1]], 1)
        a = sysm.p
        left = k < a
        k2 = np.where(left, k / a, (k - a) / (1 - a))
        p2 = np.where(left, a * p, a + (1 - a) * p)
        sx = np.where(left, 1 / a, 1 / (1 - a))
        sy = np.where(left, a, 1 - a)
        return k2 % 1.0, p2 % 1.0, np.stack([sx * v[:, 0], sy * v[:, 1]], 1)

    def advance(self, steps):
        self.launches += 1
        logA = np.zeros(self.k.size)
        for _ in range(int(steps)):
            for t, sysm in enumerate(self.systems):
                sel = slice(None) if len(self.systems) == 1 else (self.ti == t)
                k, p, v = self._map(sysm, self.k[sel], self.p[sel], self.v[sel])
                nv = np.hypot(v[:, 0], v[:, 1])
                logA[sel] += np.log(nv)
                self.k[sel], self.p[sel], self.v[sel] = k, p, v / nv[:, None]
            self.step += 1
            if self.eps:
                g1, g2 = normals(self.seed, self.ids, self.step)
                for t, sysm in enumerate(self.systems):
                    sel = slice(None) if len(self.systems) == 1 else (self.ti == t)
                    P = sysm.perimeter
                    self.k[sel] = (self.k[sel] + self.eps * g1[sel]) % P
                    q = self.p[sel] + self.eps * g2[sel]
                    if isinstance(sysm, Table):  # reflect into (-1, 1)
                        q = np.where(q > 1, 2 - q, np.where(q < -1, -2 - q, q))
                    else:
                        q = q % 1.0
                    self.p[sel] = q
            if self.hlen:
                self.hk.append(self.k.copy()); self.hp.append(self.p.copy())
                del self.hk[:-self.hlen], self.hp[:-self.hlen]
        return logA

    def gather(self, indices):
        idx = np.asarray(indices, dtype=np.int64)
        N = idx.size
        first = np.zeros(N, bool)
        first[np.unique(idx, return_index=True)[1]] = True
        ids = self.ids[idx]
        ids[~first] = (self.step + 1) * N + np.flatnonzero(~first)  # fresh ids for clones
        self.k, self.p, self.v, self.ti, self.ids = self.k[idx], self.p[idx], self.v[idx], self.ti[idx], ids
        self.hk = [h[idx] for h in self.hk]
        self.hp = [h[idx] for h in self.hp]

    def to_host(self):
        return PopulationState(self.k.copy(), self.p.copy(), self.v.copy(), self.ti.copy(), self.ids.copy(),
                               self.step)

    def history(self):
        if not self.hk:
            return np.empty((0, self.k.size)), np.empty((0, self.k.size))
        return np.array(self.hk), np.array(self.hp)


class Engine:
    def __init__(self, device=None, precision="double"):
        pass


# ------------------------------------------------------- checks of the stand-in
def test_standin_cat_stretch_is_golden():
    pop = Population(None, TestMap("cat"), np.random.default_rng(0).random(10), np.random.default_rng(1).random(10),
                     eps=1e-3)
    pop.advance(20)
    A = pop.advance(5)
    assert np.allclose(A, 5 * np.log((3 + 5 ** 0.5) / 2), rtol=0, atol=1e-12)


def test_standin_noise_is_counter_based():
    a = normals(3, np.arange(5), 7)
    b = normals(3, np.arange(5), 7)
    c = normals(3, np.arange(5), 8)
    assert np.array_equal(a[0], b[0]) and not np.any(a[0] == c[0])
    g = np.concatenate(normals(1, np.arange(20000), 2))
    assert abs(g.mean()) < 0.03 and abs(g.std() - 1) < 0.03


def population_kit():
    """(engine, Population class, TestMap class, is_real): the real engine
    once ``pybill.engine`` provides it, else this stand-in."""
    try:
        from pybill.engine import Engine as E, Population as P, TestMap as TM
    except ImportError:
        return Engine(), Population, TestMap, False
    return E(device=None, precision="double"), P, TM, True
