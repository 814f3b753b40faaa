"""The OpenCL walker engine: populations of noisy walkers and their tangent
vectors, advanced in parallel on any OpenCL device (see README.md).

    from pybill.engine import Engine, Population, TestMap, list_devices
"""
import os as _os

if _os.environ.get("PYBILL_INTEL", "") not in ("", "0"):
    from .intel_setup import enable as _enable_intel

    _enable_intel()

from .device import DeviceInfo, list_devices, select_device
from .engine import Engine
from .errors import EngineError
from .population import Population, PopulationState
from .systems import TestMap, pack_tables

__all__ = ["Engine", "EngineError", "Population", "PopulationState", "TestMap", "list_devices",
           "select_device", "DeviceInfo", "pack_tables"]
