"""Figure f:param: where the low-period orbits r l, b r l r and b l r b r l
exist and are elliptic in the (b, c) plane, with the curve c0(b) = 2/(1-b).

    python scripts/fig_orbits_param.py [--nb 25] [--nc 60] [--out figs/fig_param.png]
"""
import argparse
import time

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from pybill.orbits.plots import save  # noqa: E402
from pybill.orbits.regions import stability_region  # noqa: E402

FAMILIES = [("rl", (0.0, 1.0), (1.0, 30.0)), ("brlr", (0.0, 1.0), (2.0, 30.0)),
            ("blrbrl", (0.0, 1.0), (1.5, 30.0))]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--nb", type=int, default=25)
    ap.add_argument("--nc", type=int, default=60)
    ap.add_argument("--out", default="figs/fig_param.png")
    a = ap.parse_args()
    fig, ax = plt.subplots(figsize=(7, 5))
    colours = ["tab:orange", "tab:blue", "tab:green"]
    for (code, (b0, b1), (c0_, c1)), col in zip(FAMILIES, colours):
        t0 = time.time()
        bs = np.linspace(b0 + 0.02, b1 - 0.02, a.nb)
        cs = np.geomspace(c0_ + 0.01, c1, a.nc)
        reg = stability_region(code, bs, cs)
        B, C = np.meshgrid(bs, cs, indexing="ij")
        ax.contourf(B, C, reg.elliptic.astype(float), levels=[0.5, 1.5], colors=[col], alpha=0.45)
        ax.plot([], [], color=col, lw=6, alpha=0.45, label=code)
        print(f"{code}: elliptic at {reg.elliptic.sum()} of {reg.elliptic.size} grid points "
              f"({time.time() - t0:.0f} s)", flush=True)
        for i, b in enumerate(bs):
            e = cs[reg.elliptic[i]]
            if e.size:
                print(f"   b = {b:.3f}: elliptic for c in [{e.min():.3f}, {e.max():.3f}]")
    bb = np.linspace(0, 0.94, 200)
    ax.plot(bb, 2 / (1 - bb), "k--", lw=1, label="c0(b) = 2/(1-b)")
    ax.set_yscale("log"); ax.set_ylim(1, 30); ax.set_xlim(0, 1)
    ax.set_xlabel("b"); ax.set_ylabel("c"); ax.legend(fontsize=8)
    ax.set_title("regions of stability (elliptic orbits)")
    save(fig, a.out)


if __name__ == "__main__":
    main()
