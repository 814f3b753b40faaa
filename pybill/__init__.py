"""pybill: exact billiard dynamics, tangent maps, periodic orbits and
Lyapunov-weighted dynamics on walker populations, on any OpenCL device."""
__version__ = "0.1.0"

from .geometry import Table, circle, c0, from_pieces, parse_table, polygon, squash, stadium  # noqa: E402
from .dynamics import billiard_map, birkhoff_jacobian, iterate, lyapunov, tangent_matrix  # noqa: E402

__all__ = ["__version__", "Table", "circle", "c0", "from_pieces", "parse_table", "polygon", "squash",
           "stadium", "billiard_map", "birkhoff_jacobian", "iterate", "lyapunov", "tangent_matrix"]
