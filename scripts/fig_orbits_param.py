"""Figure f:param: where the low-period orbits r l, b r l r and b l r b r l
exist and are elliptic in the (b, c) plane, with the curve c0(b) = 2/(1-b).

Each family is swept on a grid (b linear, c geometric) by
pybill.orbits.regions.stability_region (Newton warm start along c, symmetric
line search otherwise); shaded cell = elliptic (|s| < 2) at
that grid point. The grid is coarse
(the search is ~0.3-0.8 s per grid point on one core where the orbit does
not exist), so the region edges are resolved to one grid cell.

    python scripts/fig_orbits_param.py [--nb 10] [--nc 28] [--out figures/fig_orbits_param.png] [--quick]
"""
import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from matplotlib.figure import Figure  # noqa: E402

from pybill.orbits.regions import stability_region  # noqa: E402
from pybill.plotting import save  # noqa: E402

#: code, b range, c range, colour
FAMILIES = [("rl", (0.0, 1.0), (1.0, 30.0), "tab:orange"), ("brlr", (0.0, 1.0), (2.0, 30.0), "tab:blue"),
            ("blrbrl", (0.0, 1.0), (1.5, 30.0), "tab:green")]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--nb", type=int, default=None, help="b grid points (default 10, quick 4)")
    ap.add_argument("--nc", type=int, default=None, help="c grid points (default 28, quick 8)")
    ap.add_argument("--n-scan", type=int, default=200, help="symmetric-line search resolution")
    ap.add_argument("--quick", action="store_true", help="4 x 8 grid")
    ap.add_argument("--out", default="figures/fig_orbits_param.png")
    ap.add_argument("--dpi", type=int, default=100)
    a = ap.parse_args(argv)
    nb = a.nb or (4 if a.quick else 10)
    nc = a.nc or (8 if a.quick else 28)
    fig = Figure(figsize=(7, 5), constrained_layout=True)
    ax = fig.add_subplot(111)
    for code, (b0, b1), (c0_, c1), col in FAMILIES:
        t0 = time.time()
        bs = np.linspace(b0 + 0.05, b1 - 0.05, nb)
        cs = np.geomspace(c0_ + 0.01, c1, nc)
        reg = stability_region(code, bs, cs, n_scan=a.n_scan, show_progress=False)
        B, C = np.meshgrid(bs, cs, indexing="ij")
        if reg.elliptic.any():  # one cell per grid point (no interpolation across the region edge)
            from matplotlib.colors import ListedColormap
            ax.pcolormesh(B, C, np.ma.masked_where(~reg.elliptic, np.ones(B.shape)), shading="nearest",
                          cmap=ListedColormap([col]), alpha=0.45, linewidth=0)
        ax.plot(B[reg.elliptic], C[reg.elliptic], ".", color=col, ms=3)
        ax.plot([], [], color=col, lw=6, alpha=0.45, label=f"{' '.join(code)} elliptic")
        print(f"{code}: elliptic at {reg.elliptic.sum()} of {reg.elliptic.size} grid points "
              f"({time.time() - t0:.0f} s)", flush=True)
        for i, b in enumerate(bs):
            e = cs[reg.elliptic[i]]
            if e.size:
                print(f"   b = {b:.3f}: elliptic for c in [{e.min():.3f}, {e.max():.3f}]")
    # the exact b r l r window at b = 0.4 (continuation in c, events by bisection)
    from pybill.geometry import squash
    from pybill.orbits import continue_in_c, find_symmetric, same_code
    p4 = [o for o in find_symmetric(squash(0.4, 8.59), 4, n_scan=800) if same_code(o.code, "brlr")][0]
    lo = [e.value for e in continue_in_c(p4, 0.4, 8.59, 6.0).events if e.type == "saddle-node"]
    hi = [e.value for e in continue_in_c(p4, 0.4, 8.59, 9.2, follow_doubling=0).events if e.type == "period-doubling"]
    if lo and hi:
        ax.plot([0.4, 0.4], [lo[0], hi[0]], "-", color="navy", lw=2.5,
                label=f"b r l r at b = 0.4 by continuation: {lo[0]:.3f} < c < {hi[0]:.3f}")
        print(f"brlr at b = 0.4: elliptic for {lo[0]:.6f} < c < {hi[0]:.6f} (continuation)")
    bb = np.linspace(0, 0.94, 200)
    ax.plot(bb, 2 / (1 - bb), "k-", lw=1.2, label="$c_0(b) = 2/(1-b)$")
    ax.set_yscale("log"); ax.set_ylim(1, 30); ax.set_xlim(0, 1)
    ax.set_xlabel("b"); ax.set_ylabel("c")
    ax.legend(fontsize=8, loc="upper left")
    ax.set_title(f"f:param: regions of stability (grid {nb} b x {nc} c, dots = elliptic grid points)", fontsize=9)
    save(fig, a.out, dpi=a.dpi)
    print(a.out)


if __name__ == "__main__":
    main()
