"""LWD on the device (pybill.lwd.device, kernels/lwd.cl): the
weights, the block-by-block path and whole blocks per launch give the
numbers of the numpy resampler, bit for bit.

- ``wexp`` (pybill.lwd.weights) equals the OpenCL ``pyb_wexp`` and
  ``pyb_wexp8`` bit for bit over the whole range, and numpy's exp to 1 ulp;
- the device's weights and square sums equal ``numpy_weights``, so the
  Resampler's indices are the same with either;
- whole blocks per launch equal the block-by-block run (records, walkers,
  tangent vectors, ids, history, ancestry, Lambda): one table and keyed
  batches, alpha < 0, > 0 and 0, tau 1 and 3, group sizes that are not a
  multiple of the lane width and groups larger than one round of a work
  group, a test map.
"""
import numpy as np
import pytest

import pybill.lwd.driver as driver
from pybill.engine import TestMap
from pybill.geometry import squash
from pybill.lwd import LWD, Groups, Resampler
from pybill.lwd.keys import GroupUniforms, block_uniforms, group_words
from pybill.lwd.resample import fixed_point_bits, numpy_weights, square_sums
from pybill.lwd.weights import wexp
from population_kit import engine

RESULT_KEYS = ("Lambda", "log_mean_w", "ess", "ancestors", "k", "p", "v", "table_index", "history_k", "history_p")


def _inputs():
    rng = np.random.default_rng(0)
    return np.concatenate([-rng.exponential(1.0, 40_000), -rng.exponential(300.0, 4000), -rng.random(4000) * 1e-9,
                           [0.0, -0.0, -700.0, -700.0000001, -745.2, -1e300, -5e-324, -1e-300]])


def test_wexp_is_exp_to_one_ulp():
    d = _inputs()
    w = wexp(d)
    ok = d >= -700.0
    ref = np.exp(d[ok])
    assert np.max(np.abs(w[ok] - ref) / ref) <= 2.3e-16
    assert np.all(w[~ok] == 0.0) and w[d == 0.0].tolist() == [1.0, 1.0]
    out = d.copy()
    assert wexp(out, out) is out and np.array_equal(out, w)  # (in place)


def test_wexp_equals_the_opencl_weights_bit_for_bit():
    import pyopencl as cl
    from pybill.engine.programs import kernel_dir
    eng = engine()
    src = """#include "pyb_weights.h"
    __kernel void s(__global const double *d, __global double *w) { int i = get_global_id(0); w[i] = pyb_wexp(d[i]); }
    __kernel void v(__global const double *d, __global double *w) {
        int i = get_global_id(0); vstore8(pyb_wexp8(vload8(i, d)), i, w); }"""
    prg = cl.Program(eng.context, src).build(options=[f"-I{kernel_dir()}"])
    d = _inputs()
    d = d[: d.size // 8 * 8]
    ref = wexp(d)
    mf = cl.mem_flags
    db = cl.Buffer(eng.context, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=d)
    wb = cl.Buffer(eng.context, mf.READ_WRITE, d.nbytes)
    for name, size in (("s", d.size), ("v", d.size // 8)):
        cl.Kernel(prg, name)(eng.queue, (size,), None, db, wb)
        w = np.empty_like(d)
        cl.enqueue_copy(eng.queue, w, wb)
        assert np.array_equal(w.view(np.int64), ref.view(np.int64)), name


@pytest.mark.parametrize("G, n", [(1, 1000), (1, 70_001), (3, 37)])
def test_device_weights_equal_numpy_weights(G, n):
    from pybill.engine import Population
    from pybill.lwd.device import LWDKernels
    eng = engine()
    t = squash(0.6, 1.6)
    rng = np.random.default_rng(n)
    N = G * n
    pop = Population(eng, [t] * G, rng.random(N) * t.perimeter, rng.uniform(-1, 1, N), eps=1e-3, seed=2,
                     table_index=np.repeat(np.arange(G), n).astype(np.int32))
    A = pop.advance(3)
    alpha = np.linspace(-2.0, 1.5, G)
    x = (A.reshape(G, n) * alpha[:, None])
    mx = x.max(axis=1)
    kern = LWDKernels(pop, G, n)
    w, Q = kern.weights(alpha, mx)
    wn, Qn = numpy_weights(x, mx)
    assert np.array_equal(w.reshape(G, n), wn) and np.array_equal(Q, Qn)
    assert np.array_equal(Q, square_sums(wn, fixed_point_bits(n)))
    r_dev = Resampler(Groups(np.full(G, n)))(x.ravel(), GroupUniforms(1, group_words(None, G), [n] * G, 5),
                                             weights=lambda m: kern.weights(alpha, m))
    r_np = Resampler(Groups(np.full(G, n)))(x.ravel(), GroupUniforms(1, group_words(None, G), [n] * G, 5))
    assert np.array_equal(r_dev.indices, r_np.indices) and r_dev.identity == r_np.identity
    assert r_dev.log_mean_w.tobytes() == r_np.log_mean_w.tobytes() and r_dev.ess.tobytes() == r_np.ess.tobytes()


def test_the_parents_can_stay_on_the_device():
    """resample_one(read_parents=False) gives the same block with the
    parents left on the device; a gather from the device's parents alone
    (indices None) gives the walkers and the sampled slots' history of the
    gather from host indices (the history is kept by slot: no parents
    needed for it)."""
    from pybill.engine import Population
    from pybill.lwd.device import LWDKernels
    eng = engine()
    t = squash(0.6, 1.6)
    rng = np.random.default_rng(3)
    n = 4096
    slots = np.array([0, 5, 77, 4095])
    pops = [Population(eng, t, rng.random(n) * t.perimeter if i == 0 else k0, rng.uniform(-1, 1, n) if i == 0 else p0,
                       eps=1e-3, seed=2, history_len=3, history_trace=False, history_slots=slots)
            for i, (k0, p0) in enumerate([(None, None)])]
    st = pops[0].to_host()
    pops.append(Population(eng, t, st.k, st.p, eps=1e-3, seed=2, history_len=3, history_trace=False,
                           history_slots=slots))
    out = []
    for i, pop in enumerate(pops):
        pop.advance(2, read=False)
        kern = LWDKernels(pop, 1, n)
        r = kern.resample_one(-2.0, 0.37, read_parents=(i == 0))
        assert r[4] is False
        if i == 0:
            full = r[5].copy()
            pop.gather(full, check=False, device_indices=kern.src)
        else:
            assert r[5] is None
            pop.gather(None, device_indices=kern.src)
        pop.advance(2)
        out.append((pop.to_host(), pop.history(slots)))
    a, b = out
    assert a[0].k.tobytes() == b[0].k.tobytes() and np.array_equal(a[0].ids, b[0].ids)
    assert a[1][0].tobytes() == b[1][0].tobytes() and a[1][1].tobytes() == b[1][1].tobytes()


def test_block_uniforms_are_the_group_uniforms():
    words = group_words([5, 9, 11], 3)
    U = block_uniforms(7, words, 40, 25)
    ref = np.array([GroupUniforms(7, words, [1, 1, 1], 40 + j).random(3) for j in range(25)])
    assert U.shape == (25, 3) and np.array_equal(U, ref)


def _both(monkeypatch, system, alpha, blocks, **kw):
    """(whole blocks per launch, block by block) Results of one run."""
    kw.setdefault("engine", engine())
    run = LWD(system, alpha, **kw)
    a = run.run(blocks, progress=False)
    assert run.stepper.name == "device-blocks"  # (the device path ran)
    monkeypatch.setattr(driver, "DEVICE_BLOCKS_MAX_WALKERS", 0)
    host = LWD(system, alpha, **kw)
    b = host.run(blocks, progress=False)
    assert host.stepper.name == "host-resampling"
    monkeypatch.setattr(driver, "DEVICE_RESAMPLING_MIN_WALKERS", 0)  # (block by block, weights on the device)
    c = LWD(system, alpha, **kw).run(blocks, progress=False)
    monkeypatch.undo()
    _same(b, c)
    return a, b


def _same(a, b):
    for key in RESULT_KEYS:
        x, y = np.asarray(getattr(a, key)), np.asarray(getattr(b, key))
        assert x.shape == y.shape and x.tobytes() == y.tobytes(), key


@pytest.mark.slow
@pytest.mark.parametrize("alpha, tau, n", [(-1.0, 1, 300), (1.0, 3, 37), (-2.0, 2, 3001)])
def test_whole_blocks_equal_block_by_block(monkeypatch, alpha, tau, n):
    a, b = _both(monkeypatch, squash(0.6, 1.6), alpha, 40, n_walkers=n, tau=tau, seed=11, history_len=20)
    _same(a, b)
    assert a.ancestors[0] < n and np.any(a.ess < n)  # (walkers were cloned)


def test_whole_blocks_record_the_sampled_slots_through_the_map(monkeypatch):
    """A sample of the slots recorded (history_walkers < n): lwd_blocks
    stores them through the population's slot -> column map, as the advance
    kernel of the block-by-block path does: the same history, bit for bit."""
    a, b = _both(monkeypatch, squash(0.6, 1.6), -1.0, 20, n_walkers=300, tau=2, seed=12, history_len=15,
                 history_walkers=41)
    _same(a, b)
    assert a.history_k.shape == (15, 41) and np.array_equal(a.history_slots, b.history_slots)
    assert a.ancestors[0] < 300  # (walkers were cloned)


def test_whole_blocks_alpha_zero_is_the_identity(monkeypatch):
    a, b = _both(monkeypatch, squash(0.4, 8.7), 0.0, 25, n_walkers=64, seed=2, history_len=5)
    _same(a, b)
    assert a.Lambda[0] == 0.0 and np.all(a.ess == 64) and a.ancestors[0] == 64


@pytest.mark.slow
def test_whole_blocks_keyed_batch_equal_block_by_block(monkeypatch):
    from pybill.lwd.keys import table_key
    pairs = [(0.6, 1.6), (0.4, 8.7), (0.9, 3.0)]
    tabs = [squash(b, c) for b, c in pairs]
    keys = [table_key(b, c, 3) for b, c in pairs]
    a, b = _both(monkeypatch, tabs, np.array([-1.0, 0.0, 1.0]), 30, n_walkers=50, tau=2, seed=3,
                 history_len=10, group_keys=keys)
    _same(a, b)
    assert a.Lambda[1] == 0.0 and a.Lambda[0] < 0 < a.Lambda[2]


@pytest.mark.slow
def test_whole_blocks_on_a_test_map(monkeypatch):
    a, b = _both(monkeypatch, TestMap("baker", p=0.3), 1.0, 30, n_walkers=128, eps=0.05, seed=1, history_len=4)
    _same(a, b)
    assert abs(a.Lambda[0] - np.log(2.0)) < 0.05  # baker map, alpha = 1: log 2 exactly


@pytest.mark.slow
def test_checkpoints_end_the_launches(tmp_path, monkeypatch):
    """checkpoint_every cuts the launches, so the checkpoints fall on the
    same blocks as block by block and a resumed run is the same run."""
    from pybill.lwd import NpzBackend
    kw = dict(n_walkers=80, tau=1, seed=5, history_len=6, engine=engine(), warmup=3)
    ref = LWD(squash(0.6, 1.6), -1.0, **kw).run(47, progress=False)
    path = tmp_path / "r.npz"
    part = LWD(squash(0.6, 1.6), -1.0, backend=NpzBackend(path), checkpoint_every=10, **kw)
    it = part.sample(47)
    for _ in range(23):
        next(it)  # (the launch of blocks 21-30 has run: its States come one by one)
    assert part._block == 30 and part._ck_block == 30
    again = LWD(squash(0.6, 1.6), -1.0, backend=NpzBackend(path), resume=True, **kw)
    _same(again.run(17, progress=False), ref)


@pytest.mark.slow
def test_resampling_on_the_device_equals_numpy(monkeypatch, tmp_path):
    """A run of one large table resamples on the device (extremes, weights,
    the scan of the fixed-point weights, floors, parents, ancestry:
    LWDKernels.resample_one); with DEVICE_RESAMPLING off the numpy resampler
    does it: the same bits, snapshot and resume included (many chunks of the
    scan, groups not a multiple of the chunk)."""
    from pybill.lwd import NpzBackend
    monkeypatch.setattr(driver, "DEVICE_RESAMPLING_MIN_WALKERS", 0)  # (this small run too)
    n = 3 * 4096 + 1000  # (> DEVICE_BLOCKS_MAX_WALKERS: block by block)
    kw = dict(n_walkers=n, tau=2, seed=9, history_len=20, history_walkers=500, engine=engine(), warmup=2)
    dev = LWD(squash(0.6, 1.6), -1.0, backend=NpzBackend(tmp_path / "a.npz"), checkpoint_every=7, **kw)
    a = dev.run(15, progress=False)
    assert dev.stepper.name == "device-resampling" and dev.ancestry.on_device  # (the device resampled)
    monkeypatch.setattr(driver, "DEVICE_RESAMPLING", False)
    b = LWD(squash(0.6, 1.6), -1.0, **kw).run(15, progress=False)
    _same(a, b)
    with np.load(tmp_path / "a.npz") as z:
        anc_dev = z["ancestor"]
    host = LWD(squash(0.6, 1.6), -1.0, **kw)
    host.run(15, progress=False)
    assert np.array_equal(anc_dev, host.snapshot()["ancestor"])
    monkeypatch.setattr(driver, "DEVICE_RESAMPLING", True)
    again = LWD(squash(0.6, 1.6), -1.0, backend=NpzBackend(tmp_path / "a.npz"), resume=True, **kw)
    assert again._block == 15
    _same(again.run(6, progress=False), LWD(squash(0.6, 1.6), -1.0, **kw).run(21, progress=False))


@pytest.mark.slow
def test_whole_blocks_of_groups_above_two_to_the_sixteen(monkeypatch):
    """Whole blocks on the device have no 65,536-walker limit: a group of
    70,001 walkers (its work group's scan over ranges of ~270 walkers) gives
    the block-by-block numbers, device and host resampling alike."""
    monkeypatch.setattr(driver, "DEVICE_BLOCKS_MAX_WALKERS", 80_000)
    monkeypatch.setattr(driver, "DEVICE_BLOCKS_WORK", 1 << 18)  # (several launches)
    a, b = _both(monkeypatch, squash(0.6, 1.6), -1.5, 6, n_walkers=70_001, tau=1, seed=8, history_len=3,
                 history_walkers="all")
    _same(a, b)
    assert a.ancestors[0] < 70_001 and np.all(a.ess < 70_001)


def test_switching_the_resampling_between_blocks_keeps_the_run(monkeypatch):
    """Blocks resampled on the device, then on the host, then on the device
    again (DEVICE_RESAMPLING switched between sample() calls): the same run
    as all on the host; the ancestry follows."""
    monkeypatch.setattr(driver, "DEVICE_RESAMPLING_MIN_WALKERS", 0)
    kw = dict(n_walkers=9000, tau=1, seed=4, history_len=5, engine=engine(), warmup=1)
    mixed = LWD(squash(0.6, 1.6), -1.0, **kw)
    for on, nb in ((True, 4), (False, 4), (True, 4)):
        monkeypatch.setattr(driver, "DEVICE_RESAMPLING", on)
        for _ in mixed.sample(nb):
            pass
    a = mixed.result()
    monkeypatch.setattr(driver, "DEVICE_RESAMPLING", False)
    b = LWD(squash(0.6, 1.6), -1.0, **kw).run(12, progress=False)
    _same(a, b)
    host = LWD(squash(0.6, 1.6), -1.0, **kw)
    host.run(12, progress=False)
    assert np.array_equal(mixed.snapshot()["ancestor"], host.snapshot()["ancestor"])


def _snap_same(a, b):
    sa, sb = a.snapshot(), b.snapshot()
    for key in ("k", "p", "v", "ids", "ancestor", "history_k", "history_p", "step", "block"):
        assert np.asarray(sa[key]).tobytes() == np.asarray(sb[key]).tobytes(), key


@pytest.mark.parametrize("first, then", [("device-resampling", "host-resampling"),
                                         ("device-blocks", "host-resampling")])
def test_the_strategy_changes_at_a_resume_and_the_run_does_not(monkeypatch, tmp_path, first, then):
    """A run checkpointed under one strategy and resumed under another
    (forced), then under the first again: the same parents (walkers, ids,
    ancestors), records and history as the run made under the host
    strategy alone, bit for bit, snapshot and resume included."""
    from pybill.lwd import NpzBackend
    n = 9000 if first == "device-resampling" else 300
    monkeypatch.setattr(driver, "DEVICE_RESAMPLING_MIN_WALKERS", 0 if first == "device-resampling" else 1 << 40)
    kw = dict(n_walkers=n, tau=1, seed=6, history_len=5, engine=engine(), warmup=1,
              history_walkers=200 if first == "device-resampling" else "all")  # (whole blocks: every slot)
    path = tmp_path / "s.npz"

    def force(strategy):
        monkeypatch.setattr(driver, "DEVICE_RESAMPLING", strategy == "device-resampling")
        monkeypatch.setattr(driver, "DEVICE_BLOCKS_MAX_WALKERS", 8192 if strategy == "device-blocks" else 0)

    runs, total = [], 0
    for strategy, blocks in ((first, 5), (then, 4), (first, 3)):
        force(strategy)
        run = LWD(squash(0.6, 1.6), -1.0, backend=NpzBackend(path), resume=bool(runs), **kw)
        run.run(blocks, progress=False)
        total += blocks
        assert run.stepper.name == strategy and int(run.snapshot()["block"]) == total
        runs.append(run)
    force("host-resampling")
    ref = LWD(squash(0.6, 1.6), -1.0, **kw)
    b = ref.run(12, progress=False)
    assert ref.stepper.name == "host-resampling"
    _same(runs[-1].result(), b)
    _snap_same(runs[-1], ref)
    assert b.ancestors[0] < n  # (walkers were cloned)


def test_on_a_gpu_one_table_spreads_over_work_groups_with_the_same_numbers(monkeypatch):
    """On a GPU, one table of more walkers than one work group should hold
    goes block by block with the resampling on the device (many work
    groups) instead of whole blocks in one work group: the same bits as the
    CPU's choice (whole blocks), ancestry included."""
    from pybill.lwd import steppers
    kw = dict(n_walkers=3000, tau=5, seed=4, history_len=10, history_walkers=200, engine=engine(), warmup=1)
    cpu = LWD(squash(0.6, 1.6), -1.0, **kw)
    a = cpu.run(12, progress=False)
    assert cpu.stepper.name == "device-blocks"
    monkeypatch.setattr(steppers, "on_gpu", lambda pop: True)
    gpu = LWD(squash(0.6, 1.6), -1.0, **kw)
    b = gpu.run(12, progress=False)
    assert gpu.stepper.name == "device-resampling"
    _same(a, b)
    small = LWD(squash(0.6, 1.6), -1.0, **dict(kw, n_walkers=500))
    small.run(2, progress=False)
    assert small.stepper.name == "device-blocks"  # (one work group is enough)


def test_whole_blocks_do_not_depend_on_the_work_group(monkeypatch):
    """The CPU work group of lwd_blocks (CPU_LOCAL work items, each running
    several chunks of walkers) and one work item per chunk give the same
    run bit for bit (a keyed batch, 1000 walkers: 125 chunks)."""
    import pybill.lwd.device as device
    from pybill.lwd.keys import table_key
    pairs = [(0.6, 1.6), (0.1, 6.0)]
    kw = dict(engine=engine(), n_walkers=1000, tau=10, seed=1, history_len=0,
              group_keys=[table_key(b, c, 1) for b, c in pairs])
    tabs = [squash(b, c) for b, c in pairs]
    seen = []
    real = device.LWDKernels.blocks

    def spy(self, *a, **k):
        seen.append(device.CPU_LOCAL)
        return real(self, *a, **k)

    monkeypatch.setattr(device.LWDKernels, "blocks", spy)
    runs = []
    for cap in (4, device.MAX_LOCAL):
        monkeypatch.setattr(device, "CPU_LOCAL", cap)
        runs.append(LWD(tabs, -1.0, **kw).run(8, progress=False))
    assert seen and set(seen) == {4, device.MAX_LOCAL}
    _same(*runs)
    assert runs[0].ancestors[0] < 1000  # (walkers were cloned)
