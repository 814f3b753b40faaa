"""Other tables made of circular arcs and segments: circle, Bunimovich stadium,
and a general constructor from a list of arcs and segments."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .table import LABELS, Table, from_midpoints


def _positive(name, v):
    try:
        v = float(v)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a positive number, got {v!r}") from None
    if not (0 < v < math.inf):
        raise ValueError(f"{name} must be a positive finite number, got {name}={v}")
    return v


def circle(radius: float = 1.0) -> Table:
    """Circle of given radius, centred at 0, as four quarter arcs b r t l
    (k = 0 at the bottom point)."""
    R = _positive("radius", radius)
    mid = [(0, -R), (R, 0), (0, R), (-R, 0)]
    u = [(1, 0), (0, 1), (-1, 0), (0, -1)]
    return from_midpoints(mid, u, [1 / R] * 4, [math.pi * R / 2] * 4, LABELS,
                          name=f"circle(radius={R:g})", params=dict(radius=R))


def stadium(length: float = 1.0, radius: float = 1.0) -> Table:
    """Bunimovich stadium: flat bottom (b) and top (t) segments of the given
    length, joined by semicircles of the given radius on the right (r) and
    left (l). k = 0 at the middle of the bottom segment."""
    a = _positive("length", length)
    R = _positive("radius", radius)
    mid = [(0, -R), (a / 2 + R, 0), (0, R), (-a / 2 - R, 0)]
    u = [(1, 0), (0, 1), (-1, 0), (0, -1)]
    return from_midpoints(mid, u, [0, 1 / R, 0, 1 / R], [a, math.pi * R, a, math.pi * R], LABELS,
                          name=f"stadium(length={a:g}, radius={R:g})", params=dict(length=a, radius=R))


@dataclass(frozen=True)
class Segment:
    """Straight piece from p0 to p1 (counter-clockwise around the table)."""
    p0: tuple
    p1: tuple
    label: str = ""


@dataclass(frozen=True)
class Arc:
    """Convex circular arc of centre ``center`` and radius ``radius``, running
    counter-clockwise from polar angle theta0 to theta1 (radians, theta1 > theta0)."""
    center: tuple
    radius: float
    theta0: float
    theta1: float
    label: str = ""


def from_pieces(pieces, name: str = "custom", tol: float = 1e-9) -> Table:
    """General table from a closed, counter-clockwise list of Arc / Segment.

    k = 0 is the midpoint of the first piece. Raises ValueError when the
    boundary does not close, is not convex, or a piece is degenerate. Joints
    where the tangent jumps (C^0 only) are listed in ``table.corners``.
    """
    mid, u, kap, L, lab = [], [], [], [], []
    for i, pc in enumerate(pieces):
        label = pc.label or (LABELS[i] if i < 4 else f"p{i}")
        if isinstance(pc, Segment):
            p0, p1 = np.asarray(pc.p0, float), np.asarray(pc.p1, float)
            d = p1 - p0
            ln = float(np.hypot(*d))
            if not ln > 0:
                raise ValueError(f"piece {i}: segment of zero length at {p0.tolist()}")
            mid.append(0.5 * (p0 + p1)); u.append(d / ln); kap.append(0.0); L.append(ln)
        elif isinstance(pc, Arc):
            R = _positive(f"piece {i} radius", pc.radius)
            if not pc.theta1 > pc.theta0:
                raise ValueError(f"piece {i}: arc needs theta1 > theta0, got {pc.theta0}, {pc.theta1}")
            tm = 0.5 * (pc.theta0 + pc.theta1)
            c = np.asarray(pc.center, float)
            mid.append(c + R * np.array([math.cos(tm), math.sin(tm)]))
            u.append((-math.sin(tm), math.cos(tm))); kap.append(1 / R); L.append(R * (pc.theta1 - pc.theta0))
        else:
            raise ValueError(f"piece {i}: expected Arc or Segment, got {type(pc).__name__}")
        lab.append(label)
    return from_midpoints(mid, u, kap, L, lab, name=name, tol=tol)


def polygon(vertices, name: str = "polygon") -> Table:
    """Convex polygon from counter-clockwise vertices (every vertex is a corner)."""
    v = [tuple(map(float, p)) for p in vertices]
    if len(v) < 3:
        raise ValueError(f"polygon needs at least 3 vertices, got {len(v)}")
    return from_pieces([Segment(v[i], v[(i + 1) % len(v)]) for i in range(len(v))], name=name)
