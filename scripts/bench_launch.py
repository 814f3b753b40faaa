"""Host time per kernel launch: arguments by name through pybill.engine.kargs
(``set_scalar_arg_dtypes``, one pyopencl call) side by side with the two
ways pybill launched before -- pyopencl's plain call with every argument
positional (its types found per call; LWD's lwd_blocks, lwd_weights) and
``set_arg`` by index of the per-launch scalars on a kernel whose other
arguments stay set (the advance).

    python scripts/bench_launch.py [--launches 2000]

For each kernel: the main thread's CPU time (``time.thread_time``) per
enqueue, microseconds, median of 5 rounds; the kernels do no work (no
collision, no block), and the queue is drained outside the timing.
"""
from __future__ import annotations

import argparse
import os
import time

import numpy as np


def _time(fn, launches, queue):
    rounds = []
    for _ in range(5):
        queue.finish()
        t = 0.0
        for i in range(launches):
            c0 = time.thread_time()
            fn()
            t += time.thread_time() - c0
            if i % 64 == 63:
                queue.finish()
        rounds.append(1e6 * t / launches)
    return float(np.median(rounds))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--launches", type=int, default=2000)
    a = ap.parse_args()
    import pyopencl as cl

    import pybill as pb
    from pybill.engine import Engine, Population
    from pybill.lwd.device import LWDKernels
    eng = Engine(device=None, precision="double")
    q = eng.queue
    print("device:", eng.name, "| cores:", os.cpu_count(), "| launches per round:", a.launches, flush=True)
    t = pb.squash(0.6, 1.6)
    n = 64
    pop = Population(eng, t, np.linspace(0.1, 3.0, n), np.zeros(n), eps=1e-3, seed=1, history_len=2)
    pop.advance(1)
    rows = []

    # the advance: old = set_arg(index) of the per-launch scalars + enqueue; new = named call
    launcher, args = pop._launch_args(pop._buf, pop._npad // eng.width, None)  # noqa: SLF001 - a benchmark
    old = cl.Kernel(pop._advance_prg, "advance")  # noqa: SLF001
    full = {**args, "nsteps": 0, "step0": pop.step, "acc": 0}
    for i, (name, dt) in enumerate(launcher.signature.dtypes_by_name(eng.dtype)):
        v = full[name]
        old.set_arg(i, v if dt is None else dt.type(v))
    gs = (8,)

    def adv_old():
        old.set_arg(9, np.uint32(0))
        old.set_arg(10, np.uint64(pop.step))
        old.set_arg(18, np.uint32(0))
        cl.enqueue_nd_range_kernel(q, old, gs, None)

    def adv_new():
        launcher(q, gs, None, **args, nsteps=0, step0=pop.step, acc=0)
    rows.append(("advance (19 arguments)", "set_arg by index", _time(adv_old, a.launches, q),
                 _time(adv_new, a.launches, q)))

    # LWD kernels: old = pyopencl's positional call with numpy scalars; new = named call
    kern = LWDKernels(pop, 1, n)
    mf = cl.mem_flags

    def buf(nbytes):
        return cl.Buffer(eng.context, mf.READ_WRITE | mf.COPY_HOST_PTR, hostbuf=np.zeros(nbytes, np.uint8))
    b0, b1, h = pop._buf, pop._new_buffers(pop._npad), pop._hist  # noqa: SLF001 - a benchmark
    cases = [("lwd_weights", {"logA": b0["logA"], "alpha": buf(8), "mx": buf(8), "w": buf(8 * n), "wpart": buf(8),
                              "qpart": buf(8), "n": n, "cpi": 1, "scale": 2.0 ** 40}, ((1,), None)),
             ("lwd_blocks", {**{f"{f}{x}": bb[name] for x, bb in (("a", b0), ("b", b1)) for f, name in
                                (("k", "k"), ("p", "p"), ("v0", "v0"), ("v1", "v1"), ("t", "tidx"), ("i", "ids"))},
                             "aa": buf(4 * n), "ab": buf(4 * n), "pk": pop._pk, "toff": pop._toff,  # noqa: SLF001
                             "xg": buf(8 * n), "srcg": buf(4 * n), "U": buf(8), "alpha": buf(8), "rec": buf(16),
                             "recq": buf(8), "reci": buf(8), "ctr": buf(8), "keyhi": buf(8), "hk": h["hk"],
                             "hp": h["hp"], "hcol": h["hcol"], "hlen": 2, "hstride": pop._npad, "nw": n, "G": 1,  # noqa: SLF001
                             "nblocks": 0, "tau": 1, "step0": 0, "seed": 1, "eps": 1e-3, "scale": 2.0 ** 40},
              ((8,), (8,)))]
    for kname, call_args, size in cases:
        new = kern._knl[kname]  # noqa: SLF001 - a benchmark
        plain = cl.Kernel(new.kernel.program, kname)
        sig = new.signature
        pos = [call_args[nm] if dt is None else dt.type(call_args[nm]) for nm, dt in sig.dtypes_by_name(eng.dtype)]
        gsz, lsz = size

        def k_old(plain=plain, pos=pos, gsz=gsz, lsz=lsz):
            plain(q, gsz, lsz, *pos)

        def k_new(new=new, call_args=call_args, gsz=gsz, lsz=lsz):
            new(q, gsz, lsz, **call_args)
        rows.append((f"{kname} ({len(sig.names)} arguments)", "positional call", _time(k_old, a.launches, q),
                     _time(k_new, a.launches, q)))
    q.finish()
    print(f"{'kernel':<28} {'before':<17} {'us/launch':>9}   {'by name':>9}   ratio", flush=True)
    for name, how, before, after in rows:
        print(f"{name:<28} {how:<17} {before:9.1f}   {after:9.1f}   {before / after:5.1f}x", flush=True)


if __name__ == "__main__":
    main()
