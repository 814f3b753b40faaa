"""The adaptive atlas: ĉ(b), the largest c with a certified island, bracketed
to a tolerance by scanning only near the boundary between island and no
island.

``atlas(b, c, out, ...)`` first scans the grid ``b`` × ``c`` (pybill scan's
syntax) into the store ``out`` and certifies every island verdict
(:func:`pybill.scans.islands.certify_stored`). Then, for each b, with
``lo`` the largest scanned c whose island is *certified* and ``hi`` the
next scanned c above it, it scans the midpoint of (lo, hi) and moves lo or
hi to it, all b values in one scan per round, until hi − lo ≤ 2·tol(hi):
tol(c) = 0.05 for c ≤ 10 and 0.5 % of c above (``abs_tol``, ``rel_tol``).
Every table it adds goes into the same store, so an interrupted atlas
resumes (the bisection is a function of the stored verdicts) and runs on
Dask like any scan (``scheduler=``).

Continuation: before each round, the certified island at lo is followed
upward in c (:func:`continue_island`: ``pybill.orbits.continue_in_c``, the
orbit itself, not its period-doubled children) to where it stops being
elliptic, and certified there (on a 10^-3 grid in c). When that c is above
lo it becomes lo (``lo_by`` "continuation"), and the bisection goes on
above it: an island the LWD missed (below its detection limit) no longer
ends the atlas early.

Islands are not promised to be monotone in c. The bisection assumes no
island between a table without one and ``hi``; ``brackets`` lists every
scanned table above lo with an island verdict that is not certified
(``reappear``, with the reason its certificate failed), and every island
verdict whose certificate failed (``uncertified``). Verdicts depend on the
seed at the margin (docs/scans.md): ĉ(b) is the largest c at which *this*
scan proved an island, a lower bound of the true one within its detection
limit.
"""
from __future__ import annotations

import math
import os

__all__ = ["atlas", "atlas_json", "brackets", "continue_island", "plot_atlas", "tolerance"]


def tolerance(c: float, abs_tol: float = 0.05, rel_tol: float = 0.005) -> float:
    """The half-width allowed for ĉ near c: abs_tol up to c = abs_tol/rel_tol (10), rel_tol·c above."""
    return max(abs_tol, rel_tol * c)


def _certified(row) -> bool:
    return bool(row["island"]) and bool((row["evidence"].get("certificate") or {}).get("certified"))


def _reason(row) -> str:
    cert = row["evidence"].get("certificate")
    if cert is None:
        return "not certified yet"
    return cert.get("failed") or cert.get("reason") or "not certified"


def brackets(rows, abs_tol: float = 0.05, rel_tol: float = 0.005, continued=None):
    """[{b, lo, hi, done, n, reappear, uncertified, lo_by}] per b of the
    store rows: lo the largest c with a certified island (None: none), hi the
    next scanned c above it (None when lo is the largest scanned c, or the
    smallest scanned c when lo is None); done: hi − lo ≤ 2·tolerance(hi) or
    nothing left to refine; reappear: [{c, period, code, reason}] island
    verdicts above lo, none certified; uncertified: the same for every
    island verdict whose certificate failed. ``continued``: {b: {c, ...}}
    certified islands found by continuation (:func:`continue_island`); lo
    is then the larger of the two, and ``lo_by`` says which ("scan" or
    "continuation")."""
    by = {}
    for r in rows:
        by.setdefault(float(r["b"]), []).append(r)
    out = []
    for b in sorted(by):
        rs = sorted(by[b], key=lambda r: float(r["c"]))
        cs = [float(r["c"]) for r in rs]
        cert = [float(r["c"]) for r in rs if _certified(r)]
        lo = max(cert) if cert else None
        lo_by = "scan"
        ext = (continued or {}).get(b)
        if ext is not None and ext.get("c") is not None and (lo is None or ext["c"] > lo):
            lo, lo_by = float(ext["c"]), "continuation"
        above = [c for c in cs if lo is None or c > lo]
        hi = above[0] if above else None
        done = lo is None or hi is None or hi - lo <= 2 * tolerance(hi, abs_tol, rel_tol) + 1e-12
        unc = [{"c": float(r["c"]), "period": r["period"], "code": r["code"], "reason": _reason(r)}
               for r in rs if r["island"] and not _certified(r)]
        out.append({"b": b, "lo": lo, "hi": hi, "done": bool(done), "n": len(rs), "lo_by": lo_by,
                    "reappear": [u for u in unc if lo is None or u["c"] > lo], "uncertified": unc})
    return out


def continue_island(b: float, c: float, points, period: int, c_max: float, *, decimals: int = 3,
                    tries: int = 4, certify_fn=None) -> dict:
    """Follow the elliptic island of squash(b, c) (its orbit through
    ``points[0]``, of ``period``) upward in c by continuation
    (:func:`pybill.orbits.continuation.continue_in_c`, no period doubling)
    to where it stops being elliptic or to ``c_max``, and certify it at the
    largest c on a 10^-decimals grid before that end (stepping back towards
    c, ``tries`` times at most, while the certificate fails).

    Returns {"c": the certified c or None, "period", "code", "trace",
    "end": c where the elliptic branch ends (or c_max), "end_reason",
    "from": c}. A certified island above the scanned ``hi`` is an island the
    scan missed (below its detection limit)."""
    import numpy as np

    from ..geometry.squash import squash
    from ..orbits.certify import certify
    from ..orbits.continuation import continue_in_c
    from ..orbits.periodic import make_orbit
    certify_fn = certify_fn or certify
    o = make_orbit(squash(b, c), float(points[0][0]), float(points[0][1]), int(period))
    out = {"from": float(c), "c": None, "period": int(period), "code": o.code, "trace": float(o.trace),
           "end": float(c), "end_reason": ""}
    if not c_max > c:
        out["end_reason"] = "nothing above"
        return out
    values, orbits = [float(c)], [o]
    reason = ""
    while True:  # windows of tolerance-sized width, until the orbit is no longer elliptic (or c_max)
        c1 = min(c_max, values[-1] + 4 * tolerance(values[-1]))
        br = continue_in_c(orbits[-1], b, values[-1], c1, max_step=0.02, follow_doubling=0)
        tr = np.abs(br.traces)
        ell = np.flatnonzero(tr >= 2)
        stop = int(ell[0]) if ell.size else len(br.values)
        values += [float(v) for v in br.values[1:stop]]
        orbits += list(br.orbits[1:stop])
        if ell.size:  # locate the end to 10^-decimals / 4 by bisection between the last two branch points
            reason = "no longer elliptic"
            lo_v, hi_v, lo_o = values[-1], float(br.values[stop]), orbits[-1]
            while hi_v - lo_v > 0.25 * 10 ** -decimals:
                mid = 0.5 * (lo_v + hi_v)
                seg = continue_in_c(lo_o, b, lo_v, mid, max_step=0.02, follow_doubling=0)
                if seg.stop_reason == "reached end" and abs(seg.orbits[-1].trace) < 2:
                    lo_v, lo_o = mid, seg.orbits[-1]
                    values.append(mid)
                    orbits.append(lo_o)
                else:
                    hi_v = mid
            break
        if br.stop_reason != "reached end" or c1 >= c_max:
            reason = br.stop_reason
            break
    br_values = np.array(values)
    last = len(values) - 1
    out["end"] = values[last]
    out["end_reason"] = reason
    if last < 1:
        return out
    scale = 10 ** decimals
    targets = sorted({math.floor(values[i] * scale) / scale
                      for i in np.linspace(last, 0, tries + 1).astype(int)[:tries]}, reverse=True)
    for ct in targets:
        if not ct > c:
            break
        j = int(np.searchsorted(br_values, ct, side="right")) - 1  # the branch orbit just below ct
        seg = continue_in_c(orbits[j], b, values[j], ct, max_step=0.02, follow_doubling=0)
        oc = seg.orbits[-1]
        if seg.stop_reason != "reached end" or not abs(oc.trace) < 2:
            continue
        cert = certify_fn(squash(b, ct), oc)
        if getattr(cert, "certified", False):
            out.update(c=float(ct), code=oc.code, trace=float(oc.trace))
            return out
    return out


def _certified_elsewhere(paths, bs) -> dict:
    """{(b, c): row} of the largest certified island at each b in ``bs`` over the stores ``paths``."""
    from .store import read_results
    best = {}
    for path in paths or ():
        for r in read_results(path):
            b, c = float(r["b"]), float(r["c"])
            if b in bs and _certified(r) and (b not in best or c > best[b][0]):
                best[b] = (c, dict(r, _store=os.path.basename(str(path))))
    return {(b, c): r for b, (c, r) in best.items()}


def _midpoint(lo: float, hi: float) -> float:
    return round((lo + hi) / 2, 9)


def atlas(b, c, out, *, seed: int = 1, detect=None, abs_tol: float = 0.05, rel_tol: float = 0.005,
          max_rounds: int = 20, mode: str = "auto", progress=None, scan_fn=None, certify_fn=None,
          continuation: bool = True, continue_certify=None, islands_from=(), **scan_kw):
    """Bracket ĉ(b) (module doc). b, c: the coarse grid (pybill scan's
    syntax or lists); out: the SQLite store (created, or resumed when it
    exists); scan_kw go to :func:`pybill.scans.runner.scan` (backend,
    scheduler, device, batch, ...). Returns (brackets, rows, rounds):
    :func:`brackets` of the final store, its rows, and the bisection rounds
    run. mode: of the first scan ("new", "resume", "overwrite"; "auto":
    resume ``out`` when it exists); every later round resumes it.
    ``scan_fn``/``certify_fn`` replace scan and certify_stored (tests).
    continuation: follow each certified island at lo upward in c
    (:func:`continue_island`; ``continue_certify`` replaces its certifier);
    a certified island found that way above lo becomes lo.
    islands_from: other stores (paths) whose certified islands are followed
    too (a certified island is a theorem however it was found: a scan with
    other settings or seeds sees islands this one misses); only their
    certificates count, never their "no island" verdicts."""
    from ..errors import UserError
    from .grid import grid
    from .islands import DetectSettings, certify_stored
    from .runner import scan
    scan_fn = scan_fn or scan
    certify_fn = certify_fn or certify_stored
    detect = detect or DetectSettings()
    if not (abs_tol > 0 and rel_tol > 0 and math.isfinite(abs_tol) and math.isfinite(rel_tol)):
        raise UserError(f"tolerances must be finite and > 0, got abs_tol={abs_tol!r}, rel_tol={rel_tol!r}")
    if int(max_rounds) < 0:
        raise UserError(f"max_rounds must be >= 0, got {max_rounds!r}")

    def run(pairs, first=False):
        m = mode if first and mode != "auto" else ("resume" if os.path.exists(out) else "new")
        rows, _ = scan_fn(pairs, out, seed=seed, detect=detect, mode=m, extend=True, progress=progress,
                          **scan_kw)
        certify_fn(out, rows, progress=progress)
        return rows

    pairs = grid(b, c)
    # (the other stores are read, and refused when they are not stores, before any scan)
    others = _certified_elsewhere(islands_from, {float(bb) for bb, _ in pairs})
    rows = run(pairs, first=True)
    cont, tried = {}, {}

    def current():
        """The brackets with every certified island at lo followed upward (once per (b, lo))."""
        while continuation:
            br = brackets(rows, abs_tol, rel_tol, cont)
            new = [x for x in br if x["lo"] is not None and tried.get(x["b"]) != x["lo"]]
            if not new:
                return br
            by = {(float(r["b"]), float(r["c"])): r for r in rows}
            by.update({k: v for k, v in others.items() if k not in by or not _certified(by[k])})
            for x in new:
                tried[x["b"]] = x["lo"]
                r = by.get((x["b"], x["lo"]))
                if r is None:  # (lo came from a continuation already: nothing new to follow)
                    continue
                orb = r["evidence"]["island"]["orbit"]
                c_max = max(float(rr["c"]) for rr in rows if float(rr["b"]) == x["b"])
                ext = continue_island(x["b"], x["lo"], orb["points"], int(r["period"]), c_max,
                                      certify_fn=continue_certify)
                if ext["c"] is not None:
                    cont[x["b"]] = ext
        return brackets(rows, abs_tol, rel_tol, cont)

    for (bb, cc), r in sorted(others.items()):  # another store's largest certified island above this one's
        lo_here = [float(x["c"]) for x in rows if float(x["b"]) == bb and _certified(x)]
        if lo_here and cc <= max(lo_here):
            continue
        cont[bb] = {"from": cc, "c": cc, "period": int(r["period"]), "code": r["code"], "trace": float(r["trace"]),
                    "end": cc, "end_reason": "certified in another store", "source": r["_store"]}
        if continuation:
            orb = r["evidence"]["island"]["orbit"]
            c_max = max(float(x["c"]) for x in rows if float(x["b"]) == bb)
            ext = continue_island(bb, cc, orb["points"], int(r["period"]), c_max, certify_fn=continue_certify)
            if ext["c"] is not None:
                cont[bb] = dict(ext, source=r["_store"])
        tried[bb] = cont[bb]["c"]

    rounds = 0
    while rounds < int(max_rounds):
        todo = [(x["b"], _midpoint(x["lo"], x["hi"])) for x in current() if not x["done"]]
        if not todo:
            break
        rows = run(todo)
        rounds += 1
    final = current()
    for x in final:
        x["continued"] = cont.get(x["b"])
    return final, rows, rounds


def atlas_json(br, *, stamp: dict | None = None) -> dict:
    """The atlas file: {**stamp, "c_hat": [{b, lo, hi}], "continued": [{b,
    from, c, end, end_reason, period, code, trace, is_lo, (source)}],
    "unbracketed": [b ...], "reappear": [{b, c, period, code, reason}],
    "uncertified": [...]}; ``is_lo``: that continuation gives ĉ(b)'s lo."""
    return {**(stamp or {}),
            "c_hat": [{"b": x["b"], "lo": x["lo"], "hi": x["hi"]} for x in br],
            "continued": [{"b": x["b"], **x["continued"], "is_lo": x.get("lo_by") == "continuation"}
                          for x in br if x.get("continued")],
            "unbracketed": [x["b"] for x in br if not x["done"]],
            "reappear": [{"b": x["b"], **r} for x in br for r in x["reappear"]],
            "uncertified": [{"b": x["b"], **r} for x in br for r in x["uncertified"]]}


def plot_atlas(br, ax=None, title: str | None = None):
    """ĉ(b) brackets on a log-c axis (bars from lo to hi), c0(b) = 2/(1 − b)
    in black, island verdicts that are not certified above ĉ as crosses.
    Returns the figure."""
    import matplotlib.pyplot as plt
    import numpy as np
    if ax is None:
        fig, ax = plt.subplots(figsize=(6.5, 4.5))
    fig = ax.figure
    bs = np.array([x["b"] for x in br if x["lo"] is not None])
    lo = np.array([x["lo"] for x in br if x["lo"] is not None])
    hi = np.array([x["hi"] if x["hi"] is not None else x["lo"] for x in br if x["lo"] is not None])
    ax.plot(bs, (lo + hi) / 2, "-", color="tab:red", lw=0.8)
    byc = [x["b"] for x in br if x["lo"] is not None and x.get("lo_by") == "continuation"]
    if byc:
        ax.plot(byc, [x["lo"] for x in br if x["b"] in byc], "s", mfc="none", color="tab:red", ms=6,
                label="lo: a scanned island followed by continuation")
    ax.errorbar(bs, (lo + hi) / 2, yerr=(hi - lo) / 2, fmt="o", ms=3.5, color="tab:red", capsize=3,
                label=r"$\hat c(b)$: bracket (lo, hi], a certified island at lo")
    bb = np.linspace(0.0, 0.97, 300)
    ax.plot(bb, 2 / (1 - bb), "k-", lw=1, label=r"$c_0(b) = 2/(1-b)$")
    re = [(x["b"], r["c"]) for x in br for r in x["reappear"]]
    if re:
        ax.plot(*zip(*re), "x", color="tab:blue", ms=5, label="island verdict above, not certified")
    ax.set_yscale("log")
    from matplotlib.ticker import FixedLocator, NullFormatter, ScalarFormatter
    ax.yaxis.set_major_locator(FixedLocator([1, 2, 3, 5, 10, 20, 30, 50, 100]))
    ax.yaxis.set_major_formatter(ScalarFormatter())
    ax.yaxis.set_minor_formatter(NullFormatter())
    ax.set_ylim(1.5, 60)
    ax.set_xlim(0, 1)
    ax.set_xlabel("b")
    ax.set_ylabel("c")
    ax.set_title(title or r"$\hat c(b)$: the largest c with a certified island")
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    return fig
