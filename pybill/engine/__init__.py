"""The OpenCL walker engine: populations of noisy walkers and their tangent
vectors, advanced in parallel on any OpenCL device (see docs/engine.md).

    from pybill.engine import Engine, Population, TestMap, list_devices
"""
from .device import DeviceInfo, list_devices, select_device
from .engine import Engine
from .errors import EngineError
from .population import Population, PopulationState
from .systems import TestMap, pack_tables

__all__ = ["Engine", "EngineError", "Population", "PopulationState", "TestMap", "list_devices",
           "select_device", "DeviceInfo", "pack_tables"]
