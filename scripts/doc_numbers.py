"""The numbers the docs quote from committed data, written from that data.

A number in a Markdown page that comes from a data file under figures/ is
written between two markers naming what it is,

    islands in <!--data:islands-->382<!--/data--> tables

and this script renders every such value from the data files
(``figures/fig_parameter_space_chat.json`` and
``figures/fig_parameter_space_certified.json``, written by
``scripts/fig_parameter_space.py --certify``; ``figures/atlas.json``, written
by ``pybill scan --adaptive --atlas``; ``figures/detection_limit.json``,
written by ``scripts/detection_limit.py``; ``figures/seed_agreement.json``,
written by ``scripts/seed_agreement.py --areas --json``):

    python scripts/doc_numbers.py            # check: list every stale value, exit 1 if any
    python scripts/doc_numbers.py --write    # rewrite the stale values in place

``tests/test_doc_numbers.py`` runs the check, so a doc that disagrees with
the committed data fails the suite. The names are the keys of
``values()``; an unknown name is an error.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PAGES = ["README.md", "BENCHMARKS.md", "docs"]
MARK = re.compile(r"<!--data:([\w.-]+)-->(.*?)<!--/data-->", re.DOTALL)


def _g(x: float) -> str:
    return f"{x:g}"


def _periods(counts: dict, order: str) -> str:
    """'2 (228 tables), 6 (33), ...': by count (largest first) or by period."""
    items = sorted(((int(k), v) for k, v in counts.items()),
                   key=(lambda kv: (-kv[1], kv[0])) if order == "count" else (lambda kv: kv[0]))
    return ", ".join(f"{n} ({v} tables)" if i == 0 else f"{n} ({v})" for i, (n, v) in enumerate(items))


def _bracket(b, lo, hi, bracketed=True) -> str:
    """One ĉ(b) bracket as the docs write it: '(lo, hi] at b = B'."""
    if lo is None:
        return f"below {_g(hi)} at b = {_g(b)}"
    if not bracketed or hi is None:
        return f"above {_g(lo)} at b = {_g(b)} (not bracketed)"
    return f"({_g(lo)}, {_g(hi)}] at b = {_g(b)}"


def _verdict(v) -> str:
    if v is None:
        return "no island"
    return f"period {v['period']} {' '.join(v['code'])}, s = {v['trace']:+.3f}"


def values(chat: dict, cert: dict) -> dict:
    """{name: text} of every value the docs may quote."""
    ch = chat["c_hat"]
    out = {
        "tables": str(chat["tables"]),
        "islands": str(chat["islands"]),
        "walkers": str(chat["settings"]["walkers"]),
        "collisions": str(chat["settings"]["collisions"]),
        "seed": str(chat["seed"]),
        "periods": _periods(chat["periods"], "count"),
        "period2": str(chat["periods"].get("2", 0)),
        "c_hat": ", ".join(_bracket(x["b"], x["lo"], x["hi"], x["bracketed"]) for x in ch),
        "c_hat_top": _g(max(x["lo"] for x in ch if x["lo"] is not None)),
        "c_hat_top_hi": _g(max(x["hi"] for x in ch if x["lo"] is not None and x["hi"] is not None)),
        "made_by": f"`{chat['command']}` (pybill {chat['pybill']}, commit {chat['commit'] or 'unknown'})",
        "with_certificate": str(cert["with_certificate"]),
        "certified": str(cert["certified"]),
        "uncertified_count": str(cert["with_certificate"] - cert["certified"]),
        "uncertified": "; ".join(f"(b, c) = ({_g(u['b'])}, {_g(u['c'])}): {u['failed']}" for u in cert["uncertified"])
        or "none",
        "periods_certified": _periods(cert["periods"], "period"),
        "cert_seconds": _g(cert.get("seconds", float("nan"))),
        "cert_seconds_max": _g(cert.get("seconds_max", float("nan"))),
        "bits": ", ".join(f"{v} at {k} bits" for k, v in sorted(cert.get("bits", {}).items(), key=lambda kv: int(kv[0]))),
    }
    names = {"joint": "to a joint", "parabolic": "to parabolic", "resonance_1/3": "to the 1/3 resonance",
             "resonance_1/4": "to the 1/4 resonance", "twist": "smallest |tau1|"}
    sm = cert.get("smallest_margins", {})
    out["margins"] = "; ".join(f"{names[k]} {sm[k]['value']:.2g} (({_g(sm[k]['b'])}, {_g(sm[k]['c'])}) "
                               f"{' '.join(sm[k]['code'])})" for k in names if k in sm)
    for key, v in chat.get("known", {}).items():
        b, c = (float(x) for x in key.split(","))
        out[f"known_{_g(b)}_{_g(c)}"] = _verdict(v)
    return out


def atlas_values(a: dict) -> dict:
    """{name: text} of figures/atlas.json (pybill scan --adaptive)."""
    def item(r):
        return f"(b, c) = ({_g(r['b'])}, {_g(r['c'])}): {r['reason']}"
    return {
        "atlas_made_by": f"`{a['command']}` (pybill {a['pybill']})",
        "atlas_tables": str(a["tables"]),
        "atlas_rounds": str(a["rounds"]),
        "atlas_c_hat": ", ".join(_bracket(x["b"], x["lo"], x["hi"]) for x in a["c_hat"]
                                 if x["lo"] is not None and x["hi"] is not None),
        "atlas_unbracketed": ", ".join(_g(b) for b in a["unbracketed"]) or "none",
        "atlas_reappear": "; ".join(item(r) for r in a["reappear"]) or "none",
        "atlas_uncertified": "; ".join(item(r) for r in a["uncertified"]) or "none",
        "atlas_continued": "; ".join(
            f"b = {_g(e['b'])}: the period-{e['period']} island of c = {_g(e['from'])}, certified at "
            f"c = {_g(e['c'])} (elliptic up to {e['end']:.4f})" for e in a.get("continued", []) if e.get("is_lo"))
        or "none",
        "atlas_by_continuation": ", ".join(_g(e["b"]) for e in a.get("continued", []) if e.get("is_lo"))
        or "none",
    }


def detection_values(d: dict) -> dict:
    """{name: text} of figures/detection_limit.json (scripts/detection_limit.py)."""
    def g2(x):
        return "–" if x is None else f"{x:.2g}"
    rows = [f"| {s['walkers']} × {s['collisions']} | {g2(s['a0'])} | **{g2(s['a99'])}** | "
            f"{g2(s['smallest_always_found'])} | {g2(s['largest_missed'])} |" for s in d["settings"]]
    tables = d["tables"]
    return {
        "detlim_made_by": f"`{d['made_by']['command']}` (pybill {d['made_by']['pybill']})",
        "detlim_tables": str(len(tables)),
        "detlim_seeds": str(d["settings"][0]["seeds"]),
        "detlim_range": f"{g2(min(t['fraction'] for t in tables))} to {g2(max(t['fraction'] for t in tables))}",
        "detlim_table": "\n".join(["| walkers × collisions | A0 | A99 (99 %) | smallest island every seed found "
                                   "| largest island some seed missed |", "| --- | --- | --- | --- | --- |", *rows]),
    }


def seed_values(runs: list) -> dict:
    """{name: text} of figures/seed_agreement.json (scripts/seed_agreement.py --areas --json)."""
    r = runs[0]
    n = r["tables"]
    same = round(r["agreement"] * n)

    def item(x):
        per = ", ".join("–" if p is None else str(p) for p in x["periods"])
        area = f" area {x['area']:.2g}" if "area" in x else ""
        return f"({_g(x['b'])}, {_g(x['c'])}) [{per}]{area}"
    below = [x for x in r["differ"] if x.get("below_limit")]
    return {
        "seeds_made_by": f"`{r['made_by']['command']}` (pybill {r['made_by']['pybill']})",
        "seeds_setting": f"{r['walkers']} × {r['collisions']}",
        "seeds_agree": f"{same} / {n} = {100 * r['agreement']:.2f} %",
        "seeds_islands": ", ".join(str(x) for x in r["islands"]),
        "seeds_differ": "; ".join(item(x) for x in r["differ"]) or "none",
        "seeds_below": f"{len(below)} of {len(r['differ'])}",
        "seeds_a99": f"{r['a99']:.2g}" if r.get("a99") is not None else "not calibrated",
    }


def load(root: str = ROOT) -> dict:
    with open(os.path.join(root, "figures", "fig_parameter_space_chat.json")) as f:
        chat = json.load(f)
    with open(os.path.join(root, "figures", "fig_parameter_space_certified.json")) as f:
        cert = json.load(f)
    out = values(chat, cert)
    path = os.path.join(root, "figures", "atlas.json")
    if os.path.exists(path):
        with open(path) as f:
            out.update(atlas_values(json.load(f)))
    path = os.path.join(root, "figures", "seed_agreement.json")
    if os.path.exists(path):
        with open(path) as f:
            out.update(seed_values(json.load(f)))
    path = os.path.join(root, "figures", "detection_limit.json")
    if os.path.exists(path):
        with open(path) as f:
            out.update(detection_values(json.load(f)))
    return out


def pages(root: str = ROOT):
    for p in PAGES:
        full = os.path.join(root, p)
        if os.path.isdir(full):
            for dirpath, _, files in sorted(os.walk(full)):
                yield from (os.path.join(dirpath, f) for f in sorted(files) if f.endswith(".md"))
        elif os.path.exists(full):
            yield full


def check(root: str = ROOT, write: bool = False):
    """[(page, name, written, expected)] for every stale value (rewritten when ``write``).
    Raises KeyError naming an unknown value."""
    vals = load(root)
    stale = []
    for page in pages(root):
        with open(page, encoding="utf-8") as f:
            text = f.read()

        def sub(m, page=page):
            name, got = m.group(1), m.group(2)
            if name not in vals:
                raise KeyError(f"{os.path.relpath(page, root)}: unknown data value {name!r} "
                               f"(known: {', '.join(sorted(vals))})")
            if got != vals[name]:
                stale.append((os.path.relpath(page, root), name, got, vals[name]))
            return f"<!--data:{name}-->{vals[name]}<!--/data-->"

        new = MARK.sub(sub, text)
        if write and new != text:
            from pybill.util.atomic import write_bytes
            write_bytes(page, new.encode("utf-8"))
    return stale


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--write", action="store_true", help="rewrite the stale values in place")
    a = ap.parse_args(argv)
    sys.path.insert(0, ROOT)
    try:
        stale = check(write=a.write)
    except KeyError as e:
        print(f"doc_numbers.py: {e.args[0]}", file=sys.stderr)
        return 2
    for page, name, got, want in stale:
        print(f"{page}: {name}: the page says {got!r}, the data {want!r}" + (" (rewritten)" if a.write else ""))
    return 0 if (a.write or not stale) else 1


if __name__ == "__main__":
    sys.exit(main())
