"""The parameters of an LWD run, the fingerprint of its tables, and the
check that a stored run is the run being resumed.

A run is continued bit for bit only with the same tables (their pieces, not
only their names: tables are compared by fingerprint, so ``squash:0.40,8.590``
and ``squash:0.4,8.59`` are the same table), alpha, eps, tau, walkers per
table, seed, warm-up, history (rows and recorded walkers), resampling method,
groups and group keys, in the same precision on the same kind of device.
``check_resume`` compares the stored parameters with the given ones and
raises a UserError naming the first field that differs, with both values
exactly as stored and given. The device kind (:func:`device_kind`: the
device, its platform and its driver version) may differ when asked for
(``allow_other_device``): the run then continues, but its numbers differ
from an uninterrupted run's in the last bits (another compiler rounds
differently), and the file records every device that ran it.
"""
from __future__ import annotations

import hashlib

import numpy as np

from ..errors import UserError

__all__ = ["LWD_FORMAT", "RESUME_FIELDS", "SNAPSHOT_FIELDS", "check_resume", "check_snapshot", "device_kind", "table_fingerprint"]

#: the version of the LWD run format, stored as the meta entry ``format``:
#: it names the arithmetic that decides a run's random stream. 2: integer
#: (fixed-point) cumulative weights (``pybill.lwd.resample``); 1 (files
#: without the entry): floating-point cumulative weights. A file of another
#: format is read (its records, Lambda, walkers), but not resumed: its run
#: would not continue as it began.
LWD_FORMAT = 2

#: the fields compared on resume, in this order
RESUME_FIELDS = ("format", "table_fingerprint", "n_groups", "alpha", "eps", "tau", "n_walkers", "seed", "warmup",
                 "history_len", "history_walkers", "method", "group_keys", "precision", "device")


def device_kind(engine=None, population_cls=None, device=None) -> str:
    """What decides the last bits of a run: the OpenCL device (``device``, a
    pyopencl Device, or the engine's), its platform and driver version
    ('cpu-... (Portable Computing Language), OpenCL 3.0 PoCL ...'), or the
    population class when it needs no engine (the numpy reference)."""
    if population_cls is not None and not getattr(population_cls, "needs_engine", True):
        return f"{population_cls.__name__} (numpy, no OpenCL device)"
    dev = device if device is not None else getattr(engine, "device", None)
    if dev is not None and hasattr(dev, "platform"):
        return f"{dev.name.strip()} ({dev.platform.name.strip()}), {dev.version.strip()}"
    return str(getattr(engine, "name", None) or type(engine).__name__)


def table_fingerprint(systems) -> str:
    """Hex SHA-256 (first 16 bytes) of the kernel parameters of every table
    (``pybill.engine.systems.pack_tables``: each arc's centre, direction,
    curvature, length, joints) or test map, in order."""
    from ..engine.systems import TestMap, pack_tables  # (numpy only)
    h = hashlib.sha256()
    for s in systems:
        if isinstance(s, TestMap):
            arr = s.packed()
            h.update(b"testmap")
        elif hasattr(s, "kappa"):
            arr = pack_tables([s], "double")[0]
            h.update(b"table")
        else:  # any other system: its packed() if it has one, else its repr
            arr = np.frombuffer(repr(s).encode(), np.uint8) if not hasattr(s, "packed") else s.packed()
            h.update(type(s).__name__.encode())
        a = np.ascontiguousarray(arr, dtype=np.float64 if arr.dtype.kind == "f" else arr.dtype)
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()[:32]


def _norm(v):
    """A stored or given value in a comparable form."""
    if v is None:
        return None
    a = np.asarray(v)
    if a.dtype.kind in "US":
        return str(a)
    if a.ndim == 0:
        return a.item()
    return a


def _same(a, b) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        if a.size == 0 and b.size == 0:
            return True
        return a.shape == b.shape and np.array_equal(a, b)
    if isinstance(a, float) or isinstance(b, float):
        return float(a) == float(b)  # bit for bit: a different float is a different run
    return a == b


def check_resume(stored: dict, given: dict, allow_other_device: bool = False) -> bool:
    """UserError naming the first of ``RESUME_FIELDS`` where ``stored``
    (the file's meta) and ``given`` (this LWD's meta) differ. A field the
    given side leaves as None (warmup: "decide at the first block") takes
    the stored value; a field missing from the stored meta is an error.
    Returns True when only the device differs and ``allow_other_device``
    lets the run continue there."""
    moved = False
    fmt = _norm(stored.get("format", 1))
    if fmt != _norm(given.get("format", LWD_FORMAT)):
        raise UserError(f"resume: the stored run has LWD format {fmt!r} (format 1: floating-point cumulative "
                        f"weights), this version of pybill writes format {LWD_FORMAT} (integer cumulative "
                        "weights): its random stream differs, so the run cannot continue as it began; start a "
                        "new run (the stored records can still be read)")
    for key in RESUME_FIELDS:
        g = _norm(given.get(key))
        if key not in stored:
            raise UserError(f"resume: the stored run has no {key!r} (not a checkpoint of this version of pybill)")
        s = _norm(stored[key])
        if key == "warmup" and (g is None or g == -1):
            continue
        if key == "table_fingerprint" and s != g:
            raise UserError(f"resume: table_fingerprint differs: stored {s!r} (table {stored.get('table')!r}), "
                            f"given {g!r} (table {given.get('table')!r}): another table")
        if key == "device" and s != g:
            if allow_other_device:
                moved = True
                continue
            raise UserError(f"resume: device differs: stored {s!r}, given {g!r}; another device or driver "
                            "rounds differently, so the run would not repeat the uninterrupted one bit for "
                            "bit: allow it explicitly (allow_other_device=True, --allow-other-device) to "
                            "continue here anyway, with results that differ in the last bits")
        if key == "alpha":
            s = np.atleast_1d(np.asarray(s, np.float64))
            g = np.atleast_1d(np.asarray(g, np.float64))
        if key == "group_keys":
            s = np.asarray(s if s is not None else [], np.int64).ravel()
            g = np.asarray(g if g is not None else [], np.int64).ravel()
        if not _same(s, g):
            show = (lambda x: x.tolist() if isinstance(x, np.ndarray) else x)
            raise UserError(f"resume: {key} differs: stored {show(s)!r}, given {show(g)!r}")
    return moved


#: what every checkpoint of ``pybill.lwd.LWD`` holds
SNAPSHOT_FIELDS = ("k", "p", "v", "ids", "step", "block", "ancestor", "history_k", "history_p")


def check_snapshot(backend):
    """(meta, snapshot) of the checkpoint a backend holds, or a UserError:
    none, or one that lacks a field of ``SNAPSHOT_FIELDS``."""
    meta, snap = backend.get("meta"), backend.get("snapshot")
    if meta is None or snap is None:
        raise UserError("resume: the backend holds no checkpoint")
    missing = [k for k in SNAPSHOT_FIELDS if k not in snap]
    if missing:
        raise UserError(f"resume: the stored checkpoint lacks {', '.join(missing)} (damaged, or not written "
                        "by pybill.lwd.LWD)")
    return meta, snap
