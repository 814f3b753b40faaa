"""Benchmark LWD as users run it: ``pybill lwd`` in a subprocess, with the
CLI's default history and checkpoints, against the bare engine (same device,
walkers, table (0.6, 1.6), tangent vectors and noise), side by side.

    python scripts/bench_lwd.py                      # N = 1e6, tau = 10 and 1; paper size
    python scripts/bench_lwd.py --walkers 100000 --tau 10 --reps 3
    python scripts/bench_lwd.py --paper-only

For each tau: the CLI runs ``--collisions`` collisions (long, default 500)
and ``--short`` collisions (100); the difference of their wall times is the
cost of the extra collisions without start-up, engine build and the final
write. The short run is at least as long as the CLI's default history
(m = 100 collisions), so that both runs write files of the same size. The
bare engine does the same extra collisions (``Population.advance(tau)`` per
block, on the same device) in a fresh process too, starting from the short
run's final walkers: a collision's cost depends on where the walkers are,
and LWD at alpha = -1 moves them (to the bottom arc's bouncing orbits).
Each repetition is one side-by-side pair (long, short, bare); the printed
LWD/bare is the median of the pairs' ratios, each pair's shown too.
Printed as well: both marginal rates (walker-collisions/s, medians), the
CLI's peak memory, the final file, and from an in-process run of the driver
its time outside the advance per walker per block (ns: resampling -- its
kernels included where it runs on the device --, bookkeeping), the
host's own CPU time per walker per block (the main thread's: launches,
Python, numpy, read-backs; not the device's threads) and what that means
next to a device 100x faster than this one (the fraction of time such a
device would wait on the host). On a shared machine only ratios measured
side by side mean much.
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np


def cli_run(walkers, steps, tau, out, device=None, extra=()):
    """(wall seconds, peak RSS MB) of one ``pybill lwd`` subprocess."""
    cmd = [sys.executable, "-m", "pybill", "lwd", "0.6", "1.6", "--alpha", "-1", "--walkers", str(walkers),
           "--collisions", str(steps), "--tau", str(tau), "--quiet", "--overwrite", "--out", out, *extra]
    if device:
        cmd += ["--device", device]
    env = dict(os.environ, PYBILL_PROGRESS="0")
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, ru = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode:
        raise SystemExit(f"pybill lwd failed ({proc.returncode}): {proc.stderr.read().decode()}")
    return wall, ru.ru_maxrss / 1024.0


def bare_seconds(eng, table, walkers, steps, tau, start=None):
    """Seconds of ``steps // tau`` advance(tau) launches of a bare population,
    from ``start`` = (k, p) (default: uniform points). The cost of a
    collision depends on where the walkers are (the flight and the table's
    pieces), so the comparison with LWD starts from the LWD run's own walkers."""
    from pybill.engine import Population
    rng = np.random.default_rng(0)
    k, p = start if start is not None else (rng.random(walkers) * table.perimeter, rng.uniform(-1, 1, walkers))
    pop = Population(eng, table, k, p, eps=1e-3, seed=1)
    pop.advance(tau)  # (build and first launch outside the timing)
    t0 = time.perf_counter()
    for _ in range(steps // tau):
        pop.advance(tau)
    return time.perf_counter() - t0


def host_cost(eng, table, walkers, steps, tau, tmp):
    """(ns per walker per block outside the advance, wall: resampling --
    device kernels included where it runs there --, ancestry,
    records, the gather call; ns per walker per block of the host's own CPU
    time, the main thread's, advance launches included: what a faster device
    would wait on; seconds of one checkpoint: read back + atomic write +
    fsync)."""
    from pybill.lwd import LWD, NpzBackend
    lwd = LWD(table, -1.0, n_walkers=walkers, tau=tau, engine=eng, seed=1,
              backend=NpzBackend(os.path.join(tmp, "h.npz")))
    lwd.start().advance(tau)
    blocks = max(1, steps // tau)
    it = lwd.sample(blocks + 1)
    next(it)  # (kernel builds outside the timing)
    for k in lwd.timing:
        lwd.timing[k] = 0.0
    c0 = time.thread_time()
    for _ in range(blocks - 1):
        next(it)
    cpu = time.thread_time() - c0
    T = dict(lwd.timing)
    outside = T["resample"] + T["other"] + T["gather"]
    next(it)
    lwd._snap_cache = None
    t0 = time.perf_counter()
    lwd.checkpoint()
    ck = time.perf_counter() - t0
    it.close()
    n = walkers * max(blocks - 1, 1)
    return 1e9 * outside / n, 1e9 * cpu / n, ck


def median(x):
    return float(np.median(np.asarray(x)))


def bare_subprocess(walkers, steps, tau, start_file, device=None):
    """Seconds of the bare engine (``bare_seconds``) in a fresh process, as
    the CLI runs in one: a process's speed varies on this kind of machine
    (by up to 15 % from one process to the next), so both sides pay it."""
    cmd = [sys.executable, os.path.abspath(__file__), "--bare-worker", start_file, str(walkers), str(steps), str(tau)]
    if device:
        cmd += ["--device", device]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return float(out.split()[-1])


def bench(eng, table, walkers, long, short, tau, reps, device, tmp):
    extra_coll = walkers * (long - short)
    bare, lwd, mem, fin, ratios = [], [], [], [], []
    for _ in range(reps):
        tl, ml = cli_run(walkers, long, tau, os.path.join(tmp, "l.npz"), device)
        ts, _ = cli_run(walkers, short, tau, os.path.join(tmp, "s.npz"), device)
        lwd.append(tl - ts)
        # the walkers where the extra collisions begin: the short run's final ones
        bare.append(bare_subprocess(walkers, long - short, tau, os.path.join(tmp, "s.npz"), device))
        ratios.append(bare[-1] / lwd[-1])
        mem.append(ml)
        fin.append(tl)
    rb, rl = extra_coll / median(bare), extra_coll / median(lwd)
    ns, cpu_ns, ck = host_cost(eng, table, walkers, min(long - short, 20 * tau), tau, tmp)
    dev_ns = 1e9 * tau / rb  # device ns per walker per block (bare engine)
    wait = cpu_ns / (cpu_ns + dev_ns / 100.0)
    size = os.path.getsize(os.path.join(tmp, "l.npz")) / 2**20
    print(f"N={walkers:>8} tau={tau:>3} collisions {short}->{long}: bare {rb:9.3g}/s  LWD (CLI) {rl:9.3g}/s  "
          f"LWD/bare = {median(ratios):5.2f} (median of {reps} side-by-side pairs: "
          f"{', '.join(f'{r:.2f}' for r in ratios)})   CLI wall {median(fin):6.2f} s, peak {median(mem):6.0f} MB, "
          f"file {size:5.1f} MB", flush=True)
    own = 1e9 * tau / rl - dev_ns  # the LWD's own work, from the two marginal rates
    print(f"{'':>14} the LWD's own work (its marginal time per block minus the bare advance's) {own:6.1f} "
          f"ns/walker/block", flush=True)
    print(f"{'':>14} outside the advance {ns:6.1f} ns/walker/block (bare advance {dev_ns:6.1f}; with the "
          "resampling on the device this includes waiting for the asynchronous advance); host CPU "
          f"{cpu_ns:5.2f} ns/walker/block: a device 100x faster would wait {100 * wait:4.1f}% of the time on the "
          f"host", flush=True)
    print(f"{'':>14} one checkpoint (read back, atomic write, fsync) {ck:5.2f} s = {100 * ck / 60:4.1f}% of the "
          f"CLI's default 60 s between checkpoints; {100 * ck / (median(lwd) * long / (long - short)):4.1f}% of "
          f"this {long}-collision run", flush=True)
    return median(ratios)


def paper(eng, table, walkers, steps, reps, device, tmp):
    walls, bare = [], []
    for _ in range(reps):
        bare.append(bare_seconds(eng, table, walkers, steps, 1))
        t_full, _ = cli_run(walkers, steps, 1, os.path.join(tmp, "p.npz"), device)
        t_min, _ = cli_run(walkers, 1, 1, os.path.join(tmp, "p1.npz"), device)
        walls.append((t_full, t_full - t_min))
    full = median([w[0] for w in walls])
    net = median([w[1] for w in walls])
    print(f"paper size: {walkers} walkers x {steps} collisions, tau=1: CLI wall {full:.2f} s, "
          f"{net:.2f} s without start-up (minus a 1-collision run); the bare engine's {steps} launches "
          f"alone {median(bare):.2f} s", flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--walkers", type=int, default=1_000_000)
    ap.add_argument("--collisions", "--steps", dest="steps", type=int, default=500,
                    help="collisions of the long run (default 500)")
    ap.add_argument("--short", type=int, default=100, help="collisions of the short run (default 100, the "
                                                             "CLI's default history)")
    ap.add_argument("--tau", type=int, nargs="*", default=[10, 1])
    ap.add_argument("--reps", type=int, default=1)
    ap.add_argument("--device", default=None)
    ap.add_argument("--paper-only", action="store_true")
    ap.add_argument("--no-paper", action="store_true")
    ap.add_argument("--bare-worker", nargs=4, metavar=("START", "N", "STEPS", "TAU"), help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.bare_worker:  # (one bare-engine timing, in its own process: bare_subprocess)
        import pybill as pb
        from pybill.engine import Engine
        f, n, steps, tau = a.bare_worker
        with np.load(f) as z:
            start = (z["k"], z["p"])
        print(bare_seconds(Engine(device=a.device, precision="double"), pb.squash(0.6, 1.6), int(n), int(steps),
                           int(tau), start))
        return
    import pybill as pb
    from pybill.engine import Engine
    eng = Engine(device=a.device, precision="double")
    print("device:", getattr(eng, "device_name", None) or eng, "| cores:", os.cpu_count(), flush=True)
    table = pb.squash(0.6, 1.6)
    with tempfile.TemporaryDirectory() as tmp:
        if not a.paper_only:
            for tau in a.tau:
                bench(eng, table, a.walkers, a.steps, a.short, tau, a.reps, a.device, tmp)
        if not a.no_paper:
            paper(eng, table, 1000, 10_000, a.reps, a.device, tmp)


if __name__ == "__main__":
    main()
