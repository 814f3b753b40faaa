"""float32 build against float64 on short orbits."""
import numpy as np
import pytest

from pybill.dynamics import random_phase_points
from pybill.engine import Engine, Population, TestMap
from pybill.geometry import squash, stadium


@pytest.mark.parametrize("width", [8, 1])
@pytest.mark.parametrize("table", [squash(0.4, 8.59), stadium(1.0, 0.5)], ids=lambda t: t.name)
def test_single_agrees_with_double_to_float32_precision(width, table):
    e32, e64 = Engine(precision="single", width=width), Engine(width=width)
    k, p = random_phase_points(table, 4000, 3)
    p = np.clip(p, -0.95, 0.95)
    k = k.astype(np.float32).astype(float)  # the same starting points in both
    p = p.astype(np.float32).astype(float)
    P = table.perimeter
    a = Population(e32, table, k, p, history_len=3)
    b = Population(e64, table, k, p, history_len=3)
    la32, la64 = a.advance(3), b.advance(3)
    hk32, hp32 = a.history()
    hk64, hp64 = b.history()
    for i in range(3):
        dk = np.abs((hk32[i] - hk64[i] + 0.5 * P) % P - 0.5 * P)
        dp = np.abs(hp32[i] - hp64[i])
        # errors of a few float32 ulps times the orbit's stretch: the median
        # stays at 1e-6, a wrong build (e.g. double constants truncated,
        # sin/cos polynomial off) gives 1e-3 or worse
        assert np.median(dk) < 2e-6 * (i + 1) ** 2 and np.median(dp) < 2e-6 * (i + 1) ** 2
        assert np.quantile(dk, 0.9) < 1e-4 and np.quantile(dp, 0.9) < 1e-4
    assert np.median(np.abs(la32 - la64)) < 1e-4
    assert np.median(np.abs(la64)) > 0.1
    # float32 is really float32 (not silently double)
    assert np.any(hk32[0] != hk64[0])


def test_single_noise_and_testmaps_run():
    e32 = Engine(precision="single")
    pop = Population(e32, TestMap("cat"), np.random.default_rng(1).random(100), np.random.default_rng(2).random(100),
                     eps=1e-3)
    pop.advance(20)
    la = pop.advance(10)
    assert np.abs(la / 10 - np.log((3 + 5**0.5) / 2)).max() < 1e-5
    t = squash(0.4, 8.59)
    k, p = random_phase_points(t, 1000, 1)
    pop = Population(e32, t, k, p, eps=1e-3, seed=1)
    la = pop.advance(50)
    st = pop.to_host()
    assert np.all(np.isfinite(st.k)) and np.all(np.abs(st.p) < 1) and np.all(np.isfinite(la))
    assert np.all((st.k >= 0) & (st.k < t.perimeter))
