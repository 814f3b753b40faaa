"""Paper fig:parabolic_and_ergodic -- LWD on the squash (0.1, 13): no island,
alpha = -1 gathers the walkers on the parabolic diametrical orbits, alpha = +1
shows the set of maximal expansion. Paper: 1000 walkers, 10000 collisions.

    python scripts/fig_lwd_parabolic_and_ergodic.py [--out figures/fig_lwd_parabolic_and_ergodic.png] [--quick]
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import pybill as pb  # noqa: E402
from fig_lwd_common import main  # noqa: E402

if __name__ == "__main__":
    t = pb.squash(0.1, 13.0)
    main("fig_lwd_parabolic_and_ergodic", [(t, -1.0, "(a)"), (t, +1.0, "(b)")], doc=__doc__,
         paper=(1000, 10000))
