"""Parsing of parameter grids for scans: ``--b 0.05:1:0.05``, ``--c 4``,
``--c 1.5,4,13``.

Syntax (one string):

* ``start:stop:step`` -- the arithmetic grid start, start+step, ... up to
  stop. ``stop`` is *included* when it lies on the grid within rounding
  (|(stop-start)/step - n| < 1e-9 for an integer n), so ``0.05:1:0.05`` has 20
  values ending at 1.0 and ``1.5:49.5:0.5`` has 97. Values are rounded to 12
  significant digits so that 0.15 is stored as 0.15, not 0.15000000000000002
  (the same string always gives the same floats: stores match across runs).
* ``v`` -- a single value; ``v1,v2,...`` -- a list (duplicates dropped, order
  kept). Items of a list may themselves be ranges.

Errors (ValueError naming the value): an empty or inverted range
(start > stop), step <= 0, a non-number; b outside (0, 1]; c < 1 (c = inf,
written ``inf``, is allowed: the skewed stadium).
"""
from __future__ import annotations

import math

__all__ = ["parse_values", "parse_b", "parse_c", "grid"]


def _num(s, what):
    try:
        v = float(s)
    except (TypeError, ValueError):
        raise ValueError(f"{what}: {s!r} is not a number") from None
    if math.isnan(v):
        raise ValueError(f"{what}: {s!r} is not a number")
    return v


def _clean(v: float) -> float:
    return v if not math.isfinite(v) or v == 0 else float(f"{v:.12g}")


def _range(text, what):
    parts = text.split(":")
    if len(parts) != 3:
        raise ValueError(f"{what}: range {text!r} must be start:stop:step")
    a, b, h = (_num(x, what) for x in parts)
    if not all(map(math.isfinite, (a, b, h))):
        raise ValueError(f"{what}: range {text!r} must have finite start, stop and step")
    if h <= 0:
        raise ValueError(f"{what}: range {text!r} has step {h:g} <= 0")
    if a > b:
        raise ValueError(f"{what}: range {text!r} is inverted (start {a:g} > stop {b:g}): empty")
    x = (b - a) / h
    n = int(math.floor(x + 1e-9))
    return [_clean(a + i * h) for i in range(n + 1)]


def parse_values(text, what="value"):
    """Parse a grid string (see module doc) into a list of floats (>= 1 item)."""
    if isinstance(text, (int, float)):
        return [_clean(_num(text, what))]
    if not isinstance(text, str) or not text.strip():
        raise ValueError(f"{what}: empty grid {text!r}")
    out = []
    for item in text.split(","):
        item = item.strip()
        if not item:
            raise ValueError(f"{what}: empty item in list {text!r}")
        vals = _range(item, what) if ":" in item else [_clean(_num(item, what))]
        for v in vals:
            if v not in out:
                out.append(v)
    if not out:
        raise ValueError(f"{what}: grid {text!r} is empty")
    return out


def parse_b(text):
    """b values, each in (0, 1]; ValueError naming a bad one."""
    vals = parse_values(text, "b")
    for v in vals:
        if not (0.0 < v <= 1.0):
            raise ValueError(f"b = {v:g} is outside (0, 1]")
    return vals


def parse_c(text):
    """c values, each >= 1 (inf allowed); ValueError naming a bad one."""
    vals = parse_values(text, "c")
    for v in vals:
        if not (v >= 1.0):
            raise ValueError(f"c = {v:g} is < 1 (c = R_inf/R must be >= 1)")
    return vals


def grid(b, c):
    """All (b, c) pairs, b-major: list of (float, float). Accepts strings or lists."""
    bs = parse_b(b) if isinstance(b, str) else [parse_b(x)[0] for x in b]
    cs = parse_c(c) if isinstance(c, str) else [parse_c(x)[0] for x in c]
    return [(x, y) for x in bs for y in cs]
