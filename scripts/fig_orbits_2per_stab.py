"""Figure f:2per_stab: the period-2 orbit r l and the phase portrait around
it for c = 100, b = 1 (left) and b = 0.99 (right).

    python scripts/fig_orbits_2per_stab.py [--out figs/fig_2per_stab.png]
"""
import argparse

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from pybill.geometry import squash  # noqa: E402
from pybill.orbits import find_symmetric  # noqa: E402
from pybill.orbits.plots import save  # noqa: E402
from pybill.plotting.portrait import portrait  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="figs/fig_2per_stab.png")
    a = ap.parse_args()
    fig, axs = plt.subplots(1, 2, figsize=(14, 4.5))
    for ax, b in zip(axs, (1.0, 0.99)):
        t = squash(b, 100.0)
        o = [x for x in find_symmetric(t, 2, n_scan=400) if x.code == "lr"][0]
        print(f"b = {b}: r l at k = {o.points[:, 0].round(6).tolist()}, s = {o.trace:+.6f} ({o.kind})")
        portrait(t, n_orbits=80, n_steps=1500, ax=ax, title=False)
        ax.plot(o.points[:, 0], o.points[:, 1], "r+", ms=10)
        ax.set_title(f"b = {b}, c = 100: s = {o.trace:+.4f}", fontsize=9)
    save(fig, a.out)


if __name__ == "__main__":
    main()
