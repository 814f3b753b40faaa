"""The many-table reference map (pybill.dynamics.stack) is the one-table
reference map bit for bit."""
import numpy as np
import pytest

from pybill.dynamics.billiard_map import billiard_map, birkhoff_jacobian, section_matrix
from pybill.dynamics.orbit import iterate
from pybill.dynamics.stack import TableStack, stacks
from pybill.geometry.squash import squash


def _points(S, n, seed=0):
    rng = np.random.default_rng(seed)
    tix = rng.integers(0, len(S.tables), n)
    k = rng.uniform(0, 1, n) * S.perimeter[tix]
    p = rng.uniform(-1, 1, n)
    p[:20] = 0.0  # diameters
    k[20:40] = S.joints[tix[20:40], 1]  # exactly at a joint
    p[40:45] = 1.0  # grazing
    return tix, k, p


def test_stack_map_jacobian_orbits_bit_identical():
    tabs = [squash(b, c) for b in (0.1, 0.5, 1.0) for c in (1.5, 4.0, 49.5)]
    S = TableStack(tabs)
    tix, k, p = _points(S, 3000)
    st = S.billiard_map(tix, k, p)
    J = S.birkhoff_jacobian(tix, k, p, st)
    Sm = S.section_matrix(tix, k, p)
    K, P = S.orbits(tix, k, p, 12)
    for t, table in enumerate(tabs):
        sel = tix == t
        r = billiard_map(table, k[sel], p[sel])
        for a, b in zip(st, r):
            np.testing.assert_array_equal(a[sel], b)
        np.testing.assert_array_equal(J[sel], birkhoff_jacobian(table, k[sel], p[sel], r))
        np.testing.assert_array_equal(Sm[sel], section_matrix(table, k[sel], p[sel]))
        o = iterate(table, k[sel], p[sel], 12)
        np.testing.assert_array_equal(K[:, sel], o.k)
        np.testing.assert_array_equal(P[:, sel], o.p)


def test_stacks_groups_by_pieces_and_refuses_mixed():
    from pybill.geometry import sinai
    tabs = [squash(0.5, 4.0), sinai(0.25), squash(0.1, 13.0)]
    groups, rest = stacks(tabs)
    assert [ix.tolist() for ix, _ in groups] == [[0, 2]]
    assert rest == [1]
    with pytest.raises(ValueError):
        TableStack([tabs[0], tabs[1]])


def _refined(tabs, per_table=25, seed=3):
    from pybill.orbits.newton_multi import newton_multi
    rng = np.random.default_rng(seed)
    tix, ks, ps, ns = [], [], [], []
    for t, tab in enumerate(tabs):
        n = rng.integers(1, 9, per_table)
        r = newton_multi(tab, rng.uniform(0, tab.perimeter, per_table), rng.uniform(-0.9, 0.9, per_table), n,
                         max_iter=30)
        tix.append(np.full(r.converged.sum(), t)); ks.append(r.k[r.converged]); ps.append(r.p[r.converged])
        ns.append(n[r.converged])
    return [np.concatenate(a) for a in (tix, ks, ps, ns)]


def test_make_orbits_is_make_orbit_bit_for_bit():
    from pybill.orbits.periodic import make_orbit, make_orbits
    tabs = [squash(0.1, 4.0), squash(0.5, 6.5), squash(0.9, 13.0)]
    tix, k, p, n = _refined(tabs)
    assert k.size > 20 and np.unique(n).size > 3
    got = make_orbits(tabs, tix, k, p, n)
    for o, t, a, b, q in zip(got, tix, k, p, n):
        r = make_orbit(tabs[t], float(a), float(b), int(q))
        assert (o.period, o.code, o.kind) == (r.period, r.code, r.kind)
        assert (o.trace, o.residual, o.joint_distance, o.lyapunov) == (r.trace, r.residual, r.joint_distance, r.lyapunov)
        np.testing.assert_array_equal(o.points, r.points)
        np.testing.assert_array_equal(o.monodromy, r.monodromy)


def test_reference_newton_of_a_batch_is_newton_multi_per_table():
    from pybill.orbits.newton_multi import newton_multi
    from pybill.scans.islands import reference_newton
    tabs = [squash(0.1, 4.0), squash(0.6, 1.6)]
    rng = np.random.default_rng(5)
    tix = np.repeat([0, 1], 30)
    k = rng.random(60) * np.array([t.perimeter for t in tabs])[tix]
    p = rng.uniform(-0.9, 0.9, 60)
    n = rng.integers(1, 7, 60)
    rk, rp, conv = reference_newton(tabs, tix, k, p, n, max_iter=12)
    assert conv.sum() > 10
    for t, tab in enumerate(tabs):
        sel = tix == t
        r = newton_multi(tab, k[sel], p[sel], n[sel], max_iter=12)
        np.testing.assert_array_equal(rk[sel], r.k)
        np.testing.assert_array_equal(rp[sel], r.p)
        np.testing.assert_array_equal(conv[sel], r.converged)
