"""The engine's error type."""


class EngineError(RuntimeError):
    """No usable OpenCL device: no platform, no fp64, or a build failure.

    The message says what is missing and what to try instead (another
    device, ``precision="single"``, or ``PYOPENCL_CTX``)."""
