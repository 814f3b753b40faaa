"""The sampled history of ``Population(history_slots=...)``: the advance
kernel stores the S sampled slots through a slot -> column map into a ring
of S columns. The walkers are those of a population recording every slot,
and the history equals what that population records at the sampled slots,
bit for bit: on one table, several tables, mixed tables, a test map, in
float32, without tangents, across gathers (fused into the next advance, run
at once, with fresh or keyed ids), split launches and a resume from a
snapshot."""
import numpy as np
import pytest

from pybill.dynamics import random_phase_points
from pybill.engine import Engine, Population, TestMap
from pybill.engine import population as population_mod
from pybill.engine.selftest import mixed_inputs
from pybill.geometry import squash


@pytest.fixture(scope="module")
def eng():
    return Engine()


def _inputs(case, n):
    """(system, k, p, table_index) of a named case, n walkers."""
    if case == "mixed":
        ts, tix, k, p = mixed_inputs(n)
        return ts, k, p, tix.astype(np.int32)
    if case == "baker":
        rng = np.random.default_rng(3)
        return TestMap("baker", p=0.3), rng.random(n), rng.random(n), None
    t = {"squash": squash(0.6, 1.6), "squash2": squash(0.4, 8.59)}[case]
    k, p = random_phase_points(t, n, 11)
    return t, k, p, None


def _pair(eng, case, n, slots, **kw):
    system, k, p, tix = _inputs(case, n)
    kw = dict(eps=1e-3, seed=9, history_len=4, history_trace=False, table_index=tix) | kw
    return (Population(eng, system, k, p, history_slots=slots, **kw),
            Population(eng, system, k, p, **kw))


def _same_walkers(part, full, slots):
    """The population recording the sampled slots = the one recording every
    slot (tangent vectors: only where they are evolved)."""
    a, b = part.to_host(), full.to_host()
    for name in ("k", "p", "ids", "table_index") + (("v",) if part.tangent else ()):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name


@pytest.mark.slow
@pytest.mark.parametrize("case", ["squash", "squash2", "mixed", "baker"])
def test_sampled_slots_equal_the_full_history(eng, case):
    n = 203  # (not a multiple of the width: padding slots in both populations)
    slots = np.array([0, 7, 8, 50, 101, 150, n - 1])
    part, full = _pair(eng, case, n, slots)
    rng = np.random.default_rng(5)
    for block in range(5):
        part.advance(3), full.advance(3)
        for x, y in zip(part.history(slots), full.history(slots)):
            assert x.shape == (min(3 * block + 3, 4), slots.size) and np.array_equal(x, y)
        idx = np.sort(rng.integers(0, n, n))
        ids = (np.uint64(5 << 32) + np.uint64(block * n) + np.arange(n, dtype=np.uint64)) if block % 2 else None
        part.gather(idx, ids=ids, check=False), full.gather(idx, ids=ids)
        if block == 3:  # (the gather run now, not fused)
            part.to_host()
        else:
            assert part._pending is not None
    part.advance(2), full.advance(2)
    _same_walkers(part, full, slots)
    for x, y in zip(part.history(slots), full.history(slots)):
        assert x.shape == (4, slots.size) and np.array_equal(x, y)
    # a subset, in another order: the ring's columns of those slots
    sub = np.array([150, 0, 8])
    for x, y in zip(part.history(sub), full.history(sub)):
        assert np.array_equal(x, y)
    # the recorded points are the walkers' states: the last row is now
    st = full.to_host()
    assert np.array_equal(part.history(slots)[0][-1], st.k[slots])


def test_no_ring_of_all_slots(eng):
    """The ring has S columns (padded to the width), not N: O(S m) memory;
    the map sends slot history_slots[j] to column j, every other slot to -1;
    all slots: the identity."""
    import pyopencl as cl
    n = 1000
    slots = np.arange(0, n, 97)
    part, full = _pair(eng, "squash", n, slots, history_len=10)
    assert part._defines["PYB_HISTORY"] == 1 and full._defines["PYB_HISTORY"] == 1
    item = eng.dtype.itemsize
    S = part.padded_size(slots.size)
    assert part._hist["hk"].size == 10 * S * item and full._hist["hk"].size == 10 * full._npad * item
    for pop, want in ((part, np.full(part.padded_n, -1)), (full, np.arange(full.padded_n))):
        if pop is part:
            want[slots] = np.arange(slots.size)
        got = np.empty(pop.padded_n, np.int32)
        cl.enqueue_copy(eng.queue, got, pop.history_ring()[0]["hcol"])
        assert np.array_equal(got, want)


@pytest.mark.parametrize("every", [1, 3])
def test_split_launches_and_history_every(eng, monkeypatch, every):
    """advance split into several launches (MAX_WORK_PER_LAUNCH); recording
    every 3rd collision."""
    monkeypatch.setattr(population_mod, "MAX_WORK_PER_LAUNCH", 4 * 208)  # (4 steps per launch)
    n = 203
    slots = np.array([3, 4, 5, 199])
    part, full = _pair(eng, "squash2", n, slots, history_len=5, history_every=every)
    rng = np.random.default_rng(8)
    for _ in range(3):
        part.advance(11), full.advance(11)
        idx = rng.integers(0, n, n)
        part.gather(idx), full.gather(idx)
    part.advance(7), full.advance(7)
    _same_walkers(part, full, slots)
    for x, y in zip(part.history(slots), full.history(slots)):
        assert x.shape == (5, slots.size) and np.array_equal(x, y)


@pytest.mark.slow
@pytest.mark.parametrize("kw", [dict(tangent=False), dict(eps=0.0)], ids=["no-tangent", "no-noise"])
def test_without_tangent_or_noise(eng, kw):
    n = 64
    slots = np.array([1, 2, 63])
    part, full = _pair(eng, "squash", n, slots, **kw)
    for _ in range(2):
        part.advance(5), full.advance(5)
        part.gather(np.arange(n)[::-1]), full.gather(np.arange(n)[::-1])
    part.advance(1), full.advance(1)
    _same_walkers(part, full, slots)
    for x, y in zip(part.history(slots), full.history(slots)):
        assert np.array_equal(x, y)


@pytest.mark.slow
def test_float32(eng):
    """The float32 build: the sampled slots equal the float32 population
    recording every slot (and that one is validated against double elsewhere)."""
    e32 = Engine(precision="single")
    n = 100
    t = squash(0.6, 1.6)
    k, p = random_phase_points(t, n, 2)
    p = np.clip(p, -0.95, 0.95)
    slots = np.array([0, 33, 99])
    kw = dict(eps=1e-3, seed=4, history_len=3, history_trace=False)
    part = Population(e32, t, k, p, history_slots=slots, **kw)
    full = Population(e32, t, k, p, **kw)
    for _ in range(3):
        part.advance(4), full.advance(4)
        idx = np.repeat(np.arange(0, n, 2), 2)
        part.gather(idx), full.gather(idx)
    part.advance(2), full.advance(2)
    _same_walkers(part, full, slots)
    for x, y in zip(part.history(slots), full.history(slots)):
        assert np.array_equal(x, y)


def test_resume_from_snapshot(eng):
    """A population rebuilt from a snapshot (k, p, v, ids, step, history of
    the sampled slots) continues bit for bit like the uninterrupted one."""
    n = 120
    slots = np.array([2, 40, 41, 119])
    t = squash(0.6, 1.6)
    k, p = random_phase_points(t, n, 6)
    kw = dict(eps=1e-3, seed=12, history_len=6, history_trace=False, history_slots=slots)
    a = Population(eng, t, k, p, **kw)
    rng = np.random.default_rng(1)
    for _ in range(2):
        a.advance(2)
        a.gather(rng.integers(0, n, n))
    a.advance(1)  # (5 collisions: 5 of the 6 rows recorded)
    st = a.to_host()
    hk, hp = a.history(slots)
    assert hk.shape == (5, slots.size)
    full_k, full_p = np.zeros((5, n)), np.zeros((5, n))  # (other slots: never read)
    full_k[:, slots], full_p[:, slots] = hk, hp
    b = Population(eng, t, st.k, st.p, v=st.v, ids=st.ids, step=st.step, history=(full_k, full_p), **kw)
    for x, y in zip(b.history(slots), (hk, hp)):
        assert np.array_equal(x, y)
    idx = rng.integers(0, n, n)
    for pop in (a, b):
        pop.advance(3)
        pop.gather(idx)
        pop.advance(2)
    _same_walkers(b, a, slots)
    for x, y in zip(a.history(slots), b.history(slots)):
        assert x.shape == (6, slots.size) and np.array_equal(x, y)


def test_subset_and_errors(eng):
    n = 80
    slots = np.array([5, 10, 20, 70])
    part, full = _pair(eng, "squash", n, slots)
    sub = np.array([70, 10])
    part.advance(6), full.advance(6)
    for x, y in zip(part.history(sub), full.history(sub)):
        assert x.shape == (4, 2) and np.array_equal(x, y)
    with pytest.raises(ValueError, match="history_slots"):
        part.history(np.array([5, 6]))


def test_advances_that_record_nothing(eng):
    """history_every = 4, advances of 3: some record no row; the rows of
    the others are the full population's."""
    n = 90
    slots = np.array([0, 44, 89])
    part, full = _pair(eng, "squash", n, slots, history_len=3, history_every=4)
    rng = np.random.default_rng(2)
    for _ in range(6):
        part.advance(3), full.advance(3)
        for x, y in zip(part.history(slots), full.history(slots)):
            assert np.array_equal(x, y)
        idx = rng.integers(0, n, n)
        part.gather(idx), full.gather(idx)
    part.advance(4), full.advance(4)  # (records at step 20)
    _same_walkers(part, full, slots)
    for x, y in zip(part.history(slots), full.history(slots)):
        assert x.shape == (3, slots.size) and np.array_equal(x, y)
