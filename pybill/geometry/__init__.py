"""Geometry: tables as data (pieces in midpoint form) and their constructors."""
from .table import LABELS, Table, from_midpoints
from .squash import c0, squash, squash_angles
from .shapes import Arc, Segment, circle, from_pieces, polygon, stadium
from .spec import parse_table

__all__ = ["LABELS", "Table", "from_midpoints", "c0", "squash", "squash_angles", "Arc", "Segment",
           "circle", "from_pieces", "polygon", "stadium", "parse_table"]
