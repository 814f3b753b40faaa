"""The LWD kernels (kernels/lwd.cl) on the buffers of one engine Population.

``LWDKernels(pop, G, n)`` gives the driver three things, all with the
numbers of the numpy resampler (``pybill.lwd.resample.Resampler``) bit for
bit:

- ``weights(alpha, mx)``: the cloning weights of the block just advanced,
  computed on the device from its log-stretch buffer (numpy's exp differs
  from any device's in the last bit; ``pybill.lwd.weights`` is the one
  definition) -- the per-block path of large batches;
- ``resample_one(alpha, u)`` and ``ancestry(anc)``: the whole systematic
  resampling of one large group and its ancestry, on the device; the host
  reads a few numbers and the parents;
- ``blocks(...)``: whole blocks -- advance, weights, systematic resampling,
  copies, ids, ancestry, records -- many per launch, one work group per
  group of walkers: small populations (the paper's 10^3 walkers) are
  otherwise bound by the latency of one launch and one read-back per block.

The cumulative weights are integers (fixed point, ``pybill.lwd.resample``):
exact in any order, so ``resample_one`` scans the chunks' sums in one work
group (lwd_scan) and ``blocks`` scans its work items' ranges in each work
group; neither has a sequential pass over the walkers, nor a limit on the
group size.

Memory on the device, per walker: weights 8 bytes; with ``resample_one``
parents and ancestors twice (16 more), and 32 bytes per chunk of WCHUNK
walkers; with ``blocks`` parents and ancestors twice (12); per launch of B
blocks 32 B G bytes of records and uniforms.
"""
from __future__ import annotations

import numpy as np

from ..engine.kargs import BUF, REAL, Signature
from ..errors import InternalError
from .resample import fixed_point_bits

__all__ = ["SIGNATURES", "WCHUNK", "LWDKernels"]

#: the largest work group of lwd_blocks (PYB_LWD_MAXL of kernels/lwd.cl)
MAX_LOCAL = 256
#: the work group of lwd_blocks on a CPU device: each work item then runs
#: several chunks of walkers in turn. On PoCL (2-core Zen 5) 16 work items
#: take about 13 % less CPU time than one per chunk (125 for 1000 walkers),
#: with the same numbers (the resampling's sums are integers: exact in any
#: order); BENCHMARKS.md, "The paper-size parameter scan"
CPU_LOCAL = 16
#: walkers per work item of lwd_weights, lwd_extremes, lwd_parents
#: (PYB_CH of kernels/lwd.cl)
WCHUNK = 64

_u32, _u64, _f64, _BLOCK_SETS = np.uint32, np.uint64, np.float64, ("a", "b")
#: the signatures of kernels/lwd.cl's kernels (pybill.engine.kargs)
SIGNATURES = {sig.name: sig for sig in (
    Signature("lwd_weights", [("logA", BUF), ("alpha", BUF), ("mx", BUF), ("w", BUF), ("wpart", BUF),
                              ("qpart", BUF), ("n", _u32), ("cpi", _u32), ("scale", _f64)]),
    Signature("lwd_extremes", [("logA", BUF), ("alpha", _f64), ("hi", BUF), ("lo", BUF), ("n", _u32)]),
    Signature("lwd_stats", [("hi", BUF), ("lo", BUF), ("nparts", _u32), ("stats", BUF)]),
    Signature("lwd_scan", [("wpart", BUF), ("qpart", BUF), ("woff", BUF), ("tot", BUF), ("nparts", _u32)]),
    Signature("lwd_resample", [("w", BUF), ("woff", BUF), ("tot", BUF), ("u", _f64), ("src", BUF), ("nonone", BUF),
                               ("n", _u32), ("scale", _f64)]),
    Signature("lwd_ancestry", [("src", BUF), ("anc", BUF), ("anc2", BUF), ("steps", BUF), ("n", _u32)]),
    Signature("lwd_blocks", [*((f"{f}{s}", BUF) for s in _BLOCK_SETS for f in ("k", "p", "v0", "v1", "t", "i", "a")),
                             ("pk", BUF), ("toff", BUF), ("xg", BUF), ("srcg", BUF), ("U", BUF), ("alpha", BUF),
                             ("rec", BUF), ("recq", BUF), ("reci", BUF), ("ctr", BUF), ("keyhi", BUF), ("hk", BUF),
                             ("hp", BUF), ("hcol", BUF), ("hlen", _u32), ("hstride", _u32), ("nw", _u32), ("G", _u32),
                             ("nblocks", _u32), ("tau", _u32), ("step0", _u64), ("seed", _u64), ("eps", REAL),
                             ("scale", _f64)]))}


class LWDKernels:
    """The LWD kernels for Population ``pop`` (an engine Population with
    tangent vectors) of G groups of n walkers each (group g at slots
    g n .. g n + n - 1)."""

    def __init__(self, pop, G: int, n: int):
        import pyopencl as cl
        if not pop.tangent:
            raise InternalError("LWD kernels need a population with tangent vectors")
        if G * n != pop.n:
            raise InternalError(f"{G} groups of {n} walkers do not make the population's {pop.n}")
        self.pop, self.G, self.n = pop, int(G), int(n)
        eng = pop.engine
        self._prg = eng.program("lwd.cl", pop.config.replace(gather=0, flights=0, PYB_CH=WCHUNK,
                                                             PYB_LWD_MAXL=MAX_LOCAL))
        self._knl = {name: sig.bind(self._prg, eng.dtype) for name, sig in SIGNATURES.items()}
        ctx = eng.context
        mf = cl.mem_flags
        N = pop.n
        self._cpg = (n + WCHUNK - 1) // WCHUNK  # work items (chunks) per group
        self._scale = float(2.0 ** fixed_point_bits(n))
        self._w_host = np.empty(N)
        self._q_host = np.empty(G * self._cpg, np.int64)
        self._x = cl.Buffer(ctx, mf.READ_WRITE, N * 8)
        self._q = cl.Buffer(ctx, mf.READ_WRITE, G * self._cpg * 8)
        self._wq = cl.Buffer(ctx, mf.READ_WRITE, G * self._cpg * 8)  # (the chunks' fixed-point weight sums)
        self._g8 = cl.Buffer(ctx, mf.READ_WRITE, G * 8)  # (alpha)
        self._mx = cl.Buffer(ctx, mf.READ_WRITE, G * 8)
        self._blk = None  # per-launch buffers of blocks(), sized for B blocks
        self._B = 0
        self._og = None  # buffers and kernels of resample_one
        self.src = None  # the parents of the last resample_one, on the device

    def kernel_info(self) -> dict:
        """Per LWD kernel: private and local memory and the largest work
        group on the device (``pybill.engine.population.kernel_memory``)."""
        from ..engine.population import kernel_memory
        return {name: kernel_memory(k.kernel, self.pop.engine.device) for name, k in self._knl.items()}

    # ------------------------------------------------------------ weights
    def weights(self, alpha, mx):
        """(w (N,) float64, Q (G,) int64): w = wexp(alpha_g logA - mx_g) of
        every walker of the last advance and its group's fixed-point square
        sum (``resample.square_sums``). alpha, mx: (G,) float64. w is a
        buffer of this object, valid until the next call."""
        import pyopencl as cl
        pop, q = self.pop, self.pop.engine.queue
        cl.enqueue_copy(q, self._g8, np.ascontiguousarray(np.broadcast_to(alpha, (self.G,)), np.float64),
                        is_blocking=False)
        cl.enqueue_copy(q, self._mx, np.ascontiguousarray(mx, np.float64), is_blocking=False)
        self._knl["lwd_weights"](q, (self.G * self._cpg,), None, logA=pop.buffers["logA"], alpha=self._g8, mx=self._mx,
                                 w=self._x, wpart=self._wq, qpart=self._q, n=self.n, cpi=self._cpg,
                                 scale=self._scale)
        cl.enqueue_copy(q, self._w_host, self._x, is_blocking=False)
        cl.enqueue_copy(q, self._q_host, self._q)
        return self._w_host, self._q_host.reshape(self.G, self._cpg).sum(axis=1)

    # ------------------------------------------------- one large group
    def _one_group_buffers(self):
        import pyopencl as cl
        if self._og is not None:
            return self._og
        ctx, mf, N = self.pop.engine.context, cl.mem_flags, self.pop.n
        nparts = self._cpg
        npar = (N + WCHUNK - 1) // WCHUNK
        self._og = og = {
            "hi": cl.Buffer(ctx, mf.READ_WRITE, nparts * 8), "lo": cl.Buffer(ctx, mf.READ_WRITE, nparts * 8),
            "stats": cl.Buffer(ctx, mf.READ_WRITE, 2 * 8), "tot": cl.Buffer(ctx, mf.READ_WRITE, 2 * 8),
            "woff": cl.Buffer(ctx, mf.READ_WRITE, nparts * 8),
            "src": cl.Buffer(ctx, mf.READ_WRITE, N * 8),
            "nonone": cl.Buffer(ctx, mf.READ_WRITE, npar * 4), "npar": npar, "nparts": nparts,
            "steps": cl.Buffer(ctx, mf.READ_WRITE, npar * 4), "steps_h": np.empty(npar, np.int32),
            "stats_h": np.empty(2), "tot_h": np.empty(2, np.int64), "nonone_h": np.empty(npar, np.int32),
            "idx_h": np.empty(N, np.int64)}
        og["alpha"] = None
        return og

    def resample_one(self, alpha: float, u: float, read_parents: bool = True):
        """Systematic resampling of one group (G = 1) of the block just
        advanced, on the device: the numbers of ``Resampler`` (one group),
        bit for bit. alpha: the bias; u: the block's uniform.

        Returns (mx, mn, s1, Q, identity, indices): the extremes of the
        log-weights, the cumulative weight sum, the fixed-point square sum,
        whether every walker has one child, and the parents (N,) int64 (a
        buffer of this object, valid until the next call; None when all
        log-weights are equal). ``self.src`` then holds the parents on the
        device (``Population.gather(..., device_indices=)``). read_parents=False:
        the parents are not read back (indices None: they stay on the
        device)."""
        import pyopencl as cl
        if self.G != 1:
            raise InternalError("resample_one needs one group")
        pop, q = self.pop, self.pop.engine.queue
        og = self._one_group_buffers()
        N = pop.n
        a = float(alpha)
        if og["alpha"] is not None and og["alpha"] != a:
            raise InternalError("resample_one: alpha is fixed for the run")
        if og["alpha"] is None:  # (the weights kernel's alpha, once)
            cl.enqueue_copy(q, self._g8, np.array([a]))
            og["alpha"] = a
        logA, K, npart = pop.buffers["logA"], self._knl, self._cpg
        K["lwd_extremes"](q, (npart,), None, logA=logA, alpha=a, hi=og["hi"], lo=og["lo"], n=N)
        K["lwd_stats"](q, (1,), None, hi=og["hi"], lo=og["lo"], nparts=npart, stats=og["stats"])
        K["lwd_weights"](q, (npart,), None, logA=logA, alpha=self._g8, mx=og["stats"], w=self._x, wpart=self._wq,
                         qpart=self._q, n=N, cpi=npart, scale=self._scale)  # (mx: stats[0])
        # the chunks' first cumulative weights and the totals S, Q (integers: exact in any order)
        sc = K["lwd_scan"]
        Ls = min(MAX_LOCAL, sc.work_group_size(pop.engine.device))
        sc(q, (Ls,), (Ls,), wpart=self._wq, qpart=self._q, woff=og["woff"], tot=og["tot"], nparts=npart)
        K["lwd_resample"](q, (og["npar"],), None, w=self._x, woff=og["woff"], tot=og["tot"], u=float(u),
                          src=og["src"], nonone=og["nonone"], n=N, scale=self._scale)
        st, no, tot = og["stats_h"], og["nonone_h"], og["tot_h"]
        cl.enqueue_copy(q, no, og["nonone"], is_blocking=False)
        cl.enqueue_copy(q, tot, og["tot"], is_blocking=False)
        cl.enqueue_copy(q, st, og["stats"])
        mx, mn = float(st[0]), float(st[1])
        s1, Q = int(tot[0]) / 2.0 ** fixed_point_bits(N), int(tot[1])
        self.src = og["src"]
        if mn == mx:
            return mx, mn, s1, Q, True, None
        ident = not no.any()
        if ident:
            return mx, mn, s1, Q, True, None
        if not read_parents:
            return mx, mn, s1, Q, False, None
        idx = og["idx_h"]
        cl.enqueue_copy(q, idx, og["src"])
        return mx, mn, s1, Q, False, idx

    def ancestry(self, anc):
        """The ancestors after the last ``resample_one`` on the device, from
        ``anc`` (N,) int32 (host: uploaded once; then kept on the device,
        ``ancestors_host`` reads it back): returns their number of distinct
        values (sorted ancestors: systematic resampling). Unchanged by an
        identity step (its parents are the identity)."""
        import pyopencl as cl
        og = self._one_group_buffers()
        q, ctx, N = self.pop.engine.queue, self.pop.engine.context, self.pop.n
        if og.get("anc") is None:
            og["anc"] = cl.Buffer(ctx, cl.mem_flags.READ_WRITE | cl.mem_flags.COPY_HOST_PTR,
                                  hostbuf=np.ascontiguousarray(anc, np.int32))
            og["anc2"] = cl.Buffer(ctx, cl.mem_flags.READ_WRITE, N * 4)
        self._knl["lwd_ancestry"](q, (og["npar"],), None, src=og["src"], anc=og["anc"], anc2=og["anc2"],
                                  steps=og["steps"], n=N)
        og["anc"], og["anc2"] = og["anc2"], og["anc"]
        cl.enqueue_copy(q, og["steps_h"], og["steps"])
        return 1 + int(og["steps_h"].sum())

    def drop_ancestry(self) -> None:
        """Forget the device's ancestors (the next ``ancestry`` uploads them)."""
        if self._og is not None:
            self._og["anc"] = None

    def ancestors_host(self, out):
        """Copy the device's ancestors (after ``ancestry``) into out (N,)
        int32; returns out (unchanged when ``ancestry`` never ran)."""
        import pyopencl as cl
        if self._og is not None and self._og.get("anc") is not None:
            cl.enqueue_copy(self.pop.engine.queue, out, self._og["anc"])
        return out

    # ------------------------------------------------------------- blocks
    def _block_buffers(self, B):
        import pyopencl as cl
        if self._B >= B:
            return
        ctx, mf, G = self.pop.engine.context, cl.mem_flags, self.G
        self._B = B
        self._blk = {"U": cl.Buffer(ctx, mf.READ_ONLY, B * G * 8), "rec": cl.Buffer(ctx, mf.READ_WRITE, B * G * 16),
                     "recq": cl.Buffer(ctx, mf.READ_WRITE, B * G * 8),
                     "reci": cl.Buffer(ctx, mf.READ_WRITE, B * G * 8)}

    def blocks(self, nblocks: int, tau: int, alpha, U, anc, counters, keyhi):
        """Run ``nblocks`` blocks of ``tau`` collisions with the resampling
        after each, on the device (lwd_blocks).

        alpha: (G,) float64; U: (nblocks, G) float64, the systematic uniform
        of each block and group; anc: (N,) int32 ancestors before the first
        block; counters: (G,) uint64 id counters (ids of a
        resampled group g: keyhi_g | (counter_g + j); then counter_g += n;
        returned updated); keyhi: (G,) uint64 (key << 32, or 0).

        Returns (mx, s1, Q, flags, ancestors, counters, anc): the first five
        (nblocks, G) -- flags bit 0 = all log-weights equal, bit 1 = the
        identity (no copy); ancestors = distinct ancestors after each block
        --, the id counters (G,) and the ancestors (N,) int32 after the last
        block. The population's walkers, ids, step and history are those
        after the last block."""
        import pyopencl as cl
        pop, eng = self.pop, self.pop.engine
        q, ctx, mf = eng.queue, eng.context, cl.mem_flags
        G, n, B = self.G, self.n, int(nblocks)
        self._block_buffers(B)
        bb = self._blk
        a, s = pop.buffers, pop.spare_buffers()  # (the walkers end in a: the kernel copies them back)
        anc = np.ascontiguousarray(anc, np.int32)
        ab = cl.Buffer(ctx, mf.READ_WRITE | mf.COPY_HOST_PTR, hostbuf=anc)
        ab2 = cl.Buffer(ctx, mf.READ_WRITE, anc.nbytes)
        src = cl.Buffer(ctx, mf.READ_WRITE, max(pop.n, 1) * 4)
        ctr = np.ascontiguousarray(counters, np.uint64).copy()
        ctr_b = cl.Buffer(ctx, mf.READ_WRITE | mf.COPY_HOST_PTR, hostbuf=ctr)
        key_b = cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=np.ascontiguousarray(keyhi, np.uint64))
        cl.enqueue_copy(q, bb["U"], np.ascontiguousarray(U, np.float64), is_blocking=False)
        cl.enqueue_copy(q, self._g8, np.ascontiguousarray(np.broadcast_to(alpha, (G,)), np.float64),
                        is_blocking=False)
        h, hstride = pop.history_ring()
        nch = (n + eng.width - 1) // eng.width
        knl = self._knl["lwd_blocks"]
        L = max(1, min(nch, knl.work_group_size(eng.device), MAX_LOCAL, CPU_LOCAL if eng.is_cpu else MAX_LOCAL))
        sets = {f"{f}{x}": buf[name] for x, buf in (("a", a), ("b", s)) for f, name in
                (("k", "k"), ("p", "p"), ("v0", "v0"), ("v1", "v1"), ("t", "tidx"), ("i", "ids"))}
        knl(q, (G * L,), (L,), **sets, aa=ab, ab=ab2, **pop.table_buffers, xg=self._x, srcg=src, U=bb["U"],
            alpha=self._g8, rec=bb["rec"], recq=bb["recq"], reci=bb["reci"], ctr=ctr_b, keyhi=key_b, hk=h["hk"],
            hp=h["hp"], hcol=h["hcol"], hlen=max(pop.history_len, 1), hstride=hstride, nw=n, G=G, nblocks=B, tau=tau,
            step0=pop.step, seed=pop.seed, eps=pop.eps, scale=self._scale)
        rec = np.empty((B, G, 2))
        recq = np.empty((B, G), np.int64)
        reci = np.empty((B, G, 2), np.int32)
        cl.enqueue_copy(q, rec, bb["rec"], is_blocking=False)
        cl.enqueue_copy(q, recq, bb["recq"], is_blocking=False)
        cl.enqueue_copy(q, reci, bb["reci"], is_blocking=False)
        cl.enqueue_copy(q, anc, ab, is_blocking=False)
        cl.enqueue_copy(q, ctr, ctr_b)
        gathers = int(np.count_nonzero(reci[:, :, 0] == 0))
        pop.commit_steps(B * tau, gathered=gathers > 0,
                         next_id=int(ctr[0]) if gathers and not np.any(keyhi) else None)
        return rec[:, :, 0], rec[:, :, 1], recq, reci[:, :, 0], reci[:, :, 1], ctr, anc
