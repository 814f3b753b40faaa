"""Paper fig:parabolic_vs_islands -- LWD with alpha = -1 on the squashes
(0.1, 4) (an elliptic period-6 island besides parabolic diametrical orbits)
and (0.1, 6) (two period-18 islands). The paper uses 10000 walkers, 10000
collisions; the default here is 10000 walkers x 5000 collisions (time on a
2-core machine); last 100 collisions shown. Panel (c) repeats (0.1, 6) with
the noise eps = 1e-4: with the default eps = 1e-3 (panel b) the walkers end
on the parabolic diametrical family instead of the small period-18 islands.

    python scripts/fig_lwd_parabolic_vs_islands.py [--out figures/fig_lwd_parabolic_vs_islands.png] [--quick]
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import pybill as pb  # noqa: E402
from fig_lwd_common import main  # noqa: E402

if __name__ == "__main__":
    main("fig_lwd_parabolic_vs_islands",
         [(pb.squash(0.1, 4.0), -1.0, "(a)"), (pb.squash(0.1, 6.0), -1.0, "(b)"),
          (pb.squash(0.1, 6.0), -1.0, "(c)", 1e-4)], walkers=10000, steps=5000,
         doc=__doc__, paper=(10000, 10000))
