"""Paper fig:parabolic_vs_islands -- LWD with alpha = -1 on the squashes
(0.1, 4) (an elliptic period-6 island besides parabolic diametrical orbits)
and (0.1, 6) (two period-18 islands). The paper uses 10000 walkers, 10000
collisions; last 100 collisions shown."""
import pybill as pb
from fig_lwd_common import main

if __name__ == "__main__":
    main("fig_lwd_parabolic_vs_islands",
         [(pb.squash(0.1, 4.0), -1.0, "(a)"), (pb.squash(0.1, 6.0), -1.0, "(b)")], walkers=10000, doc=__doc__)
