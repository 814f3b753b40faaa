"""Storage backends for LWD runs (in the style of emcee's backends).

A backend stores, per block, the log mean weight and the effective sample
size of each group ((B, G) arrays), the run's parameters (``meta``) and the
last checkpoint of the population (a dict of arrays: walkers, tangent
vectors, ids, step, history, ancestry). The interface is small:

    reset(meta, n_groups)   start a new run (forget everything)
    save_step(log_mean_w, ess)   append one block, arrays (G,)
    checkpoint(snapshot)    remember the population at the current block
    get(name)               "log_mean_w" / "ess" -> (B, G); "meta" -> dict;
                            "snapshot" -> dict or None; "iteration" -> B
    iteration               number of blocks stored

``MemoryBackend`` keeps everything in memory. ``NpzBackend(path)`` also
writes an .npz file atomically at every checkpoint (temporary file +
os.replace), so an interrupted run can be resumed from the file: opening an
existing file restores the blocks *of its last checkpoint* -- blocks after it
were never written, so none is lost or repeated.

File layout (one flat .npz): every meta entry under its own name (alpha,
tau, eps, seed, n_walkers, table, version, ...), ``meta_keys`` listing them,
``log_mean_w`` and ``ess`` ((B,) for one group, else (B, G)), and every
snapshot entry (k, p, v, ids, table_index, step, history_k, history_p,
ancestor, ...) under its own name with ``snapshot_keys`` listing them, plus
any extra result arrays (Lambda, ancestors, complete).
"""
from __future__ import annotations

import os

import numpy as np

from ..util.atomic import save_npz_atomic


class MemoryBackend:
    """Everything in memory (the default)."""

    def __init__(self):
        self._meta = None
        self._G = 0
        self._lmw: list = []
        self._ess: list = []
        self._snap = None
        self.extra: dict = {}

    def reset(self, meta: dict, n_groups: int) -> None:
        self._meta = dict(meta)
        self._G = int(n_groups)
        self._lmw, self._ess, self._snap, self.extra = [], [], None, {}

    @property
    def iteration(self) -> int:
        return len(self._lmw)

    def save_step(self, log_mean_w, ess) -> None:
        lmw = np.asarray(log_mean_w, dtype=np.float64).reshape(self._G)
        e = np.asarray(ess, dtype=np.float64).reshape(self._G)
        self._lmw.append(lmw.copy())
        self._ess.append(e.copy())

    def checkpoint(self, snapshot: dict, **extra) -> None:
        self._snap = {k: np.array(v, copy=True) for k, v in snapshot.items()}
        self._snap_block = self.iteration
        self.extra.update({k: np.asarray(v) for k, v in extra.items()})

    def get(self, name):
        if name == "meta":
            return None if self._meta is None else dict(self._meta)
        if name == "snapshot":
            return None if self._snap is None else dict(self._snap)
        if name == "iteration":
            return self.iteration
        if name in ("log_mean_w", "ess"):
            rows = self._lmw if name == "log_mean_w" else self._ess
            return np.array(rows, dtype=np.float64).reshape(len(rows), self._G)
        if name in self.extra:
            return self.extra[name]
        raise KeyError(f"backend has no {name!r}")


def _to_py(x):
    x = np.asarray(x)
    if x.ndim == 0:
        return x.item()
    return x


class NpzBackend(MemoryBackend):
    """In memory, plus an atomic .npz at every checkpoint (see module doc).

    path: the .npz file. If it exists and ``load`` is true it is loaded
    (meta, blocks up to its last checkpoint, snapshot), ready to resume;
    ``reset`` starts afresh (the file is replaced at the next checkpoint)."""

    def __init__(self, path, load: bool = True):
        super().__init__()
        self.path = os.fspath(path)
        if load and os.path.exists(self.path):
            self._load()

    def _load(self):
        try:
            with np.load(self.path, allow_pickle=False) as z:
                d = {k: z[k] for k in z.files}
        except Exception as e:  # noqa: BLE001
            raise ValueError(f"cannot read LWD file {self.path!r}: {e}") from None
        if "meta_keys" not in d:
            raise ValueError(f"{self.path!r} is not an LWD run file (no meta_keys)")
        self._meta = {str(k): _to_py(d[str(k)]) for k in d["meta_keys"]}
        self._G = int(self._meta.get("n_groups", 1))
        lmw = d["log_mean_w"].reshape(-1, self._G)
        ess = d["ess"].reshape(-1, self._G)
        self._lmw = list(lmw)
        self._ess = list(ess)
        keys = [str(k) for k in d.get("snapshot_keys", [])]
        self._snap = {k: d[k] for k in keys} if keys else None
        skip = set(self._meta) | set(keys) | {"meta_keys", "snapshot_keys", "log_mean_w", "ess"}
        self.extra = {k: v for k, v in d.items() if k not in skip}

    def checkpoint(self, snapshot: dict, **extra) -> None:
        super().checkpoint(snapshot, **extra)
        self.flush()

    def flush(self) -> None:
        """Write meta, blocks, snapshot and extras to ``path`` atomically."""
        if self._meta is None:
            raise ValueError("NpzBackend.flush before reset: nothing to write")
        out = {}
        for k, v in self._meta.items():
            out[k] = np.asarray(v)
        out["meta_keys"] = np.array(list(self._meta), dtype=str)
        lmw, ess = self.get("log_mean_w"), self.get("ess")
        if self._G == 1:
            lmw, ess = lmw[:, 0], ess[:, 0]
        out["log_mean_w"], out["ess"] = lmw, ess
        snap = self._snap or {}
        out.update(snap)
        out["snapshot_keys"] = np.array(list(snap), dtype=str)
        for k, v in self.extra.items():
            if k in out:
                raise ValueError(f"extra result {k!r} clashes with a stored name")
            out[k] = v
        save_npz_atomic(self.path, **out)
