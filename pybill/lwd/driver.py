"""The Lyapunov-weighted dynamics (LWD) driver, in the style of emcee's
``EnsembleSampler``: ``LWD(system, alpha, ...)``, ``sample(n_blocks)`` (a
generator yielding a ``State`` per block), ``run(n_blocks)`` (to the end,
with a progress bar, returning a ``Result``). This module keeps the
parameters, the loop, the records, the checkpoints and Lambda; the block
step is a strategy (``pybill.lwd.steppers``, chosen once per ``sample``
call), the set-up is in ``pybill.lwd.setup``, the ancestry in
``pybill.lwd.ancestry``, the history in ``pybill.lwd.history``. The
algorithm, batched and keyed runs and reproducibility: ``pybill.lwd`` and
docs/lwd.md.
"""
from __future__ import annotations

import time

import numpy as np

from ..util.deprecation import renamed_kwargs
from ..util.progress import progress as progress_bar
from ..util.signals import Deferred
from .ancestry import Ancestry
from .backends import MemoryBackend
from .history import HISTORY_WALKERS, Recorder, history_slots
from .meta import table_fingerprint
from .resample import Resampler
from .setup import RunSetup, blocks_to_run, checked_parameters
from .state import Result, State
from .steppers import Limits, StepContext, choose_stepper

#: default noise amplitude: after each collision k += EPS g1, p += EPS g2 (g standard
#: normal); small against islands of ~1e-2, large enough to separate clones in the sea
DEFAULT_EPS = 1e-3
#: default number of recorded collisions per walker (the paper's figures)
DEFAULT_HISTORY = 100
#: walkers per table up to which whole blocks run on the device, many per
#: launch (``steppers.DeviceBlocks``; one work group per table)
DEVICE_BLOCKS_MAX_WALKERS = 8192
#: larger runs of one table (systematic): the whole resampling of each block
#: on the device (``steppers.DeviceResampling``; False: the cumulative
#: weights, floors and parents in numpy -- the same numbers)
DEVICE_RESAMPLING = True
#: walkers from which the block-by-block path weights (one table: resamples) on the device
DEVICE_RESAMPLING_MIN_WALKERS = 1 << 16
#: walker-collisions per launch of whole blocks (~0.3 s on one CPU core): blocks per launch = this // (N tau)
DEVICE_BLOCKS_WORK = 1 << 24


class LWD(RunSetup):
    """Lyapunov-weighted dynamics on a walker population.

    system: a Table, a TestMap, or a list of G Tables (batched run).
    alpha: float, or (G,) floats (one per table).
    n_walkers: walkers per table (default 1000).
    tau: collisions per cloning interval (one ``advance`` launch), >= 1.
    eps: noise amplitude (default DEFAULT_EPS = 1e-3), >= 0.
    seed: int in [0, 2^64); seeds the initial points, the engine noise and
        the resampling.
    k0, p0: optional initial points, (n_walkers,) or (G*n_walkers,); default:
        the invariant measure (k uniform on [0, perimeter), p uniform).
    warmup: blocks excluded from Lambda; default None = 10% of the blocks of
        the first ``sample``/``run`` call.
    history_len: recorded collisions per walker m (default 100; 0: none).
    history_walkers: walkers recorded per table: an int >= 1 (all walkers
        when n_walkers is not larger; default 10^4) or "all" (see
        ``pybill.lwd.history`` for what is recorded).
    method: "systematic" (default) or "multinomial".
    engine: a ``pybill.engine.Engine`` (default: Engine(device=None,
        precision="double")).
    backend: a MemoryBackend (default) or NpzBackend; with ``resume=True``
        a backend holding a checkpoint continues that run: every parameter
        that decides the run (``meta.RESUME_FIELDS``: the tables' pieces,
        alpha, eps, tau, n_walkers, seed, warmup, history, method, group
        keys, precision, device kind) must equal the stored one, else a
        UserError naming the field; ``allow_other_device=True`` continues a
        run on another kind of device (its numbers then differ from an
        uninterrupted run's in the last bits; ``meta.check_resume``).
    checkpoint_every: blocks between checkpoints (0: none in between);
        checkpoint_seconds: also checkpoint when this many seconds passed
        since the last one (None: never by time). ``sample`` always writes
        a checkpoint when it stops after a whole block (end, break,
        exception between blocks). Checkpoints never change the run.
    population_cls: the Population class (default ``pybill.engine.Population``).
    group_keys: optional (G,) distinct ints in [0, 2^32): per-table keying
        (``pybill.lwd``); the run of group g then depends only on (seed, key_g,
        table g, alpha_g, n_walkers, tau, eps, method), not on the batch.
    meta: extra entries stored with the run's parameters (``pybill lwd``
        stores the collisions asked for, ``steps``).
    """

    def __init__(self, system, alpha, n_walkers: int = 1000, tau: int = 1, eps: float = DEFAULT_EPS,
                 seed: int = 0, *, k0=None, p0=None, warmup: int | None = None,
                 history_len: int = DEFAULT_HISTORY, history_walkers=HISTORY_WALKERS,
                 method: str = "systematic", engine=None, backend=None, resume: bool = False,
                 checkpoint_every: int = 0, checkpoint_seconds: float | None = None,
                 population_cls=None, label: str = "", progress_desc: str = "LWD", group_keys=None,
                 meta: dict | None = None, allow_other_device: bool = False):
        vars(self).update(checked_parameters(system, alpha, n_walkers, tau, eps, seed, warmup, history_len,
                                             history_walkers, method, checkpoint_every, checkpoint_seconds,
                                             group_keys))
        self.backend = backend if backend is not None else MemoryBackend()
        self.progress_desc, self.label = progress_desc, label
        self._extra_meta = dict(meta or {})
        self._engine, self._pop_cls = engine, population_cls
        self.timing = {"advance": 0.0, "resample": 0.0, "gather": 0.0, "other": 0.0}
        self._fingerprint = table_fingerprint(self.systems)
        self.allow_other_device = bool(allow_other_device)
        self._pop = self._keyed = self._ctx = self.stepper = None  # (population, KeyedIds, StepContext, strategy)
        self.ancestry = Ancestry(self.groups, self.method)
        self.history_slots = history_slots(self.n_walkers, self.groups.G, self.history_walkers, self.seed,
                                           self.words)
        self.recorder = Recorder(self.history_len, self.history_slots)
        self._k0, self._p0 = k0, p0
        self._block = self._nacc = 0
        self._lsum = np.zeros(self.groups.G)  # sum of log mean weights after the warm-up
        self._ck_block, self._ck_time = -1, time.monotonic()  # (the last checkpoint)
        self._snap_cache = None  # (block, snapshot) read at that block
        if resume:
            self._resume()

    # ------------------------------------------------------------- the loop
    def _choose(self):
        """The block step of this ``sample`` call (``steppers.choose_stepper``,
        from the configuration and this module's limits as they are now)."""
        pop = self.start()
        if self._ctx is None:
            self._ctx = StepContext(pop, self.groups, self.alpha, self.tau, self.seed, self.words, self.method,
                                    self.n_walkers, Resampler(self.groups, self.method), self.ancestry,
                                    self._keyed, self.checkpoint_every, self.timing)
        self.stepper = choose_stepper(self._ctx, Limits(DEVICE_BLOCKS_MAX_WALKERS, DEVICE_BLOCKS_WORK,
                                                        DEVICE_RESAMPLING_MIN_WALKERS, DEVICE_RESAMPLING))
        return self.stepper

    @renamed_kwargs(progress_bar="progress")
    def sample(self, n_blocks: int | None = None, *, n_collisions: int | None = None, progress=None):
        """Run ``n_blocks`` more blocks of ``tau`` collisions; yield a State
        after each. Checkpoints every ``checkpoint_every`` blocks and every
        ``checkpoint_seconds``, and -- in a ``finally`` -- when it stops after
        a whole block: at the end (marked complete), at a ``break`` of the
        caller, or at an exception raised between blocks. An exception inside
        a block leaves the last checkpoint as it was. SIGINT (Ctrl-C) and
        SIGTERM (in the main thread) wait for the end of the block (or of
        the set-up), which is checkpointed; then the signal acts as it would
        have (KeyboardInterrupt, the ``pybill`` command's exit 130 / 143, or
        SIGTERM's default end of the process). A second signal acts at once.

        Whole blocks on the device (``steppers.DeviceBlocks``, small
        populations) come several per launch: their States after it, a
        ``break`` at its end (launches end on multiples of
        ``checkpoint_every``). ``n_collisions``: ``n_blocks = n_collisions /
        tau``. (``progress``: for :meth:`run`'s signature; no bar here.)"""
        n_blocks = blocks_to_run(n_blocks, n_collisions, self.tau)
        # Ctrl-C / SIGTERM: the block in progress ends, is checkpointed, then the signal acts
        # (during the set-up too: the start of the run is checkpointed, so --resume finds it)
        sig = Deferred("saving a checkpoint at the end of the block")
        sig.arm()
        try:
            stepper = self._choose()
            if self.warmup is None:
                self.warmup = n_blocks // 10
                self.backend.set_meta(warmup=self.warmup)
        except BaseException:
            sig.disarm()
            raise
        if sig.signum is not None:
            self.checkpoint(complete=False)
            sig.deliver()
        whole, done = True, 0  # (whole: the state is that of the end of a block)
        try:
            while done < n_blocks:
                sig.arm()
                whole = False
                states = [self._record(*rec) for rec in stepper.step(self._block, n_blocks - done)]
                whole = True
                done += len(states)
                t0 = time.perf_counter()
                self._maybe_checkpoint(done == n_blocks, sig)
                self.timing["other"] += time.perf_counter() - t0
                sig.deliver()
                yield from states
        finally:
            sig.disarm()
            if whole and self._ck_block != self._block:
                self.checkpoint(complete=done == n_blocks)

    def _record(self, log_mean_w, ess, ancestors=None) -> State:
        """Store one block's records ((G,) each; ``ancestors`` None: the ancestry
        holder's count), add it to Lambda after the warm-up; its State."""
        self._block += 1
        self.backend.save_step(log_mean_w, ess, self.ancestors() if ancestors is None else ancestors)
        warm = self._block <= self.warmup
        if not warm:
            self._lsum += log_mean_w
            self._nacc += 1
        return State(self._block, self._block * self.tau, log_mean_w, ess, self.Lambda(), warm)

    def _maybe_checkpoint(self, complete: bool, sig=None) -> None:
        """Checkpoint when one is due (every ``checkpoint_every`` blocks,
        ``checkpoint_seconds``) or a signal waits in ``sig`` (a Deferred)."""
        if (self.checkpoint_every and self._block % self.checkpoint_every == 0) or (
                self.checkpoint_seconds and time.monotonic() - self._ck_time >= self.checkpoint_seconds) or (
                sig is not None and sig.signum is not None):
            self.checkpoint(complete=complete)

    def Lambda(self) -> np.ndarray:
        """(G,) current estimate of Lambda(alpha) per collision (nan if no
        block after the warm-up yet)."""
        if self._nacc == 0:
            return np.full(self.groups.G, np.nan)
        return self._lsum / (self._nacc * self.tau)

    @renamed_kwargs(progress_bar="progress")
    def run(self, n_blocks: int | None = None, *, n_collisions: int | None = None, progress=None) -> Result:
        """Run ``n_blocks`` more blocks of tau collisions (or ``n_collisions``
        more collisions, a multiple of tau) to the end and return the Result;
        with a file backend, the file then holds it. ``progress``: the bar
        (True, False, or None: on a terminal, ``PYBILL_PROGRESS``)."""
        n_blocks = blocks_to_run(n_blocks, n_collisions, self.tau)
        for _ in progress_bar(self.sample(n_blocks), total=int(n_blocks), desc=self.progress_desc,
                              enabled=progress):
            pass
        return self.result()

    # --------------------------------------------------------------- output
    def ancestors(self) -> np.ndarray:
        """(G,) number of distinct initial walkers with surviving descendants."""
        return self.ancestry.distinct()

    def checkpoint(self, complete: bool = False) -> None:
        """Hand the current snapshot and Lambda (G,) to the backend (a file
        backend writes them atomically). The population on the device is only read."""
        self.backend.checkpoint(self.snapshot(), Lambda=self.Lambda(), complete=np.bool_(complete))
        self._ck_block = self._block
        self._ck_time = time.monotonic()

    def result(self, final: bool = False) -> Result:
        """The Result now (``final=True``: also checkpoint it as complete,
        when the last checkpoint is not of this block already)."""
        snap = self.snapshot()
        lam, anc = self.Lambda(), self.ancestors()
        if final and self._ck_block != self._block:
            self.checkpoint(complete=True)
        return Result(Lambda=lam, log_mean_w=self.backend.get("log_mean_w"),
                      ess=self.backend.get("ess"), ancestors=anc, k=snap["k"], p=snap["p"],
                      v=snap["v"], table_index=snap["table_index"].astype(np.int64),
                      history_k=snap["history_k"], history_p=snap["history_p"],
                      meta=self.meta() | {"warmup": self.warmup}, history_slots=self.history_slots)
