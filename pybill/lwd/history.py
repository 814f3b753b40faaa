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

Cost: O(S m) bytes, on the device: the population's advance kernel stores
every recorded collision through a slot -> column map (-1: not recorded;
all walkers: the identity) into its ring of m rows and S columns
(``Population(history_slots=)``; kernels/walkers.cl, and lwd_blocks in
kernels/lwd.cl), with no second population and no second launch; nothing
is read per block. A population without ``history_slots`` (the numpy
reference) records every slot and the driver reads the S columns.
"""
from __future__ import annotations

import numpy as np

from ..errors import UserError
from .keys import STREAM_HISTORY, generator

__all__ = ["HISTORY_WALKERS", "history_slots", "Recorder"]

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


class Recorder:
    """The history of an LWD run, in one place: the S columns ``slots``
    of the last m collisions, kept in the population's ring (m rows; only
    the sampled slots where the population records ``history_slots``)."""

    def __init__(self, m: int, slots):
        self.m, self.slots = int(m), slots

    def arrays(self, pop):
        """(history_k, history_p), each (m, S), oldest first."""
        return pop.history(self.slots)

    def restore(self, snap, N: int):
        """Resume from a checkpoint ``snap``: the rows for the population's
        ring ((hk, hp), each (rows, N); unrecorded slots 0, never read), or
        None without a history."""
        if "history_slots" in snap and not np.array_equal(snap["history_slots"], self.slots):
            raise UserError("resume: the stored history records other walkers (history_slots differ)")
        if not self.m:
            return None
        hk = np.zeros((snap["history_k"].shape[0], N))
        hp = np.zeros_like(hk)
        hk[:, self.slots] = snap["history_k"]
        hp[:, self.slots] = snap["history_p"]
        return hk, hp
