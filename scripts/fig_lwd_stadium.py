"""Paper fig:parabolic_and_ergodic2 -- LWD on the (ergodic) Bunimovich stadium
(straight segments of length 1, semicircles of radius 1), alpha = -1
(bouncing-ball orbits) and alpha = +1. Paper: 1000 walkers, 10000 collisions.

    python scripts/fig_lwd_stadium.py [--out figures/fig_lwd_stadium.png] [--quick]
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import pybill as pb  # noqa: E402
from fig_lwd_common import main  # noqa: E402

if __name__ == "__main__":
    t = pb.stadium(1.0, 1.0)
    main("fig_lwd_stadium", [(t, -1.0, "(a)"), (t, +1.0, "(b)")], doc=__doc__, paper=(1000, 10000))
