"""One test suite for both storage backends (memory and atomic npz file)."""
import numpy as np
import pytest

from pybill.lwd.backends import MemoryBackend, NpzBackend

META = {"alpha": -1.0, "n_walkers": 3, "tau": 2, "eps": 1e-3, "seed": 5, "warmup": 1, "history_len": 2,
        "method": "systematic", "n_groups": 2, "table": "squash:0.6,1.6", "version": "0.1.0"}


@pytest.fixture(params=["memory", "npz"])
def make(request, tmp_path):
    path = tmp_path / "run.npz"
    return (lambda: MemoryBackend()) if request.param == "memory" else (lambda: NpzBackend(path))


def _snap(b):
    return {"k": np.arange(6.0) + b, "p": np.linspace(-1, 1, 6), "v": np.ones((6, 2)),
            "ids": np.arange(6) + 10 * b, "step": np.int64(2 * b), "block": np.int64(b),
            "history_k": np.zeros((2, 6)) + b, "history_p": np.ones((2, 6))}


def test_reset_save_get(make):
    be = make()
    be.reset(META, 2)
    assert be.iteration == 0 and be.get("log_mean_w").shape == (0, 2)
    for b in range(3):
        be.save_step([b, -b], [3.0, 2.5])
    assert be.iteration == 3
    assert np.array_equal(be.get("log_mean_w"), [[0, 0], [1, -1], [2, -2]])
    assert np.array_equal(be.get("ess")[:, 1], [2.5, 2.5, 2.5])
    assert be.get("meta") == META
    assert be.get("snapshot") is None
    with pytest.raises(KeyError):
        be.get("nonsense")


def test_checkpoint_roundtrip(make):
    be = make()
    be.reset(META, 2)
    be.save_step([0.5, 0.25], [3, 3])
    be.checkpoint(_snap(1), Lambda=np.array([0.1, 0.2]))
    s = be.get("snapshot")
    for k, v in _snap(1).items():
        assert np.array_equal(s[k], v), k
    assert np.array_equal(be.get("Lambda"), [0.1, 0.2])
    be.reset(META, 2)  # reset forgets everything
    assert be.iteration == 0 and be.get("snapshot") is None


def test_file_reopens_at_last_checkpoint(tmp_path):
    path = tmp_path / "run.npz"
    be = NpzBackend(path)
    be.reset(META | {"n_groups": 1}, 1)
    be.save_step([0.5], [3])
    be.save_step([0.75], [2])
    be.checkpoint(_snap(2), Lambda=np.float64(0.3))
    be.save_step([9.0], [1])  # after the checkpoint: never written
    again = NpzBackend(path)
    assert again.iteration == 2
    assert np.array_equal(again.get("log_mean_w"), [[0.5], [0.75]])
    assert again.get("meta") == META | {"n_groups": 1}
    assert int(again.get("snapshot")["block"]) == 2
    with np.load(path) as z:  # flat layout: one-group arrays are (B,)
        assert z["ess"].shape == (2,) and float(z["Lambda"]) == 0.3 and float(z["alpha"]) == -1.0
        assert str(z["table"]) == "squash:0.6,1.6" and z["k"].shape == (6,)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".tmp")]


def test_not_an_lwd_file(tmp_path):
    path = tmp_path / "x.npz"
    np.savez(path, a=np.zeros(2))
    with pytest.raises(ValueError, match="not an LWD run file"):
        NpzBackend(path)
