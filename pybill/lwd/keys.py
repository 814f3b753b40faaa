"""Per-group keys: what makes one table's LWD independent of its batch.

In a batched LWD run (G tables on one population) every random number a
table's walkers see is keyed by that table's own 32-bit ``key`` -- never by
the table's position in the batch, by the batch size or by the other tables:

* walker ids ``key << 32 | counter``: the initial walkers get counters
  0 .. n-1, and every resampling that changes a group gives its new
  walkers ``counter, counter + 1, ...`` from the group's own running counter
  (a group resampled to the identity keeps its walkers and ids). The
  engine's noise is keyed by (seed, id, step), so a walker's noise depends
  on its table only.
* the initial points: uniforms ``keyed_uniforms(key, stream, n)``.
* the resampling uniforms of block b: :class:`KeyedRNG` (``random`` with the
  shapes ``resample`` asks for: (G,), (G, n) or (N,)).

The uniforms are a counter-based hash (SplitMix64 finaliser of
(key, stream, index)), vectorised in numpy: statistically sound for this
purpose and free of any per-group Python loop.

``table_key(b, c, seed)``: the key of the squash table (b, c) in a scan with
``seed`` (stable: sha256 of the rounded parameters).
"""
from __future__ import annotations

import hashlib

import numpy as np

__all__ = ["table_key", "walker_ids", "keyed_uniforms", "KeyedRNG", "check_keys"]

_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_G = np.uint64(0x9E3779B97F4A7C15)


def table_key(b: float, c: float, seed: int) -> int:
    """Stable 32-bit key of the table (b, c) (rounded to 12 significant
    digits) in a scan with ``seed``."""
    s = repr((f"{float(b):.12g}", f"{float(c):.12g}", int(seed))).encode()
    return int.from_bytes(hashlib.sha256(s).digest()[:4], "little")


def check_keys(keys, G: int) -> np.ndarray:
    """(G,) uint64 array of distinct keys in [0, 2^32); ValueError otherwise."""
    k = np.asarray(keys)
    if k.shape != (G,) or not np.issubdtype(k.dtype, np.integer):
        raise ValueError(f"group_keys must be {G} integers, got {k.dtype} {k.shape}")
    if np.any(k < 0) or np.any(k.astype(np.uint64) >= np.uint64(1 << 32)):
        raise ValueError(f"group_keys must lie in [0, 2**32), got {k.tolist()[:10]}")
    if np.unique(k).size != G:
        raise ValueError("group_keys must be distinct (two tables of the batch share a key)")
    return k.astype(np.uint64)


def walker_ids(keys, counters, n: int) -> np.ndarray:
    """(G*n,) uint64 ids key_g << 32 | (counter_g + j), j = 0..n-1, group-major."""
    keys = np.asarray(keys, np.uint64)
    ctr = np.asarray(counters, np.uint64)
    if np.any(ctr + np.uint64(n) > np.uint64(1 << 32)):
        raise ValueError("walker id counter of a group exceeds 2**32")
    j = np.arange(n, dtype=np.uint64)
    return ((keys[:, None] << np.uint64(32)) | (ctr[:, None] + j[None, :])).ravel()


def _mix(z):
    z = (z ^ (z >> np.uint64(30))) * _M1
    z = (z ^ (z >> np.uint64(27))) * _M2
    return z ^ (z >> np.uint64(31))


def keyed_uniforms(keys, stream: int, m: int) -> np.ndarray:
    """(G, m) float64 uniforms in [0, 1), a pure function of (key_g, stream, j)."""
    keys = np.asarray(keys, np.uint64)
    with np.errstate(over="ignore"):
        s = _mix(np.uint64(stream & 0xFFFFFFFFFFFFFFFF) * _G + np.uint64(0x5DEECE66D))
        base = _mix((keys << np.uint64(32)) ^ s)
        z = _mix(base[:, None] + (np.arange(m, dtype=np.uint64)[None, :] + np.uint64(1)) * _G)
    return (z >> np.uint64(11)).astype(np.float64) * (1.0 / 9007199254740992.0)


class KeyedRNG:
    """Stands in for a numpy Generator in ``resample``: ``random(shape)``
    returns uniforms keyed by each group's key and ``stream`` (the block).

    keys: (G,) group keys; sizes: (G,) walkers per group."""

    def __init__(self, keys, stream: int, sizes):
        self.keys = np.asarray(keys, np.uint64)
        self.stream = int(stream)
        self.sizes = np.asarray(sizes, np.int64)

    def random(self, size):
        G = self.keys.size
        if size == G or size == (G,):
            return keyed_uniforms(self.keys, self.stream, 1)[:, 0]
        if isinstance(size, tuple) and len(size) == 2 and size[0] == G:
            return keyed_uniforms(self.keys, self.stream, int(size[1]))
        N = int(self.sizes.sum())
        if size == N or size == (N,):
            u = keyed_uniforms(self.keys, self.stream, int(self.sizes.max()))
            mask = np.arange(u.shape[1])[None, :] < self.sizes[:, None]
            return u[mask]
        raise ValueError(f"KeyedRNG: unsupported shape {size!r} for {G} groups")
