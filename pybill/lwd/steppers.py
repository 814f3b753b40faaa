"""The block step of an LWD run as a strategy (in the manner of emcee's
moves): advance every walker ``tau`` collisions, weight, resample, copy.

There are three strategies, with the same numbers bit for bit (tested):

- ``DeviceBlocks``: whole blocks on the device, many per launch
  (``LWDKernels.blocks``: advance, weights, systematic resampling, copies,
  ids, ancestry, records): small populations, one table or keyed tables;
- ``DeviceResampling``: block by block, the whole systematic resampling of
  one large group on the device (``LWDKernels.resample_one``); the parents
  stay there (read only for keyed ids and the recorded slots);
- ``HostResampling``: block by block, the indices from the numpy
  ``Resampler`` (the weights on the device for large populations,
  ``LWDKernels.weights``), copied inside the next advance -- any population,
  the numpy one included.

``choose_stepper`` decides once, at the start of a ``sample`` call, from the
run's configuration and the capabilities the population declares
(``pybill.engine.protocol``), never by probing it. A strategy sees only a
``StepContext``: the population through its public surface, the groups,
alpha, tau, the seed and group words, keyed ids, the resampler, the
ancestry holder (``pybill.lwd.ancestry``) and the timing (the history is
recorded by the population's advance kernel: ``pybill.lwd.history``). ``step(block, left)``
runs one or more (at most ``left``) blocks starting after block ``block``
and returns their records; the driver (``pybill.lwd.LWD``) stores them,
checkpoints and sums Lambda.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import NamedTuple, Protocol

import numpy as np

from ..engine.protocol import ADVANCE_OUT, DEVICE_SURFACE, GATHER_UNCHECKED, capabilities_of
from .keys import GroupUniforms, block_uniforms
from .resample import Resampled, block_stats, scale_into

__all__ = ["BlockRecord", "DeviceBlocks", "DeviceResampling", "HostResampling", "Limits", "StepContext", "Stepper",
           "choose_stepper"]


class BlockRecord(NamedTuple):
    """One block's records: log mean weight and ESS (G,) each, and the
    distinct ancestors (G,) counted with it (None: the ancestry holder
    counts them)."""
    log_mean_w: np.ndarray
    ess: np.ndarray
    ancestors: np.ndarray | None = None


@dataclass(frozen=True)
class Limits:
    """Where the strategies apply (``pybill.lwd.driver``'s constants):
    walkers per table up to which whole blocks run on the device, the
    walker-collisions per launch of whole blocks, the walkers from which the
    block-by-block path weights (and, for one table, resamples) on the
    device, and whether one table's resampling may run there."""
    device_blocks_max_walkers: int
    device_blocks_work: int
    device_resampling_min_walkers: int
    device_resampling: bool
    #: on a GPU, one table's walkers above which its blocks go block by block
    #: over many work groups (device resampling) instead of whole blocks in
    #: one work group (one compute unit)
    gpu_one_group_max_walkers: int = 1024


def on_gpu(pop) -> bool:
    """True when the population runs on an OpenCL GPU (its engine's device type)."""
    dev = getattr(getattr(pop, "engine", None), "device", None)
    try:
        import pyopencl as cl
        return bool(dev is not None and dev.type & cl.device_type.GPU)
    except (ImportError, AttributeError):
        return False


@dataclass
class StepContext:
    """What a strategy works over (``pybill.lwd.LWD`` makes it once per run)."""
    pop: object  # the population (its public surface)
    groups: object  # resample.Groups
    alpha: np.ndarray  # (G,)
    tau: int
    seed: int
    words: list  # (G,) group words (keys.group_words)
    method: str
    n_walkers: int
    resampler: object  # resample.Resampler
    ancestry: object  # ancestry.Ancestry
    keyed: object = None  # keys.KeyedIds of a keyed run, or None
    checkpoint_every: int = 0
    timing: dict = field(default_factory=dict)
    kernels: object = None  # the LWDKernels of ``pop`` (made once, kept across sample calls)

    def device_kernels(self):
        """The LWDKernels of the population (an engine population in double
        precision declaring DEVICE_SURFACE), or None."""
        pop = self.pop
        if DEVICE_SURFACE not in capabilities_of(type(pop)) or pop.engine.dtype != np.float64:
            return None
        if self.kernels is None or self.kernels.pop is not pop:
            from .device import LWDKernels
            self.kernels = LWDKernels(pop, self.groups.G, self.n_walkers)
        return self.kernels

    def add_time(self, **seconds) -> None:
        for k, v in seconds.items():
            self.timing[k] = self.timing.get(k, 0.0) + v


class Stepper(Protocol):
    """A block step: ``name`` and ``step(block, left)`` -> [BlockRecord, ...]
    (between 1 and ``left`` blocks, run after block ``block``)."""
    name: str

    def step(self, block: int, left: int) -> list:
        ...


class DeviceBlocks:
    """Whole blocks on the device, several per launch (``LWDKernels.blocks``)."""
    name = "device-blocks"

    def __init__(self, ctx: StepContext, kern, work: int):
        self.ctx, self.kern, self.work = ctx, kern, int(work)

    def _chunk(self, block: int, left: int) -> int:
        """Blocks of the next launch: work // (N tau), no more than ``left``,
        ending on a multiple of checkpoint_every."""
        c = self.ctx
        B = max(1, self.work // (c.groups.N * c.tau))
        if c.checkpoint_every:
            B = min(B, c.checkpoint_every - block % c.checkpoint_every)
        if c.keyed is not None:  # (counters that would pass 2^32: the per-block path says so)
            room = int(((1 << 32) - int(c.keyed.counters.max())) // c.n_walkers)
            B = min(B, max(room, 1))
        return min(B, left)

    def step(self, block: int, left: int) -> list:
        c = self.ctx
        t0 = time.perf_counter()
        B = self._chunk(block, left)
        U = block_uniforms(c.seed, c.words, block, B)
        if c.keyed is not None:
            ctr, keyhi = c.keyed.counters, c.keyed.keys << np.uint64(32)
        else:
            ctr, keyhi = np.array([c.pop.next_id], np.uint64), np.zeros(1, np.uint64)
        mx, s1, Q, flags, anc, ctr, last = self.kern.blocks(B, c.tau, c.alpha, U, c.ancestry.to_host(), ctr, keyhi)
        c.ancestry.replace(last)
        if c.keyed is not None:
            c.keyed.counters = ctr
            c.keyed.ids = c.pop.to_host().ids
        lm, ess = block_stats(mx, s1, Q, c.n_walkers, (flags & 1).astype(bool))  # (B, G): the per-block formula
        c.add_time(advance=time.perf_counter() - t0)
        return [BlockRecord(lm[j], ess[j], anc[j]) for j in range(B)]


class _PerBlock:
    """One block: advance, resample, copy (the two block-by-block strategies)."""

    def __init__(self, ctx: StepContext):
        self.ctx = ctx
        caps = capabilities_of(type(ctx.pop))
        self._gkw = {"check": False} if GATHER_UNCHECKED in caps else {}  # (our indices: in range)
        self._A = np.empty(ctx.groups.N) if ADVANCE_OUT in caps else None  # (log-stretch buffer, reused)

    def step(self, block: int, left: int) -> list:
        c = self.ctx
        t0 = time.perf_counter()
        self.advance()  # (the history recorded by the advance kernel itself)
        t1 = time.perf_counter()
        r = self.resample(block)
        t2 = time.perf_counter()
        if not r.identity:  # (no copy when nobody was cloned: walkers keep their ids/noise)
            ids = {} if c.keyed is None else {"ids": c.keyed.after_resample(r.indices)}
            self.gather(r, ids)
        c.add_time(advance=t1 - t0, resample=t2 - t1, gather=time.perf_counter() - t2)
        return [BlockRecord(r.log_mean_w, r.ess)]


class HostResampling(_PerBlock):
    """Block by block, the indices from the numpy ``Resampler`` (``kern``:
    LWDKernels for the weights on the device, or None: numpy)."""
    name = "host-resampling"

    def __init__(self, ctx: StepContext, kern=None):
        super().__init__(ctx)
        g = ctx.groups.gid
        a = ctx.alpha
        self._alpha_w = a[g] if a.size > 1 and np.any(a != a[0]) else a[0]
        self._x = np.empty(ctx.groups.N)  # (log-weights of a block)
        self._weights = None if kern is None else (lambda mx: kern.weights(ctx.alpha, mx))

    def advance(self):
        c = self.ctx
        self._logA = c.pop.advance(c.tau, out=self._A) if self._A is not None else c.pop.advance(c.tau)

    def resample(self, block: int):
        c = self.ctx
        scale_into(self._logA, self._alpha_w, self._x)
        return c.resampler(self._x, GroupUniforms(c.seed, c.words, c.groups.sizes, block), weights=self._weights)

    def gather(self, r, ids):
        c = self.ctx
        c.pop.gather(r.indices, **self._gkw, **ids)
        c.ancestry.take(r.indices)


class DeviceResampling(_PerBlock):
    """Block by block, the systematic resampling of one group on the device
    (``LWDKernels.resample_one``); the parents stay there unless keyed ids
    need them, and so do the ancestors."""
    name = "device-resampling"

    def __init__(self, ctx: StepContext, kern):
        super().__init__(ctx)
        self.kern = kern

    def advance(self):
        self.ctx.pop.advance(self.ctx.tau, read=False)

    def resample(self, block: int):
        c = self.ctx
        u = GroupUniforms(c.seed, c.words, c.groups.sizes, block).random(1)[0]
        mx, mn, s1, Q, ident, idx = self.kern.resample_one(c.alpha[0], u, c.keyed is not None)
        lm, ess = block_stats(np.array([mx]), np.array([s1]), np.array([Q]), c.n_walkers, np.array([mn == mx]))
        return Resampled(c.resampler.arange if ident else idx, lm, ess, ident)

    def gather(self, r, ids):
        c = self.ctx
        c.pop.gather(r.indices, **self._gkw, **ids, device_indices=self.kern.src)
        c.ancestry.device_step(self.kern)


def choose_stepper(ctx: StepContext, limits: Limits):
    """The strategy of a run's blocks, from its configuration and the
    capabilities its population declares (module doc): whole blocks on the
    device for an engine population in double precision, systematic
    resampling, one table or keyed tables, <= ``device_blocks_max_walkers``
    walkers per table and one launch per block of the per-block path; else block by block, with the
    resampling of one unpadded systematic group on the device from
    ``device_resampling_min_walkers`` walkers (``device_resampling``), or on
    the host (its weights on the device from that size). On a GPU
    (:func:`on_gpu`), one table of more than ``gpu_one_group_max_walkers``
    walkers goes block by block with the resampling on the device, so that
    its advance spreads over many work groups."""
    from ..engine.population import MAX_WORK_PER_LAUNCH
    pop, G, N = ctx.pop, ctx.groups.G, ctx.groups.N
    systematic = ctx.method == "systematic"
    blocks = (systematic and ctx.n_walkers <= limits.device_blocks_max_walkers
              and (G == 1 or ctx.keyed is not None) and N * ctx.tau <= MAX_WORK_PER_LAUNCH
              and pop.history_every == 1)
    # a GPU: one table of many walkers in one work group would use one compute unit of many, so it
    # goes block by block (the resampling on the device over many work groups): the same numbers
    gpu_wide = G == 1 and N > limits.gpu_one_group_max_walkers and on_gpu(pop)
    blocks = blocks and not gpu_wide
    kern = (ctx.device_kernels() if blocks or gpu_wide or N >= limits.device_resampling_min_walkers
            else None)
    if kern is not None and blocks:
        return DeviceBlocks(ctx, kern, limits.device_blocks_work)
    if kern is not None and limits.device_resampling and G == 1 and systematic and pop.padded_n == N:
        return DeviceResampling(ctx, kern)
    return HostResampling(ctx, kern)
