"""The one place that builds OpenCL programs (silx-style cache).

Kernel sources live in the package ``pybill.kernels`` (the repository's
``kernels/`` folder, shipped in the wheel) and are found with
``importlib.resources``. A program is built once per (context, source file,
build options) and kept for the life of the process; pyopencl's on-disk
binary cache also tracks the ``#include``d headers (passed with ``-I``), so
editing a header rebuilds.
"""
from __future__ import annotations

import importlib.resources
import threading
import weakref

import pyopencl as cl

from .errors import EngineError

# context.int_ptr -> (weakref to the Context, {(name, options): Program}). The
# weakref check matters: a new context can reuse a dead one's address, and a
# program of another context segfaults when launched.
_CACHE: dict = {}
_LOCK = threading.Lock()


def kernel_dir() -> str:
    """Absolute path of the folder holding pybill's ``.cl`` and ``.h`` files."""
    return str(importlib.resources.files("pybill.kernels"))


def kernel_source(name: str) -> str:
    """Text of kernel file ``name`` (e.g. ``"walkers.cl"``)."""
    return importlib.resources.files("pybill.kernels").joinpath(name).read_text()


def build_options(defines: dict) -> tuple:
    """Sorted ``-D`` options plus the include path, as a hashable tuple.

    ``defines`` maps macro names to values; ``True`` gives a bare ``-D NAME``,
    ``False``/``None`` leave the macro undefined."""
    opts = [f"-I{kernel_dir()}"]
    for key in sorted(defines):
        val = defines[key]
        if val is None or val is False:
            continue
        opts.append(f"-D{key}" if val is True else f"-D{key}={val}")
    return tuple(opts)


def get_program(context: cl.Context, name: str, defines: dict) -> cl.Program:
    """The built program of kernel file ``name`` with ``defines`` in ``context``
    (built on first use, then cached). Raises EngineError on build failure."""
    opts = build_options(defines)
    key = (name, opts)
    with _LOCK:
        entry = _CACHE.get(context.int_ptr)
        if entry is None or entry[0]() is not context:
            entry = _CACHE[context.int_ptr] = (weakref.ref(context), {})
        progs = entry[1]
        prg = progs.get(key)
        if prg is None:
            try:
                prg = cl.Program(context, kernel_source(name)).build(options=list(opts))
            except cl.Error as e:  # pragma: no cover - message depends on the driver
                raise EngineError(f"building {name} with {' '.join(opts)} failed:\n{e}") from e
            progs[key] = prg
    return prg
