"""Figures f:orbits, f:stab and f:doubling: the b = 0.4 period-4 orbit b r l r,
its s(c) from the saddle-node to the period doubling, and the period-8 orbit.

    python scripts/fig_orbits_doubling.py [--out-dir figs]
Prints the located events (c to 1e-9).
"""
import argparse
import os

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from pybill.geometry import squash  # noqa: E402
from pybill.orbits import continue_in_c, find_symmetric, orbits_from_points, same_code  # noqa: E402
from pybill.orbits.plots import draw_orbit, plot_stability, save  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out-dir", default="figs")
    a = ap.parse_args()
    os.makedirs(a.out_dir, exist_ok=True)
    b = 0.4
    t = squash(b, 8.59)
    p4 = [o for o in find_symmetric(t, 4, n_scan=800) if same_code(o.code, "brlr")][0]
    down = continue_in_c(p4, b, 8.59, 6.0)
    up = continue_in_c(p4, b, 8.59, 9.2)
    for br in (down, up):
        for e in br.all_events():
            print(f"{e.type:22s} c = {e.value:.9f}  ({e.orbit.code}, s = {e.orbit.trace:+.6f})")
    # f:stab
    fig = plot_stability([down, up], labels=["period 4 (c decreasing)", "period 4", "period 8"])
    fig.axes[0].set_title("b = 0.4: stability of the period-4 and period-8 orbits")
    save(fig, os.path.join(a.out_dir, "fig_stab.png"))
    # f:orbits (a) period 4 at 8.59, (b) period 8 at 8.61
    child = up.events[0].child
    j = int(np.argmin(np.abs(np.array(child.values) - 8.61)))
    fig, axs = plt.subplots(1, 2, figsize=(10, 5))
    draw_orbit(t, p4, ax=axs[0])
    draw_orbit(squash(b, child.values[j]), child.orbits[j], ax=axs[1])
    save(fig, os.path.join(a.out_dir, "fig_orbits.png"))
    print(f"period 8 at c = {child.values[j]:.4f}: s = {child.orbits[j].trace:+.6f} ({child.orbits[j].kind})")
    # f:doubling: portraits around the orbit at c = 8.59, 8.61, 8.63, 8.69
    fig, axs = plt.subplots(1, 4, figsize=(16, 4))
    for ax, c in zip(axs, (8.59, 8.61, 8.63, 8.69)):
        tc = squash(b, c)
        o4 = orbits_from_points(tc, p4.points[:, 0], p4.points[:, 1], 4)
        o4 = [o for o in o4 if o.code == "brlr"][0]
        x0 = o4.points[0]
        rng = np.random.default_rng(0)
        k0 = x0[0] + rng.uniform(-0.04, 0.04, 40)
        p0 = x0[1] + rng.uniform(-0.08, 0.08, 40)
        from pybill.dynamics import iterate
        orb = iterate(tc, k0, p0, 2000)
        K, P = orb.k[::4], orb.p[::4]  # the return map T^4 near x0
        sel = (np.abs(K - x0[0]) < 0.08) & (np.abs(P - x0[1]) < 0.15)
        ax.plot(K[sel], P[sel], ",", color="k")
        ax.plot([x0[0]], [x0[1]], "r+", ms=8)
        ax.set_title(f"c = {c}: s4 = {o4.trace:+.4f}", fontsize=9)
        ax.set_xlabel("k"); ax.set_ylabel("cos phi")
    save(fig, os.path.join(a.out_dir, "fig_doubling.png"))


if __name__ == "__main__":
    main()
