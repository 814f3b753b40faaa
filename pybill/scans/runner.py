"""Running a scan over (b, c) tables: batches, devices, Dask, the store.

``scan(pairs, out, ...)`` runs island detection
(:func:`pybill.scans.islands.analyse_walkers` on the walkers of
:func:`pybill.scans.lwd_source.lwd_walkers`) for every (b, c) of ``pairs`` not
yet in the store ``out`` and commits each batch's verdicts in one SQLite
transaction (every row atomic; a killed scan loses at most the batches in
flight).

Batches. The sorted grid is cut into consecutive batches of ``batch``
tables (one device launch each). Every table's randomness is keyed by the
table itself (:func:`pybill.scans.lwd_source.table_keys`), so its verdict
does not depend on the batch it is in or on ``batch``: a resumed scan may
use another ``--batch`` (the batch size is not part of the store's
settings; each row's evidence records its batch). A batch is skipped when
all its tables are stored; a partially stored batch is rerun whole and only
its missing rows are inserted.

Executors.

* local (default): one thread per local OpenCL device (all of them), each
  with its own Engine; with a single device the LWD of batch i + 1 overlaps
  the analysis of batch i (``pipeline``); with the numpy backend, ``workers``
  processes (default 1) run batches in parallel.
* Dask (``scheduler="tcp://host:8786"``): one task per batch on the
  cluster; each worker uses its own OpenCL device, chosen by the worker's
  name (``dask worker --name 0``, ``1``, ...; LocalCluster names them so) modulo
  the number of devices on its machine, or pinned by the worker's own
  environment variable PYBILL_DEVICE (an Engine device spec, e.g.
  ``PYBILL_DEVICE=1 dask worker ...``). The client alone writes the store.
"""
from __future__ import annotations

import os
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, ThreadPoolExecutor, wait
from dataclasses import asdict

from ..geometry.squash import squash
from ..util.deprecation import renamed_kwargs
from ..util.progress import progress as progress_bar
from ..util.signals import Deferred
from .islands import DetectSettings, analyse_batch
from .lwd_source import local_devices, lwd_walkers, resolve_backend
from .store import open_store
from ..errors import UserError

__all__ = ["make_batches", "run_batch", "scan", "scan_settings"]


def make_batches(pairs, batch: int):
    """Sorted, de-duplicated (b, c) pairs cut into consecutive lists of <= batch."""
    if int(batch) < 1:
        raise UserError(f"batch must be >= 1 tables, got {batch}")
    srt = sorted(set((float(b), float(c)) for b, c in pairs))
    return [srt[i:i + batch] for i in range(0, len(srt), batch)]


#: how a table's randomness is keyed (stored: stores of the older
#: batch-keyed scans are refused rather than mixed in)
KEYING = "per-table"


def scan_settings(detect: DetectSettings, seed: int, batch: int, backend: str) -> dict:
    """The settings dict stored in (and checked against) the results store.
    ``batch`` is accepted for the call signature but not stored: verdicts do
    not depend on it (per-table keying)."""
    if int(seed) != seed or seed < 0:
        raise UserError(f"seed must be an integer >= 0, got {seed!r}")
    if int(batch) < 1:
        raise UserError(f"batch must be >= 1 tables, got {batch}")
    d = {f"detect.{k}": v for k, v in asdict(detect).items()}
    d.update(seed=int(seed), backend=backend, keying=KEYING)
    return d


def lwd_stage(pairs, detect: DetectSettings, seed: int, backend: str, device=None, precision: str = "double"):
    """First half of :func:`run_batch`: the LWD of one batch (on the device
    in ``precision``). Returns (pairs, tables, walkers, timing)."""
    t0 = time.perf_counter()
    tables = [squash(b, c) for b, c in pairs]
    walkers, timing = lwd_walkers(tables, detect, seed, backend, device, precision=precision)
    return pairs, tables, walkers, dict(timing, lwd=time.perf_counter() - t0)


def analysis_stage(staged, detect: DetectSettings, backend: str, device=None, precision: str = "double",
                   launches_done=None):
    """Second half of :func:`run_batch`: island analysis of a batch's LWD
    walkers (``staged`` = lwd_stage's result). Returns (verdicts, timing).
    With precision "single" the analysis (orbits, Newton, the stability
    trace that certifies an island) runs in double on the host (the numpy
    reference): float32 cannot serve Newton. launches_done: called (once)
    when the analysis' many small device launches are over, or it failed
    (:func:`pybill.scans.islands.analyse_batch`)."""
    pairs, tables, walkers, timing = staged
    t1 = time.perf_counter()
    orbits = refine = None
    if launches_done is not None:
        launches_done = _once(launches_done)
    try:
        if backend == "opencl" and precision == "double":  # the analysis orbits: eps = 0 launches on the same device
            from ..orbits.engine_orbits import engine_orbits
            from .lwd_source import engine_for
            from ..orbits.engine_newton import engine_newton
            eng = engine_for(device)
            orbits, refine = engine_orbits(eng), engine_newton(eng)
        out = analyse_batch(tables, [(w["k"], w["p"]) for w in walkers], detect,
                            [w["info"] for w in walkers], orbits, refine, launches_done=launches_done)
    finally:
        if launches_done is not None:
            launches_done()
    t2 = time.perf_counter()
    timing = dict(timing, refine=t2 - t1, tables=len(tables))
    for v in out:
        v["evidence"]["batch"] = dict(first=list(pairs[0]), size=len(pairs), lwd_seconds=timing["lwd"])
    return out, timing


def _once(fn):
    """fn, called at most once however often the result is called."""
    called = []

    def once():
        if not called:
            called.append(True)
            fn()
    return once


def run_batch(pairs, detect: DetectSettings, seed: int, backend: str, device=None, precision: str = "double"):
    """Detect islands on the tables of one batch. Returns (verdicts, timing)."""
    return analysis_stage(lwd_stage(pairs, detect, seed, backend, device, precision), detect, backend, device,
                          precision)


def _pipelined(subs, detect, seed, backend, commit, precision="double", sig=None):
    """One device, OpenCL: the LWD of batch i + 1 (main thread; the kernels
    run without the GIL) overlaps the analysis of batch i (one helper thread,
    its own Engine) -- all of it but its launch-heavy part (Newton: a few
    hundred short launches per batch), which runs before the next LWD
    starts: beside the LWD's long launches on the same device each short
    one waits its turn (measured on PoCL: the analysis of 64 tables took
    0.75 s alone and 52 s beside an LWD). Same results as run_batch in
    sequence. A signal waiting in ``sig`` (a Deferred) stops the loop once
    the batch in analysis is stored."""
    import threading
    with ThreadPoolExecutor(1) as pool:
        fut = None
        for bt, dev in subs:
            staged = lwd_stage(bt, detect, seed, backend, dev, precision)
            if fut is not None:
                commit(fut.result())
                if sig is not None and sig.signum is not None:
                    return
            launched = threading.Event()
            fut = pool.submit(analysis_stage, staged, detect, backend, dev, precision, launched.set)
            launched.wait()
        if fut is not None:
            commit(fut.result())


def _worker_init():
    """Local worker processes leave Ctrl-C to the scan (which stores the
    batches they finish and stops): no KeyboardInterrupt in the workers."""
    import signal
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _device_for_worker():
    """This Dask worker's OpenCL device (see module doc): the worker's own
    PYBILL_DEVICE (any Engine(device=...) spec: an index, 'P:D', a name) if
    set in its environment (``PYBILL_DEVICE=1 dask worker ...``, or a Nanny's
    ``env``), else the local device number ``name mod count`` for a worker
    named by an integer, else the default device."""
    env = os.environ.get("PYBILL_DEVICE", "").strip()
    if env:
        return env
    devs = local_devices("opencl")
    try:
        from distributed import get_worker
        name = get_worker().name
        i = int(str(name).rsplit("-", 1)[-1])
    except Exception:
        i = 0
    return devs[i % len(devs)]


def _dask_task(pairs, detect_dict, seed, backend, precision="double"):
    detect = DetectSettings(**detect_dict)
    device = _device_for_worker() if backend == "opencl" else None
    return run_batch(pairs, detect, seed, backend, device, precision)


def _local_task(pairs, detect_dict, seed, backend, device=None, precision="double"):
    return run_batch(pairs, DetectSettings(**detect_dict), seed, backend, device, precision)


@renamed_kwargs(progress_bar="progress")
def scan(pairs, out, *, seed: int = 1, detect: DetectSettings = DetectSettings(), batch: int = 16,
         backend: str = "auto", mode: str = "new", scheduler=None, workers: int = 1,
         progress=None, max_batches=None, pipeline: bool = True, device=None, precision: str = "double",
         extend=None, devices=None, connect_timeout: float = 30.0, worker_timeout: float = 60.0,
         allow_other_device: bool = False, option: str | None = None):
    """Run the scan (module doc) and return (rows of the whole store, timing).

    pairs: iterable of (b, c); out: path of the SQLite store; mode: "new",
    "resume" or "overwrite" (:func:`pybill.scans.store.open_store`);
    scheduler: a Dask scheduler address (str) or a distributed.Client;
    workers: local processes for the numpy backend; progress: the bar (True,
    False, or None: on a terminal, PYBILL_PROGRESS); max_batches: stop after
    this many batches (for tests and benchmarks); pipeline: on one OpenCL
    device, overlap batch i's analysis with batch i + 1's LWD (default
    True; results identical); device: an Engine device spec (index, 'P:D',
    name; default: every local non-simulated fp64 device, or PYBILL_DEVICE);
    devices: several such specs for the local run (overrides device);
    precision: "double" (default) or "single" (the LWD in float32 on the
    device, the analysis in double on the host; stored in the settings, so a
    store is never resumed in the other precision); extend: the grid check of
    :func:`pybill.scans.store.open_store` (None: record only; False: refuse
    tables outside the store's grid; True: add them); connect_timeout:
    seconds to reach a Dask scheduler (then a PybillError); worker_timeout:
    seconds a Dask scan waits with no worker left before it fails (the
    tables finished so far stay stored); allow_other_device: resume a store
    whose rows were computed on another kind of device
    (:func:`pybill.scans.store.open_store`); option: how the user named
    ``out`` (messages). The store's lock is held for the whole scan; a store
    this call created is removed when the scan fails before its first
    result. timing: seconds spent in LWD kernels (advance), cloning,
    refinement, store I/O, and wall.
    """
    from ..util.checks import timeout_seconds
    backend = resolve_backend(backend)
    if precision not in ("double", "single"):
        raise UserError(f"precision must be 'double' or 'single', got {precision!r}")
    connect_timeout = timeout_seconds(connect_timeout, "connect_timeout")
    worker_timeout = timeout_seconds(worker_timeout, "worker_timeout")
    batches = make_batches(pairs, batch)
    settings = scan_settings(detect, seed, batch, backend)
    settings["precision"] = precision
    T = dict(advance=0.0, cloning=0.0, lwd=0.0, refine=0.0, io=0.0, tables=0, wall=0.0)
    tw = time.perf_counter()
    if scheduler is None:
        if devices:
            devices = list(devices)
        else:
            devices = local_devices(backend, precision) if device is None else [device]
    kinds = None if scheduler is not None or backend != "opencl" else device_kinds(devices, precision)
    t_io = time.perf_counter()
    store = open_store(out, settings, mode, grid=[pc for bt in batches for pc in bt], extend=extend, option=option,
                       devices=kinds, allow_other_device=allow_other_device)
    sig = None
    ok = False
    try:
        done = store.done()
        todo = [bt for bt in batches if not all(pc in done for pc in bt)]
        if max_batches is not None:
            todo = todo[: int(max_batches)]
        T["io"] += time.perf_counter() - t_io
        n_tab = sum(len(bt) for bt in todo)
        bar = progress_bar(total=n_tab, desc="scan", enabled=progress)
        dd = asdict(detect)

        def commit(res):
            verdicts, timing = res
            t = time.perf_counter()
            new = [v for v in verdicts if (v["b"], v["c"]) not in done]
            store.add_many(new, seconds=timing["lwd"] / max(1, len(verdicts)) +
                           timing["refine"] / max(1, len(verdicts)))
            done.update((v["b"], v["c"]) for v in new)
            T["io"] += time.perf_counter() - t
            for key in ("advance", "cloning", "lwd", "refine", "tables"):
                T[key] += timing.get(key, 0.0)
            bar.update(len(verdicts))

        # Ctrl-C / SIGTERM: the batches in flight are finished and stored, then the signal acts
        sig = Deferred("storing the batches in progress")
        sig.arm()
        if scheduler is not None:
            _run_dask(scheduler, todo, dd, seed, backend, commit, precision, connect_timeout, worker_timeout, sig)
        else:
            if backend == "opencl" and len(devices) > 1:
                pool, nslots = ThreadPoolExecutor(len(devices)), len(devices)
                subs = [(bt, devices[i % len(devices)]) for i, bt in enumerate(todo)]
            elif workers > 1:
                pool, nslots = ProcessPoolExecutor(int(workers), initializer=_worker_init), int(workers)
                subs = [(bt, devices[0]) for bt in todo]
            else:
                pool, nslots, subs = None, 1, [(bt, devices[0]) for bt in todo]
            if pool is None and backend == "opencl" and pipeline:
                _pipelined(subs, detect, seed, backend, commit, precision, sig)
            elif pool is None:
                for bt, dev in subs:
                    commit(_local_task(bt, dd, seed, backend, dev, precision))
                    if sig.signum is not None:
                        break
            else:
                with pool:
                    it = iter(subs)
                    pending = set()
                    for _ in range(2 * nslots):
                        nxt = next(it, None)
                        if nxt is not None:
                            pending.add(pool.submit(_local_task, nxt[0], dd, seed, backend, nxt[1], precision))
                    while pending:
                        fin, pending = wait(pending, return_when=FIRST_COMPLETED)
                        for f in fin:
                            if f.cancelled():
                                continue
                            commit(f.result())
                            if sig.signum is not None:  # (the batches not started yet are dropped)
                                for q in pending:
                                    q.cancel()
                                continue
                            nxt = next(it, None)
                            if nxt is not None:
                                pending.add(pool.submit(_local_task, nxt[0], dd, seed, backend, nxt[1],
                                                        precision))
        bar.close()
        sig.deliver()
        rows = store.rows()
        ok = True
    finally:
        if sig is not None:
            sig.disarm()
        store.close(discard_if_empty=not ok)
    T["wall"] = time.perf_counter() - tw
    return rows, T


def device_kinds(devices, precision: str = "double") -> list:
    """The device kinds (:func:`pybill.lwd.meta.device_kind`) of local device
    specs (None: the default device), for the store's record."""
    from ..engine.device import select_device
    from ..lwd.meta import device_kind
    return sorted({device_kind(device=select_device(d, need_fp64=precision == "double")) for d in devices})


#: seconds between two looks at a Dask cluster while no batch finishes
DASK_POLL = 2.0


def _run_dask(scheduler, todo, dd, seed, backend, commit, precision="double", connect_timeout=30.0,
              worker_timeout=60.0, sig=None):
    """The batches on a Dask cluster; the client commits each result. Fails
    (PybillError) when the scheduler cannot be reached in connect_timeout s,
    when it has no worker for worker_timeout s at the start, or when every
    worker is gone for worker_timeout s during the scan. After Ctrl-C /
    SIGTERM (``sig``, a Deferred) the batches finished are stored and the
    rest are cancelled."""
    from ..errors import PybillError
    from ..util.optional import require
    distributed = require("distributed", "a scan on a Dask cluster (--scheduler)", extra="dask")
    Client, wait = distributed.Client, distributed.wait
    own = not hasattr(scheduler, "submit")
    if own:
        check_scheduler_address(scheduler)
        try:
            client = Client(scheduler, timeout=connect_timeout)
        except (OSError, TimeoutError, ValueError) as e:
            raise PybillError(f"cannot reach the Dask scheduler {scheduler!r} within {connect_timeout:g} s "
                              f"({type(e).__name__}: {' '.join(str(e).split())[:200]})") from None
    else:
        client = scheduler
    name = scheduler if own else "the Dask cluster"
    futs = []
    try:
        try:
            client.wait_for_workers(1, timeout=worker_timeout)
        except (TimeoutError, OSError) as e:
            raise PybillError(f"{name!r}: no Dask worker within {worker_timeout:g} s ({type(e).__name__}); start "
                              "workers (dask worker ADDRESS) or scan locally, without --scheduler") from None
        futs = [client.submit(_dask_task, bt, dd, seed, backend, precision, pure=False) for bt in todo]
        pending, idle = set(futs), None
        n_done = 0
        while pending:
            try:
                fin, pending = wait(pending, timeout=DASK_POLL, return_when="FIRST_COMPLETED")
            except TimeoutError:
                fin = set()
            for f in fin:
                commit(f.result())
                n_done += 1
            if sig is not None and sig.signum is not None:  # (stored what finished; the rest is dropped)
                client.cancel(list(pending))
                break
            if fin:
                idle = None
                continue
            if _n_workers(client) > 0:
                idle = None
            elif idle is None:
                idle = time.monotonic()
            elif time.monotonic() - idle > worker_timeout:
                raise PybillError(f"{name!r}: every Dask worker is gone and none came back within "
                                  f"{worker_timeout:g} s; {n_done} of {len(futs)} batches are stored, "
                                  "--resume continues the scan")
    finally:
        if own:
            for f in futs:
                f.cancel()
            client.close()


def _n_workers(client) -> int:
    try:
        return len(client.scheduler_info()["workers"])
    except Exception:  # noqa: BLE001 - the scheduler itself is unreachable: no worker either
        return 0


#: scheduler protocols pybill connects with
SCHEDULER_PROTOCOLS = ("tcp",)


def check_scheduler_address(addr) -> str:
    """A Dask scheduler address pybill can use, ``tcp://host:port`` (or
    ``host:port``); UserError naming the address otherwise (tls:// needs
    certificates and ucx:// the ucx-py package, neither of which pybill sets up)."""
    from ..errors import UserError
    if not isinstance(addr, str) or not addr.strip():
        raise UserError(f"--scheduler: expected an address tcp://host:port, got {addr!r}")
    a = addr.strip()
    scheme, sep, rest = a.partition("://")
    if not sep:
        scheme, rest = "tcp", a
    if scheme.lower() not in SCHEDULER_PROTOCOLS:
        raise UserError(f"--scheduler {addr!r}: protocol {scheme!r} is not supported; pybill connects to "
                        "tcp://host:port (tls:// needs certificates, ucx:// the ucx-py package)")
    host, colon, port = rest.rpartition(":")
    if not colon or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise UserError(f"--scheduler {addr!r}: expected tcp://host:port with a port in 1..65535")
    return a
