"""The set-up of an LWD run: its checked parameters, its initial points and
its population (``pybill.lwd.LWD`` calls these; the numbers of a run do not
depend on how they are spelt here)."""
from __future__ import annotations

import math

import numpy as np

from .. import __version__
from ..engine.protocol import HISTORY_BY_SLOT, HISTORY_SLOTS, RESTART_STEP, capabilities_of
from ..errors import UserError
from .ancestry import Ancestry
from .keys import STREAM_INIT, KeyedIds, check_keys, generator, group_words
from .meta import LWD_FORMAT, check_resume, check_snapshot, device_kind
from .resample import METHODS, Groups

__all__ = ["RunSetup", "blocks_to_run", "check_int", "checked_parameters", "domain", "initial_points", "make_population", "system_list"]


def system_list(system):
    """(list of systems, is_batched)."""
    if isinstance(system, (list, tuple)):
        if not system:
            raise UserError("system is an empty list of tables")
        return list(system), True
    return [system], False


def domain(s):
    """(k range, p range) of a system's phase space for uniform starts."""
    P = getattr(s, "perimeter", None)
    if P is None:
        P = getattr(s, "period", 1.0)
    lo = getattr(s, "p_range", None)
    if lo is not None:
        return float(P), tuple(lo)
    # billiard tables: p = cos(phi) in (-1, 1); test maps: the unit torus
    return float(P), ((-1.0, 1.0) if hasattr(s, "kappa") else (0.0, 1.0))


def check_int(name, v, lo):
    if isinstance(v, bool) or int(v) != v or v < lo:
        raise UserError(f"{name} must be an integer >= {lo}, got {v!r}")
    return int(v)


def blocks_to_run(n_blocks, n_collisions, tau: int) -> int:
    """Blocks to run from ``n_blocks`` or ``n_collisions`` (a multiple of tau), exactly one given."""
    if (n_blocks is None) == (n_collisions is None):
        raise UserError(f"give n_blocks or n_collisions (= n_blocks x tau {tau}), exactly one, got "
                        f"n_blocks={n_blocks!r}, n_collisions={n_collisions!r}")
    if n_collisions is not None:
        c = check_int("n_collisions", n_collisions, 0)
        if c % tau:
            raise UserError(f"n_collisions {c} must be a multiple of tau {tau}")
        return c // tau
    return check_int("n_blocks", n_blocks, 0)


def checked_parameters(system, alpha, n_walkers, tau, eps, seed, warmup, history_len, history_walkers, method,
                       checkpoint_every, checkpoint_seconds, group_keys) -> dict:
    """The run's parameters, checked (a UserError naming the first bad
    value), as the attributes of ``LWD``: systems, batched, system, alpha
    (G,), n_walkers, tau, eps, seed, warmup, history_len, history_walkers
    (None: all), method, checkpoint_every, checkpoint_seconds, groups,
    group_keys, words."""
    systems, batched = system_list(system)
    G = len(systems)
    a = np.asarray(alpha, dtype=np.float64)
    if a.ndim > 1 or (a.ndim == 1 and a.size != G) or not np.all(np.isfinite(a)):
        raise UserError(f"alpha must be a finite number or {G} numbers, got {alpha!r}")
    out = {"n_walkers": check_int("n_walkers", n_walkers, 1), "tau": check_int("tau", tau, 1)}
    if not (eps >= 0 and math.isfinite(eps)):
        raise UserError(f"eps must be finite and >= 0, got {eps!r}")
    out["seed"] = check_int("seed", seed, 0)
    if out["seed"] >= 2**64:
        raise UserError(f"seed must be < 2**64, got {seed!r}")
    out["warmup"] = None if warmup is None else check_int("warmup (blocks)", warmup, 0)
    out["history_len"] = check_int("history_len", history_len, 0)
    if isinstance(history_walkers, str) and history_walkers == "all":
        out["history_walkers"] = None
    else:
        out["history_walkers"] = check_int("history_walkers (or 'all')", history_walkers, 1)
    if method not in METHODS:
        raise UserError(f"method must be one of {METHODS}, got {method!r}")
    out["checkpoint_every"] = check_int("checkpoint_every", checkpoint_every, 0)
    if checkpoint_seconds is not None and not checkpoint_seconds > 0:
        raise UserError(f"checkpoint_seconds must be > 0 or None, got {checkpoint_seconds!r}")
    keys = None if group_keys is None else check_keys(group_keys, G)
    return out | {"systems": systems, "batched": batched, "system": system, "method": method,
                  "alpha": np.broadcast_to(a, (G,)).astype(np.float64), "eps": float(eps),
                  "checkpoint_seconds": checkpoint_seconds, "groups": Groups(np.full(G, out["n_walkers"])),
                  "group_keys": keys, "words": group_words(keys, G)}


def initial_points(systems, n: int, seed: int, words, k0=None, p0=None):
    """(k, p), each (G n,): the given k0, p0 ((n,) or (G n,)), or uniform
    on each table's phase space from its group's INIT generator."""
    G = len(systems)
    N = G * n
    if k0 is not None or p0 is not None:
        if k0 is None or p0 is None:
            raise UserError("give both k0 and p0, or neither")
        k = np.asarray(k0, dtype=np.float64).ravel()
        p = np.asarray(p0, dtype=np.float64).ravel()
        if k.shape != p.shape or k.size not in (n, N):
            raise UserError(f"k0, p0 must have {n} or {N} entries, got {k.size}, {p.size}")
        return np.resize(k, N), np.resize(p, N)
    k = np.empty(N)
    p = np.empty(N)
    for g, s in enumerate(systems):  # group g: 2n uniforms of its INIT generator
        P, (lo, hi) = domain(s)
        u = generator(seed, words[g], STREAM_INIT).random(2 * n)
        k[g * n:(g + 1) * n] = u[:n] * P
        p[g * n:(g + 1) * n] = lo + u[n:] * (hi - lo)
    return k, p


def make_population(cls, engine, lwd, recorder, k, p, v=None, ids=None, step=0, history=None):
    """The population of run ``lwd`` (its public parameters) of class
    ``cls`` on ``engine`` (None: a class that needs none), its history
    recorded by slot, of the slots of ``recorder`` (a ``history.Recorder``)
    where the class records ``history_slots``; ``history``: rows to start the ring from (resume); ``step``: the
    collision number to start at."""
    caps = capabilities_of(cls)
    if lwd.history_len and HISTORY_BY_SLOT not in caps:
        raise UserError(f"{cls.__name__} has no history_trace: it cannot record the history by slot")
    kw = dict(v=v, ids=ids, seed=lwd.seed, eps=lwd.eps, history_every=1, history_len=lwd.history_len)
    if lwd.batched:
        kw["table_index"] = lwd.groups.gid.astype(np.int32)
    if HISTORY_BY_SLOT in caps:
        kw["history_trace"] = False  # history by slot (pybill.lwd.history)
    if lwd.history_len and HISTORY_SLOTS in caps and recorder.slots.size < lwd.groups.N:
        kw["history_slots"] = recorder.slots  # (the engine writes only the recorded slots)
    if history is not None:
        kw["history"] = history
    if step:
        if RESTART_STEP not in caps:
            raise UserError("this Population cannot restart at a given step: exact resume impossible")
        kw["step"] = int(step)
    return cls(engine, lwd.systems if lwd.batched else lwd.systems[0], k, p, **kw)


class RunSetup:
    """The state of ``pybill.lwd.LWD`` in and out: its stored parameters
    (``meta``), its engine and precision, the creation of its walkers
    (``start``), its resume from a checkpoint and its snapshot (what a
    checkpoint holds)."""

    def meta(self) -> dict:
        """Every parameter of the run (stored in the backend / file)."""
        names = [getattr(s, "name", None) or getattr(s, "spec", None) or repr(s) for s in self.systems]
        return {"format": LWD_FORMAT, "alpha": self.alpha if self.batched else float(self.alpha[0]),
                "n_walkers": self.n_walkers, "tau": self.tau, "eps": self.eps, "seed": self.seed,
                "warmup": -1 if self.warmup is None else self.warmup, "history_len": self.history_len,
                "history_walkers": -1 if self.history_walkers is None else self.history_walkers,
                "method": self.method, "n_groups": self.groups.G,
                "table": self.label or ";".join(str(n) for n in names), "table_fingerprint": self._fingerprint,
                "group_keys": (np.zeros(0, np.int64) if self.group_keys is None
                               else self.group_keys.astype(np.int64)),
                "keyed": self.group_keys is not None, "precision": self.precision, "device": self.device_kind(),
                "version": __version__} | self._extra_meta

    @property
    def precision(self) -> str:
        """'double' or 'single': the engine's precision (the numpy reference: double)."""
        if not getattr(self._pop_cls, "needs_engine", True):
            return "double"
        return str(getattr(self._make_engine(), "precision", "double"))

    def device_kind(self) -> str:
        """The kind of device the run is on (``meta.device_kind``), stored and compared on resume."""
        if not getattr(self._pop_cls, "needs_engine", True):
            return device_kind(population_cls=self._pop_cls)
        return device_kind(self._make_engine())

    def _make_engine(self):
        if self._engine is None:
            from ..engine import Engine
            self._engine = Engine(device=None, precision="double")
        return self._engine

    def _population(self, k, p, **kw):
        cls = self._pop_cls
        if cls is None:
            from ..engine import Population as cls  # noqa: N813
        eng = self._make_engine() if getattr(cls, "needs_engine", True) else None
        return make_population(cls, eng, self, self.recorder, k, p, **kw)

    def start(self):
        """Create the walkers now (else the first ``sample``/``run`` does),
        resetting the backend with the run's parameters; returns the engine
        Population. Idempotent (a resumed run has its population already)."""
        if self._pop is None:
            k, p = initial_points(self.systems, self.n_walkers, self.seed, self.words, self._k0, self._p0)
            ids = None
            if self.group_keys is not None:
                self._keyed = KeyedIds(self.group_keys, self.n_walkers)
                ids = self._keyed.ids
            self._pop = self._population(k, p, ids=ids)
            self.backend.reset(self.meta(), self.groups.G)
        return self._pop

    @property
    def population(self):
        """The engine Population, or None before :meth:`start` / the first
        ``sample``. (Reading it before then once created the walkers: that
        still happens for one release, with a DeprecationWarning.)"""
        if self._pop is None:
            from ..util.deprecation import warn_renamed
            warn_renamed("LWD.population (to create the walkers)", "LWD.start()", "pybill.lwd")
            return self.start()
        return self._pop

    def _resume(self):
        meta, snap = check_snapshot(self.backend)
        if check_resume(meta, self.meta(), self.allow_other_device):
            before = str(meta.get("devices_before", ""))
            self.backend.set_meta(devices_before=(before + "; " if before else "") + str(meta["device"]),
                                  device=self.device_kind())
        self.warmup = None if int(meta["warmup"]) < 0 else int(meta["warmup"])
        self._block = int(snap["block"])
        if self._block != self.backend.iteration:
            raise UserError(f"resume: checkpoint at block {self._block} but {self.backend.iteration} blocks stored")
        hist = self.recorder.restore(snap, self.groups.N)
        self._pop = self._population(snap["k"], snap["p"], v=snap["v"], ids=snap["ids"], step=int(snap["step"]),
                                     history=hist)
        if self.group_keys is not None:
            if "id_counter" not in snap:
                raise UserError("resume: the checkpoint is not from a keyed run (no id_counter)")
            self._keyed = KeyedIds(self.group_keys, self.n_walkers, counters=snap["id_counter"], ids=snap["ids"])
        self.ancestry = Ancestry(self.groups, self.method, snap["ancestor"])
        for row in self.backend.get("log_mean_w")[self.warmup or 0:]:  # (in the live run's order)
            self._lsum += row
            self._nacc += 1
        self._ck_block = self._block

    # ------------------------------------------------------ history, snapshot
    def history(self):
        """(history_k, history_p), each (m, S): the last m <= history_len
        collisions of the S recorded walker slots ``history_slots``, oldest
        first (``pybill.lwd.history``)."""
        return self.recorder.arrays(self.start())

    def snapshot(self) -> dict:
        """Everything needed to continue exactly: walkers, tangent vectors,
        ids, step, history, ancestry, block count (read from the device,
        O(N); the population itself is untouched)."""
        if self._snap_cache is not None and self._snap_cache[0] == self._block:
            return self._snap_cache[1]
        st = self.start().to_host()
        hk, hp = self.history()
        snap = {"k": np.asarray(st.k), "p": np.asarray(st.p), "v": np.asarray(st.v),
                "ids": np.asarray(st.ids), "table_index": np.asarray(self.groups.gid, dtype=np.int32),
                "step": np.int64(st.step), "block": np.int64(self._block),
                "history_k": hk, "history_p": hp, "history_slots": self.history_slots,
                "ancestor": self.ancestry.array().copy(),
                **({} if self._keyed is None else {"id_counter": self._keyed.counters.copy()})}
        self._snap_cache = (self._block, snap)
        return snap
