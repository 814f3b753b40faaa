"""Sliding trajectories (section 4.1): measured psi -> psi' at R -> R_inf and
R_inf -> R passages against the exact relation and the paper's second-order
formulas, and the collisions / corner passages needed to leave psi < 0.1,
as a function of c (b fixed).

    python scripts/fig_orbits_sliding.py [--b 0.4] [--out FILE.png] [--quick]

Not a figure of the paper (section 4.1 is analytic), so
scripts/reproduce_paper.py does not run it. --out: draws the median number of
collisions and corner passages to escape versus c. --quick: c in {5, 100}, 60
trajectories, 500 corner passages.
"""
import argparse

import numpy as np

from pybill.geometry import squash
from pybill.orbits.sliding import corner_passages, escape_times


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--b", type=float, default=0.4)
    ap.add_argument("--c", type=float, nargs="+", default=[3.0, 5.0, 10.0, 20.0, 50.0, 100.0, 1000.0])
    ap.add_argument("--n", type=int, default=300)
    ap.add_argument("--out", default=None, help="figure file (optional)")
    ap.add_argument("--quick", action="store_true", help="2 values of c, fewer trajectories")
    a = ap.parse_args(argv)
    n_pass = 2000
    if a.quick:
        a.c, a.n, n_pass = [5.0, 100.0], 60, 500
    print(f"b = {a.b}; psi log-uniform in [1e-5, 1e-2]")
    print(f"{'c':>7} {'passage':>10} {'max|psi_-exact|':>16} {'med rel err paper':>18} {'med psi_/psi':>12}")
    for c in a.c:
        t = squash(a.b, c)
        for piece, name in (("b", "R->Rinf"), ("l", "Rinf->R")):
            r = corner_passages(t, piece, n=n_pass)
            print(f"{c:7g} {name:>10} {np.max(np.abs(r.psi_new - r.psi_exact)):16.2e} "
                  f"{np.median(np.abs(r.psi_new - r.psi_paper) / r.psi_new):18.3e} "
                  f"{np.median(r.psi_new / r.psi):12.3f}")
    print(f"\nescape from psi < 0.1 (start on b, psi in [0.002, 0.01], {a.n} trajectories)")
    print(f"{'c':>7} {'median coll':>12} {'mean coll':>10} {'median passages':>16} {'stuck':>6}")
    med = []
    for c in a.c:
        coll, npass = escape_times(squash(a.b, c), n=a.n)
        ok = coll > 0
        print(f"{c:7g} {np.median(coll[ok]):12.1f} {np.mean(coll[ok]):10.1f} {np.median(npass[ok]):16.1f} "
              f"{(~ok).sum():6d}", flush=True)
        med.append((c, np.median(coll[ok]), np.median(npass[ok])))
    if a.out:
        from matplotlib.figure import Figure

        from pybill.plotting import save
        fig = Figure(figsize=(5.5, 4), constrained_layout=True)
        ax = fig.add_subplot(111)
        m = np.array(med)
        ax.loglog(m[:, 0], m[:, 1], "o-", label="collisions")
        ax.loglog(m[:, 0], m[:, 2], "s-", label="corner passages")
        ax.set_xlabel("c"); ax.set_ylabel("median to leave psi < 0.1")
        ax.set_title(f"sliding trajectories, b = {a.b}: escape from the sliding region", fontsize=9)
        ax.legend(fontsize=8)
        save(fig, a.out, dpi=100)
        print(a.out)


if __name__ == "__main__":
    main()
