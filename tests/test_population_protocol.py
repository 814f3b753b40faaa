"""The population protocol (pybill.engine.protocol): the engine's and the
numpy population offer its members, and each declares exactly the
capabilities its signatures support -- the LWD driver decides from these
declarations, never by probing."""
import inspect

import numpy as np
import pytest
from population_kit import engine

from pybill.engine import Population
from pybill.engine import protocol as pr
from pybill.errors import UserError
from pybill.geometry import squash
from pybill.lwd.reference import ReferencePopulation

#: capability -> what makes it true of a class
PROBES = {pr.ADVANCE_OUT: lambda c: "out" in inspect.signature(c.advance).parameters,
          pr.GATHER_UNCHECKED: lambda c: "check" in inspect.signature(c.gather).parameters,
          pr.HISTORY_BY_SLOT: lambda c: "history_trace" in inspect.signature(c).parameters,
          pr.HISTORY_SLOTS: lambda c: "history_slots" in inspect.signature(c).parameters,
          pr.RESTART_STEP: lambda c: "step" in inspect.signature(c).parameters,
          pr.DEVICE_SURFACE: lambda c: callable(getattr(c, "commit_steps", None))}


@pytest.mark.parametrize("cls", [Population, ReferencePopulation])
def test_declared_capabilities_are_what_the_class_offers(cls):
    assert set(PROBES) == pr.CAPABILITIES
    caps = pr.capabilities_of(cls)
    assert caps == {c for c, probe in PROBES.items() if probe(cls)}, cls.__name__
    t = squash(0.6, 1.6)
    pop = cls(engine() if cls.needs_engine else None, t, np.full(8, 0.3), np.linspace(-0.5, 0.5, 8), eps=1e-3,
              history_len=2)
    assert isinstance(pop, pr.PopulationProtocol)
    assert pop.advance(1).shape == (8,)


def test_the_engine_population_offers_everything_and_the_reference_what_it_has():
    assert pr.capabilities_of(Population) == pr.CAPABILITIES
    assert pr.capabilities_of(ReferencePopulation) == {pr.HISTORY_BY_SLOT, pr.RESTART_STEP}


def test_an_unknown_capability_is_an_error():
    class Odd:
        capabilities = frozenset({"teleport"})
    with pytest.raises(UserError, match="unknown capabilities .'teleport'."):
        pr.capabilities_of(Odd)
    assert pr.capabilities_of(object) == frozenset()
