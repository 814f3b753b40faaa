"""Calibrate the scan's detection limit: the probability that `pybill scan`
finds an island, against the island's phase-space area, over seeds.

Calibration tables: elliptic orbits followed in c by continuation
(`pybill.orbits.continue_in_c`) from three islands of the paper grid
(``FAMILIES``),
so that along each family the island shrinks. Each island's area is measured
independently of any LWD run (`pybill.orbits.island_area.island_area_mc`:
Monte Carlo with noiseless orbits). Each table is then scanned with seeds
1..S at each detection setting, and

    P(found | area A) = 1 - exp(-A / A0)

is fitted by maximum likelihood (one A0 per setting); the 99 % limit is
A99 = A0 ln 100, the smallest island found with probability 0.99.

    python scripts/detection_limit.py --seeds 20 --setting 4000x500 --setting 1000x2000 \\
        --out figures/detection_limit.json --plot docs/img/detection_limit.png

The areas are cached in the output file (``--resume`` reuses them).
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from seed_agreement import setting_arg  # noqa: E402  (the same WALKERSxCOLLISIONS settings)

#: (b, c_start, a point (k, p) of the elliptic orbit of squash(b, c_start), its period, the c values
#: of the calibration tables): three families followed by continuation from an island of the paper grid
FAMILIES = [
    (0.1, 8.0, (0.43631971327230784, -0.682204099637692), 9, [8.0, 8.1, 8.2, 8.3, 8.4, 8.5, 8.6, 8.65]),
    (0.3, 9.5, (0.16118076528197567, -5.551115123125783e-16), 4, [9.5, 9.6, 9.75, 9.9, 10.0, 10.1, 10.25, 10.35]),
    (0.2, 10.0, (1.1102230246251565e-16, -0.15799915952547272), 8, [10.0, 10.1, 10.2, 10.25, 10.3]),
]


def family_orbits(b, c_start, point, period, cs):
    """[(c, PeriodicOrbit or None)]: the orbit of squash(b, c_start) through
    ``point`` continued to each c in cs (None past the branch's end or where
    it is no longer elliptic)."""
    from pybill.geometry import squash
    from pybill.orbits import make_orbit
    from pybill.orbits.continuation import continue_in_c
    o = make_orbit(squash(b, c_start), *point, period)
    out, c_prev = [], c_start
    for c in cs:
        if o is not None and c != c_prev:
            br = continue_in_c(o, b, c_prev, c, max_step=0.02)
            o = br.orbits[-1] if br.stop_reason == "reached end" else None
        c_prev = c
        out.append((c, o if o is not None and abs(o.trace) < 2 else None))
    return out


def measure_areas(progress=print):
    """[{b, c, period, code, trace, fraction, error, h}] of every calibration table."""
    from pybill.geometry import squash
    from pybill.orbits.island_area import island_area_mc
    rows = []
    for b, c0, point, period, cs in FAMILIES:
        for c, o in family_orbits(b, c0, point, period, cs):
            if o is None:
                continue
            t0 = time.perf_counter()
            a = island_area_mc(squash(b, c), o.points)
            rows.append({"b": b, "c": c, "period": o.period, "code": o.code, "trace": float(o.trace),
                         "fraction": float(a["fraction"]), "error": float(a["error"]), "h": a["h"]})
            progress(f"  area ({b}, {c}) period {o.period} trace {o.trace:+.3f}: {a['fraction']:.3g} "
                     f"+- {a['error']:.1g} ({time.perf_counter() - t0:.0f} s)")
    return rows


def detections(tables, walkers, collisions, seeds, progress=print):
    """(T, S) bool: island verdict of each table for each seed."""
    from pybill.scans.islands import DetectSettings
    from pybill.scans.runner import run_batch
    d = DetectSettings(walkers=walkers, collisions=collisions)
    pairs = [(t["b"], t["c"]) for t in tables]
    found = np.zeros((len(pairs), len(seeds)), bool)
    for j, s in enumerate(seeds):
        out, _ = run_batch(pairs, d, s, "opencl")
        found[:, j] = [bool(v["island"]) for v in out]
        progress(f"  {walkers}x{collisions} seed {s}: {int(found[:, j].sum())}/{len(pairs)} found")
    return found


def fit_a0(area, hits, trials):
    """Maximum-likelihood A0 of P = 1 - exp(-A / A0) from per-table hits
    out of trials (a grid search on log A0, then a golden refinement)."""
    area = np.asarray(area, float)
    hits = np.asarray(hits, float)
    trials = np.asarray(trials, float)

    def nll(log_a0):
        q = np.exp(-area / np.exp(log_a0))  # miss probability
        q = np.clip(q, 1e-300, 1 - 1e-16)
        return -np.sum(hits * np.log1p(-q) + (trials - hits) * np.log(q))

    grid = np.linspace(np.log(1e-9), np.log(1.0), 400)
    x = grid[int(np.argmin([nll(g) for g in grid]))]
    lo, hi = x - 0.05, x + 0.05
    g = (np.sqrt(5) - 1) / 2
    for _ in range(60):
        a, b = hi - g * (hi - lo), lo + g * (hi - lo)
        if nll(a) < nll(b):
            hi = b
        else:
            lo = a
    return float(np.exp((lo + hi) / 2))


def plot(result, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from pybill.util.atomic import write_bytes
    import io
    fig, ax = plt.subplots(figsize=(6, 4))
    tabs = result["tables"]
    A = np.array([t["fraction"] for t in tabs])
    pos = A > 0
    xs = np.geomspace(max(A[pos].min() / 3, 1e-7), A.max() * 2, 200)
    marks = "osD^v<>"
    n_set = len(result["settings"])
    for i, s in enumerate(result["settings"]):
        rate = np.array([t["found"][s["name"]] for t in tabs]) / s["seeds"]
        col = f"C{i}"
        shift = 1.06 ** (i - (n_set - 1) / 2)  # (side by side: the settings' points would hide each other)
        ax.semilogx(np.where(pos, A, xs[0]) * shift, rate, marks[i % len(marks)], color=col, mfc="none", ms=6,
                    label=f"{s['name']} (A99 = {s['a99']:.2g})")
        ax.semilogx(xs, 1 - np.exp(-xs / s["a0"]), "-", color=col)
        ax.axvline(s["a99"], color=col, ls=":")
    ax.set_xlabel("island area (fraction of phase space)")
    ax.set_ylabel("fraction of seeds that find it")
    ax.set_ylim(-0.03, 1.03)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    write_bytes(path, buf.getvalue())


def main(argv=None):
    import pybill
    from pybill.util.atomic import write_bytes
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=20, help="seeds 1..S per table (default 20)")
    ap.add_argument("--setting", action="append", type=setting_arg, help="WALKERSxCOLLISIONS, repeatable")
    ap.add_argument("--out", default=os.path.join(ROOT, "figures", "detection_limit.json"))
    ap.add_argument("--plot", help="PNG of the detection rate against the area")
    ap.add_argument("--resume", action="store_true", help="reuse the areas (and settings done) in --out")
    ap.add_argument("--replot", action="store_true", help="only draw --plot from the existing --out file")
    a = ap.parse_args(argv)
    if a.replot:
        if not a.plot or not os.path.exists(a.out):
            ap.error("--replot needs --plot and an existing --out file")
        with open(a.out) as f:
            plot(json.load(f), a.plot)
        return 0
    from pybill.scans.islands import DetectSettings
    d0 = DetectSettings()
    settings = a.setting or [(d0.walkers, d0.collisions)]
    seeds = list(range(1, a.seeds + 1))
    old = json.load(open(a.out)) if a.resume and os.path.exists(a.out) else None
    t0 = time.perf_counter()
    if old is not None:
        tables = [{k: v for k, v in t.items() if k != "found"} for t in old["tables"]]
    else:
        print("island areas (Monte Carlo, noiseless orbits):", flush=True)
        tables = measure_areas(lambda s: print(s, flush=True))
    t_area = time.perf_counter() - t0
    done = {s["name"]: s for s in (old or {}).get("settings", []) if s["seeds"] == a.seeds}
    res_settings = []
    for t in tables:
        t["found"] = {}
    for w, n in settings:
        name = f"{w}x{n}"
        if name in done:
            s = done[name]
            for t, o in zip(tables, old["tables"]):
                t["found"][name] = o["found"][name]
            res_settings.append(s)
            continue
        t1 = time.perf_counter()
        f = detections(tables, w, n, seeds, lambda s: print(s, flush=True))
        for t, row in zip(tables, f):
            t["found"][name] = int(row.sum())
        A = np.array([t["fraction"] for t in tables])
        a0 = fit_a0(A, f.sum(axis=1), np.full(len(tables), len(seeds)))
        all_found = [t["fraction"] for t in tables if t["found"][name] == len(seeds)]
        missed = [t["fraction"] for t in tables if t["found"][name] < len(seeds)]
        res_settings.append({"name": name, "walkers": w, "collisions": n, "seeds": len(seeds),
                             "a0": a0, "a99": a0 * np.log(100.0),
                             "smallest_always_found": min(all_found) if all_found else None,
                             "largest_missed": max(missed) if missed else None,
                             "seconds": round(time.perf_counter() - t1, 1)})
    result = {"made_by": {"pybill": pybill.__version__,
                          "command": " ".join(["python", "scripts/detection_limit.py", *(argv or sys.argv[1:])]),
                          "area_seconds": round(t_area, 1)},
              "model": "P(found | A) = 1 - exp(-A / A0); A99 = A0 ln 100",
              "settings": res_settings, "tables": tables}
    write_bytes(a.out, (json.dumps(result, indent=1) + "\n").encode())
    for s in res_settings:
        print(f"{s['name']}: A0 = {s['a0']:.3g}, A99 = {s['a99']:.3g}; smallest always found "
              f"{s['smallest_always_found']}, largest missed {s['largest_missed']}")
    if a.plot:
        plot(result, a.plot)
    return 0


if __name__ == "__main__":
    sys.exit(main())
