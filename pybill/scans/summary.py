"""Summaries of a finished scan: the JSON list of verdicts and c-hat(b).

``verdict_list(rows)`` is what ``pybill scan --json`` prints: a list of
{b, c, island, period, code, trace}, island a boolean, period/code/trace
null where no island was found.

``c_hat(rows)``: for each b, the estimate of Conjecture 1's c-hat(b), the c
above which no island is found. With c_1 < ... < c_m the scanned values at
this b, ``lower`` = the largest c_i with an island and ``upper`` = the
next scanned c above it (no island there nor at any larger scanned c):
c-hat(b) lies in (lower, upper]. ``bracketed`` is False when an island was
found at the largest scanned c (then c-hat >= lower, upper = None); when
no island was found at all, lower = None and upper = c_1 (c-hat <= c_1,
within the scanned range).
"""
from __future__ import annotations

import math

__all__ = ["verdict_list", "c_hat"]


def _num(x):
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else ("inf" if x > 0 else None)


def verdict_list(rows):
    """[{b, c, island, period, code, trace}] sorted by (b, c)."""
    out = []
    for r in sorted(rows, key=lambda r: (r["b"], r["c"])):
        isl = bool(r["island"])
        out.append(dict(b=_num(r["b"]), c=_num(r["c"]), island=isl,
                        period=int(r["period"]) if isl and r["period"] is not None else None,
                        code=r["code"] if isl else None,
                        trace=float(r["trace"]) if isl and r["trace"] is not None else None))
    return out


def c_hat(rows):
    """[{b, lower, upper, bracketed, n}] per scanned b (module doc)."""
    by = {}
    for r in rows:
        by.setdefault(float(r["b"]), []).append((float(r["c"]), bool(r["island"])))
    out = []
    for b in sorted(by):
        cs = sorted(by[b])
        isl = [c for c, i in cs if i]
        if not isl:
            out.append(dict(b=b, lower=None, upper=cs[0][0], bracketed=True, n=len(cs)))
            continue
        last = max(isl)
        above = [c for c, _ in cs if c > last]
        out.append(dict(b=b, lower=last, upper=above[0] if above else None, bracketed=bool(above), n=len(cs)))
    return out
