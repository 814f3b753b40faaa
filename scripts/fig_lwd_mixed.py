"""Paper fig:mixed -- LWD on the squash (b, c) = (0.6, 1.6): alpha = -1 finds
an elliptic island, alpha = +1 stays in (part of) the chaotic sea.
1000 walkers, 10000 collisions, last 100 collisions shown."""
import pybill as pb
from fig_lwd_common import main

if __name__ == "__main__":
    t = pb.squash(0.6, 1.6)
    main("fig_lwd_mixed", [(t, -1.0, "(a)"), (t, +1.0, "(b)")], doc=__doc__)
