"""Shared runner of the LWD figure scripts (scripts/fig_lwd_*.py): run LWD
for each panel and draw the walkers' last 100 collisions (dark red) over the
phase portrait (light blue), panels side by side."""
from __future__ import annotations

import argparse
import os
import time

import numpy as np


def main(name, panels, walkers=1000, steps=10000, doc=""):
    """panels: list of (table, alpha, subtitle). Writes <outdir>/<name>.png and
    <outdir>/<name>.npz (Lambda, ESS, ancestors, history of every panel)."""
    ap = argparse.ArgumentParser(description=doc)
    ap.add_argument("--walkers", type=int, default=walkers)
    ap.add_argument("--steps", type=int, default=steps)
    ap.add_argument("--tau", type=int, default=1)
    ap.add_argument("--eps", type=float, default=None)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--outdir", default=os.path.join(os.path.dirname(__file__), "..", "docs", "lwd"))
    ap.add_argument("--device", default=None)
    a = ap.parse_args()
    from matplotlib.figure import Figure

    from pybill.engine import Engine
    from pybill.lwd import DEFAULT_EPS, LWD
    from pybill.lwd.plot import plot_walkers
    from pybill.util.atomic import atomic_path, save_npz_atomic
    eng = Engine(device=a.device, precision="double")
    eps = DEFAULT_EPS if a.eps is None else a.eps
    fig = Figure(figsize=(7.5 * len(panels), 4.8), constrained_layout=True)
    out = {}
    for i, (table, alpha, sub) in enumerate(panels):
        t0 = time.perf_counter()
        L = LWD(table, alpha, n_walkers=a.walkers, tau=a.tau, eps=eps, seed=a.seed, engine=eng)
        r = L.run(a.steps // a.tau)
        dt = time.perf_counter() - t0
        ax = fig.add_subplot(1, len(panels), i + 1)
        plot_walkers(table, r.history_k, r.history_p, ax=ax,
                     title=f"{sub}: {table.name}, $\\alpha={alpha:+g}$, $\\Lambda={r.Lambda[0]:.4f}$")
        print(f"{name}[{i}] {table.name} alpha={alpha:+g}: Lambda={r.Lambda[0]:.5f} per collision, "
              f"mean ESS {r.ess.mean():.1f}/{a.walkers}, ancestors {int(r.ancestors[0])}, "
              f"{a.walkers} walkers x {a.steps} collisions (tau={a.tau}, eps={eps:g}) in {dt:.1f} s", flush=True)
        out.update({f"Lambda_{i}": r.Lambda[0], f"ess_{i}": r.ess[:, 0], f"ancestors_{i}": r.ancestors[0],
                    f"history_k_{i}": r.history_k, f"history_p_{i}": r.history_p, f"alpha_{i}": alpha,
                    f"table_{i}": np.array(table.name)})
    os.makedirs(a.outdir, exist_ok=True)
    png = os.path.join(a.outdir, f"{name}.png")
    with atomic_path(png) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    save_npz_atomic(os.path.join(a.outdir, f"{name}.npz"), walkers=a.walkers, steps=a.steps, tau=a.tau,
                    eps=eps, seed=a.seed, **out)
    print("wrote", os.path.normpath(png))
