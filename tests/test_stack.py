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
