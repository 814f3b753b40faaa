"""The recorded history of an LWD run: the last m collisions of a fixed,
seeded sample of walker slots.

Definition. The population has N = G n slots (n per table); the history
records S of them, ``slots`` (S,) sorted, fixed for the whole run: all n
slots of a group when n <= ``history_walkers`` (default 10^4), else a
sample of ``history_walkers`` slots of each group drawn without
replacement by the group's keyed generator (``keys.STREAM_HISTORY``).
After every collision the phase point (k, p) of the walker then in slot
slots[j] is written to column j. So column j is the orbit of one walker
between two resamplings and jumps to the clone that takes the slot over at
a resampling (systematic resampling keeps children next to their parents'
slots). Row t is the population's sampled points after collision t (before the
resampling that ends a block); the rows are the population's sampled
points over the last m collisions -- the distribution the paper's figures
show. The last row is the walkers before the last resampling: the final
walkers are their clones. This is not a genealogy: the
genealogical history of the final walkers (``Population.history`` with
``history_trace=True``) needs every walker's history on the device and
O(N m) bytes per checkpoint; the slot history needs O(S m), independent of
N.

Cost: O(S m) bytes. Small runs keep the whole history in the engine's ring;
larger ones keep min(m, tau) rows there and the driver reads the S sampled
columns after each block (``Population.track``/``tracked``, or
``Population.history(slots)``) into this host ring of m rows. When the
engine records a subset (``Population(history_slots=)``, S < N), its N
walkers run without any history (no ring of N slots, no store in their
collision loop): a shadow population of the S sampled walkers
(``pybill.engine.shadow``), copied on the device from the big one at the
start of every block, re-runs the block with the same noise keys and
records its ring, bit for bit what the sampled slots would record. Time:
one S-walker launch per block, about S/N of the big launch, with no extra
host-device synchronisation; memory: O(S m) on the device too.
"""
from __future__ import annotations

import numpy as np

from ..errors import UserError
from .keys import STREAM_HISTORY, generator

__all__ = ["HISTORY_WALKERS", "history_slots", "Recorder", "SampledHistory"]

#: default number of recorded walkers per table (all walkers up to this many)
HISTORY_WALKERS = 10_000


def history_slots(n: int, G: int, per_group, seed: int, words) -> np.ndarray:
    """(S,) int64 sorted slots recorded: per group all n slots when
    per_group is None ("all") or >= n, else ``per_group`` slots of the group
    drawn by the generator (seed, words[g], STREAM_HISTORY)."""
    if per_group is None or per_group >= n:
        return np.arange(G * n, dtype=np.int64)
    out = []
    for g in range(G):
        pick = generator(seed, words[g], STREAM_HISTORY).choice(n, size=int(per_group), replace=False)
        out.append(np.sort(pick).astype(np.int64) + g * n)
    return np.concatenate(out)


class SampledHistory:
    """Host ring of the last m recorded rows of S columns (float64).

    m: rows kept; S: columns. ``push(hk, hp)`` appends rows (r, S) oldest
    first; ``arrays()`` returns (hk, hp), each (min(count, m), S), oldest
    first; ``load(hk, hp)`` restores a stored history (resume)."""

    def __init__(self, m: int, S: int):
        self.m, self.S = int(m), int(S)
        self._hk = np.zeros((self.m, self.S))
        self._hp = np.zeros((self.m, self.S))
        self.count = 0  # rows pushed so far (ring row of the next: count % m)

    def push(self, hk, hp) -> None:
        r = hk.shape[0]
        if r == 0 or self.m == 0:
            return
        if r > self.m:
            hk, hp, self.count, r = hk[-self.m:], hp[-self.m:], self.count + r - self.m, self.m
        rows = (self.count + np.arange(r)) % self.m
        if r == 1:
            self._hk[rows[0]] = hk[0]
            self._hp[rows[0]] = hp[0]
        else:
            self._hk[rows] = hk
            self._hp[rows] = hp
        self.count += r

    def arrays(self):
        m = min(self.count, self.m)
        if m == 0:
            return np.empty((0, self.S)), np.empty((0, self.S))
        rows = (self.count - m + np.arange(m)) % self.m
        return self._hk[rows], self._hp[rows]

    def load(self, hk, hp) -> None:
        hk, hp = np.asarray(hk, np.float64), np.asarray(hp, np.float64)
        if hk.shape != hp.shape or hk.ndim != 2 or hk.shape[1] != self.S or hk.shape[0] > self.m:
            raise UserError(f"stored history has shapes {hk.shape}, {hp.shape}; expected (<= {self.m}, {self.S})")
        self.count = 0
        self.push(hk, hp)


class Recorder:
    """Where an LWD run keeps its history, in one place: the S columns
    ``slots`` of the last m collisions, in the population's own ring when
    N m <= ``budget`` (``in_ring``: no reads per block), else in a host
    ``SampledHistory`` filled after every block from a ring of min(m, tau)
    rows (``Population.track``/``tracked`` where the population declares
    TRACK, else ``history(slots)``)."""

    def __init__(self, m: int, slots, N: int, budget: int):
        self.m, self.slots = int(m), slots
        self.in_ring = 0 < self.m and N * self.m <= budget
        self.host = SampledHistory(self.m, slots.size)
        self._tracking = False

    @property
    def on_host(self) -> bool:
        """Whether the rows are read after every block into the host ring."""
        return bool(self.m) and not self.in_ring

    def ring_len(self, tau: int) -> int:
        """The rows of the population's ring."""
        return self.m if self.in_ring else min(self.m, tau)

    def start(self, pop, caps) -> None:
        """Before the blocks of a ``sample`` call: tracked slots where the
        population offers them (read with each advance, no extra sync)."""
        from ..engine.protocol import TRACK
        self._tracking = self.on_host and TRACK in caps
        if self._tracking and not pop.tracking:
            pop.track(self.slots)

    def after_block(self, pop) -> None:
        """The rows of the block just advanced into the host ring (when it is there)."""
        if self.on_host:
            self.host.push(*(pop.tracked() if self._tracking else pop.history(self.slots)))

    def arrays(self, pop):
        """(history_k, history_p), each (m, S), oldest first."""
        if self.in_ring:
            return pop.history(self.slots)
        return self.host.arrays()

    def restore(self, snap, N: int):
        """Resume from a checkpoint ``snap``: the rows for the population's
        ring ((hk, hp), each (rows, N); unrecorded slots 0, never read), or
        None when the host ring takes them (loaded here)."""
        if "history_slots" in snap and not np.array_equal(snap["history_slots"], self.slots):
            raise UserError("resume: the stored history records other walkers (history_slots differ)")
        if not self.in_ring:
            if self.m:
                self.host.load(snap["history_k"], snap["history_p"])
            return None
        hk = np.zeros((snap["history_k"].shape[0], N))
        hp = np.zeros_like(hk)
        hk[:, self.slots] = snap["history_k"]
        hp[:, self.slots] = snap["history_p"]
        return hk, hp
