"""Paper fig:parabolic_and_ergodic -- LWD on the squash (0.1, 13): no island,
alpha = -1 gathers the walkers on the parabolic diametrical orbits, alpha = +1
shows the fractal set of maximal expansion. 1000 walkers, 10000 collisions."""
import pybill as pb
from fig_lwd_common import main

if __name__ == "__main__":
    t = pb.squash(0.1, 13.0)
    main("fig_lwd_parabolic_and_ergodic", [(t, -1.0, "(a)"), (t, +1.0, "(b)")], doc=__doc__)
