"""Paper fig:mixed -- LWD on the squash (b, c) = (0.6, 1.6): alpha = -1 finds
an elliptic island, alpha = +1 stays in (part of) the chaotic sea.
Paper: 1000 walkers, 10000 collisions, last 100 collisions shown.

    python scripts/fig_lwd_mixed.py [--out figures/fig_lwd_mixed.png] [--quick]
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import pybill as pb  # noqa: E402
from fig_lwd_common import main  # noqa: E402

if __name__ == "__main__":
    t = pb.squash(0.6, 1.6)
    main("fig_lwd_mixed", [(t, -1.0, "(a)"), (t, +1.0, "(b)")], doc=__doc__, paper=(1000, 10000))
