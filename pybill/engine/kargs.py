"""Kernel signatures, declared once: the name and type of every argument of
every kernel the host launches, in the order of its C signature.

``Signature(name, args)`` lists (argument name, type) pairs: ``BUF`` for a
buffer (a ``__global`` pointer), a numpy dtype for a scalar, or ``REAL``
for a scalar of the engine's precision (``real`` in the kernels).
``sig.bind(program, real)`` gives a ``Launcher``: the kernel with its
scalar types declared once (pyopencl's ``set_scalar_arg_dtypes``), so that
a launch is one pyopencl call -- no per-argument type inference, no
positional index anywhere -- with every argument given by name::

    knl = ADVANCE.bind(prg, np.float64)
    knl(queue, (gsize,), None, k=..., p=..., nsteps=3, ...)

A missing or unknown name is an InternalError naming it.
``tests/test_engine_kargs.py`` checks every declaration against the
kernel's own argument names, read from the built program.
"""
from __future__ import annotations

import numpy as np

from ..errors import InternalError

__all__ = ["ADVANCE", "BUF", "COPY_WALKERS", "REAL", "RNG_CHECK", "Launcher", "Signature"]

#: a buffer argument (``__global`` pointer)
BUF = None
#: a scalar of the engine's precision (``real``)
REAL = "real"


class Signature:
    """The arguments of kernel ``name``: ``args`` ((name, type), ...) in the
    order of its C signature (type: BUF, REAL or a numpy dtype)."""

    def __init__(self, name: str, args):
        self.name = name
        self.args = tuple((str(a), t if t in (BUF, REAL) else np.dtype(t)) for a, t in args)
        self.names = tuple(a for a, _ in self.args)
        if len(set(self.names)) != len(self.names):
            raise InternalError(f"kernel {name}: an argument name appears twice in {self.names}")

    def extended(self, *more) -> Signature:
        """This signature with the arguments ``more`` appended (a build
        switch that adds arguments at the end, e.g. PYB_GATHER)."""
        return Signature(self.name, self.args + tuple(more))

    def dtypes(self, real) -> list:
        """The scalar dtypes for ``set_scalar_arg_dtypes`` (None for buffers)."""
        return [np.dtype(real) if t is REAL else t for _, t in self.args]

    def dtypes_by_name(self, real) -> list:
        """[(argument name, dtype or None for a buffer), ...] in order."""
        return list(zip(self.names, self.dtypes(real)))

    def bind(self, program, real=np.float64) -> Launcher:
        """A Launcher of this kernel of the built ``program``; ``real``: the
        dtype of REAL scalars."""
        import pyopencl as cl
        return Launcher(self, cl.Kernel(program, self.name), real)


class Launcher:
    """A kernel whose scalar types are declared: ``launcher(queue, global,
    local, **arguments)`` enqueues it with the arguments by name (all of
    them: see ``Signature``) and returns the event."""

    def __init__(self, signature: Signature, kernel, real=np.float64):
        self.signature, self.kernel = signature, kernel
        kernel.set_scalar_arg_dtypes(signature.dtypes(real))
        self._names = signature.names

    def __call__(self, queue, global_size, local_size, **args):
        try:
            vals = [args[n] for n in self._names]
        except KeyError as e:
            raise InternalError(f"kernel {self.signature.name}: argument {e.args[0]!r} not given") from None
        if len(args) != len(vals):
            extra = sorted(set(args) - set(self._names))
            raise InternalError(f"kernel {self.signature.name} has no argument {extra[0]!r}")
        return self.kernel(queue, global_size, local_size, *vals)

    def work_group_size(self, device) -> int:
        """The largest work group this kernel runs in on ``device``."""
        import pyopencl as cl
        return int(self.kernel.get_work_group_info(cl.kernel_work_group_info.WORK_GROUP_SIZE, device))


u32, u64 = np.uint32, np.uint64

#: walkers.cl: advance (plain; see ADVANCE_GATHER, ADVANCE_FLIGHTS for the
#: arguments that PYB_GATHER and PYB_FLIGHTS append)
ADVANCE = Signature("advance", [
    ("k", BUF), ("p", BUF), ("v0g", BUF), ("v1g", BUF), ("tidx", BUF), ("ids", BUF), ("logA", BUF),
    ("pk", BUF), ("toff", BUF), ("nsteps", u32), ("step0", u64), ("seed", u64), ("eps", REAL),
    ("hk", BUF), ("hp", BUF), ("hcol", BUF), ("hstride", u32), ("hlen", u32), ("hevery", u32), ("nvec", u32),
    ("acc", u32)])
#: the arguments PYB_GATHER appends to advance (the fused copy of a resampling)
GATHER_ARGS = (("src", BUF), ("ko", BUF), ("po", BUF), ("v0o", BUF), ("v1o", BUF), ("tidx2", BUF),
               ("ids2", BUF), ("id_base", u64), ("keyed", u32))
#: the argument PYB_FLIGHTS appends to advance (after GATHER_ARGS)
FLIGHTS_ARGS = (("tlen", BUF),)
#: the arguments PYB_HOLES > 0 appends to advance (after FLIGHTS_ARGS): the hole
#: segments and each walker's escape hole, collision and flight time
HOLES_ARGS = (("hseg", BUF), ("esch", BUF), ("escn", BUF), ("esct", BUF))


def advance_signature(gather: bool, flights: bool, holes: bool = False) -> Signature:
    """The signature of walkers.cl's advance in a build with PYB_GATHER =
    ``gather``, PYB_FLIGHTS = ``flights`` and PYB_HOLES > 0 = ``holes``."""
    return ADVANCE.extended(*(GATHER_ARGS if gather else ()), *(FLIGHTS_ARGS if flights else ()),
                            *(HOLES_ARGS if holes else ()))


#: walkers.cl: copy_walkers
COPY_WALKERS = Signature("copy_walkers", [
    ("src", BUF), ("n", u32), ("k", BUF), ("p", BUF), ("v0", BUF), ("v1", BUF), ("tidx", BUF), ("ids", BUF),
    ("k2", BUF), ("p2", BUF), ("v02", BUF), ("v12", BUF), ("tidx2", BUF), ("ids2", BUF), ("id_base", u64),
    ("idmode", u32)])

#: rng_check.cl: rng_check
RNG_CHECK = Signature("rng_check", [("ids", BUF), ("seed", u64), ("n", u64), ("out_ref", BUF), ("out_vec", BUF),
                                    ("g", BUF)])
