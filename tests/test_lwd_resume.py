"""Resume of LWD runs on the OpenCL engine (PoCL on CI):

* ``pybill lwd`` killed with SIGKILL at random moments, then --resume, gives
  bit for bit the run made in memory without any checkpoint;
* the library's resume refuses every parameter that differs, naming the
  field and both values;
* a checkpoint only reads the population (the same device population goes
  on), costs the snapshot plus 24 bytes per group and block, and a resumed
  run equals the uninterrupted one with the history in the engine's ring
  and in the host ring.
"""
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import pybill as pb
import pybill.lwd.driver as driver
from pybill.engine import Engine
from pybill.lwd import LWD, MemoryBackend, NpzBackend
from pybill.lwd.keys import table_key


@pytest.fixture(scope="module")
def eng():
    return Engine(device=None, precision="double")


T = pb.squash(0.6, 1.6)
KEYS = ("k", "p", "v", "ids", "history_k", "history_p", "history_slots")


def _plain(eng, n_blocks, **kw):
    """The reference: one in-memory run, no checkpoint at all."""
    lwd = LWD(T, kw.pop("alpha", -1.0), engine=eng, backend=MemoryBackend(), **kw)
    res = lwd.run(n_blocks, progress=False)
    res.ids = lwd.population.to_host().ids
    return res


def _same(res, z, G=1):
    """Result ``res`` against a stored file's arrays ``z``."""
    for key in KEYS:
        assert np.array_equal(getattr(res, key), z[key]), key
    for key in ("log_mean_w", "ess"):
        assert np.array_equal(getattr(res, key), z[key]), key
    assert np.array_equal(res.Lambda, z["Lambda"])
    assert np.array_equal(z["ancestors"][-1], res.ancestors)


def _load(path):
    with np.load(path) as z:
        return {k: z[k] for k in z.files}


@pytest.mark.slow
def test_kill_9_at_random_moments_then_resume_equals_a_run_without_checkpoints(eng, tmp_path):
    """SIGKILL of the CLI at random moments (mostly during checkpoint writes:
    one per collision), resume until done; the file equals the in-memory run
    bit for bit. After every kill the file is absent or a readable run."""
    out = tmp_path / "run.npz"
    N, steps = 1500, 240
    args = [sys.executable, "-m", "pybill", "lwd", "0.6", "1.6", "--alpha", "-1", "--walkers", str(N),
            "--steps", str(steps), "--tau", "1", "--seed", "7", "--history", "20", "--checkpoint", "1",
            "--quiet", "--out", str(out)]
    env = dict(os.environ, PYBILL_PROGRESS="0", MPLBACKEND="Agg")
    rng = np.random.default_rng(2026)
    kills, blocks_seen, stale = 0, [], 0
    for attempt in range(12):
        cmd = args + (["--resume"] if out.exists() else [])
        proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        if attempt < 4:
            # wait for the run to be under way (file written past its last state), then a random delay
            b0 = blocks_seen[-1] if blocks_seen else -1
            t0 = time.monotonic()
            while proc.poll() is None and time.monotonic() - t0 < 60:
                if out.exists():
                    try:
                        if int(_load(out)["block"]) > b0:
                            break
                    except Exception:  # noqa: BLE001 (being replaced right now)
                        pass
                time.sleep(0.02)
            time.sleep(rng.uniform(0.0, 0.15))  # (a few to ~100 blocks: the run is 240)
            if proc.poll() is None:
                os.kill(proc.pid, signal.SIGKILL)
                kills += 1
            proc.wait()
            stale += len(list(tmp_path.glob(".run.npz.tmp-*")))  # killed during a write
            if out.exists():  # never a broken file
                z = NpzBackend(out, lock=False).get("snapshot")
                blocks_seen.append(int(z["block"]))
            continue
        _, err = proc.communicate(timeout=300)
        assert proc.returncode == 0, err.decode()
        break
    assert kills >= 2, "the run ended before it could be killed"
    print(f"{kills} kills, {stale} during a write, at blocks {blocks_seen}")
    assert blocks_seen and blocks_seen[0] < steps  # killed mid-run
    z = _load(out)
    assert bool(z["complete"]) and int(z["block"]) == steps
    assert not [p for p in tmp_path.iterdir() if p.name != "run.npz"]  # no temporary file left
    ref = _plain(eng, steps, n_walkers=N, tau=1, seed=7, warmup=steps // 10, history_len=20)
    _same(ref, z)


@pytest.mark.parametrize("recorded", [20, "all"])
def test_library_resume_after_break_equals_plain_run(eng, tmp_path, monkeypatch, recorded):
    """sample() stopped by the caller writes its checkpoint (finally); the
    resumed run equals the plain one, for a sample of the slots recorded
    (the ring's columns through the slot -> column map) and for all of them
    (the identity map). (Block by block: a break stops whole blocks on the
    device only at the end of a launch, test_lwd_device.py.)"""
    monkeypatch.setattr(driver, "DEVICE_BLOCKS_MAX_WALKERS", 0)
    kw = dict(n_walkers=50, tau=3, seed=11, warmup=4, history_len=7, history_walkers=recorded)
    ref = _plain(eng, 30, **kw)
    path = tmp_path / "r.npz"
    part = LWD(T, -1.0, engine=eng, backend=NpzBackend(path), **kw)
    for st in part.sample(30):
        if st.block == 13:
            break
    assert (part.population.history_slots is None) == (recorded == "all")
    assert int(_load(path)["block"]) == 13 and not bool(_load(path)["complete"])
    again = LWD(T, -1.0, engine=eng, backend=NpzBackend(path), resume=True, **kw)
    res = again.run(17, progress=False)
    _same(ref, _load(path))
    S = 50 if recorded == "all" else recorded
    assert np.array_equal(res.history_k, ref.history_k) and res.history_k.shape == (7, S)


def test_checkpoint_reads_only_and_costs_the_snapshot(eng, tmp_path):
    """The device population is the same object after a checkpoint and the
    file grows by exactly 3 records x 8 bytes x G per block between two
    checkpoints (the snapshot has a fixed size)."""
    path = tmp_path / "c.npz"
    tabs = [T, pb.squash(0.3, 2.0)]
    lwd = LWD(tabs, [-1.0, 0.5], n_walkers=40, tau=2, seed=1, history_len=5, engine=eng,
              backend=NpzBackend(path), checkpoint_every=10)
    it = lwd.sample(30)
    for _ in range(10):
        next(it)
    pop, s10 = lwd.population, path.stat().st_size
    for _ in range(10):
        next(it)
    assert lwd.population is pop and int(_load(path)["block"]) == 20
    assert path.stat().st_size - s10 == 10 * 3 * 8 * 2
    z = _load(path)
    assert z["Lambda"].shape == (2,) and z["log_mean_w"].shape == (20, 2) and z["ancestors"].shape == (20, 2)
    it.close()  # (the last checkpoint is of block 20 already: nothing new to write)
    assert int(_load(path)["block"]) == 20


def _stored(eng, path, **kw):
    LWD(T, -1.0, engine=eng, backend=NpzBackend(path), **kw).run(4, progress=False)


BASE = dict(n_walkers=16, tau=2, eps=1e-3, seed=3, warmup=1, history_len=3)


@pytest.mark.parametrize("change, field, stored, given", [
    (dict(alpha=-0.5), "alpha", "[-1.0]", "[-0.5]"),
    (dict(eps=2e-3), "eps", "0.001", "0.002"),
    (dict(tau=3), "tau", "2", "3"),
    (dict(n_walkers=17), "n_walkers", "16", "17"),
    (dict(seed=2**40), "seed", "3", str(2**40)),
    (dict(warmup=2), "warmup", "1", "2"),
    (dict(history_len=4), "history_len", "3", "4"),
    (dict(history_walkers=5), "history_walkers", "10000", "5"),
    (dict(method="multinomial"), "method", "'systematic'", "'multinomial'"),
    (dict(group_keys=[table_key(0.6, 1.6, 3)]), "group_keys", "[]", f"[{table_key(0.6, 1.6, 3)}]"),
    (dict(system=pb.squash(0.6, 1.6000001)), "table_fingerprint", "'", "'"),
])
def test_resume_refuses_every_other_parameter(eng, tmp_path, change, field, stored, given):
    path = tmp_path / "m.npz"
    _stored(eng, path, **BASE)
    kw = BASE | change
    system = kw.pop("system", T)
    alpha = kw.pop("alpha", -1.0)
    with pytest.raises(ValueError, match=f"resume: {field} differs") as e:
        LWD(system, alpha, engine=eng, backend=NpzBackend(path), resume=True, **kw)
    msg = str(e.value)
    assert f"stored {stored}" in msg and f"given {given}" in msg
    # the same parameters resume; warmup=None takes the stored one
    ok = LWD(T, -1.0, engine=eng, backend=NpzBackend(path), resume=True, **(BASE | {"warmup": None}))
    assert ok._block == 4 and ok.warmup == 1


@pytest.mark.parametrize("old", [None, 1])
def test_a_file_of_the_old_format_is_read_but_not_resumed(eng, tmp_path, old):
    """A run file of LWD format 1 (floating-point cumulative weights: no
    ``format`` entry, or format 1) still opens -- its records and walkers --
    but resuming it is a one-line UserError naming both formats."""
    from pybill.lwd.meta import LWD_FORMAT
    path = tmp_path / "old.npz"
    _stored(eng, path, **BASE)
    with np.load(path) as z:
        d = {k: z[k] for k in z.files}
    assert int(d["format"]) == LWD_FORMAT == 2
    keys = [str(k) for k in d["meta_keys"]]
    if old is None:
        del d["format"]
        keys.remove("format")
    else:
        d["format"] = np.array(old)
    d["meta_keys"] = np.array(keys)
    np.savez(path, **d)
    back = NpzBackend(path)
    assert back.iteration == 4 and back.get("log_mean_w").shape == (4, 1)
    back.close()
    with pytest.raises(pb.UserError, match="LWD format 1 .* writes format 2") as e:
        LWD(T, -1.0, engine=eng, backend=NpzBackend(path), resume=True, **BASE)
    assert "\n" not in str(e.value)


def test_resume_without_checkpoint_is_an_error(eng, tmp_path):
    with pytest.raises(ValueError, match="holds no checkpoint"):
        LWD(T, -1.0, engine=eng, backend=NpzBackend(tmp_path / "none.npz"), resume=True, **BASE)


def test_population_is_made_by_start_not_by_reading_a_property(eng):
    """LWD.start() creates the walkers; reading LWD.population before that is
    deprecated (it still creates them, with a DeprecationWarning, for one release)."""
    lwd = LWD(T, -1.0, n_walkers=8, tau=1, seed=1, history_len=0, engine=eng)
    with pytest.warns(DeprecationWarning, match=r"LWD.start\(\)"):
        pop = lwd.population
    assert pop is lwd.start() is lwd.population
    again = LWD(T, -1.0, n_walkers=8, tau=1, seed=1, history_len=0, engine=eng)
    assert again._pop is None and again.start() is again.population
    res = again.run(n_collisions=3, progress=False)  # (n_collisions: blocks x tau)
    assert res.meta["n_walkers"] == 8 and again.backend.iteration == 3
    with pytest.raises(pb.UserError, match="multiple of tau 2"):
        LWD(T, -1.0, n_walkers=8, tau=2, engine=eng).run(n_collisions=5)
