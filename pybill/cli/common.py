"""Argument helpers shared by the subcommands: the table given as ``B C``
positionals or ``--table SPEC``, and number parsing with clear errors."""
from __future__ import annotations

import math

from ..geometry import parse_table, squash


def number(text: str) -> float:
    """float() that accepts inf / infinity and names the bad value."""
    t = str(text).strip().lower()
    if t in ("inf", "infinity", "+inf", "∞"):
        return math.inf
    try:
        return float(t)
    except ValueError:
        raise ValueError(f"not a number: {text!r}") from None


def add_table_args(ap, optional: bool = False):
    """Positionals B C (squash parameters) and --table SPEC (e.g. stadium, circle:2, squash:0.4,8.59)."""
    nargs = "?"
    ap.add_argument("B", nargs=nargs, help="squash parameter b in [0, 1] (top length)")
    ap.add_argument("C", nargs=nargs, help="squash parameter c >= 1 (R_inf/R; 'inf' for straight sides)")
    ap.add_argument("--table", metavar="SPEC", help="another table instead of B C: stadium[:L,R], circle[:R], "
                    "oval:C, skewed:B, squash:B,C")


def table_from_args(args):
    """Build the Table named by the parsed arguments (ValueError if ambiguous or bad)."""
    if args.table:
        if args.B is not None:
            raise ValueError(f"give either B C or --table, not both (got B={args.B!r} and --table {args.table!r})")
        return parse_table(args.table)
    if args.B is None or args.C is None:
        raise ValueError("a table is needed: give B C (squash parameters) or --table SPEC")
    return squash(number(args.B), number(args.C))
