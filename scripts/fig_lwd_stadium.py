"""Paper fig:parabolic_and_ergodic2 -- LWD on the (ergodic) Bunimovich stadium,
alpha = -1 (bouncing-ball orbits) and alpha = +1. 1000 walkers, 10000 collisions."""
import pybill as pb
from fig_lwd_common import main

if __name__ == "__main__":
    t = pb.stadium(1.0, 1.0)
    main("fig_lwd_stadium", [(t, -1.0, "(a)"), (t, +1.0, "(b)")], doc=__doc__)
