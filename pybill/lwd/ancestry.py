"""The ancestry of an LWD run, in one place: the ancestor (initial slot)
of every walker and the number of distinct ancestors per group.

The ancestors live on the host (an (N,) int32 array, taken through the
parents of every host-resampled block) or, after blocks resampled on the
device (``LWDKernels.ancestry``), on the device, where the count of the last
block is made; they come back to the host when a block is resampled on the
host again, and are read (not moved) for a snapshot. Whole blocks on the
device hand back the host array and a count per block. Every strategy of
``pybill.lwd.steppers`` goes through this holder; the numbers do not depend
on where the ancestors were.
"""
from __future__ import annotations

import numpy as np

from .resample import distinct_per_group, distinct_sorted_per_group, take_into

__all__ = ["Ancestry"]


class Ancestry:
    """Ancestors of G groups of walkers (``groups``: a ``resample.Groups``);
    ``method``: the resampling method (systematic keeps each group's
    ancestors sorted). ``anc``: (N,) int32 to start from (resume; default:
    every walker its own ancestor)."""

    def __init__(self, groups, method: str, anc=None):
        self.groups, self.method = groups, method
        N = groups.N
        self._host = np.arange(N, dtype=np.int32) if anc is None else np.asarray(anc, np.int32).copy()
        self._spare = np.empty(N, dtype=np.int32)
        self._dev = None  # the LWDKernels holding the ancestors on the device, or None
        self._count = None  # (G,) distinct ancestors counted on the device

    @property
    def on_device(self) -> bool:
        """Whether the ancestors live on the device now."""
        return self._dev is not None

    def take(self, indices) -> None:
        """A block resampled on the host: ancestors <- ancestors[indices]."""
        self.to_host()
        take_into(self._host, indices, self._spare)
        self._host, self._spare = self._spare, self._host

    def device_step(self, kern) -> None:
        """A block resampled on the device (``kern``: its LWDKernels, after
        ``resample_one``): the ancestors follow there (uploaded once) and
        are counted there."""
        self._count = np.array([kern.ancestry(self._host)], np.int64)
        self._dev = kern

    def to_host(self) -> np.ndarray:
        """Bring the ancestors back to the host for good; the (N,) array."""
        if self._dev is not None:
            self._dev.ancestors_host(self._host)
            self._dev.drop_ancestry()
            self._dev, self._count = None, None
        return self._host

    def replace(self, anc) -> None:
        """The (N,) ancestors computed elsewhere (whole blocks on the device)."""
        self.to_host()
        self._host = np.asarray(anc, np.int32)

    def array(self) -> np.ndarray:
        """(N,) int32 ancestors now (read back from the device when they live there)."""
        if self._dev is not None:
            self._dev.ancestors_host(self._host)
        return self._host

    def distinct(self) -> np.ndarray:
        """(G,) number of distinct initial walkers with surviving descendants."""
        if self._count is not None:
            return self._count
        if self.method == "systematic":  # (ancestors then sorted in each group: no scatter)
            return distinct_sorted_per_group(self._host, self.groups.G)
        return distinct_per_group(self._host, self.groups)
