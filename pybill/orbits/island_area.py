"""The phase-space area of an elliptic island chain, measured by Monte Carlo
with noiseless orbits on the engine (independent of any LWD run).

An elliptic orbit of period n has an island around each of its n points;
the map f preserves the measure dk dp and f^n maps each island onto itself,
so the n islands of the chain have equal areas. Around the orbit's first
point x0 = (k0, p0) the function samples M starts uniformly in a box of
half-sides (h P, 2 h) (h: a fraction of the unit square, P the perimeter),
follows each for ``returns`` returns of f^n and calls a start *regular*
when every return lies in the box of twice those half-sides around x0 and
the finite-time Lyapunov exponent over the ``returns * n`` collisions is
below ``lyap_max`` (chaotic orbits in the sea have exponents of order 0.1
to 1 per collision, regular ones ~ log(T) / T). The box grows (h doubles)
until fewer than ``edge_max`` of the regular starts lie in its outer tenth,
so the island fits inside; it shrinks (h / 4) while fewer than
``min_regular`` starts are regular, down to ``h_min`` (a fraction 0 then
says: smaller than the last box can resolve). Then

    area of the chain = n * (box area) * (regular fraction),
    phase-space fraction = that / (2 P)        (dk dp over [0, P) x [-1, 1]).

The standard error of the fraction is n * box * sqrt(f (1 - f) / M) / (2P).
Sticky chaotic starts that stay near the island for all returns and keep
a small exponent count as regular (a bias upward, not measured); the
islands of one chain measured around different points agree within the
sampling error (tests/test_island_area.py).
"""
from __future__ import annotations

import numpy as np

from ..errors import UserError

__all__ = ["island_area_mc"]


def _regular(engine, table, k, p, x0, half, n, returns, lyap_max, chunk=100):
    """(M,) bool: starts (k, p) whose returns of f^n all stay within
    ``half`` = (dk, dp) of x0 and whose exponent is below lyap_max."""
    from ..engine import Population
    P = table.perimeter
    M = k.size
    inside = np.ones(M, bool)
    logA = np.zeros(M)
    pop = Population(engine, table, k, p, eps=0.0, history_len=chunk, history_every=n, tangent=True)
    done = 0
    while done < returns:
        r = min(chunk, returns - done)
        logA += pop.advance(r * n)
        hk, hp = pop.history()
        hk, hp = hk[-r:], hp[-r:]
        dk = np.abs((hk - x0[0] + P / 2) % P - P / 2)
        inside &= np.all((dk <= half[0]) & (np.abs(hp - x0[1]) <= half[1]), axis=0)
        done += r
    return inside & (logA / (returns * n) < lyap_max)


def island_area_mc(table, points, engine=None, *, starts: int = 20000, returns: int = 400,
                   h0: float = 0.002, h_min: float = 1e-6, h_max: float = 0.25,
                   min_regular: int = 200, lyap_max: float = 0.02, edge_max: float = 0.01,
                   seed: int = 0) -> dict:
    """Area of the island chain of an elliptic periodic orbit.

    table: a Table; points: (n, 2) the orbit's points (k, p) (as an orbit
    dict's ``points``); engine: a pybill.engine.Engine (default: the
    default device, double). Returns a dict: ``fraction`` (of the phase
    space [0, P) x [-1, 1]), ``error`` (its standard error), ``area`` (of
    the chain, in dk dp), ``h`` (the last box half-side, unit square),
    ``regular`` (regular starts), ``starts``, ``returns``, ``period``.
    """
    pts = np.asarray(points, float)
    if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 1:
        raise UserError(f"points must be (n, 2) orbit points, got shape {pts.shape}")
    if not (0 < h0 <= h_max <= 0.5):
        raise UserError(f"need 0 < h0 <= h_max <= 0.5, got h0={h0}, h_max={h_max}")
    if engine is None:
        from ..engine import Engine
        engine = Engine(device=None, precision="double")
    n = pts.shape[0]
    P = table.perimeter
    x0 = pts[0]
    rng = np.random.default_rng(seed)
    h, grew, shrank = h0, False, False
    while True:
        half = np.array([h * P, 2 * h])
        u = rng.uniform(-1, 1, (2, starts))
        k = (x0[0] + u[0] * half[0]) % P
        p = np.clip(x0[1] + u[1] * half[1], -1 + 1e-12, 1 - 1e-12)
        reg = _regular(engine, table, k, p, x0, 2 * half, n, returns, lyap_max)
        nreg = int(reg.sum())
        edge = (np.max(np.abs(u[:, reg]), axis=0) > 0.9).mean() if nreg else 0.0
        if nreg < min_regular and not grew and h / 4 >= h_min:
            h, shrank = h / 4, True  # (an island much smaller than the box: look closer)
        elif edge >= edge_max and not shrank and 2 * h <= h_max:
            h, grew = 2 * h, True  # (the island reaches the box's edge: look wider)
        else:
            break
    f = nreg / starts
    box = (2 * half[0]) * (2 * half[1])
    # (p clipped to (-1, 1): a box reaching past |p| = 1 samples less than its area)
    area = n * box * f
    err = n * box * np.sqrt(f * (1 - f) / starts)
    return {"fraction": area / (2 * P), "error": err / (2 * P), "area": area, "h": h, "regular": nreg,
            "starts": starts, "returns": returns, "period": n}
