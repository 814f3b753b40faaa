"""The population protocol: what every walker population offers -- the
engine's ``Population`` and the numpy ``pybill.lwd.ReferencePopulation`` --
and the capabilities it declares.

A population class has the members of ``PopulationProtocol`` and a class
attribute ``capabilities``, a frozenset of the names below; code that drives
a population (``pybill.lwd.LWD``) chooses what to use from these
declarations once, never by probing signatures or attributes.
"""
from __future__ import annotations

from typing import Protocol, runtime_checkable

__all__ = ["ADVANCE_OUT", "CAPABILITIES", "DEVICE_SURFACE", "GATHER_UNCHECKED", "HISTORY_BY_SLOT", "HISTORY_SLOTS",
           "RESTART_STEP", "PopulationProtocol", "capabilities_of"]

#: advance(n, out=) fills the caller's (N,) float64 array with the log-stretch
ADVANCE_OUT = "advance_out"
#: gather(indices, check=False) skips the range check (indices in range by construction)
GATHER_UNCHECKED = "gather_unchecked"
#: history_trace=False: the history kept by slot (a gather leaves it as it is)
HISTORY_BY_SLOT = "history_by_slot"
#: history_slots=: only the sampled slots' history is recorded
HISTORY_SLOTS = "history_slots"
#: step=: the population starts at a given collision number (exact resume)
RESTART_STEP = "restart_step"
#: the device surface for kernels made outside it (buffers, spare_buffers,
#: table_buffers, history_ring, commit_steps, gather(device_indices=); an
#: engine Population: pybill.lwd.device runs LWD blocks on it)
DEVICE_SURFACE = "device_surface"

CAPABILITIES = frozenset({ADVANCE_OUT, GATHER_UNCHECKED, HISTORY_BY_SLOT, HISTORY_SLOTS, RESTART_STEP,
                          DEVICE_SURFACE})


@runtime_checkable
class PopulationProtocol(Protocol):
    """What every population offers. ``Population(engine, system, k, p, *,
    v=None, table_index=None, ids=None, seed=0, eps=0.0, history_len=0,
    history_every=1, ...)`` builds one; ``needs_engine``: whether it needs
    an OpenCL Engine; ``capabilities``: the names above it supports."""

    needs_engine: bool
    capabilities: frozenset
    n: int
    step: int
    history_len: int

    def advance(self, n_collisions: int):
        """Advance every walker; the log-stretch (N,) of each."""

    def gather(self, indices, ids=None):
        """Replace the population by old[indices], with fresh (or the given) ids."""

    def to_host(self):
        """The walkers on the host (a PopulationState)."""

    def history(self, slots=None):
        """(hk, hp), each (m, S): the recorded phase points of ``slots``."""


def capabilities_of(cls) -> frozenset:
    """The capabilities a population class declares (none when it declares
    nothing)."""
    caps = frozenset(getattr(cls, "capabilities", frozenset()))
    unknown = caps - CAPABILITIES
    if unknown:
        from ..errors import UserError
        raise UserError(f"{getattr(cls, '__name__', cls)} declares unknown capabilities {sorted(unknown)}")
    return caps
