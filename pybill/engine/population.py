"""A population of walkers held on an OpenCL device.

Memory per walker (double): k, p, v0, v1, logA (8 bytes each), table index
(4), id (8) = 52 bytes, twice once ``gather`` has run (old and new buffers),
plus 2 * 8 * history_len for the history ring (once: ``gather`` does not copy
it), plus on the host at most 4 * history_len bytes of int32 gather maps
(the lazy history, see ``pybill.engine.history``). With ``history_slots``
(S sampled slots) the ring has S columns: 2 * 8 * history_len bytes per
sampled walker, plus 4 bytes per walker for the slot -> column map.
"""
from __future__ import annotations

import contextlib
import math
from types import MappingProxyType
from typing import NamedTuple

import numpy as np

from ..util.deprecation import renamed_kwargs, warn_renamed
from .engine import Engine
from .history import LazyHistory as _LazyHistory
from .kargs import COPY_WALKERS, advance_signature
from .protocol import CAPABILITIES
from . import walker_inputs as wi
from .systems import TestMap, pack_tables
from ..errors import UserError

# walker-steps per launch above which advance() splits into several launches
# (results are bit-identical either way; keeps each launch short)
MAX_WORK_PER_LAUNCH = 1 << 27
# convex tables of more pieces than this take the general path (their
# pieces stay in memory instead of registers)
MAX_REGISTER_PIECES = 8
# a general table of at most this many pieces, alone in its launch, gets
# unrolled piece loops (a program per piece count, as convex tables get one
# per PYB_MAXP); mixed launches loop over the pieces at run time
MAX_UNROLLED_PIECES = 32
#: walker-collisions one advance() call may do: about 30 min at the 6e7/s of
#: one CPU device (the command line's --yes threshold); longer runs call
#: advance in pieces, which give the same numbers (the noise is keyed by step)
MAX_WORK_PER_CALL = 10 ** 11


def check_call_work(n_collisions: int, n_walkers: int, limit: float = MAX_WORK_PER_CALL) -> None:
    """Refuse (UserError) one advance() of more than ``limit`` walker-collisions."""
    if float(n_collisions) * n_walkers > limit:
        from ..errors import UserError
        raise UserError(f"advance({n_collisions}) of {n_walkers} walkers is {float(n_collisions) * n_walkers:.3g} walker-collisions "
                        f"in one call, above the limit of {limit:.0e} (pybill.engine.population.MAX_WORK_PER_CALL, "
                        "about 30 min on one CPU device): call advance in pieces (they give the same numbers)")


class Escapes(NamedTuple):
    """The escapes of an open billiard's walkers (``Population.escapes``),
    each (N,): collision (int64, 0: not escaped), time (float64), hole
    (int64, -1: not escaped)."""
    collision: np.ndarray
    time: np.ndarray
    hole: np.ndarray


class PopulationState(NamedTuple):
    """Host copy of a population. k, p, table_index, ids: (N,); v: (N, 2)."""
    k: np.ndarray
    p: np.ndarray
    v: np.ndarray
    table_index: np.ndarray
    ids: np.ndarray
    step: int


int_arg = wi.int_arg


def kernel_memory(kernel, device) -> dict:
    """{private_bytes, local_bytes, work_group_size} of a pyopencl Kernel
    on ``device`` (None where the driver does not say)."""
    import pyopencl as cl
    out = {}
    for key, info in (("private_bytes", cl.kernel_work_group_info.PRIVATE_MEM_SIZE),
                      ("local_bytes", cl.kernel_work_group_info.LOCAL_MEM_SIZE),
                      ("work_group_size", cl.kernel_work_group_info.WORK_GROUP_SIZE)):
        try:
            out[key] = int(kernel.get_work_group_info(info, device))
        except cl.Error:  # pragma: no cover - driver specific
            out[key] = None
    return out


class Population:
    """N walkers (phase point, tangent vector, log-stretch, table, id) on a device.

    engine: an Engine. system: a Table, a list of Tables (then
    ``table_index`` (N,) picks each walker's table) or a TestMap.
    k, p: (N,) initial phase points (Birkhoff k in length units, p = cos phi;
    for a TestMap x, y in [0, 1)); k is reduced modulo the perimeter.
    v: (N, 2) initial tangent vectors (dr, dv), normalised (default (1,1)/sqrt 2).
    ids: (N,) uint64 stable walker ids (default arange(N)); the noise of a
    walker at collision n is keyed by (seed, id, n). seed: int in [0, 2^64).
    eps: noise strength >= 0 (0: deterministic map; see README.md).
    history_len, history_every: keep the last history_len phase points
    recorded at every history_every-th collision. tangent: evolve tangent
    vectors (advance() then returns the log-stretch; False: returns None).
    step: collisions already done (default 0): the noise of the next
    collision is keyed by this number, so a population rebuilt from a
    snapshot (k, p, v, ids, step) continues bit for bit (resume).
    history: optional (hk, hp), each (m, N), m <= min(history_len,
    step // history_every): the last m recorded points to start from.
    history_trace: True (default): ``history()`` traces each walker's
    ancestors back through ``gather`` (lazy, see pybill.engine.history);
    False: the history is kept by slot -- column i holds what the walkers
    that occupied slot i recorded, a ``gather`` leaves the ring as it is and
    keeps no gather maps (the LWD's recorded walkers, pybill.lwd.history).
    history_slots: optional (S,) slots (with history_trace=False): only
    these slots are recorded (``history`` takes only these; the LWD's
    sample), and the population keeps its size. The advance kernel stores
    each recorded collision through a slot -> column map (-1: not recorded;
    all walkers: the identity) into a ring of S columns: the points a ring
    of all slots would hold at these slots, bit for bit, in O(S
    history_len) memory, with no second launch.
    flights: also sum each walker's flight lengths (billiards; read with
    ``flight_lengths()`` after an advance: the length of that advance's
    flights, at unit speed).
    escape: an open billiard (one table with holes, ``Table.with_holes``):
    a walker whose collision lands in a hole escapes on the device -- its
    escape collision (global count), flight time and hole are recorded and
    it stops advancing (PYB_HOLES in walkers.cl); read them with
    ``escapes()``. ``gather`` carries each parent's escape state to its
    children. Without escape (the default) the holes of a table are ignored
    and the kernels are those of the closed table.
    spread (with escape): the copies that a ``gather`` makes of a walker --
    slot i whose parent is also slot i - 1's, as systematic resampling
    orders them -- get p moved by spread (2u - 1), u in [0, 1) a hash of
    the child's fresh id, clamped into [-1, 1], on the device (PYB_SPREAD;
    the cloning of pybill.open.clone_escape: copies of a walker of a
    deterministic map part). Default 0: exact copies.
    local_size: OpenCL work-group size (default: Engine.local_size_for, 8
    on PoCL: it keeps every work item's private state of a work group on one
    thread's stack, and large groups overflow it; on GPUs the kernel's
    preferred work-group multiple). The global size is rounded up to it;
    the padding work items touch no walker's memory.
    """

    needs_engine = True
    #: what it offers beyond the protocol (pybill.engine.protocol): all of it
    capabilities = CAPABILITIES

    def __init__(self, engine: Engine, system, k, p, *, v=None, table_index=None, ids=None, seed=0,
                 eps=0.0, history_len=0, history_every=1, tangent=True, local_size=None, step=0,
                 history=None, history_trace=True, history_slots=None, flights=False, escape=False,
                 spread=0.0):
        import pyopencl as cl

        if not isinstance(engine, Engine):
            raise UserError(f"engine must be a pybill.engine.Engine, got {type(engine).__name__}")
        self.engine = eng = engine
        k, p = wi.phase_points(k, p)
        n = k.size
        self.system = system
        if isinstance(system, TestMap):
            self.tables = None
            if table_index is not None and np.any(np.asarray(table_index) != 0):
                raise UserError("table_index must be 0 (or None) for a TestMap")
            tix = np.zeros(n, np.int32)
            pieces = system.packed()[None, :]
            toff = np.array([0, 1], np.int32)
            maxp = 1
            k = np.mod(k, 1.0)
            p = np.mod(p, 1.0)
            k[k >= 1.0] = 0.0
            p[p >= 1.0] = 0.0
            testmap = system.code
        else:
            tables = wi.table_list(system)
            self.tables = tables
            tix = wi.table_index(table_index, n, len(tables), np.int32)
            wi.cos_phi(p)
            pieces, toff, maxp = pack_tables(tables, eng.precision)
            per = np.array([t.perimeter for t in tables])[tix]
            k = np.mod(k, per)
            testmap = 0
        # tangent vectors already unit to the device's precision (a snapshot
        # read back from a device renormalises each collision) keep their
        # bits, so a population rebuilt from a snapshot continues bit for bit
        v = wi.tangents(v, n, tol=1e-12 if eng.dtype == np.float64 else 1e-5)
        ids = wi.walker_ids(ids, n)
        self.seed = wi.seed(seed)
        self.eps = eps = wi.noise_eps(eps)
        self.history_len = int_arg("history_len", history_len)
        self.history_every = int_arg("history_every", history_every, lo=1)
        self.tangent = bool(tangent)
        self.flights = bool(flights)
        if self.flights and isinstance(system, TestMap):
            raise ValueError("flights=True needs a billiard table (a test map has no flights)")
        self.history_trace = bool(history_trace)
        self._src = None  # gather's index buffers (host, device), reused while N is unchanged
        self._src_evt = None
        # a gather not yet run: (old buffers, index buffer, id base, keyed); the
        # next advance does the copy in its first launch (PYB_GATHER), any
        # other read of the walkers runs the gather kernel first
        self._pending = None
        if local_size is not None:
            local_size = int_arg("local_size", local_size, lo=1)
        self._next_id = int(ids.max()) + 1

        self.history_slots = None
        if history_slots is not None:
            hs = np.asarray(history_slots)
            if self.history_trace or not self.history_len:
                raise UserError("history_slots needs history_trace=False and history_len >= 1")
            if hs.ndim != 1 or hs.size == 0 or not np.issubdtype(hs.dtype, np.integer) or (
                    hs.min() < 0 or hs.max() >= n):
                raise UserError(f"history_slots must be a non-empty 1-d integer array in [0, {n}), "
                                 f"got {hs.dtype} {hs.shape}")
            self.history_slots = np.unique(hs).astype(np.int64)
        uniform = int(self.tables is None or len(self.tables) == 1)
        # convex tables of few pieces: the chord test, pieces in registers
        # (PYB_MAXP slots); any other table in the launch, or many pieces:
        # the full scan over the pieces in memory (kernels/pyb_geometry.h)
        general = int(self.tables is not None and (not all(t.is_convex for t in self.tables)
                                                   or maxp > MAX_REGISTER_PIECES
                                                   or bool(eng.options.get("PYB_GENERAL", 0))))
        # every build switch of the walkers' programs (pybill.engine.config)
        self.escape = bool(escape)
        holes = 0
        if self.escape:
            if self.tables is None or len(self.tables) != 1 or not self.tables[0].holes:
                raise UserError("escape=True needs one billiard table with holes (Table.with_holes)")
            if self.history_slots is not None:
                raise UserError("escape=True does not record history_slots (use a plain history)")
            segs = self.tables[0].hole_segments()
            holes = len(segs)
        elif spread:
            raise UserError("spread needs escape=True (the copies of cloning)")
        self.config = eng.config(maxp=1 if general else maxp, general=general,
                                 npc=maxp if general and uniform and maxp <= MAX_UNROLLED_PIECES else 0,
                                 multi=int(general and any(t.n_components > 1 for t in self.tables)),
                                 testmap=testmap, uniform=uniform, tangent=int(self.tangent), noise=int(eps > 0),
                                 history=int(self.history_len > 0),
                                 flights=int(self.flights), gather=0, holes=holes)
        if self.escape and spread:
            if not (isinstance(spread, (int, float)) and 0 < spread < 1):
                raise UserError(f"spread must be a number in [0, 1), got {spread!r}")
            self.config = self.config.replace(PYB_SPREAD=repr(float(spread)))  # (an extra define)
        # the programs are built on first use (a run of whole LWD blocks,
        # pybill.lwd.device, needs neither); the work-group size too
        self._programs = {}
        self._local_size = local_size
        mf = cl.mem_flags
        dt = eng.dtype
        self._pk = cl.Buffer(eng.context, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=pieces.astype(dt))
        if self.escape:
            self._hseg = cl.Buffer(eng.context, mf.READ_ONLY | mf.COPY_HOST_PTR,
                                   hostbuf=np.ascontiguousarray(segs.ravel(), dt))
        self._toff = cl.Buffer(eng.context, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=toff)
        self.step = int_arg("step", step)
        self._spare = None
        self._alloc_and_fill(k, p, v, tix, ids)
        if history is not None:
            self._load_history(history)

    # --------------------------------------------------------------- programs
    def _kernel(self, name):
        """(program, Launcher), built on first use: "advance" (the walkers'
        program), "fused" (advance with the gather's copy, PYB_GATHER),
        "gather" (width 1, copy_walkers)."""
        hit = self._programs.get(name)
        if hit is None:
            real = self.engine.dtype
            if name in ("advance", "fused"):
                fused = name == "fused"
                prg = self.engine.program("walkers.cl", self.config.replace(gather=int(fused)))
                hit = (prg, advance_signature(fused, self.flights, self.escape).bind(prg, real))
            else:
                prg = self.engine.program("walkers.cl", self.copy_config)
                hit = (prg, COPY_WALKERS.bind(prg, real))
            self._programs[name] = hit
        return hit

    @property
    def _advance_prg(self):
        return self._kernel("advance")[0]

    @property
    def _advance_knl(self):
        return self._kernel("advance")[1].kernel

    @property
    def _gather_prg(self):
        return self._kernel("gather")[0]

    @property
    def _gather_knl(self):
        return self._kernel("gather")[1]

    @property
    def copy_config(self):
        """The KernelConfig of the copy kernel (copy_walkers: width 1, no
        advance parts)."""
        return self.config.replace(width=1, noise=0, history=0, tangent=0, flights=0)

    @property
    def _defines(self) -> dict:
        return self.config.defines()

    @property
    def general(self) -> bool:
        """True when the walkers' tables take the general path (every piece
        scanned, pieces in memory), False for the convex chord test."""
        return bool(self.config.general)

    @property
    def local_size(self) -> int:
        """Work-group size of the advance launches: the engine's rule (8 on
        PoCL, the kernel's preferred multiple on GPUs) unless given; padding
        work items touch no walker (walkers.cl)."""
        if self._local_size is None:
            self._local_size = self.engine.local_size_for(self._advance_knl)
        return self._local_size

    # ---------------------------------------------------------------- buffers
    def _padded(self, n):
        w = self.engine.width
        return ((n + w - 1) // w) * w

    def _new_buffers(self, npad):
        import pyopencl as cl
        ctx, dt = self.engine.context, self.engine.dtype
        mf = cl.mem_flags
        rs = dt.itemsize
        names = ("k", "p", "v0", "v1", "logA") + (("tlen",) if self.flights else ())
        b = {name: cl.Buffer(ctx, mf.READ_WRITE, npad * rs) for name in names}
        b["tidx"] = cl.Buffer(ctx, mf.READ_WRITE, npad * 4)
        b["ids"] = cl.Buffer(ctx, mf.READ_WRITE, npad * 8)
        return b

    def _new_history(self, npad, rows=None):
        """Allocate the history ring (history_len rows of ``stride`` columns:
        npad, or the S sampled slots padded) with its slot -> column map
        (hcol: the identity, or column j for slot history_slots[j] and -1
        elsewhere), and fill it with ``rows`` (2, history_len, stride) host
        arrays (default zeros)."""
        import pyopencl as cl
        ctx, dt = self.engine.context, self.engine.dtype
        mf = cl.mem_flags
        H = self.history_len
        self._hist_npad = npad
        if self.history_slots is None:
            cols, stride = np.arange(npad, dtype=np.int32), npad
        else:
            S = self.history_slots.size
            cols, stride = np.full(npad, -1, np.int32), self._padded(S)
            cols[self.history_slots] = np.arange(S, dtype=np.int32)
        self._hist_stride = stride
        if not H:  # (no ring: placeholders for the kernel's arguments)
            self._hist = {name: cl.Buffer(ctx, mf.READ_WRITE, dt.itemsize) for name in ("hk", "hp")}
            self._hist["hcol"] = cl.Buffer(ctx, mf.READ_WRITE, 4)
            return
        self._hist = {"hcol": cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=cols)}
        for j, name in enumerate(("hk", "hp")):
            a = np.zeros(H * stride, dt) if rows is None else np.ascontiguousarray(rows[j], dt).ravel()
            self._hist[name] = cl.Buffer(ctx, mf.READ_WRITE | mf.COPY_HOST_PTR, hostbuf=a)

    def _alloc_and_fill(self, k, p, v, tix, ids):
        import pyopencl as cl
        n = k.size
        npad = self._padded(n)
        dt = self.engine.dtype
        q = self.engine.queue

        def pad(a, fill):
            out = np.full((npad,) + a.shape[1:], fill, dtype=a.dtype)
            out[:n] = a
            return out

        self.n, self._npad = n, npad
        self._buf = self._new_buffers(npad)
        vv = pad(v, 1.0 / math.sqrt(2.0))
        pad_ids = np.uint64(2**64 - 1) - np.arange(npad, dtype=np.uint64)
        ids_p = pad(ids, 0)
        ids_p[n:] = pad_ids[n:]
        for name, arr in (("k", pad(k, 0.0).astype(dt)), ("p", pad(p, 0.0).astype(dt)),
                          ("v0", np.ascontiguousarray(vv[:, 0], dt)), ("v1", np.ascontiguousarray(vv[:, 1], dt)),
                          ("tidx", pad(tix, 0).astype(np.int32)), ("ids", ids_p)):
            cl.enqueue_copy(q, self._buf[name], np.ascontiguousarray(arr))
        self._new_history(npad)
        self._lazy = _LazyHistory(self.history_len)
        if self.escape:
            self._new_escapes(npad)

    def _new_escapes(self, npad, hole=None, coll=None, time=None):
        """The escape buffers of npad slots (PYB_HOLES): hole (int32, -1:
        alive), collision (uint64, 0: alive), time (real); default every
        walker alive at time 0."""
        import pyopencl as cl
        ctx, dt = self.engine.context, self.engine.dtype
        mf = cl.mem_flags
        arrs = {"esch": np.full(npad, -1, np.int32) if hole is None else hole.astype(np.int32),
                "escn": np.zeros(npad, np.uint64) if coll is None else coll.astype(np.uint64),
                "esct": np.zeros(npad, dt) if time is None else time.astype(dt)}
        self._esc = {name: cl.Buffer(ctx, mf.READ_WRITE | mf.COPY_HOST_PTR, hostbuf=np.ascontiguousarray(a))
                     for name, a in arrs.items()}
        self._esc_npad = npad

    def _read_escapes(self):
        """(hole int32, collision uint64, time real) of all npad slots."""
        import pyopencl as cl
        q = self.engine.queue
        n = self._esc_npad
        out = (np.empty(n, np.int32), np.empty(n, np.uint64), np.empty(n, self.engine.dtype))
        for name, a in zip(("esch", "escn", "esct"), out):
            cl.enqueue_copy(q, a, self._esc[name])
        return out

    def escapes(self) -> Escapes:
        """The walkers' escapes (needs escape=True): an ``Escapes`` of
        (N,) arrays -- collision (int64, the global collision count at
        which the walker escaped, 0 while it survives), time (float64, its
        flight time at unit speed from its start to the escape, or so far
        for a survivor) and hole (int64, the hole it left by, -1 for a
        survivor)."""
        if not self.escape:
            raise UserError("escapes() needs a Population built with escape=True")
        self._flush_gather()
        h, c, t = self._read_escapes()
        n = self.n
        return Escapes(c[:n].astype(np.int64), t[:n].astype(np.float64), h[:n].astype(np.int64))

    def nudge(self, dp) -> None:
        """Add dp (N,) to every walker's p = cos(phi), clipped into [-1, 1]
        (one read and one write of p; a pending gather is run first): copies
        of a walker made by ``gather`` part under a deterministic map once
        they differ by a rounding error (pybill.open.clone_escape)."""
        import pyopencl as cl
        dp = np.asarray(dp, dtype=np.float64)
        if dp.shape != (self.n,):
            raise UserError(f"dp must have shape ({self.n},), got {dp.shape}")
        self._flush_gather()
        q, dt = self.engine.queue, self.engine.dtype
        host = np.empty(self._npad, dt)
        cl.enqueue_copy(q, host, self._buf["p"])
        host[: self.n] = np.clip(host[: self.n] + dp, -1.0, 1.0)
        cl.enqueue_copy(q, self._buf["p"], host)

    def alive(self) -> np.ndarray:
        """(N,) bool: the walkers that have not escaped (escape=True)."""
        if not self.escape:
            raise UserError("alive() needs a Population built with escape=True")
        import pyopencl as cl
        self._flush_gather()
        h = np.empty(self._esc_npad, np.int32)
        cl.enqueue_copy(self.engine.queue, h, self._esc["esch"])
        return h[: self.n] < 0

    def _load_history(self, history):
        import pyopencl as cl
        hk, hp = (np.atleast_2d(np.asarray(a, dtype=np.float64)) for a in history)
        H, n = self.history_len, self.n
        count = self.step // self.history_every
        m = hk.shape[0]
        if hk.shape != hp.shape or hk.shape[1] != n:
            raise UserError(f"history must be two arrays of shape (m, {n}), got {hk.shape} and {hp.shape}")
        if m > min(H, count):
            raise UserError(f"history has {m} rows but at most min(history_len={H}, "
                            f"step // history_every={count}) fit")
        dt = self.engine.dtype
        rows = np.arange(count - m, count) % H
        sl = self.history_slots
        for name, a in (("hk", hk), ("hp", hp)):
            buf = np.zeros((H, self._hist_stride), dt)
            if sl is None:
                buf[rows, :n] = a
            else:  # (only the sampled slots' columns are kept)
                buf[rows, :sl.size] = a[:, sl]
            cl.enqueue_copy(self.engine.queue, self._hist[name], buf)
        self._lazy.recorded(rows, self._lazy.gen)

    # ------------------------------------------------------------------- API
    @renamed_kwargs(steps="n_collisions")
    def advance(self, n_collisions: int, out=None, read: bool = True):
        """Advance every walker by ``n_collisions`` collisions (map, tangent
        map, noise, history). Returns the log-stretch (N,) float64 of each
        walker's tangent vector over them (natural log; None when tangent=False).
        out: optional (N,) float64 C-contiguous array to receive it (reused
        by a caller that wants no allocation per block; returned).
        read=False: the log-stretch stays on the device (for kernels that
        use it there, ``pybill.lwd.device``); returns None without
        waiting for the device."""
        import pyopencl as cl
        steps = int_arg("n_collisions", n_collisions)
        check_call_work(steps, self.n)
        eng = self.engine
        dt = eng.dtype
        q = eng.queue
        b = self._buf
        if steps == 0:
            self._flush_gather()
            if self.tangent:
                cl.enqueue_fill_buffer(q, b["logA"], dt.type(0), 0, self._npad * dt.itemsize)
        nvec = self._npad // eng.width
        chunk = max(1, MAX_WORK_PER_LAUNCH // max(self._npad, 1))
        gsize = nvec
        if self.local_size:
            gsize = ((nvec + self.local_size - 1) // self.local_size) * self.local_size
        lsize = None if not self.local_size else (self.local_size,)
        done = 0
        while done < steps:
            s = min(chunk, steps - done)
            pend, self._pending = self._pending, None
            knl, args = self._launch_args(b, nvec, pend)
            knl(q, (gsize,), lsize, **args, nsteps=s, step0=self.step, acc=int(done > 0))
            self.step += s
            done += s
        if self.history_len:
            c0 = (self.step - steps) // self.history_every
            c1 = self.step // self.history_every
            if c1 > c0:  # rows recorded by this call, at the current generation
                self._lazy.recorded(np.arange(max(c0, c1 - self.history_len), c1) % self.history_len,
                                    self._lazy.gen)
        if not self.tangent:
            q.finish()
            return None
        if not read:
            return None
        if out is not None:
            if not (isinstance(out, np.ndarray) and out.shape == (self.n,) and out.dtype == np.float64
                    and out.flags.c_contiguous):
                raise UserError(f"out must be a C-contiguous float64 array of shape ({self.n},)")
            if dt == np.float64 and self._npad == self.n:
                cl.enqueue_copy(q, out, b["logA"])
                return out
        host = np.empty(self._npad, dt)
        cl.enqueue_copy(q, host, b["logA"])
        if out is not None:
            out[:] = host[: self.n]
            return out
        return host[: self.n].astype(np.float64, copy=False)

    def flight_lengths(self) -> np.ndarray:
        """(N,) float64: each walker's summed flight lengths (unit speed)
        over the last ``advance`` (needs flights=True)."""
        import pyopencl as cl
        if not self.flights:
            raise ValueError("flight_lengths() needs a Population built with flights=True")
        self._flush_gather()
        host = np.empty(self._npad, self.engine.dtype)
        cl.enqueue_copy(self.engine.queue, host, self._buf["tlen"])
        return host[: self.n].astype(np.float64, copy=False)

    def _launch_args(self, b, nvec, pend):
        """(the advance kernel, its arguments by name but the per-launch
        nsteps, step0, acc) on buffers ``b``: the plain kernel, or with the
        gather fused in (PYB_GATHER) when ``pend`` is a pending gather, which
        copies the walkers from its old buffers."""
        h = self._hist
        args = {"k": b["k"], "p": b["p"], "v0g": b["v0"], "v1g": b["v1"], "tidx": b["tidx"], "ids": b["ids"],
                "logA": b["logA"], "pk": self._pk, "toff": self._toff, "seed": self.seed, "eps": self.eps,
                "hk": h["hk"], "hp": h["hp"], "hcol": h["hcol"],
                "hstride": self._hist_stride, "hlen": max(self.history_len, 1), "hevery": self.history_every,
                "nvec": nvec}
        if self.flights:
            args["tlen"] = b["tlen"]
        if self.escape:  # (PYB_HOLES)
            args.update(hseg=self._hseg, esch=self._esc["esch"], escn=self._esc["escn"], esct=self._esc["esct"])
        if pend is None:
            return self._kernel("advance")[1], args
        old, src_b, base, keyed = pend
        # (the old walkers' table indices and ids are read; the new ones written:
        # no buffer is bound twice)
        args.update(tidx=old["tidx"], ids=old["ids"], src=src_b, ko=old["k"], po=old["p"], v0o=old["v0"],
                    v1o=old["v1"], tidx2=b["tidx"], ids2=b["ids"], id_base=base, keyed=int(keyed))
        return self._kernel("fused")[1], args

    def _flush_gather(self):
        """Run a pending gather's copy now (the gather kernel)."""
        if self._pending is None:
            return
        old, src_b, base, keyed = self._pending
        self._pending = None
        new = self._buf
        self._gather_knl(self.engine.queue, (self._npad,), None, src=src_b, n=self._npad,
                         k=old["k"], p=old["p"], v0=old["v0"], v1=old["v1"], tidx=old["tidx"], ids=old["ids"],
                         k2=new["k"], p2=new["p"], v02=new["v0"], v12=new["v1"], tidx2=new["tidx"],
                         ids2=new["ids"], id_base=base, idmode=0)
        if keyed:  # (in-order queue: after the kernel's ids)
            import pyopencl as cl
            cl.enqueue_copy(self.engine.queue, new["ids"], self._ids_host, is_blocking=False)

    def gather(self, indices, ids=None, check=True, device_indices=None, escapes=True):
        """Replace the population by old[indices], copied on the device.

        indices: (N_new,) integers in [0, N). Each new walker keeps its
        parent's phase point, tangent vector, table index and history, and
        gets a fresh unique id from a running counter, in slot order --
        or, when ``ids`` (N_new,) unique integers >= 0 is given (uniqueness is
        not checked: O(N log N) per generation), the id
        ids[i] (the caller's keying, e.g. per-table counters: the noise of a
        walker then does not depend on its slot). check=False skips the
        range check of ``indices`` (a caller whose indices are in range by
        construction, e.g. the LWD's resampler; O(N) per block).
        device_indices: optional device buffer (int64) already holding
        ``indices`` (computed there, ``pybill.lwd.device``): no upload;
        it must stay unchanged until the next advance has run. With it,
        ``indices`` may be None (the parents stay on the device; the same
        size, history by slot).
        escapes (escape=True): each child takes its parent's escape record
        and flight time (a host copy, O(N)); False: every child is alive,
        at flight time 0 (cloning survivors: no copy).

        At the same size the copy itself runs inside the next ``advance``
        launch (PYB_GATHER in walkers.cl); ``to_host``, another gather or an
        advance(0) run the gather kernel first. The numbers are the same."""
        import pyopencl as cl
        if indices is None:  # (the parents only on the device)
            if device_indices is None or self._npad != self.n:
                raise UserError("gather(None) needs device_indices, at an unpadded size")
            if self.history_len and self.history_trace:
                raise UserError("gather(None): a genealogical history (history_trace) needs the indices on the host")
            idx = None
        else:
            idx = np.asarray(indices)
            if idx.ndim != 1 or idx.size == 0 or not np.issubdtype(idx.dtype, np.integer):
                raise UserError(f"indices must be a non-empty 1-d integer array, got {idx.dtype} {idx.shape}")
            if check and (idx.min() < 0 or idx.max() >= self.n):
                raise UserError(f"indices must lie in [0, {self.n}), got range [{idx.min()}, {idx.max()}]")
        self._flush_gather()  # (a gather not yet run: now, before this one)
        nn = self.n if idx is None else idx.size
        if ids is not None:  # (uniqueness: the caller's; not checked)
            ids = np.ascontiguousarray(wi.walker_ids(ids, nn, unique=False))
        npad = self._padded(nn)
        if self.history_slots is not None and nn != self.n:
            raise UserError(f"a population recording history_slots keeps its size {self.n}, got {nn} indices")
        eng = self.engine
        ctx, q = eng.context, eng.queue
        if self._src is None or self._src[0].size != npad:  # (one index buffer while N is unchanged)
            self._src = (np.zeros(npad, np.int64), cl.Buffer(ctx, cl.mem_flags.READ_ONLY, npad * 8))
        src, src_b = self._src
        if self._src_evt is not None:
            self._src_evt.wait()  # (the previous copy out of src; normally long done)
        if device_indices is not None and nn == npad:  # (already there)
            src_b, self._src_evt = device_indices, None
        elif nn == npad and nn >= 65536 and idx.dtype == np.int64 and idx.flags.c_contiguous:
            # large and unpadded: straight from the caller's array, not
            # blocking (the array is kept alive until the copy is done)
            self._src_evt = cl.enqueue_copy(q, src_b, idx, is_blocking=False)
            self._idx_host = idx
        else:
            src[:nn] = idx
            self._src_evt = cl.enqueue_copy(q, src_b, src, is_blocking=False)
        if self.escape and not escapes:  # every child alive, at time 0
            if npad == self._esc_npad:
                for name, val in (("esch", np.int32(-1)), ("escn", np.uint64(0)), ("esct", eng.dtype.type(0))):
                    cl.enqueue_fill_buffer(q, self._esc[name], val, 0, npad * np.dtype(type(val)).itemsize)
            else:
                self._new_escapes(npad)
        elif self.escape:  # each child takes its parent's escape state (host, O(N); in-order queue)
            eh, ec, et = (a[idx] for a in self._read_escapes())
            pad = npad - nn
            if pad:
                eh = np.concatenate([eh, np.full(pad, -1, np.int32)])
                ec = np.concatenate([ec, np.zeros(pad, np.uint64)])
                et = np.concatenate([et, np.zeros(pad, et.dtype)])
            if npad == self._esc_npad:
                for name, a in (("esch", eh), ("escn", ec), ("esct", et)):
                    cl.enqueue_copy(q, self._esc[name], np.ascontiguousarray(a))
            else:
                self._new_escapes(npad, eh, ec, et)
        old = self._buf
        # double buffering: reuse the previous generation's buffers when the size matches
        new = self._spare if (self._spare is not None and self._spare_npad == npad) else self._new_buffers(npad)
        base = self._next_id
        if ids is not None:  # padded as the gather kernel numbers padding slots: base + i
            if npad != nn:
                ids = np.concatenate([ids, np.uint64(base) + np.arange(nn, npad, dtype=np.uint64)])
            self._ids_host = ids  # kept alive until a later sync
        same = npad == self._npad
        self._buf = new
        self._spare, self._spare_npad = old, self._npad
        self.n, self._npad = nn, npad
        # the copy itself: fused into the next advance (same size), else now
        if ids is not None and same:  # (read by the fused launch; in-order queue)
            cl.enqueue_copy(q, new["ids"], ids, is_blocking=False)
        self._pending = (old, src_b, base, ids is not None)
        if not same:
            self._flush_gather()
        ids = None if ids is None else ids[:nn]
        self._next_id = max(base + nn, min(int(ids.max()) + 1, 2**63)) if ids is not None else base + nn
        if self.history_len and not self.history_trace:
            self._lazy.gen += 1
            self._lazy.materialized()  # by slot: the ring stays as it is, no map
            if npad != self._hist_npad:  # (another size: the slots are new, the rows lost)
                self._new_history(npad)
                self._lazy.row_gen[:] = -1
        elif self.history_len:
            # lazy history: remember the indices, copy nothing
            self._lazy.gathered(idx)
            if npad != self._hist_npad:  # the ring's stride changes: rebuild it in the new slot order
                hk, hp = self._composed_rows()
                rows = np.zeros((2, self.history_len, npad))
                rows[0, :, :nn], rows[1, :, :nn] = hk, hp
                self._new_history(npad, rows)
                self._lazy.materialized()

    # ------------------------------------------------ the device surface
    # (for kernels made outside the engine, e.g. pybill.lwd's: they read and
    # write these buffers, then commit what they did)
    @property
    def buffers(self):
        """The walkers' current device buffers by name (k, p, v0, v1,
        logA: ``real``; tidx: int; ids: ulong; padded_n slots each),
        read-only mapping; a pending gather is run first."""
        self.flush()
        return MappingProxyType(self._buf)

    def spare_buffers(self):
        """A second set of buffers like ``buffers`` (the other generation of
        the double buffering), allocated on first use: a kernel may write a
        generation there, as long as it leaves the walkers in ``buffers``."""
        if self._spare is None or self._spare_npad != self._npad:
            self._spare, self._spare_npad = self._new_buffers(self._npad), self._npad
        return MappingProxyType(self._spare)

    def allocate_buffers(self, npad: int):
        """A new set of walker buffers of ``npad`` slots (not the population's)."""
        return self._new_buffers(npad)

    @property
    def table_buffers(self):
        """The tables' device buffers: pk (the packed pieces), toff (each
        table's first piece)."""
        return MappingProxyType({"pk": self._pk, "toff": self._toff})

    @property
    def padded_n(self) -> int:
        """Slots of each buffer: n rounded up to the engine's vector width."""
        return self._npad

    def padded_size(self, n: int) -> int:
        """n rounded up to the engine's vector width."""
        return self._padded(n)

    def kernel_info(self) -> dict:
        """Per kernel of this population (advance, advance with the fused
        gather, copy_walkers): its private and local memory per work item /
        group (bytes) and largest work group on the device, as the driver
        reports them (built on first use)."""
        return {name: kernel_memory(self._kernel(key)[1].kernel, self.engine.device)
                for name, key in (("advance", "advance"), ("advance+gather", "fused"), ("copy_walkers", "gather"))}

    @property
    def next_id(self) -> int:
        """The id the next gather gives its first new walker (unkeyed)."""
        return self._next_id

    def flush(self) -> None:
        """Run a pending gather's copy now (else the next advance does it)."""
        self._flush_gather()

    def commit_steps(self, n_collisions: int, gathered: bool = False, next_id: int | None = None) -> None:
        """Record ``n_collisions`` collisions that a kernel outside the
        engine ran on ``buffers`` (walkers, ids and history rows written
        there; every slot recorded in its own history column, history_every
        = 1): the step count, the history rows they filled, and -- when
        ``gathered`` (the walkers were resampled in between) -- a new
        history generation by slot; ``next_id``: the id counter after the
        ids the kernel gave (unkeyed runs)."""
        steps = int_arg("n_collisions", n_collisions)
        self.step += steps
        if self.history_len:
            H, c1 = self.history_len, self.step
            lz = self._lazy
            lz.recorded(np.arange(max(c1 - steps, c1 - H), c1) % H, lz.gen)
            if gathered:
                lz.gen += 1
                lz.materialized()
        if next_id is not None:
            self._next_id = int(next_id)

    def to_host(self) -> PopulationState:
        """Copy the population to the host (float64 arrays; see PopulationState)."""
        import pyopencl as cl
        self._flush_gather()
        q = self.engine.queue
        dt = self.engine.dtype
        out = {}
        for name, t in (("k", dt), ("p", dt), ("v0", dt), ("v1", dt), ("tidx", np.int32), ("ids", np.uint64)):
            a = np.empty(self._npad, t)
            cl.enqueue_copy(q, a, self._buf[name])
            out[name] = a[: self.n]
        v = np.stack([out["v0"], out["v1"]], axis=1).astype(np.float64)
        return PopulationState(out["k"].astype(np.float64), out["p"].astype(np.float64), v,
                               out["tidx"].astype(np.int64), out["ids"], self.step)

    def _composed_rows(self):
        """All history_len ring rows (H, N) x 2, in the current slot order
        (rows never recorded: whatever the ring holds, mapped the same way)."""
        with self._mapped_history() as raw:
            return self._lazy.compose(raw, np.arange(self.history_len), self.n)

    def history_ring(self):
        """(the history ring buffers hk, hp and hcol -- the slot -> column
        map, -1: not recorded --, their row stride): all slots (identity
        map, stride padded_n), or the ``history_slots`` (column j: slot
        history_slots[j])."""
        return self._hist, self._hist_stride

    @contextlib.contextmanager
    def _mapped_history(self):
        """The two history rings as (history_len, stride) host arrays, mapped
        for reading (zero-copy on CPU devices) and unmapped on exit."""
        import pyopencl as cl
        q = self.engine.queue
        ring, stride = self.history_ring()
        shape = (self.history_len, stride)
        maps = [cl.enqueue_map_buffer(q, ring[name], cl.map_flags.READ, 0, shape, self.engine.dtype)[0]
                for name in ("hk", "hp")]
        try:
            yield maps
        finally:
            for a in maps:
                a.base.release(q)
            q.finish()

    def history(self, slots=None):
        """(hk, hp), each (m, S) float64: the last m <= history_len recorded
        phase points, oldest first (recorded after collisions history_every,
        2 history_every, ...), of the walkers ``slots`` (S,) (default: all
        N). Column j is the genealogical history of current walker slots[j]:
        its own points and, before its birth by ``gather``, its ancestors'
        (composed here from the gather indices, vectorised). With
        ``history_trace=False``: the rows recorded in slot slots[j]."""
        H = self.history_len
        count = self.step // self.history_every
        m = min(count, H)
        cols = None
        if slots is not None:
            cols = np.asarray(slots)
            if cols.ndim != 1 or not np.issubdtype(cols.dtype, np.integer) or (
                    cols.size and (cols.min() < 0 or cols.max() >= self.n)):
                raise UserError(f"slots must be a 1-d integer array in [0, {self.n}), got {cols.dtype} {cols.shape}")
        if self.history_slots is not None:
            if cols is None or not np.all(np.isin(cols, self.history_slots)):
                raise UserError("this population records only its history_slots: ask for those")
        ncol = self.n if cols is None else cols.size
        if m == 0:
            e = np.empty((0, ncol))
            return e, e.copy()
        rows = np.arange(count - m, count) % H
        if self.history_slots is not None:  # (the ring's columns of these slots)
            cols = np.searchsorted(self.history_slots, cols)
        with self._mapped_history() as raw:
            hk, hp = self._lazy.compose(raw, rows, self.n, cols)
        return hk.astype(np.float64, copy=False), hp.astype(np.float64, copy=False)

    def read_ids(self) -> np.ndarray:
        """Current walker ids (N,) uint64, read from the device."""
        return self.to_host().ids

    @property
    def ids(self) -> np.ndarray:
        """Deprecated (it reads the device): :meth:`read_ids`."""
        warn_renamed("Population.ids", "Population.read_ids()", "pybill.engine", stacklevel=3)
        return self.read_ids()

    def __repr__(self):
        return (f"Population(n={self.n}, step={self.step}, eps={self.eps}, seed={self.seed}, "
                f"engine={self.engine!r})")
