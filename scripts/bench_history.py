"""The cost of the recorded history in the advance kernel: ``advance(10)``
of N walkers on (0.6, 1.6) (tangent vectors, noise) bare, with a sampled
history (S random slots stored through the slot -> column map) and with
every slot recorded (the identity map), the three populations advanced in
turn; prints each one's time over the bare one's (minimum and median of
the pairs).

    python scripts/bench_history.py                 # N = 2e5, S = 1e4, 30 turns
    python scripts/bench_history.py --walkers 1000000 --reps 45
"""
from __future__ import annotations

import argparse
import time

import numpy as np


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--walkers", type=int, default=200_000)
    ap.add_argument("--slots", type=int, default=10_000)
    ap.add_argument("--rows", type=int, default=10)
    ap.add_argument("--reps", type=int, default=30)
    a = ap.parse_args()
    from pybill.engine import Engine, Population
    from pybill.geometry import squash
    eng = Engine(device=None, precision="double")
    t = squash(0.6, 1.6)
    rng = np.random.default_rng(0)
    N = a.walkers
    k, p = rng.random(N) * t.perimeter, rng.uniform(-0.9, 0.9, N)
    slots = np.sort(rng.choice(N, min(a.slots, N), replace=False))
    kw = dict(eps=1e-3, seed=1)
    hist = dict(history_len=a.rows, history_trace=False)
    pops = {"bare": Population(eng, t, k, p, **kw),
            "sampled": Population(eng, t, k, p, history_slots=slots, **kw, **hist),
            "all": Population(eng, t, k, p, **kw, **hist)}
    times = {name: [] for name in pops}
    for pop in pops.values():
        pop.advance(10)  # (build and first launch outside the timing)
    for _ in range(a.reps):
        for name, pop in pops.items():
            t0 = time.perf_counter()
            pop.advance(10)
            times[name].append(time.perf_counter() - t0)
    bare = np.array(times["bare"])
    print(f"{eng!r}: N = {N}, S = {slots.size}, {a.rows} rows, advance(10), {a.reps} turns; "
          f"bare median {np.median(bare) * 1e3:.1f} ms")
    for name in ("sampled", "all"):
        r = np.array(times[name]) / bare
        print(f"  {name:8s} / bare: min {r.min():.3f}  median {np.median(r):.3f}")


if __name__ == "__main__":
    main()
