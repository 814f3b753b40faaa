"""OpenCL device discovery and selection.

``list_devices()`` describes every device of every platform; ``select_device``
implements the rule of ``Engine(device=...)``:

* ``None``: honour ``PYOPENCL_CTX`` if set (pyopencl's syntax, e.g. ``"0"`` or
  ``"0:1"``), else the first device with fp64 (with ``precision="single"``:
  the first device);
* an ``int``: index into ``list_devices()`` (all platforms, in order);
* a ``str``: the first device whose name or platform name contains it
  (case-insensitive);
* a ``pyopencl.Device``.
"""
from __future__ import annotations

import os
from dataclasses import asdict, dataclass

from .errors import EngineError


@dataclass(frozen=True)
class DeviceInfo:
    """One OpenCL device, as listed by ``pybill devices``."""
    index: int
    platform: str
    name: str
    type: str
    fp64: bool
    compute_units: int
    global_mem_mib: int
    max_work_group_size: int
    version: str

    def as_dict(self) -> dict:
        return asdict(self)


def _cl():
    try:
        import pyopencl as cl
    except ImportError as e:  # pragma: no cover
        raise EngineError(f"pyopencl is not importable ({e}); install pyopencl and an OpenCL runtime "
                          "(pip install pocl-binary-distribution)") from e
    return cl


def has_fp64(dev) -> bool:
    """True when the device supports double precision (cl_khr_fp64)."""
    cl = _cl()
    try:
        if dev.double_fp_config:
            return True
    except cl.Error:
        pass
    return "cl_khr_fp64" in dev.extensions


def all_devices() -> list:
    """Every pyopencl Device of every platform, in platform order.

    Raises EngineError when no OpenCL platform is found."""
    cl = _cl()
    try:
        platforms = cl.get_platforms()
    except cl.Error as e:
        raise EngineError(f"no OpenCL platform found ({e}). Install a runtime, e.g. "
                          "pip install pocl-binary-distribution, or Intel's CPU runtime "
                          "(python -m pybill.engine.intel_setup)") from None
    devs = []
    for pl in platforms:
        try:
            devs.extend(pl.get_devices())
        except cl.Error:
            continue
    if not devs:
        raise EngineError("OpenCL platforms exist but expose no device")
    return devs


def list_devices() -> list[DeviceInfo]:
    """DeviceInfo for every available device (see ``pybill devices``)."""
    cl = _cl()
    out = []
    for i, d in enumerate(all_devices()):
        out.append(DeviceInfo(
            index=i, platform=d.platform.name.strip(), name=d.name.strip(),
            type=_type_name(d.type), fp64=has_fp64(d),
            compute_units=int(d.max_compute_units), global_mem_mib=int(d.global_mem_size >> 20),
            max_work_group_size=int(d.max_work_group_size), version=d.version.strip()))
    return out


def _type_name(t) -> str:
    import pyopencl as cl
    for name in ("GPU", "CPU", "ACCELERATOR", "CUSTOM"):
        if t & getattr(cl.device_type, name):
            return name.lower()
    return "other"


def _describe(d) -> str:
    return f"'{d.name.strip()}' on '{d.platform.name.strip()}'"


def select_device(device=None, need_fp64: bool = True):
    """The pyopencl Device chosen by ``device`` (see module doc).

    Raises ValueError for a bad ``device`` argument, EngineError when the
    chosen device lacks fp64 (and ``need_fp64``) or none is available."""
    cl = _cl()
    if isinstance(device, cl.Device):
        dev = device
    elif device is None:
        if os.environ.get("PYOPENCL_CTX"):
            try:
                ctx = cl.create_some_context(interactive=False)
            except Exception as e:
                raise EngineError(f"PYOPENCL_CTX={os.environ['PYOPENCL_CTX']!r} selects no device: {e}") from None
            dev = ctx.devices[0]
        else:
            devs = all_devices()
            ok = [d for d in devs if has_fp64(d)] if need_fp64 else devs
            if not ok:
                raise EngineError("no OpenCL device supports double precision (cl_khr_fp64): available are "
                                  + ", ".join(_describe(d) for d in devs)
                                  + "; use Engine(precision='single') or another runtime")
            dev = ok[0]
    elif isinstance(device, bool) or not isinstance(device, (int, str)):
        raise ValueError(f"device must be None, an int index, a name substring or a pyopencl.Device, got {device!r}")
    elif isinstance(device, int):
        devs = all_devices()
        if not 0 <= device < len(devs):
            raise ValueError(f"device index {device} out of range: {len(devs)} device(s) available "
                             "(see `pybill devices`)")
        dev = devs[device]
    else:
        devs = all_devices()
        hits = [d for d in devs if device.lower() in d.name.lower() or device.lower() in d.platform.name.lower()]
        if not hits:
            raise ValueError(f"device {device!r} matches no device; available: "
                             + ", ".join(_describe(d) for d in devs))
        dev = hits[0]
    if need_fp64 and not has_fp64(dev):
        raise EngineError(f"device {_describe(dev)} has no double precision (cl_khr_fp64); "
                          "use Engine(precision='single') or pick another device (`pybill devices`)")
    return dev
