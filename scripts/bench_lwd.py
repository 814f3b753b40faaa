"""Benchmark LWD: wall time split between the engine (advance kernels +
transfer of logA), numpy resampling, the device gather, and the rest.

    python scripts/bench_lwd.py                 # paper size and large, default sizes
    python scripts/bench_lwd.py --walkers 1000 --steps 10000 --tau 1
    python scripts/bench_lwd.py --batched 64 --walkers 1000 --steps 200 --tau 10

Prints one line per configuration: walkers, collisions, tau, total seconds,
collisions*walkers per second, and the percentage of time in each part
(``final``: the final Result, i.e. reading back the walkers and composing the
lazy history).
"""
from __future__ import annotations

import argparse
import time

import numpy as np

import pybill as pb
from pybill.lwd import LWD


HISTORY = 100


def one(tables, alpha, walkers, steps, tau, engine, label):
    L = LWD(tables, alpha, n_walkers=walkers, tau=tau, engine=engine, history_len=HISTORY, seed=1)
    L.population  # noqa: B018 -- build/upload outside the timing
    L.population.advance(1)  # compile + first launch outside the timing
    for k in L.timing:
        L.timing[k] = 0.0
    t0 = time.perf_counter()
    c0 = time.process_time()
    L.run(steps // tau, progress_bar=False)
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0
    T = L.timing
    N = L.groups.N
    parts = " ".join(f"{k}={100 * v / wall:5.1f}%" for k, v in T.items())
    # the rest: the final Result (snapshot: walkers and the composed history read back)
    parts += f" final={100 * (wall - sum(T.values())) / wall:5.1f}%"
    print(f"{label:<28} N={N:>8} steps={steps:>6} tau={tau:>3} hist={HISTORY:>3}  {wall:8.2f} s  "
          f"{N * steps / wall:10.3g} walker-collisions/s  {parts}  "
          f"python(resample+other)={100 * (T['resample'] + T['other']) / wall:5.1f}%  cpu={cpu:.2f} s",
          flush=True)
    return wall, T


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--walkers", type=int, default=None)
    ap.add_argument("--steps", type=int, default=None)
    ap.add_argument("--tau", type=int, nargs="*", default=None)
    ap.add_argument("--batched", type=int, default=0, help="number of tables (squash family) in one population")
    ap.add_argument("--device", default=None)
    ap.add_argument("--history", type=int, default=100, help="history_len (recorded collisions per walker)")
    ap.add_argument("--large-only", action="store_true", help="only the 1e6-walker runs")
    a = ap.parse_args()
    global HISTORY
    HISTORY = a.history
    from pybill.engine import Engine
    eng = Engine(device=a.device, precision="double")
    print("device:", getattr(eng, "device_name", None) or eng)
    t = pb.squash(0.6, 1.6)
    if a.batched:
        bs = np.linspace(0.05, 0.95, a.batched)
        tables = [pb.squash(float(b), 4.0) for b in bs]
        for tau in a.tau or [1, 10]:
            one(tables, -1.0, a.walkers or 1000, a.steps or 200, tau, eng, f"batched G={a.batched}")
        return
    if a.walkers:
        for tau in a.tau or [1]:
            one(t, -1.0, a.walkers, a.steps or 1000, tau, eng, "squash(0.6,1.6) a=-1")
        return
    for tau in (() if a.large_only else (1, 10)):
        one(t, -1.0, 1000, 10000, tau, eng, "paper size a=-1")
    for tau in (1, 10):
        one(t, -1.0, 1_000_000, 100, tau, eng, "large a=-1")


if __name__ == "__main__":
    main()
