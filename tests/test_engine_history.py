"""The lazy history of Population (gather copies no history; history()
composes the gather indices): bit-for-bit equal to a numpy emulation of the
eager semantics (every gather copies every walker's history column)."""
import warnings

import numpy as np
import pytest

from pybill.dynamics import random_phase_points
from pybill.engine import Engine, Population
from pybill.geometry import squash


@pytest.fixture(scope="module")
def eng():
    return Engine()


T = squash(0.6, 1.6)


class Eager:
    """Reference: a history-free population advanced one collision at a
    time; the points are read back after every collision and the history
    ring is kept on the host, copied column-wise at every gather."""

    def __init__(self, eng, k, p, H, every, **kw):
        self.pop = Population(eng, T, k, p, **kw)
        self.H, self.every = H, every
        self.rows = []  # list of (k, p) rows, oldest first

    def advance(self, steps):
        for _ in range(steps):
            self.pop.advance(1)
            if self.pop.step % self.every == 0:
                st = self.pop.to_host()
                self.rows = (self.rows + [(st.k, st.p)])[-self.H:]

    def gather(self, idx, ids=None):
        self.pop.gather(idx, ids=ids)
        self.rows = [(a[idx], b[idx]) for a, b in self.rows]

    def history(self):
        if not self.rows:
            return np.empty((0, self.pop.n)), np.empty((0, self.pop.n))
        return np.array([r[0] for r in self.rows]), np.array([r[1] for r in self.rows])


def same_history(lazy, ref):
    hk, hp = lazy.history()
    rk, rp = ref.history()
    assert hk.shape == rk.shape
    assert np.array_equal(hk, rk) and np.array_equal(hp, rp)
    return hk.shape[0]


def drive(eng, tau, every, H, n_blocks, sizes=None, seed=0, keyed=False):
    rng = np.random.default_rng(seed)
    n = 37
    k, p = random_phase_points(T, n, seed + 1)
    kw = dict(eps=1e-3, seed=5, tangent=False)
    lazy = Population(eng, T, k, p, history_len=H, history_every=every, **kw)
    ref = Eager(eng, k, p, H, every, **kw)
    checked = 0
    for b in range(n_blocks):
        lazy.advance(tau)
        ref.advance(tau)
        nn = n if sizes is None else int(sizes[b % len(sizes)])
        idx = rng.integers(0, n, nn)
        ids = (np.uint64(1000 * (b + 1)) + np.arange(nn, dtype=np.uint64)) if keyed else None
        lazy.gather(idx, ids=ids)
        ref.gather(idx, ids=ids)
        n = nn
        if b % 7 == 3:
            checked = max(checked, same_history(lazy, ref))
    assert np.array_equal(lazy.to_host().k, ref.pop.to_host().k)
    checked = max(checked, same_history(lazy, ref))
    # the lazy store stays bounded: at most history_len int32 maps of N slots
    assert len(lazy._lazy.maps) <= H
    assert sum(m[2].nbytes for m in lazy._lazy.maps) <= 4 * H * max(n, 37)
    return lazy, checked


@pytest.mark.parametrize("tau,every,H,blocks", [
    (1, 1, 6, 25),    # ring wraps 4 times, one row per generation
    (3, 1, 5, 12),    # several rows per generation
    (1, 3, 4, 30),    # gathers between recordings (composed maps)
    (2, 5, 3, 20),    # ditto, tau and every coprime
    (4, 2, 50, 6),    # ring never fills
])
@pytest.mark.slow
def test_lazy_history_equals_eager_copy(eng, tau, every, H, blocks):
    lazy, rows = drive(eng, tau, every, H, blocks)
    assert rows == min(H, tau * blocks // every)


def test_size_changes_and_caller_ids(eng):
    """Gathers that change N (the ring's stride changes: rebuilt in the new
    order) and gathers with caller ids, mixed with plain ones."""
    lazy, rows = drive(eng, 2, 1, 7, 15, sizes=[37, 41, 16, 16, 9, 30], keyed=True)
    assert rows == 7 and lazy.n == 16  # 15 blocks: last size sizes[14 % 6]


def test_genealogy_is_the_ancestors_orbit(eng):
    """A walker's history before its birth is its ancestors': after gathers to
    copies of walker 3 only, every column equals walker 3's own recorded
    column of the rows recorded before the gather."""
    k, p = random_phase_points(T, 16, 9)
    pop = Population(eng, T, k, p, history_len=8, eps=1e-3, seed=1)
    pop.advance(5)
    hk0, hp0 = pop.history()
    pop.gather(np.full(20, 3))
    pop.advance(2)
    hk, hp = pop.history()
    assert hk.shape == (7, 20)
    assert np.array_equal(hk[:5], np.repeat(hk0[:, 3:4], 20, axis=1))
    assert np.array_equal(hp[:5], np.repeat(hp0[:, 3:4], 20, axis=1))
    assert np.unique(hk[6]).size == 20  # clones drew their own noise


def test_snapshot_restore_through_gathers(eng):
    """A population rebuilt from (to_host, history) mid-run continues with
    the live one bit for bit, history included, through more gathers."""
    rng = np.random.default_rng(4)
    k, p = random_phase_points(T, 40, 2)
    kw = dict(eps=1e-3, seed=9, history_len=6, history_every=2)
    live = Population(eng, T, k, p, **kw)
    for _ in range(9):
        live.advance(1)
        live.gather(rng.integers(0, 40, 40))
    st = live.to_host()
    again = Population(eng, T, st.k, st.p, v=st.v, ids=st.ids, step=st.step, history=live.history(), **kw)
    for pop in (live, again):
        r = np.random.default_rng(5)
        for _ in range(5):
            pop.advance(3)
            pop.gather(r.integers(0, 40, 40))
    a, b = live.to_host(), again.to_host()
    assert np.array_equal(a.k, b.k) and np.array_equal(a.v, b.v) and np.array_equal(a.ids, b.ids)
    for x, y in zip(live.history(), again.history()):
        assert x.shape == (6, 40) and np.array_equal(x, y)


def test_kernels_fetched_once(eng):
    """No pyopencl RepeatedKernelRetrieval warning over many advance/gather
    calls and populations (kernels are fetched once per population)."""
    import pyopencl as cl
    k, p = random_phase_points(T, 24, 3)
    with warnings.catch_warnings():
        warnings.simplefilter("error", cl.RepeatedKernelRetrieval)
        for _ in range(3):
            pop = Population(eng, T, k, p, history_len=4, eps=1e-3)
            for _ in range(30):
                pop.advance(1)
                pop.gather(np.arange(24)[::-1])
            pop.history()


def test_history_of_chosen_slots_is_those_columns(eng):
    """history(slots) is history()[:, slots], through gathers (lineage traced)."""
    rng = np.random.default_rng(6)
    k, p = random_phase_points(T, 30, 4)
    pop = Population(eng, T, k, p, history_len=5, eps=1e-3, seed=2)
    slots = np.array([0, 3, 3, 17, 29])
    for i in range(4):
        pop.advance(2)
        pop.gather(rng.integers(0, 30, 30))
        full, part = pop.history(), pop.history(slots)
        for a, b in zip(full, part):
            assert b.shape == (min(2 * i + 2, 5), 5) and np.array_equal(a[:, slots], b)


def test_history_by_slot(eng):
    """history_trace=False: column i holds what slot i recorded, whoever was
    there (a numpy emulation: the points read after every collision, in
    slot order, never permuted), after every advance."""
    rng = np.random.default_rng(7)
    k, p = random_phase_points(T, 25, 5)
    kw = dict(eps=1e-3, seed=3, tangent=True)
    slot = Population(eng, T, k, p, history_len=6, history_trace=False, **kw)
    ref = Population(eng, T, k, p, **kw)
    slots = np.array([1, 2, 8, 24])
    rows = []
    for b in range(7):
        for _ in range(2):
            ref.advance(1)
            st = ref.to_host()
            rows.append((st.k, st.p))
        slot.advance(2)
        tk, tp = slot.history(slots)
        assert tk.shape == (min(len(rows), 6), 4)
        assert np.array_equal(tk, np.array([r[0][slots] for r in rows[-6:]]))
        assert np.array_equal(tp, np.array([r[1][slots] for r in rows[-6:]]))
        idx = np.sort(rng.integers(0, 25, 25))
        slot.gather(idx)
        ref.gather(idx)
    hk, hp = slot.history()
    assert hk.shape == (6, 25) and slot._lazy.maps == []
    assert np.array_equal(hk, np.array([r[0] for r in rows[-6:]]))
    assert np.array_equal(hp, np.array([r[1] for r in rows[-6:]]))
    assert np.array_equal(slot.to_host().k, ref.to_host().k)


def test_gather_large_unpadded_index_path(eng):
    """N >= 65536 and a multiple of the vector width: the indices go to the
    device straight from the caller's array; the result is old[idx], twice
    in a row (the index buffer is reused)."""
    n = 65536
    k, p = random_phase_points(T, n, 11)
    pop = Population(eng, T, k, p, eps=1e-3, seed=4, history_len=2, history_trace=False)
    rng = np.random.default_rng(12)
    for _ in range(2):
        pop.advance(1)
        old = pop.to_host()
        idx = np.sort(rng.integers(0, n, n))
        pop.gather(idx)
        new = pop.to_host()
        assert np.array_equal(new.k, old.k[idx]) and np.array_equal(new.v, old.v[idx])
        assert np.array_equal(new.ids, old.ids.max() + 1 + np.arange(n, dtype=np.uint64))


def test_advance_into_a_given_buffer(eng):
    """advance(steps, out=buf) writes the same log-stretch into buf (padded
    or not) as advance(steps) returns; a wrong buffer is refused."""
    for n in (64, 61):
        k, p = random_phase_points(T, n, 13)
        a = Population(eng, T, k, p, eps=1e-3, seed=6)
        b = Population(eng, T, k, p, eps=1e-3, seed=6)
        buf = np.empty(n)
        for _ in range(3):
            ra, rb = a.advance(3), b.advance(3, out=buf)
            assert rb is buf and np.array_equal(ra, buf)
        with pytest.raises(ValueError, match="out must be"):
            a.advance(1, out=np.empty(n, np.float32))


@pytest.mark.parametrize("n", [61, 64])
@pytest.mark.parametrize("keyed", [False, True])
def test_gather_fused_into_advance_is_exact(eng, n, keyed, monkeypatch):
    """A gather's copy runs inside the next advance launch (PYB_GATHER);
    the walkers, ids, log-stretch and history equal those of the gather
    kernel followed by a plain advance (forced by reading the walkers
    between the two), bit for bit, also when the advance is split into
    several launches (the copy only in the first)."""
    import pybill.engine.population as popmod
    k, p = random_phase_points(T, n, 21)
    kw = dict(eps=1e-3, seed=8, history_len=3, history_trace=False)
    fused, plain = Population(eng, T, k, p, **kw), Population(eng, T, k, p, **kw)
    rng = np.random.default_rng(22)
    for block in range(4):
        if block == 3:  # three launches of 2 collisions for this advance
            monkeypatch.setattr(popmod, "MAX_WORK_PER_LAUNCH", 2 * fused._npad)
        a, b = fused.advance(5), plain.advance(5)
        assert np.array_equal(a, b)
        idx = np.sort(rng.integers(0, n, n))
        ids = (np.uint64(7 << 32) + np.uint64(block * n) + np.arange(n, dtype=np.uint64)) if keyed else None
        fused.gather(idx, ids=ids, check=False)
        plain.gather(idx, ids=ids)
        plain.to_host()  # (runs the pending copy with the gather kernel)
        assert fused._pending is not None and plain._pending is None
    fused.advance(2), plain.advance(2)
    sf, sp = fused.to_host(), plain.to_host()
    for name in ("k", "p", "v", "ids", "table_index"):
        assert np.array_equal(getattr(sf, name), getattr(sp, name)), name
    for x, y in zip(fused.history(), plain.history()):
        assert np.array_equal(x, y)


@pytest.mark.parametrize("n", [61, 200])
def test_history_of_recorded_slots_only(eng, n):
    """history_slots: the ring records only those slots; their history
    after every advance, and every walker, equal those of a population recording
    all slots, bit for bit, through fused gathers; other slots and a size
    change are refused."""
    k, p = random_phase_points(T, n, 31)
    slots = np.array([0, 5, 17, n - 1])
    kw = dict(eps=1e-3, seed=9, history_len=4, history_trace=False)
    part = Population(eng, T, k, p, history_slots=slots, **kw)
    full = Population(eng, T, k, p, **kw)
    rng = np.random.default_rng(32)
    for _ in range(3):
        part.advance(3), full.advance(3)
        for x, y in zip(part.history(slots), full.history(slots)):
            assert np.array_equal(x, y)
        idx = np.sort(rng.integers(0, n, n))
        part.gather(idx), full.gather(idx)
    part.advance(2), full.advance(2)
    for x, y in zip(part.history(slots), full.history(slots)):
        assert np.array_equal(x, y) and x.shape == (4, slots.size)
    assert np.array_equal(part.to_host().k, full.to_host().k)
    with pytest.raises(ValueError, match="history_slots"):
        part.history(np.array([1]))
    with pytest.raises(ValueError, match="keeps its size"):
        part.gather(np.arange(n - 1))
    with pytest.raises(ValueError, match="history_trace=False"):
        Population(eng, T, k, p, history_len=2, history_slots=slots)
