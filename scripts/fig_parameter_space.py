"""Paper figure fig:parameter_space: where LWD (alpha = -1) finds elliptic
islands in the (b, c) plane -- islands as red diamonds, none as blue points,
the curve c0(b) = 2/(1-b) in black.

    python scripts/fig_parameter_space.py [--out figures/fig_parameter_space.png] [--quick]

The scan is stored in (and resumed from) --store (default
figures/parameter_space.sqlite next to the figure), so an interrupted run
continues where it stopped. Full: the paper's grid (b 0.05..0.95 step 0.05,
c 1.5..49.5 step 0.5; 1000 walkers, 2000 collisions). --quick: b 0.1..0.9
step 0.2, c in {1.5, 3, 6, 12, 24, 48}, 300 walkers, 600 collisions.
--b/--c choose another grid (pybill scan syntax: A:B:STEP, a list, or a
value) at the paper's LWD size, e.g. the medium grid of README.md:

    python scripts/fig_parameter_space.py --b 0.1:0.9:0.1 \
        --c 1.5,2,2.5,3,4,5,6,8,10,13,16,20,25,32,40,49 --out figures/fig_parameter_space.png

--certify proves each island (``pybill scan --certify``: ball arithmetic,
Moser's twist theorem) and stores the certificates in the store; tables with
a certificate are circled in black, and the counts (certified, and the
failed conditions of the others) go to <out>_certified.json.
"""
import argparse
import json
import os
import sys
from collections import Counter

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from pybill.scans.figure import plot_parameter_space
from pybill.scans.grid import grid
from pybill.scans.islands import PAPER_DETECT, DetectSettings
from pybill.scans.runner import scan
from pybill.scans.summary import c_hat
from pybill.util.atomic import write_bytes

#: tables whose verdicts the docs quote (the paper's sec. 4.3 and fig:mixed)
KNOWN = [(0.1, 4.0), (0.1, 6.0), (0.1, 13.0), (0.4, 7.0), (0.6, 1.6)]


def certificate_counts(rows):
    """{islands, with_certificate, certified, failed: {condition: count}, periods: {n: certified count}}."""
    pairs = [(r, r["evidence"].get("certificate")) for r in rows if r["island"]]
    pairs = [(r, c) for r, c in pairs if c is not None]
    certs = [c for _, c in pairs]
    ok = [c for c in certs if c["certified"]]
    return {"islands": sum(bool(r["island"]) for r in rows), "with_certificate": len(certs),
            "certified": len(ok),
            "failed": dict(Counter(c["failed"] for c in certs if not c["certified"])),
            "uncertified": [{"b": r["b"], "c": r["c"], "failed": c["failed"]} for r, c in pairs if not c["certified"]],
            "periods": counts_by(c["period"] for c in ok),
            "bits": counts_by(c["precision_bits"] for c in ok),
            "smallest_margins": _smallest_margins([(r, c) for r, c in pairs if c["certified"]]),
            # the certificates' own times (each stored with its certificate), in seconds
            "seconds": round(sum(float(c.get("seconds") or 0.0) for c in certs), 1),
            "seconds_max": round(max((float(c.get("seconds") or 0.0) for c in certs), default=0.0), 2)}


def counts_by(values) -> dict:
    """{str(value): count} in increasing order of value (periods, bits)."""
    return {str(k): v for k, v in sorted(Counter(values).items())}


def _smallest_margins(pairs):
    """{margin: {"value", "b", "c", "code"}}: the certified orbit closest to each
    failure (joint, parabolic, the 1/3 and 1/4 resonances, |tau1|)."""
    out = {}
    for r, c in pairs:
        m = dict(c.get("margins") or {})
        tw = c.get("twist")
        if tw:
            m["twist"] = min(abs(tw[0]), abs(tw[1]))
        for name in ("joint", "parabolic", "resonance_1/3", "resonance_1/4", "twist"):
            v = m.get(name)
            if isinstance(v, (int, float)) and (name not in out or v < out[name]["value"]):
                out[name] = {"value": float(v), "b": r["b"], "c": r["c"], "code": c["code"]}
    return out


def stamp(argv, det, seed, tables):
    """What made a data file: pybill's version, its git commit (when in a
    checkout), the command, the detection settings and seed, the table count."""
    import subprocess

    import pybill
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], check=False, capture_output=True, text=True,
                                cwd=os.path.dirname(os.path.abspath(__file__)), timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        commit = ""
    return {"pybill": pybill.__version__, "commit": commit,
            "command": " ".join(["python", "scripts/fig_parameter_space.py", *argv]),
            "seed": seed, "settings": det.to_dict(), "tables": tables}


def draw(rows, out, title):
    """The scan figure, with the certified island tables circled."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from pybill.util.atomic import save_figure

    fig, ax = plt.subplots(figsize=(6.5, 5))
    plot_parameter_space(rows, ax=ax, c_max=50.0, title=title)
    cert = [r for r in rows if r["island"] and (r["evidence"].get("certificate") or {}).get("certified")]
    if cert:
        ax.plot([r["b"] for r in cert], [r["c"] for r in cert], "o", mfc="none", mec="k", ms=6, mew=0.8,
                label="island certified (Moser)")
        ax.legend(loc="best", fontsize=8, framealpha=0.8)
    fig.tight_layout()
    save_figure(fig, out, dpi=150)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="figures/fig_parameter_space.png")
    ap.add_argument("--store", default=None, help="results store (default: next to --out)")
    ap.add_argument("--quick", action="store_true", help="coarse grid, fewer walkers")
    ap.add_argument("--backend", default="auto", choices=("auto", "numpy", "opencl"))
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--b", default=None, help="b grid (overrides the paper's / the quick one)")
    ap.add_argument("--c", default=None, help="c grid (overrides the paper's / the quick one)")
    ap.add_argument("--certify", action="store_true", help="certify every island (stored with the evidence)")
    argv = sys.argv[1:] if argv is None else list(argv)
    a = ap.parse_args(argv)
    if a.b or a.c:
        if a.quick:
            raise SystemExit("--b/--c and --quick do not go together")
        pairs = grid(a.b or "0.05:0.95:0.05", a.c or "1.5:49.5:0.5")
        det = PAPER_DETECT
    elif a.quick:
        pairs = grid("0.1:0.9:0.2", "1.5,3,6,12,24,48")
        det = DetectSettings(walkers=300, collisions=600)
    else:
        pairs = grid("0.05:0.95:0.05", "1.5:49.5:0.5")
        det = PAPER_DETECT  # (the paper's LWD size; the scan's default is 4000 x 500)
    stem = os.path.splitext(a.out)[0]
    tag = "_quick" if a.quick else ("_grid" if (a.b or a.c) else "")
    store = a.store or f"{stem}{tag}.sqlite"
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    rows, _T = scan(pairs, store, seed=1, detect=det, batch=16, backend=a.backend, mode="resume",
                   workers=a.workers)
    want = set(pairs)
    rows = [r for r in rows if (r["b"], r["c"]) in want]
    n_isl = sum(bool(r["island"]) for r in rows)
    if a.certify:
        from pybill.scans.islands import certify_stored
        certify_stored(store, rows)
    counts = certificate_counts(rows)
    made = stamp(argv, det, 1, len(rows))
    title = (f"fig:parameter_space: LWD $\\alpha=-1$, {det.walkers} walkers x {det.collisions} "
             f"collisions\n{len(rows)} tables, islands in {n_isl}")
    if counts["with_certificate"]:
        title += f", certified in {counts['certified']}"
    draw(rows, a.out, title)
    print(f"{len(rows)} tables, islands found in {n_isl}")
    if counts["with_certificate"]:
        print(f"certified {counts['certified']} of {counts['with_certificate']} island tables; "
              f"not certified: {counts['failed']}")
        write_bytes(f"{stem}{tag}_certified.json", json.dumps({**made, **counts}, indent=1).encode())
    # (a quick pass never replaces the full run's file)
    chat = {**made, "islands": n_isl, "periods": counts_by(r["period"] for r in rows if r["island"]),
            "known": {f"{b}, {c}": next(({"period": r["period"], "code": r["code"], "trace": r["trace"]}
                                         if r["island"] else None) for r in rows if (r["b"], r["c"]) == (b, c))
                      for b, c in KNOWN if (b, c) in want},
            "c_hat": [{"b": x["b"], "lo": x["lower"], "hi": x["upper"], "bracketed": x["bracketed"], "n": x["n"]}
                      for x in c_hat(rows)]}
    write_bytes(f"{stem}{tag}_chat.json", json.dumps(chat, indent=1).encode())
    print(a.out)


if __name__ == "__main__":
    main()
