#!/usr/bin/env python
"""Benchmark of the paper-size parameter scan:
b = 0.05..0.95 step 0.05, c = 1.5..49.5 step 0.5 (19 x 97 = 1843 tables),
at the scan's default size (4000 walkers x 500 collisions each, the same
walker-collisions as the paper's 1000 x 2000: --walkers 1000 --collisions
2000). Target: < 60 s end to end on the 2-core CI machine.

    python scripts/bench_scan.py                       # the whole scan, backend auto
    python scripts/bench_scan.py --sample 12           # 12 tables spread over the grid, extrapolated
    python scripts/bench_scan.py --sample 8 --compare  # numpy bridge and OpenCL side by side

Prints the time breakdown (LWD kernels, cloning, orbit refinement and
regularity analysis, store I/O), seconds per table, the extrapolation to
1843 tables and the ratio to the 60-second target. Results go to a temporary
store (deleted) unless --out is given.
"""
from __future__ import annotations

import argparse
import os
import platform
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from pybill.scans.grid import grid  # noqa: E402
from pybill.scans.islands import DetectSettings  # noqa: E402
from pybill.scans.lwd_source import resolve_backend  # noqa: E402
from pybill.scans.runner import scan  # noqa: E402

PAPER_B, PAPER_C = "0.05:0.95:0.05", "1.5:49.5:0.5"
TARGET_S = 60.0


def run(backend, pairs, args):
    d = DetectSettings(walkers=args.walkers, collisions=args.collisions, clone_every=args.clone_every)
    with tempfile.TemporaryDirectory() as tmp:
        out = args.out or os.path.join(tmp, "bench.sqlite")
        t0 = time.perf_counter()
        c0 = time.process_time()
        rows, T = scan(pairs, out, seed=1, detect=d, batch=args.batch, backend=backend,
                       mode="overwrite", workers=args.workers, progress=None)
        wall = time.perf_counter() - t0
    T["wall"] = wall
    T["cpu"] = time.process_time() - c0  # this process, all its threads (PoCL's included)
    T["islands"] = sum(r["island"] for r in rows)
    return T


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--backend", default="auto", choices=("auto", "numpy", "opencl"))
    ap.add_argument("--compare", action="store_true", help="run the numpy bridge and OpenCL side by side")
    ap.add_argument("--sample", type=int, default=0, help="only this many tables, spread over the grid")
    ap.add_argument("--walkers", type=int, default=DetectSettings().walkers,
                    help="default: the scan's (pybill scan), 4000; the paper's size is --walkers 1000 --collisions 2000")
    ap.add_argument("--collisions", type=int, default=DetectSettings().collisions, help="default: the scan's, 500")
    ap.add_argument("--batch", type=int, default=32)
    ap.add_argument("--clone-every", type=int, default=10, help="cloning interval tau (collisions)")
    ap.add_argument("--workers", type=int, default=1, help="local processes (numpy backend)")
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    full = grid(PAPER_B, PAPER_C)
    pairs = full if not args.sample else [full[int(i * len(full) / args.sample)] for i in range(args.sample)]
    print(f"# machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, python {platform.python_version()}")
    backends = ["numpy", "opencl"] if args.compare else [resolve_backend(args.backend)]
    res = {}
    for be in backends:
        try:
            be = resolve_backend(be)
        except ValueError as e:
            print(f"# {be}: unavailable ({e})")
            continue
        if be == "opencl":
            try:
                from pybill.engine import list_devices
                print("# devices:", [str(x) for x in list_devices()])
            except Exception:
                pass
        res[be] = run(be, pairs, args)
    n, N = len(pairs), len(full)
    keys = ["advance", "cloning", "lwd", "refine", "io", "wall", "cpu"]
    names = dict(advance="LWD kernels (advance)", cloning="cloning (resample+copy)", lwd="LWD total",
                 refine="analysis (engine orbits+Newton)", io="store I/O", wall="wall (end to end)",
                 cpu="CPU time (process)")
    print(f"# {n} of {N} tables, {args.walkers} walkers x {args.collisions} collisions, batch {args.batch}")
    print(f"{'stage':34s}" + "".join(f"{be + ' [s]':>14s}{'per table':>12s}" for be in res))
    for k in keys:
        print(f"{names[k]:34s}" + "".join(f"{T[k]:14.2f}{T[k] / n:12.4f}" for T in res.values()))
    for be, T in res.items():
        ext = T["wall"] / n * N
        print(f"{be}: CPU time {T['cpu']:.1f} s = {T['cpu'] / T['wall']:.2f} x wall "
              f"(2 cores: 2.0 = both cores busy; less = waiting for the shared machine)")
        print(f"{be}: islands found in {T['islands']}/{n}; extrapolated paper scan {ext:.0f} s "
              f"= {ext / TARGET_S:.2f} x the {TARGET_S:.0f}-second target")
    if len(res) == 2:
        a, b = res["numpy"], res["opencl"]
        print("ratio numpy/opencl: " + ", ".join(f"{k} {a[k] / max(b[k], 1e-9):.1f}x" for k in keys))
    return 0


if __name__ == "__main__":
    sys.exit(main())
