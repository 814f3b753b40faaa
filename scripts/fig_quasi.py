"""Paper figure f:quasi: quasi-integrable motion in stadia.

(a) bouncing and sliding orbits in the straight stadium (b = 1, c = inf);
(b) diametrical orbits on the bottom arc (longer than a semicircle) of the
skewed stadium b = 0.3, c = inf.

    python scripts/fig_quasi.py [--out figures/fig_quasi.png]
"""
import argparse
import math

import numpy as np
from matplotlib.figure import Figure

from pybill import squash
from pybill.dynamics import iterate
from pybill.plotting import draw_table, save


def orbit_points(t, k0, p0, n):
    o = iterate(t, [k0], [p0], n)
    return np.stack([o.k[:, 0], o.p[:, 0]], 1)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="figures/fig_quasi.png")
    ap.add_argument("--quick", action="store_true", help="(no effect: this figure is always fast)")
    a = ap.parse_args(argv)
    fig = Figure(figsize=(10, 5), constrained_layout=True)
    ax1, ax2 = fig.subplots(1, 2)
    st = squash(1.0, math.inf)
    draw_table(st, ax=ax1, title=False)
    # bouncing: nearly perpendicular between the flat sides r and l
    draw_table(st, ax=ax1, orbit_points=orbit_points(st, st.k_mid[1] + 0.1, 0.03, 12), orbit_color="tab:red",
               joints=False, labels=False, title=False, marker="", lw=0.8)
    # sliding: nearly tangent along the top semicircle
    draw_table(st, ax=ax1, orbit_points=orbit_points(st, st.k_mid[2] - 0.7, 0.985, 14), orbit_color="tab:blue",
               joints=False, labels=False, title=False, marker="", lw=0.8)
    ax1.set_title("(a) bouncing (red) and sliding (blue),\nstraight stadium b = 1, c = inf")
    sk = squash(0.3, math.inf)
    draw_table(sk, ax=ax2, title=False)
    draw_table(sk, ax=ax2, orbit_points=orbit_points(sk, 1.57 * sk.params["R"], 0.004, 30), orbit_color="tab:green",
               joints=False, labels=False, title=False, marker="", lw=0.6)
    ax2.set_title(f"(b) diametrical, skewed stadium b = 0.3\n(bottom arc {sk.params['theta_b']:.2f} rad > pi)")
    save(fig, a.out)
    print(a.out)


if __name__ == "__main__":
    main()
