"""Tables named by a short string, shared by the CLI and the Python API.

``"squash:0.4,8.59"``, ``"stadium"`` (= stadium:1,1), ``"stadium:2,0.5"``,
``"circle"`` / ``"circle:2"``, ``"oval:5"`` (= squash(1, 5)),
``"skewed:0.3"`` (= squash(0.3, inf)).
"""
from __future__ import annotations

from .shapes import circle, stadium
from .squash import squash

_KINDS = {
    "squash": (squash, 2, ()),
    "stadium": (stadium, 2, (1.0, 1.0)),
    "circle": (circle, 1, (1.0,)),
    "oval": (lambda c: squash(1.0, c), 1, ()),
    "skewed": (lambda b: squash(b, float("inf")), 1, ()),
}


def parse_table(spec: str):
    """Build a Table from a spec string (see module doc); ValueError if bad."""
    if not isinstance(spec, str) or not spec.strip():
        raise ValueError(f"table spec must be a non-empty string, got {spec!r}")
    kind, _, rest = spec.strip().partition(":")
    kind = kind.lower()
    if kind not in _KINDS:
        raise ValueError(f"unknown table {kind!r} in {spec!r}; known: {', '.join(_KINDS)}")
    fn, nargs, default = _KINDS[kind]
    if rest:
        try:
            args = [float(x) for x in rest.split(",")]
        except ValueError:
            raise ValueError(f"table spec {spec!r}: parameters must be numbers") from None
    else:
        args = list(default)
    if len(args) != nargs:
        raise ValueError(f"table spec {spec!r}: {kind} takes {nargs} parameter(s), got {len(args)}")
    return fn(*args)
