"""Noisy walkers (3 x 14000 x 250 > 10^7 walker-steps) never leave the table nor become NaN (10^7 walker-steps,
including near-grazing starts and tables with corners)."""
import math

import numpy as np
import pytest

from pybill.engine import Engine, Population
from pybill.geometry import circle, squash, stadium


@pytest.mark.parametrize("table,eps", [(squash(0.0, 3.0), 1e-2), (squash(0.4, math.inf), 1e-6),
                                       (stadium(1.0, 0.5), 0.5)], ids=["triangle-corner", "c=inf", "big-eps"])
def test_noisy_walkers_stay_on_the_table(table, eps):
    eng = Engine()
    n = 14_000
    rng = np.random.default_rng(4)
    k = rng.uniform(0, table.perimeter, n)
    # a quarter near grazing (both directions), a few exactly at joints
    p = rng.uniform(-1, 1, n)
    p[: n // 8] = 1 - 10.0 ** rng.uniform(-16, -6, n // 8)
    p[n // 8: n // 4] = -1 + 10.0 ** rng.uniform(-16, -6, n // 8)
    k[: 64] = np.resize(table.joints, 64)
    p[64:72] = [1, -1, 1, -1, 1, -1, 1, -1]  # exactly grazing
    pop = Population(eng, table, k, p, eps=eps, seed=11)
    total = 0.0
    for _ in range(10):
        la = pop.advance(25)
        total += la
        st = pop.to_host()
        assert np.all(np.isfinite(st.k)) and np.all(np.isfinite(st.p)) and np.all(np.isfinite(st.v))
        assert np.all((st.k >= 0) & (st.k < table.perimeter))
        assert np.all(np.abs(st.p) < 1)
        assert np.all(np.isfinite(la))
        assert np.allclose(np.hypot(st.v[:, 0], st.v[:, 1]), 1, atol=1e-12)
    assert np.mean(total) > 0  # chaotic on average
