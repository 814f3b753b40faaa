"""How often do island verdicts agree across seeds? Scans one grid of squash
tables with several seeds (each its own store) and prints, per detection
setting, the fraction of tables whose verdict (island or not) is the same
for every seed, the island count per seed, and every table where they
differ, with the period each seed found.

    python scripts/seed_agreement.py --b 0.1 --c 1.5:49.5:0.5 --seeds 1,2,3
    python scripts/seed_agreement.py --b 0.1,0.3,0.5,0.7,0.9 --c 1.5:49.5:0.5 \\
        --setting 1000x2000 --setting 4000x1000

--areas measures the island of each table that differs
(``pybill.orbits.island_area``) and says whether it lies below the
calibrated detection limit (``pybill.scans.detection``).

A setting is WALKERSxCOLLISIONS (the other detection settings at their
defaults). The stores go to --dir (default: a temporary folder) and are
resumed when the script is run again with the same --dir.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)


def setting_arg(text):
    """argparse type of a WALKERSxCOLLISIONS setting -> (walkers, collisions)."""
    try:
        w, n = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"a setting is WALKERSxCOLLISIONS, e.g. 4000x1000, got {text!r}") from None
    return w, n


def agreement(verdicts):
    """verdicts: one {(b, c): period or None} per seed -> (fraction agreeing,
    island count per seed, [(b, c, [period per seed]) where they differ])."""
    keys = sorted(verdicts[0])
    differ = [(b, c, [v[(b, c)] for v in verdicts]) for b, c in keys
              if len({v[(b, c)] is not None for v in verdicts}) > 1]
    counts = [sum(1 for k in keys if v[k] is not None) for v in verdicts]
    return 1 - len(differ) / len(keys), counts, differ


def main(argv=None):
    from pybill.errors import UserError
    import pybill
    from pybill.geometry import squash
    from pybill.orbits.island_area import island_area_mc
    from pybill.scans import DetectSettings, grid, scan
    from pybill.scans.detection import detection_limit
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--b", required=True, help="b values (pybill scan syntax)")
    ap.add_argument("--c", required=True, help="c values (pybill scan syntax)")
    ap.add_argument("--seeds", default="1,2,3", help="comma list of seeds (default 1,2,3)")
    ap.add_argument("--setting", action="append", type=setting_arg,
                    help="WALKERSxCOLLISIONS, repeatable (default: the scan's defaults)")
    ap.add_argument("--dir", help="folder of the stores (default: a temporary folder)")
    ap.add_argument("--json", action="store_true", help="print the result as JSON")
    ap.add_argument("--detect", action="append", default=[], metavar="NAME=VALUE",
                    help="another detection setting for every run (a DetectSettings field, e.g. cells=96); "
                         "repeatable")
    ap.add_argument("--areas", action="store_true",
                    help="measure the island of every table that differs (orbits.island_area) against the "
                         "calibrated detection limit")
    a = ap.parse_args(argv)
    try:
        pairs = grid(a.b, a.c)
    except UserError as e:
        ap.error(str(e))
    seeds = [int(s) for s in a.seeds.split(",")]
    fields = DetectSettings.__dataclass_fields__
    extra = {}
    for item in a.detect:
        name, _, value = item.partition("=")
        if name not in fields or not value:
            ap.error(f"--detect takes NAME=VALUE with NAME a DetectSettings field, got {item!r}")
        extra[name] = type(getattr(DetectSettings(), name))(value)
    tag = "".join(f"_{k}{v}" for k, v in sorted(extra.items()))
    d0 = DetectSettings()
    settings = a.setting or [(d0.walkers, d0.collisions)]
    folder = a.dir or tempfile.mkdtemp(prefix="pybill-seeds-")
    os.makedirs(folder, exist_ok=True)
    out = []
    for w, n in settings:
        detect = DetectSettings(walkers=w, collisions=n, **extra)
        verdicts, secs, orbits = [], [], []
        for s in seeds:
            store = os.path.join(folder, f"w{w}_n{n}{tag}_seed{s}.sqlite")
            t0 = time.perf_counter()
            rows, _ = scan(pairs, store, seed=s, detect=detect, progress=False,
                           mode="resume" if os.path.exists(store) else "new")
            secs.append(time.perf_counter() - t0)
            verdicts.append({(r["b"], r["c"]): (r["period"] if r["island"] else None) for r in rows})
            orbits.append({(r["b"], r["c"]): r["evidence"]["island"]["orbit"] for r in rows if r["island"]})
        frac, counts, differ = agreement(verdicts)
        lim = detection_limit(detect)
        rows_out = []
        for b, c, p in differ:
            row = {"b": b, "c": c, "periods": p}
            if a.areas:  # the island some seed found, measured (the largest of the seeds' orbits)
                found = [o[(b, c)] for o in orbits if (b, c) in o]
                row["area"] = max(island_area_mc(squash(b, c), o["points"])["fraction"] for o in found)
                row["below_limit"] = None if lim["a99"] is None else bool(row["area"] < lim["a99"])
            rows_out.append(row)
        out.append({"walkers": w, "collisions": n, "detect": extra, "tables": len(pairs), "seeds": seeds,
                    "agreement": frac,
                    "islands": counts, "seconds": [round(x, 1) for x in secs], "a99": lim["a99"],
                    "made_by": {"pybill": pybill.__version__, "command": " ".join(
                        ["python", "scripts/seed_agreement.py", *(sys.argv[1:] if argv is None else argv)])},
                    "differ": rows_out})
    if a.json:
        print(json.dumps(out, indent=1))
        return 0
    for r in out:
        print(f"{r['walkers']} walkers x {r['collisions']} collisions, {r['tables']} tables, seeds {r['seeds']}: "
              f"verdicts agree on {100 * r['agreement']:.1f} %; islands per seed {r['islands']}; "
              f"scan seconds per seed {r['seconds']}")
        for x in r["differ"]:
            area = (f"; island area {x['area']:.2g} ({'below' if x['below_limit'] else 'not below'} the limit "
                    f"{r['a99']:.2g})" if "area" in x and r["a99"] is not None else "")
            print(f"    (b, c) = ({x['b']}, {x['c']}): periods {x['periods']}{area}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
