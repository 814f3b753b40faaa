"""``pybill info``, ``pybill portrait`` and ``pybill draw``."""
from __future__ import annotations

import json
import math

from .common import add_table_args, table_from_args


def register(sub):
    p = sub.add_parser("info", help="print a table's geometry (radii, perimeter, area, c0, pieces)")
    add_table_args(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_info)

    p = sub.add_parser("portrait", help="write a phase portrait (PNG) in Birkhoff coordinates (k, cos phi)")
    add_table_args(p)
    p.add_argument("--orbits", type=int, default=120, help="number of initial conditions (default 120)")
    p.add_argument("--steps", type=int, default=1500, help="collisions per orbit (default 1500)")
    p.add_argument("--seed", type=int, default=0, help="seed of the initial conditions")
    p.add_argument("--out", "-o", default=None, help="output file (default portrait_B_C.png)")
    p.add_argument("--dpi", type=int, default=150)
    p.set_defaults(func=cmd_portrait)

    p = sub.add_parser("draw", help="draw the table (PNG), optionally with an orbit")
    add_table_args(p)
    p.add_argument("--orbit", nargs=2, type=float, metavar=("K", "P"), help="start an orbit at k=K, cos phi=P")
    p.add_argument("--steps", type=int, default=10, help="collisions of the drawn orbit (default 10)")
    p.add_argument("--out", "-o", default=None, help="output file (default table_B_C.png)")
    p.add_argument("--dpi", type=int, default=150)
    p.set_defaults(func=cmd_draw)


def _json_safe(d):
    if isinstance(d, dict):
        return {k: _json_safe(v) for k, v in d.items()}
    if isinstance(d, list):
        return [_json_safe(v) for v in d]
    if isinstance(d, float) and not math.isfinite(d):
        return None if math.isnan(d) else ("inf" if d > 0 else "-inf")
    return d


def cmd_info(args):
    t = table_from_args(args)
    d = t.describe()
    if args.json:
        print(json.dumps(_json_safe(d), indent=2))
        return 0
    print(t.name)
    for key in ("b", "c", "r", "R", "R_inf", "c0", "perimeter", "area", "mean_free_path"):
        if key in d:
            print(f"  {key:15s} {d[key]}")
    print("  pieces:")
    for pc in d["pieces"]:
        print(f"    {pc['label']}: {pc['kind']:7s} radius={pc['radius']!s:22s} length={pc['length']:.12g}"
              f" angle={pc['angle']:.12g} k_start={pc['k_start']:.12g}")
    if d["corners"]:
        print(f"  corners (C^0 only) at k = {d['corners']}")
    return 0


def _default_name(prefix, args, t):
    if args.table:
        return f"{prefix}_{args.table.replace(':', '_').replace(',', '_')}.png"
    return f"{prefix}_{args.B}_{args.C}.png"


def _check_pos(name, v):
    if v < 1:
        raise ValueError(f"--{name} must be >= 1, got {v}")


def cmd_portrait(args):
    from ..plotting import portrait, save
    t = table_from_args(args)
    _check_pos("orbits", args.orbits)
    _check_pos("steps", args.steps)
    out = args.out or _default_name("portrait", args, t)
    save(portrait(t, n_orbits=args.orbits, n_steps=args.steps, seed=args.seed), out, dpi=args.dpi)
    print(out)
    return 0


def cmd_draw(args):
    import numpy as np

    from ..dynamics import iterate
    from ..plotting import draw_table, save
    t = table_from_args(args)
    pts = None
    if args.orbit:
        k0, p0 = args.orbit
        if not -1 <= p0 <= 1:
            raise ValueError(f"cos phi must be in [-1, 1], got P={p0}")
        _check_pos("steps", args.steps)
        o = iterate(t, [k0 % t.perimeter], [p0], args.steps)
        pts = np.stack([o.k[:, 0], o.p[:, 0]], axis=1)
    out = args.out or _default_name("table", args, t)
    save(draw_table(t, orbit_points=pts), out, dpi=args.dpi)
    print(out)
    return 0
