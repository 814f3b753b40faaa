"""The Engine: an OpenCL context and queue on one device, a precision and a
vector width, and the kernels built for them."""
from __future__ import annotations

import numpy as np

from .device import has_fp64, select_device
from .errors import EngineError
from .programs import get_program

PRECISIONS = ("double", "single")


class Engine:
    """OpenCL device + precision for walker populations.

    device: None (``PYOPENCL_CTX``, else the first device with fp64), an int
        index into ``list_devices()``, a substring of a device/platform name,
        or a ``pyopencl.Device``.
    precision: ``"double"`` (default) or ``"single"`` (float32 kernels, for
        devices with weak or no fp64).
    width: walkers per work item, 1 (scalar kernel) or 8 (explicit
        double8/float8 vectors). Default: 8 on CPU devices (PoCL does not
        vectorise the step loop by itself), 1 on Intel's CPU runtime (its
        compiler vectorises across work items) and on GPUs.
    options: extra build defines for every program of this engine (expert
        and test use), e.g. ``{"PYB_FULLSCAN": 1}``: test every candidate
        piece in every step instead of the chord test (same results, slower).

    Raises ValueError for bad arguments and EngineError when no suitable
    device exists.
    """

    def __init__(self, device=None, precision: str = "double", width: int | None = None,
                 options: dict | None = None):
        import pyopencl as cl

        if precision not in PRECISIONS:
            raise ValueError(f"precision must be 'double' or 'single', got {precision!r}")
        self.precision = precision
        self.device = select_device(device, need_fp64=(precision == "double"))
        is_cpu = bool(self.device.type & cl.device_type.CPU)
        intel = "Intel(R) OpenCL" in self.device.platform.name
        if width is None:  # Intel's runtime vectorises work items itself
            width = 8 if is_cpu and not intel else 1
        if width not in (1, 8):
            raise ValueError(f"width must be 1 or 8, got {width!r}")
        self.width = int(width)
        if options is not None and not isinstance(options, dict):
            raise ValueError(f"options must be a dict of build defines, got {options!r}")
        self.options = dict(options or {})
        self.context = cl.Context([self.device])
        self.queue = cl.CommandQueue(self.context)
        self.dtype = np.dtype(np.float64 if precision == "double" else np.float32)
        # small work groups on CPUs: PoCL's pthread driver keeps the private
        # state of all work items of a group on one stack (a segfault when the
        # runtime picks a large group); no speed difference measured
        # (Intel's runtime vectorises across work items: it wants large groups)
        self.default_local_size = (128 if intel else 8) if is_cpu else None
        # Intel's runtime vectorises work items: rare-case branches of the
        # scalar kernel are made uniform with sub_group_any (else its
        # vectoriser executes their bodies masked in every step)
        self.subgroup_any = intel and self.width == 1

    @property
    def fp64(self) -> bool:
        return has_fp64(self.device)

    @property
    def name(self) -> str:
        """'device name (platform name)'."""
        return f"{self.device.name.strip()} ({self.device.platform.name.strip()})"

    def defines(self, **extra) -> dict:
        """Build defines for this engine (precision, width) plus ``extra``."""
        d = {"PYB_W": self.width}
        if self.subgroup_any:
            d["PYB_SGANY"] = 1
        if self.precision == "single":
            d["PYB_SINGLE"] = True
        d.update(self.options)
        d.update(extra)
        return d

    def program(self, name: str = "walkers.cl", **extra):
        """The cached program ``name`` built with this engine's defines + extra."""
        try:
            return get_program(self.context, name, self.defines(**extra))
        except EngineError:
            raise

    def __repr__(self):
        return f"Engine({self.name!r}, precision={self.precision!r}, width={self.width})"
